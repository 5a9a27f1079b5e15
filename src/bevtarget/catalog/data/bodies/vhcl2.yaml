code: 2
name: VHCL2 SUV
description: >-
  SUV body (spec Table 11 'Vehicle' SUV): everything but the powertrain, the aero
  (AERO code) and the wheels (WHL code). Curb mass = non_powertrain_mass_kg + pack +
  motors + inverters + transmissions.
non_powertrain_mass_kg: 1644
body:
  driver_mass_kg: 75
  cg_height_m: 0.55
  wheelbase_m: 3.0
  front_weight_fraction: 0.5
auxiliaries:
  lv_load_w: 300
  hv_load_w: 0
  dcdc_efficiency: 0.93
charger:
  ac_power_max_w: 11000
  ac_efficiency: 0.92
  dc_power_max_w: 150000
  dc_efficiency: 0.985
cost_usd: 19700
reference_wheelbase_m: 5.151
sources:
  non_powertrain_mass_kg: "spec Table 11 (SUV NePT mass 1644 kg)"
  body.driver_mass_kg: "test mass rule: curb + 75 kg driver (EU 2017/1151 mass in running order convention), as examples/sedan.yaml"
  body.cg_height_m: "spec Table 11 (SUV CG height 0.55 m)"
  body.wheelbase_m: "engineering estimate: 3.0 m, typical of large electric SUVs (2.9-3.1 m); spec Table 11 writes 5151 mm, which is an overall length of a large SUV, not a wheelbase (decision in docs/CATALOG.md)"
  body.front_weight_fraction: "engineering estimate: 50/50 static axle load for an AWD SUV with the pack between the axles"
  auxiliaries.lv_load_w: "spec Table 13 (auxiliary consumption 300 W, all three classes)"
  auxiliaries.hv_load_w: "spec Table 13 (no HV auxiliary load in the status; HVAC off)"
  auxiliaries.dcdc_efficiency: "engineering estimate: 93 % DCDC converter, as examples/sedan.yaml"
  charger: "engineering estimates: 11 kW three-phase on-board charger at 92 %; 150 kW DC station at 98.5 % inlet-to-battery, as examples/sedan.yaml"
  cost_usd: "engineering estimate: ~12 USD per kg of non-powertrain mass, as the sedan"
  reference_wheelbase_m: "spec Table 11 (SUV wheelbase as written: 5151 mm)"
