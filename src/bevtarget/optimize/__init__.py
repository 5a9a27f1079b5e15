"""Vehicle optimization (thesis stage 5, spec 3.5): rule-based prediction (``rule_based``),
inverse target solve (``inverse``), multi-objective NSGA-II (``multiobjective``) and the
database surrogate (``surrogate``). See docs/SENSITIVITY.md."""
