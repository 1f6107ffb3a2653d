"""Runs as tables with a TOML description (bikeid_core.data.table, data.bicycle_file): every key of
the description, the export of run 105 and its round trip to the same gains, any sample rate, the
python-control hand-over of the identified loop."""
import math
import re
import time

import numpy as np
import pandas as pd
import pytest
import tomllib
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bikeid_core import cli, config
from bikeid_core.thesis import printed
from bikeid_core.data import bicycle_file, loader, table
from bikeid_core.data.loader import RunFileError
from bikeid_core.ident import pipeline, synthetic
from bikeid_core.models import external, loop
from bikeid_core.models.rider import FOUR_GAINS, RiderGains, RiderModel
from bikeid_core.models.whipple import PARAMETER_NAMES, benchmark_parameters

BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
MAT105 = config.run105_dir() / "00105.mat"
FAST = dict(model=FOUR_GAINS, n_boot=0, n_starts=1)


@pytest.fixture(scope="module")
def sim_run():
    """A short noise-free synthetic run on the benchmark bicycle (200 Hz)."""
    return synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=20.0)


@pytest.fixture(scope="module")
def run105():
    return loader.load_file(MAT105)


@pytest.fixture(scope="module")
def gains105(run105):
    return pipeline.identify(MAT105, **FAST)


@pytest.fixture
def ride(tmp_path, sim_run):
    """An exported table, its description and bicycle file; returns the paths."""
    return table.export_run(sim_run, tmp_path / "ride.csv")


def _edit(desc, section, key, value=None, delete=False):
    """Rewrite one key of a description (text level, keeps the rest)."""
    doc = tomllib.loads(desc.read_text())
    if delete:
        del doc[section][key]
    else:
        doc.setdefault(section, {})[key] = value
    desc.write_text(_dump(doc))


def _dump(doc) -> str:
    import json
    out = []
    for section, body in doc.items():
        out.append(f"[{section}]")
        for k, v in body.items():
            if isinstance(v, dict):
                continue
            out.append(f"{k} = {_val(v)}")
        for k, v in body.items():
            if isinstance(v, dict):
                out.append(f"[{section}.{k}]")
                out += [f"{kk} = {_val(vv)}" for kk, vv in v.items()]
    return "\n".join(out) + "\n"


def _val(v):
    import json
    if hasattr(v, "isoformat"):
        return v.isoformat()
    if isinstance(v, bool):
        return "true" if v else "false"
    return json.dumps(v)


# ----------------------------------------------------------------------------- the description


def test_template_is_a_valid_description_once_filled_in(tmp_path, sim_run):
    text = table.template()
    doc = tomllib.loads(text)
    for section, keys in table.DESCRIPTION_KEYS.items():
        for key in keys:  # every key is documented in the template
            assert re.search(rf"\b{key}\b", text), key
        assert set(doc.get(section, {})) <= set(keys) | {"parameters"}
    (tmp_path / "ride_bicycle.txt").write_text(bicycle_file.format_benchmark_file(benchmark_parameters()))
    (tmp_path / "ride.toml").write_text(text)
    pd.DataFrame({"pull force [N]": sim_run.pull_force, "roll angle [rad]": sim_run.roll_angle,
                  "steer angle [rad]": sim_run.steer_angle,
                  "forward speed [m/s]": sim_run.forward_speed}).to_csv(tmp_path / "ride.csv", index=False)
    run = table.load_any(tmp_path / "ride.csv")
    assert run.fs == 200.0 and run.force_point == (0.3, -0.9)


def test_export_and_load_give_the_same_run(ride, sim_run):
    run = table.load_any(ride["table"])
    for key in ("roll_angle", "steer_angle", "pull_force", "forward_speed"):
        np.testing.assert_array_equal(getattr(run, key), getattr(sim_run, key))
    assert run.parameters == sim_run.parameters
    assert run.source_fs is None and run.description == ride["description"]
    np.testing.assert_allclose(run.H_fw, printed.H_FW_EQ_3_1, rtol=1e-14)


@pytest.mark.parametrize("section,key", [("signals", "angel_unit"), ("bicycle", "mass"), ("run", "weather")])
def test_unknown_key_is_named(ride, section, key):
    _edit(ride["description"], section, key, "x")
    with pytest.raises(RunFileError, match=rf"ride.toml: \[{section}\] {key}: unknown key") as e:
        table.load_any(ride["table"])
    assert e.value.variable == f"{section}.{key}"


