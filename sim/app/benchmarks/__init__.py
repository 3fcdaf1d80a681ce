"""Benchmark scripts (`python -m sim.app.benchmarks.<name>`): figures for the docs, not tests."""
