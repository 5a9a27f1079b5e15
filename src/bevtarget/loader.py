"""The one loader: any reference to a vehicle, dispatched explicitly.

``load_vehicle`` sits on top of the layers that each know one kind of reference:

* a ``Vehicle`` is returned as it is;
* an existing file: a vehicle file (YAML/TOML, ``bevtarget.vehicle.load``);
* an existing folder: a vehicle definition folder, one Excel workbook per component
  (``bevtarget.io.vehicle_folder``);
* the name of a shipped example (``sedan``);
* an architecture code (``5222211011021``), composed from the component catalog
  (``bevtarget.architecture``).

Anything else raises ``InputError`` naming what was accepted, with the closest example
name. No resolver is registered by importing another module: the order above is the
whole dispatch.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from bevtarget.architecture import compose_vehicle, looks_like_code, parse_code
from bevtarget.errors import InputError
from bevtarget.io.vehicle_folder import load_vehicle_folder
from bevtarget.vehicle.load import example_names, load_example, load_vehicle_file
from bevtarget.vehicle.schema import Vehicle


def load_vehicle(ref: str | Path | Vehicle) -> Vehicle:
    """Load a vehicle from a file, a folder, an example name or an architecture code.

    Parameters
    ----------
    ref : str, Path or Vehicle
        A ``Vehicle`` (returned unchanged); a path to a ``.yaml``/``.yml``/``.toml``
        vehicle file; a vehicle definition folder (``vehicle.xlsx`` and one workbook per
        component); the name of a shipped example (``sedan``); or a 13-digit
        architecture code of the component catalog.

    Returns
    -------
    Vehicle
        The validated vehicle.

    Raises
    ------
    InputError
        When ``ref`` is none of these, or the file, folder or code is invalid (one line
        per problem, naming the file and field).
    """
    if isinstance(ref, Vehicle):
        return ref
    s = str(ref)
    p = Path(s)
    if p.is_file():
        return load_vehicle_file(p)
    if p.is_dir():
        return load_vehicle_folder(p)
    names = example_names()
    if s in names:
        return load_example(s)
    if looks_like_code(s):
        return compose_vehicle(parse_code(s))
    hint = difflib.get_close_matches(s, names, n=1)
    raise InputError(
        [
            f"'{s}' is not a vehicle file, a shipped example ({', '.join(names)})"
            + ", an architecture code or a vehicle definition folder"
            + (f"; did you mean '{hint[0]}'?" if hint else "")
        ]
    )


__all__ = ["load_vehicle"]