def test_unknown_section_and_bad_toml(ride):
    d = ride["description"]
    d.write_text(d.read_text() + "\n[rider]\nname = 'x'\n")
    with pytest.raises(RunFileError, match=r"\[rider\]: unknown section"):
        table.load_any(ride["table"])
    d.write_text("[signals\nsample_rate = 200\n")
    with pytest.raises(RunFileError, match="ride.toml: is not a valid TOML description"):
        table.load_any(ride["table"])


@pytest.mark.parametrize("key", ["pull_force", "roll_angle", "steer_angle"])
def test_required_signal_keys(ride, key):
    _edit(ride["description"], "signals", key, delete=True)
    with pytest.raises(RunFileError, match=rf"\[signals\] {key}: missing"):
        table.load_any(ride["table"])
    _edit(ride["description"], "signals", key, "no such column")
    with pytest.raises(RunFileError, match=rf"\[signals\] {key}: column 'no such column' is not in ride.csv"):
        table.load_any(ride["table"])


def test_one_column_for_two_signals_is_refused(ride, sim_run):
    _edit(ride["description"], "signals", "steer_angle", "roll angle [rad]")
    with pytest.raises(RunFileError, match=r"\[signals\] steer_angle: column 'roll angle \[rad\]' is already roll_angle"):
        table.load_any(ride["table"])
    with pytest.raises(ValueError, match="column names must be distinct"):
        table.export_run(sim_run, ride["table"].with_name("dup.csv"), columns={"roll_angle": "x", "steer_angle": "x"})
    assert not ride["table"].with_name("dup.csv").exists()


def test_missing_column_suggests_a_near_name(ride):
    _edit(ride["description"], "signals", "roll_angle", "Roll Angle [rad]")
    with pytest.raises(RunFileError, match=r"did you mean 'roll angle \[rad\]'"):
        table.load_any(ride["table"])


def test_non_numeric_column(ride):
    df = pd.read_csv(ride["table"])
    df["roll angle [rad]"] = df["roll angle [rad]"].astype(str)
    df.loc[5, "roll angle [rad]"] = "n/a?"
    df.to_csv(ride["table"], index=False)
    with pytest.raises(RunFileError, match=r"column 'roll angle \[rad\]' \(\[signals\] roll_angle\) must hold numbers"):
        table.load_any(ride["table"])


def test_speed_column_or_constant(ride, sim_run):
    d = ride["description"]
    _edit(d, "signals", "speed", 3.0)
    with pytest.raises(RunFileError, match=r"\[signals\] speed: give either"):
        table.load_any(ride["table"])
    _edit(d, "signals", "forward_speed", delete=True)
    run = table.load_any(ride["table"])
    assert np.all(run.forward_speed == 3.0) and run.mean_speed == 3.0
    _edit(d, "signals", "speed", 45.0)
    with pytest.raises(RunFileError, match=r"\[signals\] speed: 45.0 m/s is outside"):
        table.load_any(ride["table"])
    _edit(d, "signals", "speed", delete=True)
    with pytest.raises(RunFileError, match=r"\[signals\] forward_speed: missing"):
        table.load_any(ride["table"])


def test_speed_column_in_km_per_h_is_refused(ride):
    df = pd.read_csv(ride["table"])
    df["forward speed [m/s]"] *= 3.6 * 3  # 32 km/h read as m/s
    df.to_csv(ride["table"], index=False)
    with pytest.raises(RunFileError, match="mean forward speed 32.4 m/s .* outside 0.5-20 m/s"):
        table.load_any(ride["table"])


def test_angle_unit(tmp_path, sim_run):
    paths = table.export_run(sim_run, tmp_path / "deg.csv", angle_unit="deg")
    df = pd.read_csv(paths["table"])
    np.testing.assert_allclose(df["roll angle [deg]"], np.rad2deg(sim_run.roll_angle), rtol=1e-15)
    run = table.load_any(paths["table"])
    np.testing.assert_allclose(run.roll_angle, sim_run.roll_angle, rtol=1e-14, atol=1e-18)
    d = paths["description"]
    for bad in ("grad", "radians", 1):
        _edit(d, "signals", "angle_unit", bad)
        with pytest.raises(RunFileError, match=r'\[signals\] angle_unit: must be "rad" or "deg"'):
            table.load_any(paths["table"])
    _edit(d, "signals", "angle_unit", delete=True)
    with pytest.raises(RunFileError, match=r"\[signals\] angle_unit: missing"):
        table.load_any(paths["table"])


