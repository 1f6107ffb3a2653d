"""The adequacy checks' study (design.adequacy): false alarms on a matched truth, power on a mismatched one."""
import pytest

from bikeid_core.data import registry
from bikeid_core.design import adequacy
from bikeid_core.ident import adequacy as checks

GAINS = {"k_phi_p": 34.2, "k_phi_d": 32.4, "k_delta_i": 88.1, "k_delta_d": -3.16}


def test_validation_record_measures_false_alarms_and_power():
    if 105 not in registry.available_runs():
        pytest.skip("run 105 not available (its remnant)")
    rec = adequacy.validation_record(3.17, GAINS, n_runs=1, seed=4, duration=40.0, truth_f_c=1.7)
    assert rec["target"] == {"false_alarm_per_check": 0.05, "power_verdict": 0.8}
    for kind in ("false_alarm", "power"):
        a = rec[kind]
        assert a["n_runs"] == 1 and set(a["checks"]) == set(checks.CHECKS)
        for c in a["checks"].values():
            assert c["rate"] in (0.0, 1.0) and len(c["statistics"]) == 1
            assert c["n_failed"] == int(c["statistics"][0] > c["threshold"])
    assert rec["power"]["truth"]["f_c"] == 1.7
    # the mismatched truth is the f_c = 1.7 Hz rider closest to the given one: other gains
    assert rec["power"]["truth"]["gains"] != rec["false_alarm"]["truth"]["gains"]
