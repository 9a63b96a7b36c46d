"""The geometry the methods share: primary actuator sets (eqs. 8–10), the wrench zonotope of a box of torques,
and friction cones.
"""
