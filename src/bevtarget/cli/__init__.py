"""The ``bevtarget`` command line. Each area registers its commands explicitly."""

from __future__ import annotations

import typer

from bevtarget.cli import analysis_cmd, app_cmd, catalog_cmd, db_cmd, specs_cmd, status_cmd, study_cmd

app = typer.Typer(
    name="bevtarget",
    help="Target setting for battery-electric vehicles: status simulation, architecture database, "
    "targets and priorities, sensitivity, optimization, validation.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)



@app.callback()
def _root() -> None:
    """bevtarget: run `bevtarget COMMAND --help` for each command."""


for _module in (status_cmd, catalog_cmd, db_cmd, study_cmd, analysis_cmd, app_cmd, specs_cmd):
    _module.register(app)


def main() -> None:
    app()