def test_degrees_read_as_radians_are_refused_with_a_hint(tmp_path, sim_run):
    paths = table.export_run(sim_run, tmp_path / "deg.csv", angle_unit="deg",
                             columns={"roll_angle": "roll", "steer_angle": "steer", "roll_rate": "rr",
                                      "steer_rate": "sr"})
    _edit(paths["description"], "signals", "angle_unit", "rad")
    with pytest.raises(RunFileError, match=r"reaches .* rad \(> 90 degrees\).*angle_unit = \"deg\"\?"):
        table.load_any(paths["table"])


def test_bracketed_unit_must_agree(ride):
    df = pd.read_csv(ride["table"]).rename(columns={"roll angle [rad]": "roll angle [deg]"})
    df.to_csv(ride["table"], index=False)
    _edit(ride["description"], "signals", "roll_angle", "roll angle [deg]")
    with pytest.raises(RunFileError, match=r"\[signals\] roll_angle: column 'roll angle \[deg\]' says its "
                                           r"unit is deg, but this signal must be in rad"):
        table.load_any(ride["table"])
    _edit(ride["description"], "signals", "pull_force", "pull force [kN]")
    with pytest.raises(RunFileError, match=r"\[signals\] pull_force: .*unit is kN"):
        table.read_description(ride["description"])


@pytest.mark.parametrize("rate,match", [(-200.0, "outside the plausible range"), (0.0, "outside"),
                                        (1e6, "outside the plausible range 50-2000 Hz"),
                                        (10.0, "outside"), ("200", "must be a number"),
                                        (float("nan"), "outside")])
def test_sample_rate_is_checked(ride, rate, match):
    if isinstance(rate, float) and math.isnan(rate):
        d = ride["description"]
        d.write_text(d.read_text().replace("sample_rate = 200.0", "sample_rate = nan"))
    else:
        _edit(ride["description"], "signals", "sample_rate", rate)
    with pytest.raises(RunFileError, match=rf"ride.toml: \[signals\] sample_rate: .*{match}"):
        table.load_any(ride["table"])


def test_sample_rate_or_time_column(tmp_path, sim_run, ride):
    _edit(ride["description"], "signals", "sample_rate", delete=True)
    with pytest.raises(RunFileError, match=r"\[signals\] sample_rate: give exactly one"):
        table.load_any(ride["table"])
    paths = table.export_run(sim_run, tmp_path / "timed.csv", time_column="time [s]")
    doc = tomllib.loads(paths["description"].read_text())
    assert doc["signals"]["time"] == "time [s]" and "sample_rate" not in doc["signals"]
    run = table.load_any(paths["table"])
    assert run.fs == 200.0 and run.source_fs is None
    np.testing.assert_array_equal(run.steer_angle, sim_run.steer_angle)
    _edit(paths["description"], "signals", "sample_rate", 200.0)
    with pytest.raises(RunFileError, match="not both"):
        table.load_any(paths["table"])
    _edit(paths["description"], "signals", "sample_rate", delete=True)
    df = pd.read_csv(paths["table"])
    df.loc[100:, "time [s]"] += 0.002  # a 40 % longer step
    df.to_csv(paths["table"], index=False)
    with pytest.raises(RunFileError, match=r"time column 'time \[s\]' is not uniformly sampled"):
        table.load_any(paths["table"])
    df["time [s]"] = np.arange(len(df)) / 200.0 * 1000  # milliseconds
    df.to_csv(paths["table"], index=False)
    with pytest.raises(RunFileError, match=r"\[signals\] time: .* sample rate of 0.2 Hz, outside"):
        table.load_any(paths["table"])
    df.loc[7, "time [s]"] = df.loc[6, "time [s]"]
    df.to_csv(paths["table"], index=False)
    with pytest.raises(RunFileError, match="is not increasing"):
        table.load_any(paths["table"])


def test_optional_signals_and_their_units(tmp_path, run105):
    paths = table.export_run(run105, tmp_path / "r.csv", angle_unit="deg")
    doc = tomllib.loads(paths["description"].read_text())
    assert {"steer_torque", "roll_rate", "steer_rate"} <= set(doc["signals"])
    run = table.load_any(paths["table"])
    for key in ("steer_torque", "roll_rate", "steer_rate"):
        np.testing.assert_allclose(getattr(run, key), getattr(run105, key), rtol=1e-13, atol=1e-15)
    for key in ("steer_torque", "roll_rate"):
        _edit(paths["description"], "signals", key, delete=True)
    run = table.load_any(paths["table"])
    assert run.steer_torque is None and run.roll_rate is None and run.steer_rate is not None


