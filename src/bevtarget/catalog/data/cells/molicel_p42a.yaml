id: molicel_p42a
name: Molicel INR-21700-P42A class 21700
description: >-
  High-power NMC/graphite 21700 cell (4.2 Ah). HVBS codes 1-4. Same values as the
  cell of examples/sedan.yaml. No measured maps: OCV and R0/R1 are generated from the
  voltage window and dc_resistance_ohm (bevtarget.components.maps, docs/CATALOG.md).
cell:
  name: Molicel P42A class 21700
  capacity_ah: 4.2
  nominal_voltage_v: 3.6
  min_voltage_v: 2.5
  max_voltage_v: 4.2
  max_continuous_discharge_a: 45
  max_pulse_discharge_a: 45
  max_continuous_charge_a: 6.0
  max_pulse_charge_a: 8.4
  pulse_duration_s: 10
  mass_kg: 0.070
  dc_resistance_ohm: 0.012
cost_usd_per_kwh: 108
sources:
  cell.capacity_ah: "Molicel INR-21700-P42A datasheet: nominal capacity 4200 mAh (minimum 4000 mAh)"
  cell.nominal_voltage_v: "Molicel INR-21700-P42A datasheet: nominal voltage 3.6 V"
  cell.min_voltage_v: "Molicel INR-21700-P42A datasheet: discharge cut-off 2.5 V"
  cell.max_voltage_v: "Molicel INR-21700-P42A datasheet: charge voltage 4.2 V"
  cell.max_continuous_discharge_a: "Molicel INR-21700-P42A datasheet: max continuous discharge 45 A (with temperature cut-off)"
  cell.max_pulse_discharge_a: "Molicel INR-21700-P42A datasheet rates 45 A continuous and publishes no pulse rating: pulse limit = continuous (as examples/sedan.yaml)"
  cell.max_continuous_charge_a: "engineering estimate: 6 A (~1.4C); datasheet-class values for this cell are 4.2 A standard and ~6 A fast charge, uncertain"
  cell.max_pulse_charge_a: "engineering estimate: 8.4 A (2C) for 10 s regen pulses; not a datasheet value"
  cell.pulse_duration_s: "engineering estimate: 10 s pulse window, the usual HPPC pulse length"
  cell.mass_kg: "Molicel INR-21700-P42A datasheet: ~70 g"
  cell.dc_resistance_ohm: "engineering estimate: 12 mOhm DC at 50 % SoC, 25 degC; the datasheet gives an AC (1 kHz) impedance bound, DC resistance of high-power 21700 cells is 10-20 mOhm; same as examples/sedan.yaml"
  cost_usd_per_kwh: "BloombergNEF Lithium-ion Battery Price Survey 2023: pack average 139 USD/kWh, cells ~78 % of it -> 108 USD/kWh; no premium for high-power cells modelled (engineering estimate)"
