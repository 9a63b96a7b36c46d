"""Benchmark harness: mechanisms, cases, metrics, runs and the bench CLI."""
