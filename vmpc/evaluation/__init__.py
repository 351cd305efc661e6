"""Evaluation: benchmark suites, their results and comparisons, and the predictor probes."""
