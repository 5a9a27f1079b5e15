id: lg_m50
name: LG INR21700-M50 class 21700
description: >-
  Energy NMC811/graphite-SiOx 21700 cell (5.0 Ah). HVBS codes 5-8. No measured maps:
  OCV and R0/R1 are generated (docs/CATALOG.md). The generic OCV shape of
  bevtarget.components.maps is itself read from published pseudo-OCV curves of this cell
  (Chen et al., J. Electrochem. Soc. 167 (2020) 080534).
cell:
  name: LG M50 class 21700
  capacity_ah: 5.0
  nominal_voltage_v: 3.63
  min_voltage_v: 2.5
  max_voltage_v: 4.2
  max_continuous_discharge_a: 7.3
  max_pulse_discharge_a: 14.6
  max_continuous_charge_a: 4.85
  max_pulse_charge_a: 7.3
  pulse_duration_s: 10
  mass_kg: 0.069
  dc_resistance_ohm: 0.022
cost_usd_per_kwh: 108
sources:
  cell.capacity_ah: "LG INR21700-M50 (M50T) datasheet: nominal capacity 5000 mAh (minimum 4850 mAh)"
  cell.nominal_voltage_v: "LG INR21700-M50 datasheet: nominal voltage 3.63 V"
  cell.min_voltage_v: "LG INR21700-M50 datasheet: discharge cut-off 2.5 V"
  cell.max_voltage_v: "LG INR21700-M50 datasheet: charge voltage 4.2 V"
  cell.max_continuous_discharge_a: "LG INR21700-M50 datasheet: max continuous discharge 7.27 A (1.5C of the minimum capacity), rounded"
  cell.max_pulse_discharge_a: "engineering estimate: 14.6 A (2 x continuous, ~3C) for 10 s; the datasheet publishes no pulse rating; its 1.5C continuous rating is a conservative energy-cell rating, and 10 s pulses of 2-3C are the usual HPPC characterisation range of such cells; uncertain, it limits the performance of HVBS 5-8 (set 7.3 for the datasheet-only reading)"
  cell.max_continuous_charge_a: "LG M50T datasheet: max charge 4.85 A (1C of minimum capacity); standard charge 1.455 A (0.3C); older M50 revisions give 0.7C (3.4 A) max: uncertain"
  cell.max_pulse_charge_a: "engineering estimate: 7.3 A (1.5C) for 10 s regen pulses; not a datasheet value"
  cell.pulse_duration_s: "engineering estimate: 10 s pulse window, the usual HPPC pulse length"
  cell.mass_kg: "LG INR21700-M50 datasheet: max 69.25 g, rounded to 69 g"
  cell.dc_resistance_ohm: "engineering estimate: 22 mOhm DC at 50 % SoC, 25 degC; the datasheet gives an AC impedance bound only; energy 21700 cells show 20-30 mOhm DC"
  cost_usd_per_kwh: "BloombergNEF Lithium-ion Battery Price Survey 2023: pack average 139 USD/kWh, cells ~78 % of it -> 108 USD/kWh"
