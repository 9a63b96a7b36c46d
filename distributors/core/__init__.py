"""The contract every method keeps and the data it moves: the problem (Γ, w, limits, cones), the
:class:`~distributors.core.distributor.Distributor` interface and its capabilities, the
:class:`~distributors.core.distribution.Distribution` it returns, the errors, and the memory of large batches.
"""
