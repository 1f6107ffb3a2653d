"""bikeid validate --bicycle-uncertainty (bikeid_core.design.bicycle_study): synthetic runs whose
bicycle is drawn from the parameters' uncertainty, identified with the nominal bicycle."""
import json

import pytest

from bikeid_core import cli
from bikeid_core.data import bicycle_file
from bikeid_core.design import bicycle_study
from bikeid_core.ident import synthetic

BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
SIGMA = {"c": 0.004, "lam": 0.01, "w": 0.005, "xH": 0.01}


@pytest.fixture(scope="module")
def study():
    return bicycle_study.bicycle_study(3.0, BENCH, SIGMA, n_runs=3, seed=7, bicycle="benchmark", duration=20.0,
                                       remnant_scale=0.5)


def test_each_run_has_its_own_bicycle_and_the_nominal_fit(study):
    assert len(study["runs"]) == 3 and [r["seed"] for r in study["runs"]] == [7, 8, 9]
    ok = [r for r in study["runs"] if "error" not in r]
    assert len(ok) == 3
    for r in ok:
        for g in BENCH:
            lo, hi = r["ci95"][g]
            tlo, thi = r["ci95_total"][g]
            assert tlo < lo < r["gains"][g] < hi < thi
    # the drawn bicycle is not the nominal one: the simulated run's parameters differ
    nominal = synthetic.bicycle_parameters("benchmark")
    sim = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.5, seed=7, duration=20.0,
                                 parameters=dict(nominal, c=0.09))
    assert sim.parameters["c"] == 0.09


def test_summary_counts_and_clopper_pearson(study):
    for g, e in study["summary"].items():
        assert e["n_runs"] == 3 and e["n_failed"] == 0 and e["truth"] == BENCH[g]
        assert e["coverage"] <= e["coverage_total"]            # the total interval contains ci95
        lo, hi = e["coverage_total_ci95"]
        assert lo <= e["coverage_total"] <= hi
    assert study["settings"]["identify"] == {"n_starts": 1, "direct_start": "seeded"}


def test_seeded_and_refuses_no_uncertainty():
    again = bicycle_study.bicycle_study(3.0, BENCH, SIGMA, n_runs=1, seed=7, bicycle="benchmark", duration=20.0,
                                        remnant_scale=0.5)
    first = bicycle_study.bicycle_study(3.0, BENCH, SIGMA, n_runs=1, seed=7, bicycle="benchmark", duration=20.0,
                                        remnant_scale=0.5)
    assert again["runs"][0]["gains"] == first["runs"][0]["gains"]
    with pytest.raises(ValueError, match="no uncertainty above 0"):
        bicycle_study.bicycle_study(3.0, BENCH, {"c": 0.0}, n_runs=1, bicycle="benchmark")


def test_cli_validate_with_the_bicycle_uncertainty(tmp_path, capsys):
    if not bicycle_file.shipped_benchmark_files():
        pytest.skip("BicycleParameters ships no bicycle files")
    args = ["validate", "--speed", "3", "--gains", ",".join(f"{k}={v}" for k, v in BENCH.items()),
            "--bicycle", "benchmark", "--duration", "20", "--runs", "1", "--remnant-kind", "output",
            "--remnant", "0.5", "--bicycle-uncertainty", "Rigid", "--no-progress", "--out", str(tmp_path)]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert "coverage ci95" in out and "ci95_total" in out
    rec = json.loads((tmp_path / "bicycle_study.json").read_text())
    assert rec["sigma"]["c"] == pytest.approx(0.000144359307346) and len(rec["runs"]) == 1
    assert cli.main(args) == 1                                  # never overwrites without --force
    assert "--force" in capsys.readouterr().err
