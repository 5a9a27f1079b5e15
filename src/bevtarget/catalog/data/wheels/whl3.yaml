code: 3
name: WHL3 225/45R18
description: >-
  Sport wheels. Rolling radius from the size code (unloaded radius, bevtarget.components.tire):
  Table 13 gives 0.329 m.
tire:
  size: 225/45R18
  rolling_resistance_kg_per_t: 8.4
  friction_coefficient: 1.15
wheel_inertia_kgm2: 1.9
sources:
  tire.size: "spec Table 11 (Sport wheel code 225/45R18)"
  tire.rolling_resistance_kg_per_t: "spec Table 13 (8.4 kg/t front and rear, all classes)"
  tire.friction_coefficient: "spec Table 13 (tire mu 1.15, all classes); slip curve: dry-asphalt magic formula defaults of the vehicle schema"
  wheel_inertia_kgm2: "engineering estimate: 18-inch wheel+tire ~22 kg: 0.7 x 22 kg x (0.33 m)^2 + brake disc ~ 1.9 kg m2"
