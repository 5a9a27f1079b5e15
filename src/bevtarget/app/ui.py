"""Small Streamlit helpers shared by the stages: kept widget values, messages, number formats."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import pandas as pd
import streamlit as st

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
