"""Write analysis results (sensitivity, optimization, surrogate) to a folder or into a study.

Every result object of ``bevtarget.sensitivity`` and ``bevtarget.optimize`` becomes

* ``<stem>.xlsx``: one sheet per table (the sensitivity matrix, trends, %-changes; the
  Sobol/Morris indices; baseline / rule based / simulated / reliability; the Pareto front),
* ``<stem>.json``: its machine-readable twin (``to_json_dict``),
* ``<stem>.png`` (and more PNGs where a result has several plots).

:func:`save_to_study` writes them into ``<study folder>/analysis/``, records the main
table as a sheet of the study workbook (``Study.record_result``) and the run in the
study's log, so the study keeps every analysis.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any

import pandas as pd

from bevtarget.io.jsonsafe import json_safe


def _safe(stem: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", stem).strip("._")
    return s[:80] or "result"


def result_sheets(result: Any) -> dict[str, pd.DataFrame]:
    """The tables of a result, by sheet name."""
    if hasattr(result, "sheets"):
        return result.sheets()
    name = type(result).__name__
    if name in ("SobolResult", "MorrisResult"):
        out = {"indices": result.indices}
        if name == "SobolResult" and len(result.second_order):
            out["second order"] = result.second_order
        out["ranges"] = pd.DataFrame({"parameter": list(result.problem.names), "label": list(result.problem.labels),
                                      "lower [%]": [100 * b[0] for b in result.problem.bounds],
                                      "upper [%]": [100 * b[1] for b in result.problem.bounds]})
        out["info"] = pd.DataFrame({"note": list(result.notes) or [""]})
        return out
    if name == "InverseResult":
        ch = pd.DataFrame({"parameter": list(result.changes_pct), "change [%]": list(result.changes_pct.values()),
                           "new value": [result.new_values[k] for k in result.changes_pct]})
        info = pd.DataFrame({"item": ["feasible", "message", "method", "evaluations"] + ["note"] * len(result.notes),
                             "value": [result.feasible, result.message, result.method, result.n_evaluations]
                             + list(result.notes)})
        return {"targets": result.targets, "changes": ch, "side effects": result.side_effects, "info": info}
    if name == "ParetoResult":
        return {"pareto front": result.front, "evaluated": result.history,
                "info": pd.DataFrame({"item": ["objectives", "targets", "seed", "generations", "population",
                                               "evaluations"],
                                      "value": [", ".join(map(str, result.objectives)),
                                                ", ".join(map(str, result.targets)), result.seed, result.n_gen,
                                                result.pop_size, result.n_evaluations]})}
    if name == "Surrogate":
        return {"accuracy": result.accuracy, "info": pd.DataFrame({"item": list(result.meta),
                                                                   "value": [str(v) for v in result.meta.values()]})}
    if name == "SurrogatePrediction":
        return {"prediction": result.table, "features": pd.DataFrame({"feature": list(result.features),
                                                                      "value": list(result.features.values())})}
    if isinstance(result, pd.DataFrame):
        return {"result": result}
    raise TypeError(f"no tables known for {name}")


def result_json(result: Any) -> Any:
    if hasattr(result, "to_json_dict"):
        return result.to_json_dict()
    if isinstance(result, pd.DataFrame):
        return result.to_dict(orient="records")
    raise TypeError(f"no JSON form for {type(result).__name__}")


def _plots(result: Any, out: Path, stem: str) -> list[Path]:
    name = type(result).__name__
    if name == "UnivariateResult":
        files = [result.plot_heatmap(out / f"{stem}.png")]
        if len(result.vehicles) > 1:
            files += [result.plot_heatmap(out / f"{stem}_{k + 1}_{_safe(v)[:30]}.png", v)
                      for k, v in enumerate(result.vehicles)]
        return files
    if hasattr(result, "plot"):
        return [result.plot(out / f"{stem}.png")]
    return []


def _default(o: Any) -> Any:
    import math

    import numpy as np

    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and (math.isnan(o) or math.isinf(o)):
        return None
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)




def write_result(result: Any, out: Path, stem: str, *, plots: bool = True) -> list[Path]:
    """Write ``<stem>.xlsx``, ``<stem>.json`` and PNG plots of ``result`` into ``out`` (each file atomic)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = _safe(stem)
    files = []
    xl = out / f"{stem}.xlsx"
    tmp = out / f".{stem}.tmp.xlsx"
    with pd.ExcelWriter(tmp, engine="openpyxl") as xw:
        for sheet, df in result_sheets(result).items():
            df.to_excel(xw, sheet_name=_safe(sheet).replace("_", " ")[:31] or "sheet",
                        index=not isinstance(df.index, pd.RangeIndex))
    os.replace(tmp, xl)
    files.append(xl)
    js = out / f"{stem}.json"
    tmpj = out / f".{stem}.tmp.json"
    tmpj.write_text(json.dumps(json_safe(result_json(result)), indent=1, default=_default, ensure_ascii=False),
                    encoding="utf-8")
    os.replace(tmpj, js)
    files.append(js)
    if plots:
        files += _plots(result, out, stem)
    return files


def save_to_study(study: Any, kind: str, result: Any, *, stem: str | None = None, summary: str = "",
                  folder: str | Path | None = None) -> list[Path]:
    """Write ``result`` into ``<study>/analysis/`` and log it in the study.

    Parameters
    ----------
    study : Study or str
        A ``bevtarget.targeting.study.Study`` or its name (opened from ``folder`` / the default studies folder).
    kind : str
        ``sensitivity``, ``sobol``, ``morris``, ``rule_based``, ``inverse``, ``pareto``, ``surrogate``.
    result : object
        The result to write.
    stem : str, optional
        File stem (default ``kind``); an existing file of that stem is replaced.
    summary : str
        One line for the study log.
    """
    from bevtarget.targeting.study import Study

    st = study if isinstance(study, Study) else Study.open(str(study), folder=folder)
    out = st.folder / "analysis"
    files = write_result(result, out, stem or kind)
    rel = [str(p.relative_to(st.folder)) for p in files]
    st.add_log(kind, (summary + "; " if summary else "") + "wrote " + ", ".join(rel))
    # the main table also becomes a sheet of the study workbook (and of its JSON twin)
    sheets = result_sheets(result)
    main = next(iter(sheets.values()))
    if not isinstance(main.index, pd.RangeIndex):
        main = main.reset_index()
    st.record_result((stem or kind)[:31], main, [summary or f"{kind}: see {', '.join(rel)}"], save=False)
    st.save()
    return files
