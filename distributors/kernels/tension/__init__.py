"""Compiled kernels of the tension distributions: the log barrier's Newton centring and the polygon's centroid."""
