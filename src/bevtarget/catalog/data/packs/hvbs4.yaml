code: 4
name: HVBS4 192s40p Molicel P42A
description: >-
  192 cells in series x 40 in parallel of the Molicel P42A class 21700 cell
  (spec Table 11, HVBS 4). Table 11 quotes 124 kWh for it; the catalog's energies
  follow from the cell data (docs/CATALOG.md, "Battery packs").
cell: molicel_p42a
pack:
  cells_series: 192
  cells_parallel: 40
  soc_min: 0.05
  soc_max: 0.95
  overhead_mass_fraction: 0.45
  thermal_resistance_k_per_w: 0.001688
integration_cost_usd_per_kwh: 31
reference_energy_kwh: 124
sources:
  cell: "spec Table 11 (battery cell type Molicel; the 4.2 Ah Molicel / 5.0 Ah LG 21700 cells named in the issue)"
  pack.cells_series: "spec Table 11 (HVBS 4: written '192s40p'); read cells-in-series first, the reading that gives Table 11's energy class, see docs/CATALOG.md"
  pack.cells_parallel: "spec Table 11 (HVBS 4: '192s40p'), same reading"
  pack.soc_min: "engineering estimate: usable window 5-95 % for every pack: the window of examples/sedan.yaml, chosen there so that HVBS 1 gives spec Table 13's UBE of 46 kWh; one rule for all packs (docs/CATALOG.md)"
  pack.soc_max: "engineering estimate: 95 % (see soc_min)"
  pack.overhead_mass_fraction: "engineering estimate: cell-to-pack mass ratio ~0.69 for cylindrical-cell packs (modules, cooling plates, housing, BMS, busbars), as examples/sedan.yaml"
  pack.thermal_resistance_k_per_w: "engineering estimate: 12.96 K/W per cell to coolant (examples/sedan.yaml: 0.004 K/W for 3240 cells), divided by the cell count"
  integration_cost_usd_per_kwh: "BloombergNEF Lithium-ion Battery Price Survey 2023: pack 139 USD/kWh minus cells 108 USD/kWh = 31 USD/kWh"
  reference_energy_kwh: "spec Table 11 (battery energy 124 kWh)"
