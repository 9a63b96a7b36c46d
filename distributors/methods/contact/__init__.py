"""Torques within friction cones: the exact second-order cone program and the linearised pyramids (QP and LP)."""
