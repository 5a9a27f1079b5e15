code: 1
name: VHCL1 Sedan
description: >-
  Sedan body (spec Table 11 'Vehicle' Sedan): everything but the powertrain, the aero
  (AERO code) and the wheels (WHL code). Curb mass = non_powertrain_mass_kg + pack +
  motors + inverters + transmissions.
non_powertrain_mass_kg: 1300
body:
  driver_mass_kg: 75
  cg_height_m: 0.5
  wheelbase_m: 3.1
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
cost_usd: 15600
sources:
  non_powertrain_mass_kg: "spec Table 11 (Sedan NePT mass 1300 kg)"
  body.driver_mass_kg: "test mass rule: curb + 75 kg driver (EU 2017/1151 mass in running order convention), as examples/sedan.yaml"
  body.cg_height_m: "spec Table 11 (Sedan CG height 0.5 m)"
  body.wheelbase_m: "spec Table 11 (Sedan wheelbase 3100 mm)"
  body.front_weight_fraction: "engineering estimate: AWD sedan with identical front and rear drive units, 50/50 (as examples/sedan.yaml)"
  auxiliaries.lv_load_w: "spec Table 13 (auxiliary consumption 300 W, all three classes)"
  auxiliaries.hv_load_w: "spec Table 13 (no HV auxiliary load in the status; HVAC off)"
  auxiliaries.dcdc_efficiency: "engineering estimate: 93 % DCDC converter, as examples/sedan.yaml"
  charger: "engineering estimates: 11 kW three-phase on-board charger at 92 %; 150 kW DC station at 98.5 % inlet-to-battery, as examples/sedan.yaml"
  cost_usd: "engineering estimate: glider (body, interior, chassis, wheels, LV electrics) ~12 USD per kg of non-powertrain mass for a volume sedan"
