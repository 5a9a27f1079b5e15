"""Streamlit helpers and widgets shared by the stages and the shell.

Kept widget values, messages, number formats, and the widgets more than one page shows:
the database build panel, the vehicle summary, the target-check table, parameter labels,
the analysis workers setting and saving an analysis into the study. Pages import this
module (never each other or the shell); the shell imports the pages.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pandas as pd
import streamlit as st

from bevtarget.app import services
from bevtarget.app.state import Flow
from bevtarget.errors import InputError

KEEP = "k."  # prefix of widget keys whose values survive a change of stage


def keep_widget_values() -> None:
    """Streamlit forgets the value of a widget that is not drawn in a run (another stage is shown).

    Re-assigning the values of the app's input widgets at the top of every run keeps them, so
    a user who goes back to stage 1 finds the targets as they left them.
    """
    for k in list(st.session_state.keys()):
        if isinstance(k, str) and k.startswith(KEEP):
            st.session_state[k] = st.session_state[k]


def default(key: str, value: Any) -> str:
    """Give widget ``key`` its first value (once per session); returns the key."""
    if key not in st.session_state:
        st.session_state[key] = value
    return key


def valid_options(key: str, options: list[Any], multi: bool = False) -> None:
    """Drop a kept value that is no longer among a select widget's options (e.g. after a new vehicle)."""
    if key not in st.session_state:
        return
    cur = st.session_state[key]
    if multi:
        keep = [c for c in (cur or []) if c in options]
        if keep != list(cur or []):
            st.session_state[key] = keep
    elif cur not in options:
        st.session_state[key] = options[0] if options else None


def flow() -> Flow:
    if "flow" not in st.session_state:
        st.session_state["flow"] = Flow()
    return st.session_state["flow"]


def go_to(stage: str) -> None:
    st.session_state["nav"] = stage


_MD_SPECIAL = re.compile(r"([\\`*_\[\]#|<>~$:])")


def md(text: Any) -> str:
    """User- or file-provided text made safe for ``st.markdown`` (no links, no formatting)."""
    return _MD_SPECIAL.sub(r"\\\1", str(text))


def show_input_error(exc: InputError, title: str = "") -> None:
    """The problems of an InputError as one red box, one plain line each."""
    lines = [md(p) for p in exc.problems] or ["(no detail)"]
    head = f"**{md(title)}**\n\n" if title else ""
    st.error(head + "\n".join(f"- {line}" for line in lines))


@contextmanager
def user_errors(title: str = "") -> Iterator[None]:
    """Show an InputError raised inside the block as a message instead of a traceback."""
    try:
        yield
    except InputError as exc:
        show_input_error(exc, title)


def fmt(v: Any, digits: int = 4) -> str:
    """A number for a table cell: ``—`` for missing, 4 significant digits, thousands separated."""
    if v is None:
        return "—"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not math.isfinite(f):
        return "—"
    if abs(f) >= 1e4:
        return f"{f:,.0f}"
    return f"{f:.{digits}g}"


def labelled(df: pd.DataFrame, label: Callable[[str], str]) -> pd.DataFrame:
    """A copy with display labels ("Name [unit]") as column names."""
    out = df.copy()
    out.columns = [label(str(c)) for c in out.columns]
    return out


def run_with_progress(title: str, fn: Callable[[Callable[[int, int], None]], Any], done_text: str = "") -> Any:
    """Run ``fn(progress_callback)`` inside an ``st.status`` box with a progress bar.

    ``progress_callback(done, total)`` updates the bar; the box closes as complete, or stays
    open with the error message when ``fn`` raises an InputError (which is re-raised).
    """
    with st.status(title, expanded=True) as box:
        bar = st.progress(0.0, text="starting…")

        def cb(done: int, total: int) -> None:
            frac = 0.0 if total <= 0 else min(max(done / total, 0.0), 1.0)
            bar.progress(frac, text=f"{done} of {total}")

        try:
            out = fn(cb)
        except InputError:
            box.update(label=f"{title}: stopped", state="error", expanded=True)
            raise
        bar.progress(1.0, text="done")
        box.update(label=done_text or f"{title}: done", state="complete", expanded=False)
    return out


