"""Optimisation baselines beside the paper's schemes: minimum norm, the limits QP through every backend (and
batched, and through cvxpy), the minimum-peak LP and the smoothing QP along a trajectory.
"""
