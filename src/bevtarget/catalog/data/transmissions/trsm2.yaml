code: 2
name: TRSM2 ratio 13.645 (600 Nm, 14000 rpm)
description: Single-speed reduction gear with differential, one per motor.
transmission:
  name: TRSM2 13.645
  ratio: 13.645
  efficiency: 0.975
  drag_torque_nm: 0.3
  max_input_torque_nm: 600
  max_input_speed_rpm: 14000
  mass_kg: 42
cost_usd: 880
sources:
  transmission.ratio: "spec Table 13 / issue: ratio 13.645 (issue text / spec Table 13 rear gear ratio of the sport car, written 13.65)"
  transmission.max_input_torque_nm: "spec Table 11 (transmission 2: max torque 600 Nm)"
  transmission.max_input_speed_rpm: "spec Table 11 (transmission 2: max 14000 rpm)"
  transmission.efficiency: "engineering estimate: two-stage helical reduction 97.5 % (as examples/sedan.yaml)"
  transmission.drag_torque_nm: "engineering estimate: 0.3 Nm spin loss at the input (as examples/sedan.yaml)"
  transmission.mass_kg: "engineering estimate: 42 kg: TRSM1's 25 kg scaled with rated torque, 25 x 600/360"
  cost_usd: "engineering estimate: 400 USD + 0.8 USD per Nm of rated input torque for a single-speed reducer with differential"
