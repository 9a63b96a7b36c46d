"""Judging answers from the problem data alone: the equilibrium and limit residuals (eq. 7), the verdicts of
:mod:`~distributors.checks.verification`, the solve pipeline of the optimisation methods (scale → solve → judge →
fall back → decide) and the handling of rank-deficient Γ.
"""
