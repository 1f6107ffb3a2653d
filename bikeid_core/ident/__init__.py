"""Identification: from a run to the rider's gains (FIR estimate, the two-stage and direct fits,
reduction, intervals, quality verdict, batches, synthetic runs with known gains).
"""
