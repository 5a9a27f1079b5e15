code: 1
name: AERO1 Sedan (Cx 0.23, 2.44 m2)
aero:
  drag_coefficient: 0.23
  frontal_area_m2: 2.44
sources:
  aero.drag_coefficient: "spec Table 11 / Table 13 (Sedan Cx 0.23)"
  aero.frontal_area_m2: "spec Table 11 / Table 13 (Sedan frontal area 2.44 m2)"
