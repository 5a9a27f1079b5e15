code: 3
name: INV3 350 kW (matched to MTR3)
description: >-
  Traction inverter sized for MTR3. INV code 0 in an architecture code means "the
  inverter matched to the motor", i.e. this entry for MTR3. No measured efficiency map:
  generated from the peak efficiency (bevtarget.components.maps.inverter_efficiency_map).
matched_motor: 3
rated_power_w: 350000
inverter:
  name: INV3
  peak_efficiency: 0.98
  mass_kg: 12.5
cost_fixed_usd: 100
cost_usd_per_kw: 5.4
sources:
  matched_motor: "spec Tables 12/13: the inverter code is 0 in every published code; catalog decision: 0 = matched inverter (docs/CATALOG.md)"
  rated_power_w: "engineering estimate: rated for MTR3's peak power (spec Table 11: 350 kW)"
  inverter.peak_efficiency: "engineering estimate: 98 % at the rated point, typical of SiC/IGBT traction inverters (as examples/sedan.yaml)"
  inverter.mass_kg: "engineering estimate: 12.5 kg: INV1's 10 kg scaled with rated power, 10 x 350/280"
  cost_fixed_usd: "engineering estimate: 100 USD per unit for housing, DC-link capacitor, connectors"
  cost_usd_per_kw: "US DRIVE Electrical and Electronics Technical Team Roadmap (2017), 2025 target 2.7 USD/kW for power electronics; catalog uses 2 x the target (engineering estimate)"
