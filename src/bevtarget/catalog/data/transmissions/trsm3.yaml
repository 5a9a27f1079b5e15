code: 3
name: TRSM3 ratio 8.4 (500 Nm, 20000 rpm)
description: Single-speed reduction gear with differential, one per motor.
transmission:
  name: TRSM3 8.4
  ratio: 8.4
  efficiency: 0.975
  drag_torque_nm: 0.3
  max_input_torque_nm: 500
  max_input_speed_rpm: 20000
  mass_kg: 35
cost_usd: 800
sources:
  transmission.ratio: "spec Table 13 / issue: ratio 8.40 (spec Table 13 front gear ratio of the sport car)"
  transmission.max_input_torque_nm: "spec Table 11 (transmission 3: max torque 500 Nm)"
  transmission.max_input_speed_rpm: "spec Table 11 (transmission 3: max 20000 rpm)"
  transmission.efficiency: "engineering estimate: two-stage helical reduction 97.5 % (as examples/sedan.yaml)"
  transmission.drag_torque_nm: "engineering estimate: 0.3 Nm spin loss at the input (as examples/sedan.yaml)"
  transmission.mass_kg: "engineering estimate: 35 kg: TRSM1's 25 kg scaled with rated torque, 25 x 500/360"
  cost_usd: "engineering estimate: 400 USD + 0.8 USD per Nm of rated input torque for a single-speed reducer with differential"
