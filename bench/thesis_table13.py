"""The thesis's three reference architectures (spec Table 13) composed from the catalog,
and the shipped example sedan, side by side with the table.

    python bench/thesis_table13.py [--markdown]

Prints one table per vehicle (thesis value, ours, difference) and, on the last line, one
JSON object with every figure. The differences are explained in docs/VALIDATION.md §3.
"""

from __future__ import annotations

import argparse
import json

from bevtarget.architecture import compose_vehicle, parse_code
from bevtarget.procedures.status import FIGURE_LABELS, run_status
from bevtarget.vehicle.load import load_vehicle

# spec Table 13 (thesis), columns Sedan / SUV / Sport
TABLE13 = {
    "curb_mass_kg": (2000, 2326, 2412),
    "usable_energy_kwh": (46, 50, 116),
    "rollout_1ft_s": (0.290, 0.312, 0.269),
    "t_0_60mph_s": (3.5, 4.6, 2.7),
    "t_0_60mph_excl_rollout_s": (3.2, 4.2, 2.5),
    "t_0_100kmh_s": (3.7, 4.8, 2.8),
    "t_0_100kmh_excl_rollout_s": (3.4, 4.5, 2.6),
    "t_0_200kmh_s": (11.6, 17.3, 7.4),
    "t_0_200kmh_excl_rollout_s": (11.3, 17.0, 7.2),
    "quarter_mile_s": (11.6, 13.1, 10.1),
    "quarter_mile_excl_rollout_s": (11.3, 12.8, 9.9),
    "quarter_mile_exit_speed_kmh": (201, 177, 237),
    "wltc_range_km": (283, 266, 564),
    "wltc_consumption_battery_wh_per_km": (163, 188, 206),
    "wltc_powertrain_efficiency": (0.87, 0.88, 0.84),
    "wltc_front_torque_share": (0.50, 0.67, 0.33),
    "top_speed_kmh": (266, 262, 277),
    "cs150_range_km": (164, 145, 360),
}
CODES = {"Sedan": "1111111011011", "SUV": "5222211011021", "Sport": "8333333022012"}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--markdown", action="store_true", help="print markdown tables (for docs/VALIDATION.md)")
    args = ap.parse_args()
    cases = [("Sedan (example file sedan.yaml)", "sedan", 0)] + [
        (f"{name} ({code}, catalog)", code, i) for i, (name, code) in enumerate(CODES.items())]
    out = {}
    for title, ref, col in cases:
        v = load_vehicle(ref) if ref == "sedan" else compose_vehicle(parse_code(ref))
        st = run_status(v)
        rows = []
        for key, vals in TABLE13.items():
            thesis = vals[col]
            ours = st.figures.get(key)
            diff = None if ours is None else (ours - thesis) / thesis * 100
            rows.append((key, thesis, ours, diff, st.reasons.get(key, "")))
        out[ref] = {k: {"thesis": t, "ours": o} for k, t, o, _, _ in rows}
        out[ref]["top_speed_limiter"] = st.info.get("top_speed.top_speed_limiter")
        if args.markdown:
            print(f"\n**{title}** — top speed limited by {st.info.get('top_speed.top_speed_limiter')}\n")
            print("| figure | thesis | bevtarget | difference |")
            print("|---|---:|---:|---:|")
            for k, t, o, d, why in rows:
                os_ = "—" if o is None else f"{o:.3g}" if abs(o) < 10 else f"{o:.1f}"
                ds = why or ("" if d is None else f"{d:+.1f} %")
                print(f"| {FIGURE_LABELS.get(k, k)} | {t:g} | {os_} | {ds} |")
        else:
            print(f"\n{title}: top speed limited by {st.info.get('top_speed.top_speed_limiter')}")
            for k, t, o, d, why in rows:
                os_ = "None" if o is None else f"{o:9.3f}"
                print(f"  {k:38s} thesis {t:9.3f}   ours {os_:>9s}   {why or ('' if d is None else f'{d:+6.1f} %')}")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
