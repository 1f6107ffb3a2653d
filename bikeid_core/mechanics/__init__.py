"""Mechanics of the perturbators and the literature models (double pendulum, sensors, the TMT
method, rounding of printed values).
"""
