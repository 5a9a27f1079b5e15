code: 3
name: AERO3 Sport (Cx 0.33, 2.2 m2)
aero:
  drag_coefficient: 0.33
  frontal_area_m2: 2.2
sources:
  aero.drag_coefficient: "spec Table 11 / Table 13 (Sport Cx 0.33)"
  aero.frontal_area_m2: "spec Table 11 / Table 13 (Sport frontal area 2.2 m2)"
