code: 3
name: VHCL3 Sport
description: >-
  Sport body (spec Table 11 'Vehicle' Sport): everything but the powertrain, the aero
  (AERO code) and the wheels (WHL code). Curb mass = non_powertrain_mass_kg + pack +
  motors + inverters + transmissions.
non_powertrain_mass_kg: 1200
body:
  driver_mass_kg: 75
  cg_height_m: 0.45
  wheelbase_m: 2.7
  front_weight_fraction: 0.45
auxiliaries:
  lv_load_w: 300
  hv_load_w: 0
  dcdc_efficiency: 0.93
charger:
  ac_power_max_w: 11000
  ac_efficiency: 0.92
  dc_power_max_w: 150000
  dc_efficiency: 0.985
cost_usd: 24000
reference_wheelbase_m: 4.43
sources:
  non_powertrain_mass_kg: "spec Table 11 (Sport NePT mass 1200 kg)"
  body.driver_mass_kg: "test mass rule: curb + 75 kg driver (EU 2017/1151 mass in running order convention), as examples/sedan.yaml"
  body.cg_height_m: "spec Table 11 (Sport CG height 0.45 m)"
  body.wheelbase_m: "engineering estimate: 2.7 m, typical of sports cars (2.45-2.9 m); spec Table 11 writes 4430 mm, which reads as an overall length (decision in docs/CATALOG.md)"
  body.front_weight_fraction: "engineering estimate: 45/55 front/rear, rear-biased sports car"
  auxiliaries.lv_load_w: "spec Table 13 (auxiliary consumption 300 W, all three classes)"
  auxiliaries.hv_load_w: "spec Table 13 (no HV auxiliary load in the status; HVAC off)"
  auxiliaries.dcdc_efficiency: "engineering estimate: 93 % DCDC converter, as examples/sedan.yaml"
  charger: "engineering estimates: 11 kW three-phase on-board charger at 92 %; 150 kW DC station at 98.5 % inlet-to-battery, as examples/sedan.yaml"
  cost_usd: "engineering estimate: ~20 USD per kg of non-powertrain mass (low-volume sports car glider)"
  reference_wheelbase_m: "spec Table 11 (Sport wheelbase as written: 4430 mm)"