# --------------------------------------------------------------------------- shared widgets
def build_panel(path: Path, key: str) -> None:
    """Build (or complete) the database at ``path`` with a progress bar (the same build as the CLI)."""
    default(f"k.db_limit_{key}", 0)
    st.number_input("Build only the first N architectures of the space (0 = all of them; a small number gives "
                    "a quick trial database)", min_value=0, max_value=100000, step=10, key=f"k.db_limit_{key}")
    if st.button("Build the architecture database", key=f"btn_build_{key}", type="primary"):
        limit = int(st.session_state.get(f"k.db_limit_{key}") or 0) or None
        try:
            report = run_with_progress(
                f"Simulating the architectures into {path.name}",
                lambda cb: services.build_database(path, cb, limit=limit),
                "Database built")
        except InputError as exc:
            show_input_error(exc, "The database could not be built")
            return
        st.success(f"{report.computed} architectures simulated ({report.ok} ok, {report.failed} failed) in "
                   f"{report.build_s:.0f} s; the database holds {report.complete}.")


def vehicle_summary(vehicle: Any, reference: Any = None) -> None:
    """The vehicle's main parameters (and the change from ``reference`` when given)."""
    from bevtarget.targeting.targets import label
    from bevtarget.targeting.validate import vehicle_values

    vals = vehicle_values(vehicle)
    ref = vehicle_values(reference) if reference is not None else {}
    rows = []
    for k, v in vals.items():
        lab = label(k)
        scale = 1.0
        if k.startswith("peak_power"):  # W -> kW for display
            lab, scale = lab.replace("[W]", "[kW]"), 1e-3
        row = {"Parameter": lab, "Value": fmt(None if v is None else v * scale)}
        if reference is not None:
            r = ref.get(k)
            row["Architecture"] = fmt(None if r is None else r * scale)
            row["Changed"] = "yes" if r is not None and v is not None and abs(float(v) - float(r)) > 1e-12 * max(
                1.0, abs(float(r))) else ""
        rows.append(row)
    rows.insert(0, {"Parameter": "Tires front / rear", "Value": f"{vehicle.front.tire.size} / {vehicle.rear.tire.size}",
                    **({"Architecture": f"{reference.front.tire.size} / {reference.rear.tire.size}", "Changed": ""}
                       if reference is not None else {})})
    st.dataframe(pd.DataFrame(rows), hide_index=True, width="stretch", height=35 * (len(rows) + 1) + 3)


def checks_frame(checks: list[Any]) -> pd.DataFrame:
    """Target checks as a display table (units in the headers' cells)."""
    rows = []
    for c in checks:
        rows.append({"Target": c.label, "Min": fmt(c.min_value), "Max": fmt(c.max_value),
                     "Value": fmt(c.value), "Met": "✓ met" if c.met else "✗ missed",
                     "Margin": "—" if c.margin is None else f"{c.margin:+.4g} {c.unit}".strip(),
                     "Checked at": c.stage, "Note": c.note})
    return pd.DataFrame(rows)


def param_label(name: str) -> str:
    """Display label of a design parameter (``bevtarget.sensitivity.parameters``)."""
    from bevtarget.sensitivity.parameters import get_parameter

    return get_parameter(name).label


def record(study: Any, kind: str, result: Any, summary: str) -> None:
    """Write an analysis into the study (``<study>/analysis/``, logged), as ``--study`` does in the CLI."""
    from bevtarget.sensitivity.results import save_to_study

    with st.spinner("Saving the result in the study…"):
        save_to_study(study, kind, result, summary=summary)


def workers() -> int | None:
    """Worker processes for the analyses (the sidebar setting; None: all cores)."""
    n = int(st.session_state.get("k.workers", 0) or 0)
    return n or None
