code: 2
name: AERO2 SUV (Cx 0.28, 2.8 m2)
aero:
  drag_coefficient: 0.28
  frontal_area_m2: 2.8
sources:
  aero.drag_coefficient: "spec Table 11 / Table 13 (SUV Cx 0.28)"
  aero.frontal_area_m2: "spec Table 11 / Table 13 (SUV frontal area 2.8 m2)"
