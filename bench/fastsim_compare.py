"""bevtarget and FASTSim 3.1 side by side on FASTSim's shipped BEVs.

Needs the optional extra: ``pip install -e .[compare]`` (fastsim==3.1.0).

    python bench/fastsim_compare.py [--repeats 15]

For each FASTSim BEV (converted with ``bevtarget.validation.fastsim_bridge``) and each
cycle (UDDS and HWFET shipped with FASTSim, WLTC class 3b shipped with bevtarget), both
tools run in this process from a full battery; the table gives the consumption at the
battery (chemical energy, battery loss included) in Wh/km, the difference, and two
ablations of bevtarget that remove physics FASTSim does not model (L1: rotor inertia and
transmission drag torque; L2: also FASTSim's efficiency-vs-power curve as the drive-unit
loss map; L3: also starting at 90 % displayed SoC, where the battery's voltage ceiling no
longer limits regen; FASTSim's battery has no voltage). Then the WLTC energy breakdown of both tools, and the time per cycle run
(median of ``--repeats`` warm runs; FASTSim: ``SimDrive(veh, cyc)`` + ``run()``;
bevtarget: ``run_cycle(compiled, cycle)``; vehicle loading/compiling excluded from both;
both record their per-step histories, as they do by default).

The last line is one JSON object: per vehicle and cycle both consumptions, the times,
and ``speed_ratio_wltc`` (FASTSim time / bevtarget time, one WLTC, Tesla Model 3).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
import warnings

warnings.filterwarnings("ignore", category=DeprecationWarning)


def _median_time(fn, repeats: int) -> float:
    fn()  # warm
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15, help="timed repetitions per tool (median reported)")
    a = ap.parse_args()

    from bevtarget.validation import fastsim_bridge as fb

    if not fb.fastsim_available():
        print("FASTSim is not installed: pip install -e .[compare]   (fastsim==3.1.0)")
        print(json.dumps({"error": "fastsim not installed"}))
        return 2
    import fastsim

    from bevtarget.data.cycles import wltc_class3b
    from bevtarget.sim.compile import compile_vehicle
    from bevtarget.sim.run import run_cycle

    wltc = wltc_class3b()
    cycles = {"UDDS": (fb.cycle_from_fastsim("udds.csv"), fastsim.Cycle.from_resource("udds.csv")),
              "HWFET": (fb.cycle_from_fastsim("hwfet.csv"), fastsim.Cycle.from_resource("hwfet.csv")),
              "WLTC": (wltc, fb.cycle_to_fastsim(wltc))}
    out: dict = {"fastsim_version": fastsim.__version__, "python": platform.python_version(), "results": {},
                 "time_ms": {}, "breakdown_wltc_wh_per_km": {}}
    rows = []
    for res in fb.FASTSIM_BEVS:
        fsv = fb.fastsim_vehicle_dict(res)
        veh = fb.vehicle_from_fastsim(res, fsv)
        l1 = fb.fastsim_like(veh, res, fsv, level=1)
        l2 = fb.fastsim_like(veh, res, fsv, level=2)
        key = fb.PUBLIC_DATA[res].key
        out["results"][key] = {}
        for cname, (bcyc, fcyc) in cycles.items():
            f = fb.run_fastsim(res, fcyc)
            b = fb.run_bevtarget(veh, bcyc)
            b1 = fb.run_bevtarget(l1, bcyc)
            b2 = fb.run_bevtarget(l2, bcyc)
            b3 = fb.run_bevtarget(l2, bcyc, soc_start=0.9)
            fw, bw = f["chemical_wh_per_km"], b["chemical_wh_per_km"]
            diff = 100.0 * (bw - fw) / fw
            rows.append((key, cname, fw, bw, diff, b1["chemical_wh_per_km"], b2["chemical_wh_per_km"],
                         b3["chemical_wh_per_km"], f["distance_km"], b["distance_km"]))
            out["results"][key][cname] = {
                "fastsim_wh_per_km": fw, "bevtarget_wh_per_km": bw, "diff_pct": diff,
                "bevtarget_l1_wh_per_km": b1["chemical_wh_per_km"], "bevtarget_l2_wh_per_km": b2["chemical_wh_per_km"],
                "bevtarget_l3_wh_per_km": b3["chemical_wh_per_km"],
                "fastsim_terminal_wh_per_km": f["terminal_wh_per_km"],
                "bevtarget_terminal_wh_per_km": b["terminal_wh_per_km"],
                "bevtarget_audit_rel_error": b["audit_rel_error"]}
            if cname == "WLTC":
                out["breakdown_wltc_wh_per_km"][key] = {"fastsim": f["breakdown_wh_per_km"],
                                                        "bevtarget": b["breakdown_wh_per_km"],
                                                        "bevtarget_l2": b2["breakdown_wh_per_km"]}
        # timing on the WLTC, warm, same process
        cv = compile_vehicle(veh)
        fveh = fastsim.Vehicle.from_resource(res)
        fcyc = cycles["WLTC"][1]

        def run_fs(fveh=fveh, fcyc=fcyc):
            sd = fastsim.SimDrive(fveh, fcyc)
            sd.run()

        def run_bt(cv=cv):
            run_cycle(cv, wltc)

        t_fs = _median_time(run_fs, a.repeats)
        t_bt = _median_time(run_bt, a.repeats)
        out["time_ms"][key] = {"fastsim_ms": 1000 * t_fs, "bevtarget_ms": 1000 * t_bt, "ratio": t_fs / t_bt}

    print(f"FASTSim {fastsim.__version__} vs bevtarget: consumption at the battery (chemical) [Wh/km], full battery")
    print()
    print("| Vehicle | Cycle | FASTSim | bevtarget | Diff [%] | L1 | L2 | L3 | L3 diff [%] | km FASTSim / bevtarget |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for key, cname, fw, bw, diff, w1, w2, w3, kf, kb in rows:
        print(f"| {key} | {cname} | {fw:.1f} | {bw:.1f} | {diff:+.1f} | {w1:.1f} | {w2:.1f} | {w3:.1f} | "
              f"{100 * (w3 - fw) / fw:+.1f} | {kf:.3f} / {kb:.3f} |")
    print()
    print("WLTC energy breakdown [Wh/km] (FASTSim / bevtarget / bevtarget L2)")
    print()
    terms = ["aero_drag", "rolling_resistance", "friction_brake", "drive_unit_loss", "transmission_loss",
             "battery_loss", "auxiliaries", "tire_slip_loss"]
    print("| Vehicle | " + " | ".join(terms) + " |")
    print("|---|" + "---:|" * len(terms))
    for key, bd in out["breakdown_wltc_wh_per_km"].items():
        cells = []
        for t in terms:
            vals = [bd[k].get(t) for k in ("fastsim", "bevtarget", "bevtarget_l2")]
            cells.append(" / ".join("-" if v is None else f"{v:.1f}" for v in vals))
        print(f"| {key} | " + " | ".join(cells) + " |")
    print()
    print(f"Time per WLTC run, median of {a.repeats} warm runs")
    print()
    print("| Vehicle | FASTSim [ms] | bevtarget [ms] | FASTSim / bevtarget |")
    print("|---|---:|---:|---:|")
    for key, t in out["time_ms"].items():
        print(f"| {key} | {t['fastsim_ms']:.2f} | {t['bevtarget_ms']:.2f} | {t['ratio']:.1f} |")
    ref = fb.PUBLIC_DATA[fb.FASTSIM_BEVS[0]].key
    out["speed_ratio_wltc"] = out["time_ms"][ref]["ratio"]
    out["speed_ratio_wltc_vehicle"] = ref
    print()
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
