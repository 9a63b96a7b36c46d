"""Compiled kernels of the baselines: minimum norm, the minimum-peak LP (d = 2) and the limits QP."""
