"""Benchmark a car from its published spec sheet: format, priors, prediction with uncertainty."""
