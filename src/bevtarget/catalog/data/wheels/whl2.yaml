code: 2
name: WHL2 275/50R20
description: >-
  SUV wheels. Rolling radius from the size code (unloaded radius, bevtarget.components.tire):
  Table 13 gives 0.390 m.
tire:
  size: 275/50R20
  rolling_resistance_kg_per_t: 8.4
  friction_coefficient: 1.15
wheel_inertia_kgm2: 3.4
sources:
  tire.size: "spec Table 11 (SUV wheel code 275/50R20)"
  tire.rolling_resistance_kg_per_t: "spec Table 13 (8.4 kg/t front and rear, all classes)"
  tire.friction_coefficient: "spec Table 13 (tire mu 1.15, all classes); slip curve: dry-asphalt magic formula defaults of the vehicle schema"
  wheel_inertia_kgm2: "engineering estimate: 20-inch wheel+tire ~30 kg: 0.7 x 30 kg x (0.39 m)^2 + brake disc ~ 3.4 kg m2"
