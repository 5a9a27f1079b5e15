"""Shared CLI plumbing: one console, clean errors for user mistakes, JSON output."""

from __future__ import annotations

import functools
import json
import math
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import typer
from rich.console import Console

from bevtarget.errors import InputError
from bevtarget.io.jsonsafe import json_safe

console = Console()
err_console = Console(stderr=True)
F = TypeVar("F", bound=Callable[..., Any])


def user_errors(fn: F) -> F:
    """Turn InputError (and missing files) into a plain message and exit code 2, no traceback."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except InputError as exc:
            for line in exc.problems:
                err_console.print(f"[bold red]error:[/] {line}", highlight=False, soft_wrap=True)
            raise typer.Exit(2) from None
        except FileNotFoundError as exc:
            err_console.print(f"[bold red]error:[/] file not found: {exc.filename}", highlight=False)
            raise typer.Exit(2) from None

    return wrapper  # type: ignore[return-value]


def fmt_value(v: Any, digits: int = 3) -> str:
    """A number for a table: thousands separators for large values, ``digits`` significant
    figures for small ones, "—" for missing, yes/no for booleans."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}" if abs(v) >= 10000 else str(v)
    if not isinstance(v, float):
        try:
            v = float(v)
        except (TypeError, ValueError):
            return str(v)
    a = abs(v)
    if a >= 1000:
        return f"{v:,.0f}"
    if a >= 100:
        return f"{v:.1f}"
    if a >= 1:
        return f"{v:.{max(digits - 1, 0)}f}"
    return f"{v:.{digits}f}" if a >= 1e-3 or a == 0 else f"{v:.2e}"




def print_json(obj: Any) -> None:
    sys.stdout.write(json.dumps(json_safe(obj), indent=2, ensure_ascii=False) + "\n")