def test_nan_in_signals(ride):
    df = pd.read_csv(ride["table"])
    df.loc[[10, 11], "steer angle [rad]"] = np.nan
    df.to_csv(ride["table"], index=False)
    with pytest.raises(RunFileError, match=r"column 'steer angle \[rad\]' .* 2 NaN/inf value\(s\)"):
        table.load_any(ride["table"])


def test_few_nans_in_an_optional_signal_are_interpolated(tmp_path, run105):
    paths = table.export_run(run105, tmp_path / "r.csv")
    df = pd.read_csv(paths["table"])
    df.loc[[50, 51], "roll rate [rad/s]"] = np.nan
    df.to_csv(paths["table"], index=False)
    run = table.load_any(paths["table"])
    assert run.repaired["roll rate [rad/s]"].tolist() == [50, 51]
    df.loc[: len(df) // 20, "roll rate [rad/s]"] = np.nan
    df.to_csv(paths["table"], index=False)
    with pytest.raises(RunFileError, match="refusing to interpolate"):
        table.load_any(paths["table"])


def test_bicycle_parameters_file(ride):
    bike = ride["bicycle"]
    text = bike.read_text()
    bike.write_text(text.replace("mB = 85.0", "mB = -85.0"))
    with pytest.raises(RunFileError, match=r"ride.toml: \[bicycle\] parameters: .*ride_bicycle.txt: "
                                           r"line \d+: implausible bicycle: parameter 'mB'") as e:
        table.load_any(ride["table"])
    assert e.value.variable == "bicycle.parameters"
    bike.write_text(text.replace("mB = 85.0", "mB = 85.0+/-0.5") + "v = 3.0\n")
    with pytest.raises(RunFileError, match="unknown parameter 'v'"):
        table.load_any(ride["table"])
    bike.write_text(text.replace("mB = 85.0", "mB = 85.0+/-0.5"))
    d = table.read_description(ride["description"])
    assert d.uncertainties == {"mB": 0.5} and d.parameters["mB"] == 85.0
    bike.write_text(text.replace("mB = 85.0", "mB = heavy"))
    with pytest.raises(RunFileError, match="mB = 'heavy' is not a number"):
        table.load_any(ride["table"])
    bike.unlink()
    with pytest.raises(FileNotFoundError, match=r"\[bicycle\] parameters: bicycle file .*ride_bicycle.txt not found"):
        table.load_any(ride["table"])


def test_bicycle_parameters_inline(ride, sim_run):
    d = ride["description"]
    _edit(d, "bicycle", "parameters", dict(sim_run.parameters))
    run = table.load_any(ride["table"])
    assert run.parameters == sim_run.parameters
    _edit(d, "bicycle", "parameters", dict(sim_run.parameters, lam=2.0))
    with pytest.raises(RunFileError, match=r"\[bicycle\] parameters: implausible bicycle: parameter 'lam'"):
        table.load_any(ride["table"])
    _edit(d, "bicycle", "parameters", dict(sim_run.parameters, wheelbase=1.0))
    with pytest.raises(RunFileError, match=r"\[bicycle\] parameters: unknown parameter 'wheelbase'"):
        table.load_any(ride["table"])
    _edit(d, "bicycle", "parameters", delete=True)
    with pytest.raises(RunFileError, match=r"\[bicycle\] parameters: missing"):
        table.load_any(ride["table"])


def test_bicycle_file_reads_like_bicycleparameters(tmp_path):
    io = pytest.importorskip("bicycleparameters.io")
    import bicycleparameters
    from pathlib import Path

    src = Path(bicycleparameters.__file__).parent / "app-data/bicycles/Browser/Parameters/BrowserBenchmark.txt"
    if not src.exists():
        pytest.skip("BicycleParameters' example files not installed")
    ours, unc = bicycle_file.read_benchmark_file(src)
    theirs = io.load_parameter_text_file(src)
    assert set(ours) == set(PARAMETER_NAMES) == set(theirs)
    for n in PARAMETER_NAMES:
        assert ours[n] == pytest.approx(getattr(theirs[n], "nominal_value", theirs[n]), rel=1e-15)
        assert unc[n] == pytest.approx(theirs[n].std_dev, rel=1e-12)
    # what we write, BicycleParameters reads back
    out = tmp_path / "BrowserBenchmark.txt"
    out.write_text(bicycle_file.format_benchmark_file(ours, unc))
    back = io.load_parameter_text_file(out)
    assert all(back[n].nominal_value == ours[n] for n in PARAMETER_NAMES)


def test_force_point(ride, sim_run):
    d = ride["description"]
    _edit(d, "bicycle", "force_point", [0.4, -1.1])
    run = table.load_any(ride["table"])
    np.testing.assert_allclose(run.H_fw, external.lateral_force_map(sim_run.parameters, 0.4, -1.1))
    assert run.force_point == (0.4, -1.1)
    for bad, match in (([0.4], "must be \\[x, z\\]"), ([0.4, 0.5], "z .*outside"),
                       ([9.0, -1.0], "x 9.0 m is outside"), (["a", -1.0], "x must be a number")):
        _edit(d, "bicycle", "force_point", bad)
        with pytest.raises(RunFileError, match=rf"\[bicycle\] force_point: {match}"):
            table.load_any(ride["table"])
    _edit(d, "bicycle", "force_point", delete=True)
    with pytest.raises(RunFileError, match=r"\[bicycle\] force_point: missing"):
        table.load_any(ride["table"])


def test_bicycle_name_and_run_metadata(ride):
    d = ride["description"]
    _edit(d, "bicycle", "name", "Davis")
    _edit(d, "run", "run_id", 7)
    _edit(d, "run", "rider", "Ann")
    _edit(d, "run", "maneuver", "Balance")
    _edit(d, "run", "environment", "Road")
    _edit(d, "run", "date", "2012-05-01 09:30:00")
    run = table.load_any(ride["table"])
    assert (run.bicycle, run.run_id, run.rider, run.maneuver, run.environment) == ("Davis", 7, "Ann",
                                                                                  "Balance", "Road")
    assert run.datetime.isoformat() == "2012-05-01T09:30:00"
    d.write_text(d.read_text().replace('date = "2012-05-01 09:30:00"', "date = 2013-01-02"))
    assert table.load_any(ride["table"]).datetime.isoformat() == "2013-01-02T00:00:00"
    for key, bad, match in (("run_id", -1, "must be an integer >= 0"), ("run_id", 1.5, "must be an integer"),
                            ("rider", 3, "must be text"), ("date", "yesterday", "must be a date")):
        _edit(d, "run", key, bad)
        with pytest.raises(RunFileError, match=rf"\[run\] {key}: {match}"):
            table.load_any(ride["table"])
        _edit(d, "run", key, "x" if key in ("rider",) else 1 if key == "run_id" else "2012-05-01")
    _edit(d, "bicycle", "name", 5)
    with pytest.raises(RunFileError, match=r"\[bicycle\] name: must be text"):
        table.load_any(ride["table"])


def test_describe_option_and_missing_description(ride, tmp_path):
    other = tmp_path / "elsewhere.toml"
    ride["description"].rename(other)
    with pytest.raises(FileNotFoundError, match=r"ride.csv needs a description .*ride.toml not found.*--describe"):
        table.load_any(ride["table"])
    other.write_text(other.read_text().replace('"ride_bicycle.txt"', f'"{ride["bicycle"]}"'))
    assert table.load_any(ride["table"], describe=other).description == other
    with pytest.raises(RunFileError, match="--describe is for .csv/.parquet tables"):
        table.load_any(MAT105, describe=other)


def test_missing_table_or_description_is_not_a_registry_run(tmp_path, ride):
    with pytest.raises(FileNotFoundError, match=r"nope.csv not found$"):
        table.load_any(tmp_path / "nope.csv")
    with pytest.raises(FileNotFoundError, match=r"other.toml not found$"):
        table.load_any(ride["table"], describe=tmp_path / "other.toml")


def test_unknown_file_kind(tmp_path):
    p = tmp_path / "ride.xlsx"
    p.write_bytes(b"PK")
    with pytest.raises(RunFileError, match="is not a run file: bikeid reads .mat exports"):
        table.load_any(p)


def test_parquet_round_trip(tmp_path, sim_run):
    pytest.importorskip("pyarrow")
    paths = table.export_run(sim_run, tmp_path / "ride.parquet", angle_unit="deg")
    run = table.load_any(paths["table"])
    np.testing.assert_allclose(run.steer_angle, sim_run.steer_angle, rtol=1e-14, atol=1e-18)
    paths["table"].write_bytes(b"PAR1 not really")
    with pytest.raises(RunFileError, match="is not a readable Parquet table"):
        table.load_any(paths["table"])


def test_export_refuses_existing_files_and_writes_nothing(ride, sim_run):
    before = ride["table"].read_bytes()
    ride["description"].unlink()
    with pytest.raises(FileExistsError, match="ride.csv exists"):
        table.export_run(sim_run, ride["table"])
    assert not ride["description"].exists() and ride["table"].read_bytes() == before


# ----------------------------------------------------------------------------- gains


def test_exported_run_105_gives_the_mat_gains(tmp_path, run105, gains105):
    for name, kw in (("r105.csv", {}), ("p105.parquet", {"angle_unit": "deg"})):
        if name.endswith(".parquet"):
            pytest.importorskip("pyarrow")
        paths = table.export_run(run105, tmp_path / name, **kw)
        res = pipeline.identify(paths["table"], **FAST)
        for k in FOUR_GAINS:
            assert res.gains[k] == pytest.approx(gains105.gains[k], rel=1e-6, abs=0), (name, k)
        np.testing.assert_allclose(res.settings["H_fw"], gains105.settings["H_fw"], rtol=1e-14)
        assert res.metadata["H_fw_source"] == "force point" and gains105.metadata["H_fw_source"] == "eq 3-1"


def test_run_105_at_1000_hz_in_degrees_gives_the_same_gains(tmp_path, run105, gains105):
    paths = table.export_run(run105, tmp_path / "fast.csv", sample_rate=1000.0, angle_unit="deg",
                             columns={"roll_angle": "Roll (deg)", "steer_angle": "Lenkwinkel",
                                      "pull_force": "F_y [N]"})
    assert len(pd.read_csv(paths["table"])) == 5 * run105.n_samples
    run = table.load_any(paths["table"])
    assert run.source_fs == 1000.0 and run.n_samples == run105.n_samples
    res = pipeline.identify(paths["table"], **FAST)
    assert res.metadata["source_fs"] == 1000.0
    for k in FOUR_GAINS:
        assert res.gains[k] == pytest.approx(gains105.gains[k], rel=0.02), k


def test_synthetic_run_sampled_at_1000_hz_gives_the_gains_of_200_hz(tmp_path):
    """The same continuous experiment sampled at 200 and at 1000 Hz (not a resampled copy)."""
    kw = dict(bicycle="benchmark", remnant_scale=0.0, duration=40.0, seed=3)
    r200 = synthetic.simulate_run(3.0, BENCH, fs=200.0, **kw)
    r1000 = synthetic.simulate_run(3.0, BENCH, fs=1000.0, **kw)
    assert r1000.fs == 1000.0
    paths = table.export_run(r1000, tmp_path / "sim1000.csv")
    g200 = pipeline.identify(r200, **FAST).gains
    g1000 = pipeline.identify(paths["table"], **FAST).gains
    for k in FOUR_GAINS:
        assert g1000[k] == pytest.approx(g200[k], rel=0.02), k


def test_resample_ratio_is_exact_enough_over_the_whole_range():
    for fs in np.linspace(table.MIN_RATE, table.MAX_RATE, 397):
        up, down = table.resample_ratio(float(fs))
        assert abs(up / down * fs / 200.0 - 1) < 5e-5
    assert table.resample_ratio(256.0) == (25, 32) and table.resample_ratio(2000.0) == (1, 10)


# ----------------------------------------------------------------------------- python-control


def test_closed_loop_and_rider_are_the_identified_ones(gains105):
    control = pytest.importorskip("control")
    G = gains105.closed_loop()
    assert G.input_labels == ["w"] and G.output_labels == ["phi", "delta"]
    assert G.state_labels[:4] == ["phi_dot", "delta_dot", "phi", "delta"] and "xi" in G.state_labels
    np.testing.assert_allclose(np.sort_complex(G.poles()), np.sort_complex(gains105.poles), rtol=1e-9)
    K = gains105.rider_controller()
    assert K.input_labels == ["phi", "delta"] and K.output_labels == ["T_delta_u"]
    w = np.array([0.5, 2.0, 8.0])
    ref = RiderModel(RiderGains(**gains105.all_gains), omega_c=gains105.settings["omega_c"],
                     zeta=gains105.settings["zeta"]).frequency_response(w)
    np.testing.assert_allclose(K(1j * w)[0].T, ref, rtol=1e-10)
    # closing the generalized plant with the rider gives the same loop
    from bikeid_core.models.whipple import WhippleModel
    P = loop.generalized_plant(WhippleModel.from_parameters(gains105.metadata["bicycle_parameters"]),
                               gains105.speed, gains105.settings["H_fw"])
    with pytest.warns(UserWarning, match="Unused output"):
        cl = control.interconnect([P, K], inplist=["w"], outlist=["phi", "delta"],
                                  connections=[["K.phi", "P.phi"], ["K.delta", "P.delta"],
                                               ["P.u", "K.T_delta_u"]])
    np.testing.assert_allclose(cl(3j), G(3j), rtol=1e-9)
    rec = gains105.to_dict()
    assert rec["schema_version"] == pipeline.SCHEMA_VERSION
    assert set(rec["metadata"]["bicycle_parameters"]) == set(PARAMETER_NAMES)


def test_rider_system_with_pade_delay_matches_the_rider_model():
    from bikeid_core.models import systems
    g = {"k_phi_p": 36.8, "k_phi_i": 3.0, "k_phi_d": 33.0, "k_phi_dd": 2.0, "k_delta_p": 5.0,
         "k_delta_i": 89.5, "k_delta_d": -3.25, "k_delta_dd": 0.4}
    K = systems.rider_system(g, delay="pade", tau_d=0.03)
    assert K.state_labels == ["xi", "nm_1", "nm_2", "pade_1", "pade_2"]
    w = np.array([0.3, 1.0, 5.0, 20.0])
    ref = RiderModel(RiderGains(**g), tau_d=0.03, delay="pade").frequency_response(w)
    np.testing.assert_allclose(K(1j * w)[0].T, ref, rtol=1e-12)
    with pytest.raises(ValueError, match="exact"):
        systems.rider_system(g, delay="exact", tau_d=0.03)
    Gd = systems.identified_loop(benchmark_parameters(), 4.0, g, printed.H_FW_EQ_3_1, delay="exact",
                                 tau_d=0.03, fs=200.0)
    assert Gd.dt == 0.005 and Gd.state_labels[-1] == "T_delta_u_delay_6"


# ----------------------------------------------------------------------------- the command


def test_cli_export_describe_identify(tmp_path, capsys, gains105):
    out = tmp_path / "ride.csv"
    assert cli.main(["export", str(MAT105), "-o", str(out), "--angle-unit", "deg"]) == 0
    assert "wrote" in capsys.readouterr().out
    assert cli.main(["export", str(MAT105), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "pass --force to replace it" in err and "overwrite=True" not in err
    assert cli.main(["describe", "--template"]) == 0
    assert tomllib.loads(capsys.readouterr().out)["signals"]["angle_unit"] == "rad"
    assert cli.main(["describe", str(out)]) == 0
    assert "the description is valid" in capsys.readouterr().out
    assert cli.main(["identify", str(out), "--free", ",".join(FOUR_GAINS), "--n-boot", "0", "--out",
                     str(tmp_path / "o"), "--json"]) == 0
    import json
    rec = json.loads(capsys.readouterr().out)
    for k in FOUR_GAINS:
        assert rec["gains"][k] == pytest.approx(gains105.gains[k], rel=1e-6)
    # --describe with a description elsewhere
    moved = tmp_path / "d" / "x.toml"
    moved.parent.mkdir()
    text = out.with_suffix(".toml").read_text().replace('"ride_bicycle.txt"', f'"{tmp_path / "ride_bicycle.txt"}"')
    moved.write_text(text)
    out.with_suffix(".toml").unlink()
    assert cli.main(["identify", str(out), "--free", ",".join(FOUR_GAINS), "--n-boot", "0", "--out",
                     str(tmp_path / "o2")]) == 1
    assert "needs a description" in capsys.readouterr().err
    assert cli.main(["identify", str(out), "--describe", str(moved), "--free", ",".join(FOUR_GAINS),
                     "--n-boot", "0", "--out", str(tmp_path / "o2")]) == 0


def test_batch_finds_described_tables_in_a_folder(tmp_path, sim_run):
    from bikeid_core.ident import batch
    table.export_run(sim_run, tmp_path / "a.csv")
    (tmp_path / "gains.csv").write_text("file,run_id\n")  # not a run: no description beside it
    assert [p.name for p in batch.expand_items([tmp_path])] == ["a.csv"]


# ----------------------------------------------------------------------------- property

_NAME = st.text(alphabet=st.sampled_from("abcxyzABC _-0123456789"), min_size=1, max_size=10).map(str.strip).filter(bool)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(names=st.lists(_NAME, min_size=4, max_size=4, unique_by=str.lower),
       unit=st.sampled_from(["rad", "deg"]),
       rate=st.sampled_from([50.0, 128.0, 200.0, 333.0, 1000.0, 2000.0]),
       timed=st.booleans(), bracket=st.booleans())
def test_table_and_description_round_trip(tmp_path_factory, sim_run, names, unit, rate, timed, bracket):
    """export -> load: the table's signals are the exported ones; at 200 Hz the Run is the original."""
    d = tmp_path_factory.mktemp("prop")
    keys = ("pull_force", "roll_angle", "steer_angle", "forward_speed")
    units = {"pull_force": "N", "roll_angle": unit, "steer_angle": unit, "forward_speed": "m/s"}
    columns = {k: f"{n} [{units[k]}]" if bracket else n for k, n in zip(keys, names)}
    paths = table.export_run(sim_run, d / "r.csv", angle_unit=unit, sample_rate=rate, columns=columns,
                             time_column="t [s]" if timed else None)
    desc = table.read_description(paths["description"])
    assert {k: desc.columns[k] for k in keys} == columns and desc.angle_unit == unit
    tab = table.read_table(paths["table"], desc)
    assert tab.fs == pytest.approx(rate, rel=1e-9)
    for k in keys:
        expected = getattr(sim_run, k) if rate == 200.0 else table.resample(getattr(sim_run, k), 200.0, rate)
        np.testing.assert_allclose(tab.signals[k], expected, rtol=1e-9, atol=1e-12)
    run = table.load_table(paths["table"])
    for k in keys:
        x = getattr(sim_run, k)
        expected = x if rate == 200.0 else table.resample(table.resample(x, 200.0, rate), rate)
        np.testing.assert_allclose(getattr(run, k), expected[: run.n_samples], rtol=1e-9, atol=1e-12)
    assert abs(run.n_samples - sim_run.n_samples) <= 1
    assert run.parameters == sim_run.parameters
    np.testing.assert_allclose(run.H_fw, printed.H_FW_EQ_3_1, rtol=1e-13)


@pytest.mark.parametrize("delay", ["pade", "exact"])
def test_closed_loop_of_a_delayed_identification(sim_run, delay):
    res = pipeline.identify(sim_run, model=FOUR_GAINS, n_boot=0, n_starts=1, delay=delay)
    G = res.closed_loop()
    if delay == "pade":
        assert G.dt == 0 and [s for s in G.state_labels if s.startswith("pade_")]
        np.testing.assert_allclose(np.sort_complex(G.poles()), np.sort_complex(res.poles), rtol=1e-8)
        assert "pade_1" in res.rider_controller().state_labels
    else:
        assert G.dt == pytest.approx(1 / 200.0) and G.state_labels[-1].startswith("T_delta_u_delay_")
        z = np.sort_complex(np.exp(np.asarray(res.poles) / 200.0))
        np.testing.assert_allclose(np.sort_complex(G.poles()), z, rtol=1e-8, atol=1e-12)
        with pytest.raises(ValueError, match="exact"):
            res.rider_controller()


def test_cli_export_of_a_table_and_describe_errors(tmp_path, capsys, ride):
    out = tmp_path / "again.parquet"
    assert cli.main(["export", str(ride["table"]), "-o", str(out), "--rate", "500"]) == 0
    capsys.readouterr()
    run = table.load_any(out)
    assert run.source_fs == 500.0 and run.fs == 200.0
    assert cli.main(["describe"]) == 1
    assert "give a table to check, or --template" in capsys.readouterr().err
    assert cli.main(["export", str(ride["table"]), "-o", str(tmp_path / "x.xlsx")]) == 1
    assert "-o must name a .csv or .parquet table" in capsys.readouterr().err
    assert cli.main(["export", str(ride["table"]), "-o", str(tmp_path / "y.csv"), "--rate", "5000"]) == 1
    assert "sample_rate must be in 50-2000 Hz" in capsys.readouterr().err
    assert not (tmp_path / "y.csv").exists() and not (tmp_path / "y.toml").exists()
