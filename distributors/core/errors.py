"""Exceptions raised by :mod:`distributors`.

A small hierarchy, one base and a few subclasses. Numerical trouble in an
instance (a singular Γ, an infeasible box, a solver that does not converge) is
never an exception: it is a per-instance :class:`~distributors.Status`.
"""

from __future__ import annotations


class DistributorError(Exception):
    """Base class of every error raised on purpose by this package."""


class InvalidProblemError(DistributorError, ValueError):
    """The arrays of a problem have the wrong shape, dtype or limits."""


class UnknownDistributorError(DistributorError, KeyError):
    """A name that is not in the registry."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class SolverNotAvailableError(DistributorError, ImportError):
    """A solver backend was requested that is not installed."""


class ConcurrentUseError(DistributorError, RuntimeError):
    """A prepared call entered by a second thread while another is in it (a prepared call keeps its work arrays, so
    it serves one thread at a time: prepare one per thread)."""
