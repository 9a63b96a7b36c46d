"""The suite's problems written out for other tools: :mod:`~benchmarks.export.solver_sets` (``bench export``)."""
