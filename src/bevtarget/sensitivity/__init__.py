"""Sensitivity analysis (thesis stage 4, spec 3.4): design parameters, batch evaluation,
the univariate matrix (``univariate``) and global indices (``global_``: Sobol, Morris).
See docs/SENSITIVITY.md."""
