# bevtarget component catalog (see docs/CATALOG.md). Bump the version when a value changes;
# database builds record it next to the sha256 of all data files.
version: "1.0"
description: >-
  Components of the thesis's architecture space (spec Table 11): 8 battery packs of two
  21700 cell types, 3 bodies with their aero and wheels, 3 motors with matched inverters,
  3 single-speed transmissions.
currency: USD
cost_year: 2023
