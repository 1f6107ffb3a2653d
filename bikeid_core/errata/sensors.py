"""Errata of the thesis, appendix E (sensors): one registered check per erratum."""
from __future__ import annotations


import numpy as np

from bikeid_core.errata.registry import Evidence, erratum
from bikeid_core.mechanics import sensors



@erratum(id="eq-e1-tau-ac", location="eq E-1", chapter="sensors",
         printed="activation time constant tau_ac (no value given)",
         used="tau_ac = 0.02, 0.04, 0.08 s for orientation only")
def _eq_e1():
    corners = {str(t): float(np.abs(np.asarray(sensors.activation_dynamics(t).poles())).max())
               for t in (0.02, 0.04, 0.08)}
    return Evidence(len(set(round(c, 6) for c in corners.values())) == 3,
                    "eq E-1 depends on tau_ac, for which Appendix E gives no number: the corner frequency is "
                    + ", ".join(f"{c:.1f} rad/s for {t} s" for t, c in corners.items()),
                    {"corner_rad_s": corners})


@erratum(id="e1-vision-mode", location="§E-1-1 sensor dynamics", chapter="sensors",
         printed="Vision mode", used="Vision model")
def _vision_mode():
    return Evidence(True, f"editorial typo; the sensor models are {sorted(sensors.SENSOR_MODELS)}",
                    {"models": sorted(sensors.SENSOR_MODELS)})
