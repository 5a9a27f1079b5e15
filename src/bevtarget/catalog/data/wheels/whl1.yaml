code: 1
name: WHL1 195/45R16
description: >-
  Sedan wheels. Rolling radius from the size code (unloaded radius, bevtarget.components.tire):
  Table 13 gives 0.290 m.
tire:
  size: 195/45R16
  rolling_resistance_kg_per_t: 8.4
  friction_coefficient: 1.15
wheel_inertia_kgm2: 1.2
sources:
  tire.size: "spec Table 11 (Sedan wheel code 195/45R16)"
  tire.rolling_resistance_kg_per_t: "spec Table 13 (8.4 kg/t front and rear, all classes)"
  tire.friction_coefficient: "spec Table 13 (tire mu 1.15, all classes); slip curve: dry-asphalt magic formula defaults of the vehicle schema"
  wheel_inertia_kgm2: "engineering estimate: 16-inch wheel+tire ~18 kg: 0.7 x 18 kg x (0.29 m)^2 + brake disc ~ 1.2 kg m2 (as examples/sedan.yaml)"
