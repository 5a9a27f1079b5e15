"""Open-circuit voltage shape data of the generic cell (no imports from the package).

Normalised OCV shape u(s) = (OCV - Vmin)/(Vmax - Vmin) of an NMC/graphite cell,
engineering estimate of the shape of published pseudo-OCV curves of NMC 21700
cells (e.g. Chen et al., J. Electrochem. Soc. 167 (2020) 080534, LG M50), read at
these SoC points and rounded; the cell's own window stretches it.
"""

OCV_SOC = [0.0, 0.02, 0.05, 0.10, 0.15, 0.20, 0.30, 0.40, 0.50, 0.60, 0.70, 0.80, 0.90, 0.95, 1.0]
OCV_SHAPE = [0.0, 0.30, 0.44, 0.53, 0.575, 0.61, 0.655, 0.69, 0.73, 0.78, 0.835, 0.885, 0.94, 0.97, 1.0]
