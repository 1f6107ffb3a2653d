"""Experiment design (thesis chapter 5 and appendix B) and the method studies, one module per method.

``signals``     multisines, crest-factor minimisation and the appendix B signals;
``reduced``     the reduced rider models the design is made for;
``noise``       output-noise (remnant) models;
``fisher``      sensitivities, Fisher information, standard errors, D-optimal design;
``simulation``  the simulated frequency-domain experiment and its Monte Carlo repetition;
``inputs``      what the design takes from the identification (bicycle, reduced riders, noise);
``fir_window``  the FIR window's trade of bias against variance;
``validation``  the method studies on synthetic runs with known gains (``bikeid validate``).
"""
