# The thesis's reference sedan (spec Table 13, first column, simulation code 111111011011).
# Values from Table 13 / Table 11 unless "sources" says otherwise. Units are in the names.
name: sedan
description: >-
  Thesis reference sedan: AWD, one 280 kW / 360 N·m motor per axle, gear 9.19,
  162 cells in series x 20 in parallel of a 4.2 Ah 21700 cell (Molicel P42A class).
sources:
  body.curb_mass_kg: "spec Table 13 (curb weight 2000 kg)"
  body.driver_mass_kg: "test mass rule: curb + 75 kg driver (EU 2017/1151 mass in running order convention); used for every test"
  body.drag_coefficient: "spec Table 13 (Cx 0.230)"
  body.frontal_area_m2: "spec Table 13 (2.44 m²)"
  body.cg_height_m: "spec Table 11 (Sedan CG height 0.5 m)"
  body.wheelbase_m: "spec Table 11 (Sedan wheelbase 3100 mm)"
  body.front_weight_fraction: "engineering estimate: AWD sedan with identical front and rear drive units, 50/50"
  body.wheel_inertia_kgm2: "engineering estimate: 16-inch wheel+tire ~18 kg, I ~ 0.7 m r² + disc ~ 1.2 kg m²"
  front.tire: "spec Table 13 (195/45R16, 8.4 kg/t, mu 1.15); slip curve: dry-asphalt magic formula defaults"
  front.drive.motor.peak_torque_nm: "spec Table 11 motor 1 (360 N·m)"
  front.drive.motor.peak_power_w: "spec Table 11 motor 1 (280 kW)"
  front.drive.motor.max_speed_rpm: "engineering estimate: 18 000 rpm, typical of 280 kW PMSM traction motors (e.g. Tesla 3D6 ~18 000 rpm); the transmission's 17 000 rpm binds first"
  front.drive.motor.peak_efficiency: "engineering estimate: 96 %, typical best point of traction PMSMs (95-97 %)"
  front.drive.motor.mass_kg: "engineering estimate: ~45 kg active motor of this class"
  front.drive.transmission.ratio: "spec Table 13 (9.19)"
  front.drive.transmission.max_input_torque_nm: "spec Table 11 transmission 1 (360 N·m)"
  front.drive.transmission.max_input_speed_rpm: "spec Table 11 transmission 1 (17 000 rpm)"
  front.drive.transmission.efficiency: "engineering estimate: two-stage helical reduction 97.5 %"
  battery.cell: "Molicel INR-21700-P42A datasheet: 4.2 Ah, 3.6 V nominal, 2.5-4.2 V, 45 A continuous discharge (no pulse rating published: pulse limit = continuous), ~70 g; charge currents and DC resistance: engineering estimates (see docs/MODEL.md)"
  battery.pack.cells_series: "spec Table 13 (162 in series; the table's 'series 20 x parallel 162' is swapped, energy only works as 162s20p)"
  battery.pack.soc_min: "usable window 5-95 % chosen so the usable energy is the table's 46 kWh (UBE is an input of Table 13)"
  battery.pack.overhead_mass_fraction: "engineering estimate: cell-to-pack mass ratio ~0.69 for cylindrical-cell packs"
  auxiliaries.lv_load_w: "spec Table 13 (auxiliary consumption 300 W)"
  control.front_torque_share: "spec Table 13 (torque distribution in WLTP 0.50)"
  charger: "engineering estimates: 11 kW three-phase on-board charger at 92 %; 150 kW DC station"
body:
  curb_mass_kg: 2000
  driver_mass_kg: 75
  drag_coefficient: 0.23
  frontal_area_m2: 2.44
  cg_height_m: 0.5
  wheelbase_m: 3.1
  front_weight_fraction: 0.5
  wheel_inertia_kgm2: 1.2
front:
  tire: &tire
    size: 195/45R16
    rolling_resistance_kg_per_t: 8.4
    friction_coefficient: 1.15
  drive: &drive
    motor:
      name: MTR1 360 Nm / 280 kW
      peak_torque_nm: 360
      peak_power_w: 280000
      max_speed_rpm: 18000
      peak_efficiency: 0.96
      mass_kg: 45
    inverter:
      name: INV0
      peak_efficiency: 0.98
      mass_kg: 10
    transmission:
      name: TRSM1 9.19
      ratio: 9.19
      efficiency: 0.975
      drag_torque_nm: 0.3
      max_input_torque_nm: 360
      max_input_speed_rpm: 17000
      mass_kg: 25
    motor_count: 1
rear:
  tire: *tire
  drive: *drive
battery:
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
  pack:
    cells_series: 162
    cells_parallel: 20
    soc_min: 0.05
    soc_max: 0.95
    overhead_mass_fraction: 0.45
    thermal_resistance_k_per_w: 0.004
auxiliaries:
  lv_load_w: 300
  hv_load_w: 0
  dcdc_efficiency: 0.93
charger:
  ac_power_max_w: 11000
  ac_efficiency: 0.92
  dc_power_max_w: 150000
  dc_efficiency: 0.985
control:
  torque_split: fixed
  front_torque_share: 0.5
