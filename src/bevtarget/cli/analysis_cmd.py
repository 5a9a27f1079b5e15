"""``bevtarget sensitivity ...``, ``bevtarget optimize ...``, ``bevtarget surrogate ...``.

Stages 4 and 5 of the thesis's procedure (spec 3.4, 3.5) and what goes beyond it:
univariate and global sensitivity, rule-based prediction, inverse target solve,
multi-objective optimization, and a surrogate fitted on the database. Every command
prints tables with units, ``--json`` prints one JSON object instead, ``--out DIR``
writes Excel, JSON and PNG plots, ``--study NAME`` saves them into a study.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import typer
from rich.markup import escape
from rich.table import Table

from bevtarget.cli.common import checked_out_dir, console, err_console, print_json, user_errors
from bevtarget.cli.common import fmt_value as _fmt
from bevtarget.errors import InputError

sensitivity_app = typer.Typer(help="Sensitivity of the status to design parameters: the thesis's univariate "
                              "matrix (spec 3.4), Sobol indices and Morris screening.", no_args_is_help=True)
optimize_app = typer.Typer(help="Vehicle optimization (spec 3.5): rule-based prediction, inverse target solve, "
                           "multi-objective Pareto front.", no_args_is_help=True)
surrogate_app = typer.Typer(help="A machine-learning surrogate of the status fitted on the architecture database: "
                            "instant what-if answers with an uncertainty, validated by simulation.",
                            no_args_is_help=True)

_NUM = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"




def _row(table: Table, *cells: Any) -> None:
    """Add a row with every cell escaped (labels hold units in brackets, e.g. [km], which rich reads as markup)."""
    table.add_row(*[escape(str(c)) for c in cells])


def _split(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _kv(item: str, what: str) -> tuple[str, str]:
    if "=" not in item:
        raise InputError([f"{what} '{item}': write NAME=VALUE"])
    k, v = item.split("=", 1)
    return k.strip(), v.strip()


def _pct(text: str, where: str) -> float:
    t = text.strip().rstrip("%").strip()
    if not re.fullmatch(_NUM, t):
        raise InputError([f"{where}: '{text}' is not a number (percent, e.g. +3 or -2.5)"])
    return float(t)


def _range(text: str, where: str) -> tuple[float, float]:
    parts = text.split(":")
    if len(parts) != 2:
        raise InputError([f"{where}: write LOWER:UPPER in percent, e.g. -5:10 (got '{text}')"])
    return _pct(parts[0], where), _pct(parts[1], where)


def _write(result: Any, out: Path | None, study: str | None, kind: str, stem: str, summary: str,
           as_json: bool) -> list[Path]:
    files: list[Path] = []
    if out is not None:
        from bevtarget.sensitivity.results import write_result

        files += write_result(result, out, stem)
    if study:
        from bevtarget.sensitivity.results import save_to_study

        files += save_to_study(study, kind, result, stem=stem, summary=summary)
    if files and not as_json:
        console.print(f"[dim]wrote {len(files)} files: {', '.join(str(f) for f in files)}[/]", highlight=False)
    return files


def _progress(as_json: bool) -> bool:
    import sys

    return sys.stderr.isatty() and not as_json


def _vehicles(refs: list[str], reference: str | None) -> list[Any]:
    if reference:
        if reference.lower() != "thesis":
            raise InputError([f"--reference '{reference}': the only reference set is 'thesis' (spec Table 13)"])
        from bevtarget.optimize.rule_based import reference_vehicles

        return list(reference_vehicles()) + list(refs)
    if not refs:
        raise InputError(["give a VEHICLE (file, example name such as 'sedan', architecture code or vehicle folder) "
                          "or --reference thesis"])
    return list(refs)


def _short(param: str) -> str:
    from bevtarget.sensitivity.parameters import get_parameter

    p = get_parameter(param)
    return p.aliases[0] if p.aliases else p.name


def register(app: typer.Typer) -> None:
    """Add the sensitivity, optimize and surrogate command groups."""

    # ================================================================= sensitivity
    @sensitivity_app.command("params")
    @user_errors
    @checked_out_dir
    def params_cmd(
        vehicle: str = typer.Argument(None, help="Show the values on this vehicle too"),
        as_json: bool = typer.Option(False, "--json", help="Print JSON"),
    ) -> None:
        """List the design parameters: name, unit, default variations and range, coupled effects."""
        from bevtarget.loader import load_vehicle
        from bevtarget.sensitivity.parameters import describe_parameters

        v = load_vehicle(vehicle) if vehicle else None
        rows = describe_parameters(v)
        if as_json:
            print_json(rows)
            return
        t = Table(title="Design parameters (changes are relative, in %)")
        for c in ("Name", "Label", "Default variations [%]", "Range [%]", "Coupled effect", "Aliases"):
            t.add_column(c, overflow="fold")
        if v is not None:
            t.add_column(f"Value on {v.name}")
        for r in rows:
            cells = [r["name"], r["label"], ", ".join(f"{x:+g}" for x in r["variations_pct"]),
                     f"{r['range_pct'][0]:+g} … {r['range_pct'][1]:+g}",
                     "pack mass -> curb mass" if r["couples_mass"] else "", ", ".join(r["aliases"])]
            if v is not None:
                cells.append(r["not_applicable"] or _fmt(r["value"], 4))
            _row(t, *cells)
        console.print(t)

    @sensitivity_app.command("matrix")
    @user_errors
    @checked_out_dir
    def matrix_cmd(
        vehicles: list[str] = typer.Argument(None, help="Vehicle(s); several are averaged (the thesis averaged "
                                             "its sedan, SUV and sport)"),
        reference: str = typer.Option(None, "--reference", help="'thesis': the three spec Table 13 architectures"),
        params: str = typer.Option("", "--params", "-p", help="Comma-separated parameters (default: all; see "
                                   "`bevtarget sensitivity params`)"),
        vary: list[str] = typer.Option([], "--vary", help="NAME=v1,v2,... variations in percent, e.g. cx=-5,-2,2,5 "
                                       "(repeatable)"),
        outputs: str = typer.Option("", "--outputs", "-o", help="Comma-separated figure keys (default: all)"),
        decoupled: bool = typer.Option(False, "--decoupled", help="Keep the curb mass when cell counts change "
                                       "(default: coupled, the pack mass follows)"),
        vehicle_view: str = typer.Option(None, "--show", help="Show this vehicle's matrix instead of the mean"),
        changes: bool = typer.Option(False, "--changes", help="Print the %-change table per variation too"),
        workers: int = typer.Option(None, "--workers", help="Local worker processes (default: all cores)"),
        scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler address tcp://host:8786, or 'local'"),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object"),
        out: Path = typer.Option(None, "--out", help="Write Excel, JSON and the heatmap PNG here"),
        study: str = typer.Option(None, "--study", help="Save the result into this study"),
    ) -> None:
        """Univariate sensitivity (spec 3.4): %-change of every figure, trend and sensitivity matrix."""
        from bevtarget.sensitivity.univariate import univariate

        vs = _vehicles(list(vehicles or []), reference)
        var: dict[str, list[float]] = {}
        for item in vary:
            k, v = _kv(item, "--vary")
            var[k] = [_pct(x, f"--vary {k}") for x in _split(v)]
        res = univariate(vs, _split(params) or None, variations=var or None, outputs=_split(outputs) or None,
                         coupled=not decoupled, workers=workers, scheduler=scheduler, progress=_progress(as_json))
        stem = "sensitivity_" + ("thesis_reference" if reference and not vehicles else "_".join(res.vehicles)[:50])
        _write(res, out, study, "sensitivity", stem,
               f"univariate sensitivity of {', '.join(res.vehicles)}", as_json)
        if as_json:
            print_json(res.to_json_dict())
            return
        who = vehicle_view or None
        m = res.matrix(who)
        tr = res.trend(who)
        from bevtarget.sensitivity.univariate import TREND_SYMBOLS

        title = (f"Sensitivity [% / %] of {who or ('mean of ' + ', '.join(res.vehicles) if len(res.vehicles) > 1 else res.vehicles[0])}"
                 f" ({'coupled' if res.coupled else 'decoupled'}; ↑↓ trend, = flat, ~ non-monotonic)")
        t = Table(title=escape(title), show_lines=False)
        t.add_column("Figure", overflow="fold")
        for p in m.columns:
            t.add_column(_short(p), justify="right")
        from bevtarget.sensitivity.evaluate import figure_label

        for f in m.index:
            _row(t, figure_label(f), *[f"{_fmt(m.loc[f, p], 2)}{TREND_SYMBOLS.get(tr.loc[f, p], '')}"
                                         for p in m.columns])
        console.print(t)
        if changes:
            c = res.changes(who)
            t2 = Table(title="%-change of each figure per variation")
            t2.add_column("Parameter")
            t2.add_column("Applied [%]", justify="right")
            for f in c.columns[1:]:
                t2.add_column(f, justify="right", overflow="fold")
            for (p, _), row in c.iterrows():
                _row(t2, _short(p), _fmt(row["applied_pct"], 2), *[_fmt(row[f], 2) for f in c.columns[1:]])
            console.print(t2)
        for n in res.notes:
            console.print(f"[dim]note: {escape(n)}[/]", highlight=False)
        console.print(f"[dim]{res.n_statuses} statuses in {res.elapsed_s:.1f} s[/]")

    def _global_common(kind: str, vehicle: str, outputs: str, params: str, ranges: list[str]) -> tuple[
            list[str], list[str] | None, dict[str, tuple[float, float]]]:
        outs = _split(outputs)
        if not outs:
            raise InputError([f"{kind}: give --outputs, e.g. --outputs wltc_range_km,t_0_100kmh_s"])
        rng = {}
        for item in ranges:
            k, v = _kv(item, "--range")
            rng[k] = _range(v, f"--range {k}")
        return outs, _split(params) or None, rng

    def _print_indices(df: Any, cols: list[tuple[str, str]], title: str) -> None:
        from bevtarget.sensitivity.evaluate import figure_label

        for out_key, g in df.groupby("output", sort=False):
            t = Table(title=escape(f"{title}: {figure_label(out_key)}"))
            t.add_column("Parameter")
            for _, lab in cols:
                t.add_column(lab, justify="right")
            for _, r in g.iterrows():
                _row(t, r["parameter"], *[_fmt(r[c], 3) for c, _ in cols])
            console.print(t)

    @sensitivity_app.command("sobol")
    @user_errors
    @checked_out_dir
    def sobol_cmd(
        vehicle: str = typer.Argument(..., help="Vehicle (file, example, architecture code, folder)"),
        outputs: str = typer.Option("", "--outputs", "-o", help="Comma-separated figure keys"),
        params: str = typer.Option("", "--params", "-p", help="Comma-separated parameters (default: all)"),
        ranges: list[str] = typer.Option([], "--range", help="NAME=LOWER:UPPER in percent, e.g. cx=-5:5"),
        n: int = typer.Option(256, "--n", help="Base sample size N (power of 2); cost N x (D + 2) statuses"),
        seed: int = typer.Option(0, "--seed", help="Seed of the sample and bootstrap"),
        second_order: bool = typer.Option(False, "--second-order", help="Pairwise indices too (cost N x (2D + 2))"),
        decoupled: bool = typer.Option(False, "--decoupled", help="Keep the curb mass when cell counts change"),
        checkpoint: Path = typer.Option(None, "--checkpoint", help=".npz file to resume an interrupted study"),
        workers: int = typer.Option(None, "--workers"),
        scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler address, or 'local'"),
        as_json: bool = typer.Option(False, "--json"),
        out: Path = typer.Option(None, "--out", help="Write Excel, JSON and the index plot PNG here"),
        study: str = typer.Option(None, "--study"),
    ) -> None:
        """Sobol first- and total-order indices with confidence intervals (SALib)."""
        from bevtarget.sensitivity.global_ import vehicle_sobol

        outs, plist, rng = _global_common("sobol", vehicle, outputs, params, ranges)
        res = vehicle_sobol(vehicle, outs, plist, ranges_pct=rng or None, n=n, seed=seed, second_order=second_order,
                            coupled=not decoupled, workers=workers, scheduler=scheduler,
                            progress=_progress(as_json), checkpoint=checkpoint)
        _write(res, out, study, "sobol", "sobol", f"Sobol N={n}, {res.n_evaluations} statuses", as_json)
        if as_json:
            print_json(res.to_json_dict())
            return
        _print_indices(res.indices, [("S1", "S1"), ("S1_conf", "± S1"), ("ST", "ST"), ("ST_conf", "± ST"),
                                     ("interaction", "ST − S1")], "Sobol indices")
        for nt in res.notes:
            console.print(f"[dim]note: {escape(nt)}[/]", highlight=False)
        console.print(f"[dim]{res.n_evaluations} statuses in {res.elapsed_s:.1f} s[/]")

    @sensitivity_app.command("morris")
    @user_errors
    @checked_out_dir
    def morris_cmd(
        vehicle: str = typer.Argument(...),
        outputs: str = typer.Option("", "--outputs", "-o", help="Comma-separated figure keys"),
        params: str = typer.Option("", "--params", "-p"),
        ranges: list[str] = typer.Option([], "--range", help="NAME=LOWER:UPPER in percent"),
        trajectories: int = typer.Option(10, "--trajectories", "-r", help="Cost r x (D + 1) statuses"),
        levels: int = typer.Option(4, "--levels"),
        seed: int = typer.Option(0, "--seed"),
        decoupled: bool = typer.Option(False, "--decoupled"),
        workers: int = typer.Option(None, "--workers"),
        scheduler: str = typer.Option(None, "--scheduler"),
        as_json: bool = typer.Option(False, "--json"),
        out: Path = typer.Option(None, "--out"),
        study: str = typer.Option(None, "--study"),
    ) -> None:
        """Morris screening: μ* (importance) and σ (non-linearity / interactions)."""
        from bevtarget.sensitivity.global_ import vehicle_morris

        outs, plist, rng = _global_common("morris", vehicle, outputs, params, ranges)
        res = vehicle_morris(vehicle, outs, plist, ranges_pct=rng or None, trajectories=trajectories,
                             num_levels=levels, seed=seed, coupled=not decoupled, workers=workers,
                             scheduler=scheduler, progress=_progress(as_json))
        _write(res, out, study, "morris", "morris", f"Morris r={trajectories}", as_json)
        if as_json:
            print_json(res.to_json_dict())
            return
        _print_indices(res.indices, [("mu_star", "μ*"), ("mu_star_conf", "± μ*"), ("sigma", "σ"),
                                     ("mu_star_rel", "μ* / mean")], "Morris")
        for nt in res.notes:
            console.print(f"[dim]note: {escape(nt)}[/]", highlight=False)

    # ================================================================= optimize
    @optimize_app.command("rule")
    @user_errors
    @checked_out_dir
    def rule_cmd(
        vehicle: str = typer.Argument(None, help="Baseline vehicle (omit with --thesis-example)"),
        change: list[str] = typer.Option([], "--change", "-c", help="NAME=PERCENT, e.g. cx=+3 (repeatable)"),
        thesis_example: bool = typer.Option(False, "--thesis-example", help="The thesis's example: spec Table 25 "
                                            "baseline, Table 26 changes"),
        reference: str = typer.Option(None, "--reference", help="'thesis': average the curves over the three "
                                      "Table 13 architectures (default: vehicle-specific)"),
        no_simulate: bool = typer.Option(False, "--no-simulate", help="Only the rule-based prediction"),
        decoupled: bool = typer.Option(False, "--decoupled"),
        workers: int = typer.Option(None, "--workers"),
        as_json: bool = typer.Option(False, "--json"),
        out: Path = typer.Option(None, "--out"),
        study: str = typer.Option(None, "--study"),
    ) -> None:
        """Rule-based prediction (spec 3.5.1): baseline / rule based / simulated / reliability."""
        from bevtarget.optimize.rule_based import (
            THESIS_TABLE26_CHANGES_PCT,
            rule_based,
            thesis_example_vehicle,
        )

        changes = {}
        for item in change:
            k, v = _kv(item, "--change")
            changes[k] = _pct(v, f"--change {k}")
        if thesis_example:
            base: Any = thesis_example_vehicle()
            changes = changes or dict(THESIS_TABLE26_CHANGES_PCT)
        elif vehicle:
            base = vehicle
        else:
            raise InputError(["give a VEHICLE or --thesis-example"])
        if not changes:
            raise InputError(["give at least one --change NAME=PERCENT, e.g. --change cx=+3"])
        rep = rule_based(base, changes, reference=reference, coupled=not decoupled, simulate=not no_simulate,
                         workers=workers, progress=_progress(as_json))
        _write(rep, out, study, "rule_based", "rule_based",
               f"rule based on {rep.vehicle}: mean reliability {100 * rep.mean_reliability:.2f} %", as_json)
        if as_json:
            print_json(rep.to_json_dict())
            return
        t = Table(title=escape(f"Rule based vs simulated, {rep.vehicle} ({rep.mode})"))
        for c in ("Figure", "Baseline", "Rule based", "Simulated", "Reliability [%]"):
            t.add_column(c, justify="left" if c == "Figure" else "right", overflow="fold")
        for _, r in rep.table.iterrows():
            _row(t, r["label"], _fmt(r["baseline"]), _fmt(r["rule_based"]), _fmt(r["simulated"]),
                      _fmt(100 * r["reliability"], 4) if r["reliability"] == r["reliability"] else "—")
        console.print(t)
        ch = ", ".join(f"{_short(p)} {c:+.2f} %" for p, c in rep.applied_pct.items() if c)
        console.print(escape(f"changes applied: {ch}"), highlight=False)
        if not no_simulate:
            console.print(f"mean reliability {100 * rep.mean_reliability:.3f} % over every figure, "
                          f"{100 * rep.mean_reliability_changed:.3f} % over the figures the change moves "
                          f"(thesis: 99.21 %); prediction {rep.predict_ms:.1f} ms, simulation "
                          f"{rep.simulate_s:.2f} s", highlight=False)
        for nt in rep.notes:
            console.print(f"[dim]note: {escape(nt)}[/]", highlight=False)

    @optimize_app.command("solve")
    @user_errors
    @checked_out_dir
    def solve_cmd(
        vehicle: str = typer.Argument(...),
        target: list[str] = typer.Option([], "--target", "-t", help="KEY>=VALUE / KEY<=VALUE / KEY==VALUE, e.g. "
                                         "wltc_range_km>=526 (repeatable)"),
        free: list[str] = typer.Option([], "--free", "-f", help="Free parameter NAME or NAME=LOWER:UPPER [%] "
                                       "(repeatable)"),
        tolerance: float = typer.Option(1e-3, "--xtol", help="Tolerance on the change [%]"),
        max_evaluations: int = typer.Option(300, "--max-evaluations"),
        decoupled: bool = typer.Option(False, "--decoupled"),
        as_json: bool = typer.Option(False, "--json"),
        out: Path = typer.Option(None, "--out"),
        study: str = typer.Option(None, "--study"),
    ) -> None:
        """Inverse solve: the change of the free parameters that meets the targets, by simulation."""
        from bevtarget.optimize.inverse import solve

        if not target:
            raise InputError(["give at least one --target, e.g. --target wltc_range_km>=526"])
        if not free:
            raise InputError(["give at least one --free parameter, e.g. --free cells_parallel"])
        fr: dict[str, tuple[float, float] | None] = {}
        for item in free:
            if "=" in item:
                k, v = _kv(item, "--free")
                fr[k] = _range(v, f"--free {k}")
            else:
                fr[item.strip()] = None
        from bevtarget.sensitivity.parameters import get_parameter

        bounds = {k: (r if r is not None else get_parameter(k).range_pct) for k, r in fr.items()}
        res = solve(vehicle, target, bounds, coupled=not decoupled, xtol_pct=tolerance,
                    max_evaluations=max_evaluations)
        _write(res, out, study, "inverse", "inverse", ("feasible: " if res.feasible else "infeasible: ")
               + ", ".join(f"{k} {v:+.2f} %" for k, v in res.changes_pct.items()), as_json)
        if as_json:
            print_json(res.to_json_dict())
            return
        console.print(("[bold green]feasible[/]" if res.feasible else "[bold red]not feasible[/]")
                      + f": {escape(res.message)}", highlight=False)
        t = Table(title="Needed change")
        for c in ("Parameter", "Change [%]", "New value"):
            t.add_column(c, justify="left" if c == "Parameter" else "right")
        for k, v in res.changes_pct.items():
            _row(t, get_parameter(k).label, f"{v:+.3f}", _fmt(res.new_values[k], 4))
        console.print(t)
        t = Table(title="Targets")
        for c in ("Target", "Baseline", "Achieved", "Met"):
            t.add_column(c, justify="left" if c == "Target" else "right")
        for _, r in res.targets.iterrows():
            _row(t, r["target"], _fmt(r["baseline"], 4), _fmt(r["achieved"], 4), "yes" if r["met"] else "no")
        console.print(t)
        if len(res.side_effects):
            se = res.side_effects[res.side_effects["change_pct"].abs() > 0.05]
            t = Table(title="What it costs the other figures (changes above 0.05 %)")
            for c in ("Figure", "Baseline", "After", "Change [%]"):
                t.add_column(c, justify="left" if c == "Figure" else "right", overflow="fold")
            for _, r in se.iterrows():
                _row(t, r["label"], _fmt(r["baseline"]), _fmt(r["solved"]), f"{r['change_pct']:+.2f}")
            console.print(t)
        for nt in res.notes:
            console.print(f"[dim]note: {escape(nt)}[/]", highlight=False)
        console.print(f"[dim]{res.n_evaluations} simulations ({res.method}) in {res.elapsed_s:.1f} s[/]")

    @optimize_app.command("pareto")
    @user_errors
    @checked_out_dir
    def pareto_cmd(
        vehicle: str = typer.Argument(..., help="Baseline; an architecture code enables --choice and cost_usd"),
        param: list[str] = typer.Option([], "--param", "-p", help="NAME or NAME=LOWER:UPPER [%] (repeatable)"),
        objective: list[str] = typer.Option([], "--objective", help="KEY:min or KEY:max, e.g. wltc_range_km:max, "
                                            "cost_usd:min (repeatable)"),
        target: list[str] = typer.Option([], "--target", "-t", help="Constraint KEY>=VALUE etc. (repeatable)"),
        choice: list[str] = typer.Option([], "--choice", help="Code field=codes, e.g. hvbs=5,6,7,8 (repeatable)"),
        pop: int = typer.Option(24, "--pop", help="Population size"),
        gen: int = typer.Option(10, "--gen", help="Generations"),
        seed: int = typer.Option(0, "--seed"),
        decoupled: bool = typer.Option(False, "--decoupled"),
        write_vehicles: Path = typer.Option(None, "--write-vehicles", help="Write every Pareto point as a "
                                            "vehicle definition folder under this folder"),
        workers: int = typer.Option(None, "--workers"),
        scheduler: str = typer.Option(None, "--scheduler"),
        as_json: bool = typer.Option(False, "--json"),
        out: Path = typer.Option(None, "--out", help="Write Excel, JSON and the Pareto plot PNG here"),
        study: str = typer.Option(None, "--study"),
    ) -> None:
        """Multi-objective optimization (NSGA-II): the Pareto front as a table and a plot."""
        from bevtarget.optimize.multiobjective import pareto_front
        from bevtarget.sensitivity.parameters import get_parameter

        if len(objective) < 1:
            raise InputError(["give --objective at least once, e.g. --objective wltc_range_km:max "
                              "--objective t_0_100kmh_s:min"])
        pr: dict[str, tuple[float, float]] = {}
        for item in param:
            if "=" in item:
                k, v = _kv(item, "--param")
                pr[k] = _range(v, f"--param {k}")
            else:
                pr[item.strip()] = get_parameter(item).range_pct
        ch: dict[str, list[int]] = {}
        for item in choice:
            k, v = _kv(item, "--choice")
            try:
                ch[k] = [int(x) for x in _split(v)]
            except ValueError:
                raise InputError([f"--choice {k}: give whole codes separated by commas (got '{v}')"]) from None
        res = pareto_front(vehicle, pr or None, objective, target, choices=ch or None, pop_size=pop, n_gen=gen,
                           seed=seed, coupled=not decoupled, workers=workers, scheduler=scheduler,
                           progress=_progress(as_json))
        written = []
        if write_vehicles is not None:
            for i in range(len(res.front)):
                written.append(str(res.write_vehicle(i, Path(write_vehicles) / f"pareto_{i:02d}", force=True)))
        _write(res, out, study, "pareto", "pareto", f"NSGA-II {pop}x{gen}, seed {seed}: {len(res.front)} points",
               as_json)
        if as_json:
            d = res.to_json_dict()
            d["vehicle_folders"] = written
            print_json(d)
            return
        t = Table(title=f"Pareto front ({len(res.front)} points of {res.n_evaluations} evaluated, seed {seed})")
        cols = ["point"] + (["code"] if ch else []) + [f"{p}_pct" for p in res.params] + \
            [o.key for o in res.objectives]
        for c in cols:
            t.add_column(c.replace("_pct", " [%]"), justify="right")
        for _, r in res.front.iterrows():
            _row(t, *[str(r[c]) if c in ("point", "code") else _fmt(r[c], 4) for c in cols])
        console.print(t)
        for w in written:
            console.print(f"[dim]vehicle folder: {w}[/]", highlight=False)
        for nt in res.notes:
            console.print(f"[dim]note: {escape(nt)}[/]", highlight=False)
        console.print(f"[dim]{res.elapsed_s:.1f} s[/]")

    # ================================================================= surrogate
    @surrogate_app.command("fit")
    @user_errors
    @checked_out_dir
    def fit_cmd(
        db: Path = typer.Option(None, "--db", help="Database file (default: the default database, built if missing)"),
        figures: str = typer.Option("", "--figures", help="Comma-separated figures (default: the main ones)"),
        test_fraction: float = typer.Option(0.2, "--test-fraction", help="Share of rows held out"),
        seed: int = typer.Option(0, "--seed"),
        save: Path = typer.Option(None, "--save", help="Where to write the model (default: "
                                  "$BEVTARGET_HOME/surrogate.joblib)"),
        as_json: bool = typer.Option(False, "--json"),
        out: Path = typer.Option(None, "--out"),
        study: str = typer.Option(None, "--study"),
    ) -> None:
        """Fit the surrogate on the database and report its held-out accuracy per figure."""
        from bevtarget.optimize.surrogate import fit_surrogate

        if not 0.05 <= test_fraction <= 0.5:
            raise InputError([f"--test-fraction must be between 0.05 and 0.5 (got {test_fraction})"])
        s = fit_surrogate(db, _split(figures) or None, test_fraction=test_fraction, seed=seed,
                          progress=_progress(as_json))
        path = s.save(save)
        _write(s, out, study, "surrogate", "surrogate", f"surrogate fitted on {s.meta['rows']} rows", as_json)
        if as_json:
            d = s.to_json_dict()
            d["path"] = str(path)
            print_json(d)
            return
        t = Table(title=f"Surrogate held-out accuracy ({s.meta['rows']} rows, {int(100 * test_fraction)} % held out)")
        for c in ("Figure", "R²", "MAPE [%]", "MAE", "90 % interval coverage"):
            t.add_column(c, justify="left" if c == "Figure" else "right")
        for _, r in s.accuracy.iterrows():
            _row(t, r["label"], _fmt(r["r2"], 4), _fmt(r["mape_pct"], 3), _fmt(r["mae"], 3),
                      _fmt(100 * r["coverage_90"], 3) + " %")
        console.print(t)
        console.print(f"saved to {path} ({s.meta['fit_s']:.1f} s)", highlight=False)

    def _values(items: list[str]) -> dict[str, float]:
        vals = {}
        for item in items:
            k, v = _kv(item, "--set")
            try:
                vals[k] = float(v)
            except ValueError:
                raise InputError([f"--set {k}: '{v}' is not a number (the new absolute value, e.g. "
                                  "drag_coefficient=0.25)"]) from None
        return vals

    @surrogate_app.command("predict")
    @user_errors
    @checked_out_dir
    def predict_cmd(
        code: str = typer.Argument(..., help="Architecture code, e.g. 5222211011021"),
        set_: list[str] = typer.Option([], "--set", help="NAME=VALUE, the parameter's new absolute value, e.g. "
                                       "drag_coefficient=0.25 (repeatable)"),
        model: Path = typer.Option(None, "--model", help="Surrogate file (default: $BEVTARGET_HOME/surrogate.joblib)"),
        validate: bool = typer.Option(False, "--validate", help="Also simulate and compare"),
        as_json: bool = typer.Option(False, "--json"),
        out: Path = typer.Option(None, "--out"),
    ) -> None:
        """Instant what-if: predicted figures with a 90 % interval (validate with --validate)."""
        from bevtarget.optimize.surrogate import load_surrogate

        s = load_surrogate(model)
        vals = _values(set_)
        if validate:
            df = s.validate(code, vals)
            if out is not None:
                from bevtarget.sensitivity.results import write_result

                write_result(df, out, "surrogate_validation", plots=False)
            if as_json:
                print_json({"code": code, "values": vals, "figures": df.to_dict(orient="records")})
                return
            t = Table(title=f"Surrogate vs simulation, {code}")
            for c in ("Figure", "Predicted", "90 % interval", "Simulated", "Error [%]", "Inside"):
                t.add_column(c, justify="left" if c == "Figure" else "right", overflow="fold")
            for _, r in df.iterrows():
                _row(t, r["label"], _fmt(r["predicted"]), f"{_fmt(r['low'])} … {_fmt(r['high'])}",
                          _fmt(r["simulated"]), _fmt(r["error_pct"], 3), "yes" if r["inside"] else "no")
            console.print(t)
            return
        p = s.predict(code, vals)
        if out is not None:
            from bevtarget.sensitivity.results import write_result

            write_result(p, out, "surrogate_prediction", plots=False)
        if as_json:
            print_json(p.to_json_dict())
            return
        t = Table(title=f"Surrogate prediction, {p.code} ({p.predict_ms:.1f} ms)")
        for c in ("Figure", "Predicted", "90 % interval"):
            t.add_column(c, justify="left" if c == "Figure" else "right", overflow="fold")
        for _, r in p.table.iterrows():
            _row(t, r["label"], _fmt(r["mean"]), f"{_fmt(r['low'])} … {_fmt(r['high'])}")
        console.print(t)
        for w in p.warnings:
            err_console.print(f"[yellow]note:[/] {escape(w)}", highlight=False)
        console.print("[dim]check by simulation: add --validate[/]")

    app.add_typer(sensitivity_app, name="sensitivity")
    app.add_typer(optimize_app, name="optimize")
    app.add_typer(surrogate_app, name="surrogate")
