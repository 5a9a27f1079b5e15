code: 1
name: TRSM1 ratio 9.19 (360 Nm, 17000 rpm)
description: Single-speed reduction gear with differential, one per motor.
transmission:
  name: TRSM1 9.19
  ratio: 9.19
  efficiency: 0.975
  drag_torque_nm: 0.3
  max_input_torque_nm: 360
  max_input_speed_rpm: 17000
  mass_kg: 25
cost_usd: 690
sources:
  transmission.ratio: "spec Table 13 / issue: ratio 9.19 (spec Table 13 front/rear gear ratio of the sedan)"
  transmission.max_input_torque_nm: "spec Table 11 (transmission 1: max torque 360 Nm)"
  transmission.max_input_speed_rpm: "spec Table 11 (transmission 1: max 17000 rpm)"
  transmission.efficiency: "engineering estimate: two-stage helical reduction 97.5 % (as examples/sedan.yaml)"
  transmission.drag_torque_nm: "engineering estimate: 0.3 Nm spin loss at the input (as examples/sedan.yaml)"
  transmission.mass_kg: "engineering estimate: 25 kg single-speed reducer with differential (as examples/sedan.yaml)"
  cost_usd: "engineering estimate: 400 USD + 0.8 USD per Nm of rated input torque for a single-speed reducer with differential"
