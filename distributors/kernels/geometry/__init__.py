"""Compiled geometry: the singular values of every Γ_S, the wrench zonotope's facets and its Farkas test."""
