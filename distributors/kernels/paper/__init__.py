"""Compiled kernels of the paper's methods: eqs. (14), (15) and single primary sets, for d = 2 and any d."""
