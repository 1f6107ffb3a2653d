"""Every BicycleParameters ``<Name>Benchmark.txt`` read (bikeid_core.data.bicycle_file): the ten files
of the installed wheel against BicycleParameters' own eigenvalues and its closed loop with state
feedback; the extra bodies (Rigid), the symmetry keys (Silver) and the files that cannot describe a
Whipple bicycle (Tms)."""
import contextlib
import io
import math

import numpy as np
import pytest

from bikeid_core.data import bicycle_file
from bikeid_core.data.bicycle_file import BicycleFileError
from bikeid_core.models import loop
from bikeid_core.models.rider import RiderGains, RiderModel
from bikeid_core.models.whipple import PARAMETER_NAMES, WhippleModel, benchmark_parameters
from bikeid_core.thesis import printed

bp = pytest.importorskip("bicycleparameters")
FILES = bicycle_file.shipped_benchmark_files()
SPEEDS = np.array([0.0, 1.0, 3.0, 4.5, 6.0, 9.0])
#: BicycleParameters' two-mass skate (its data/bicycles/Tms/Parameters/TmsBenchmark.txt, not in the
#: wheel): no wheels, point masses.
TMS = """w = 1.0\nc = 0.0\nlam = 0.0872664626\ng = 9.81\nrR = 0.0\nmR = 0.0\nIRxx = 0.0\nIRyy = 0.0
xB = 1.2\nzB = -0.4\nmB = 10.0\nIBxx = 0.0\nIByy = 0.0\nIBzz = 0.0\nIBxz = 0.0\nxH = 1.02\nzH = -0.2
mH = 1.0\nIHxx = 0.0\nIHyy = 0.0\nIHzz = 0.0\nIHxz = 0.0\nrF = 0.0\nmF = 0.0\nIFxx = 0.0\nIFyy = 0.0
"""


def _bp_bicycle(name):
    root = FILES[name].parents[2].parent   # app-data
    with contextlib.redirect_stdout(io.StringIO()):
        return bp.Bicycle(name, pathToData=str(root))


def _match(a, b):
    """Largest distance from each eigenvalue of ``a`` to the nearest of ``b`` (and back)."""
    d = np.abs(a[:, None] - b[None, :])
    return max(d.min(axis=1).max(), d.min(axis=0).max())


def test_the_wheel_ships_ten_files():
    assert len(FILES) == 10, sorted(FILES)
    assert {"Rigid", "Silver", "Benchmark", "Browser"} <= set(FILES)


@pytest.mark.parametrize("name", sorted(FILES))
def test_every_shipped_file_read_with_bicycleparameters_eigenvalues(name):
    bf = bicycle_file.read_bicycle_file(FILES[name])
    assert bf.name == name and set(bf.parameters) == set(PARAMETER_NAMES)
    ours = WhippleModel.from_parameters(bf.parameters).eigenvalues(SPEEDS)
    theirs, _ = _bp_bicycle(name).eig(SPEEDS)
    for v, a, b in zip(SPEEDS, ours, theirs):
        assert _match(a, b) <= 1e-10, (name, v)
    # the stated uncertainties are BicycleParameters' (its ufloats' std_dev)
    loaded = bp.io.load_parameter_text_file(str(FILES[name]))
    for n in PARAMETER_NAMES:
        sd = getattr(loaded[n], "std_dev", None)
        if sd is not None:
            assert bf.uncertainties[n] == pytest.approx(sd, rel=1e-12, abs=0.0)
        else:
            assert n not in bf.uncertainties


@pytest.mark.parametrize("name", sorted(FILES))
def test_closed_loop_tends_to_bicycleparameters_state_feedback(name):
    """PD gains and omega_c -> infinity: the four slow closed-loop poles tend to those of
    BicycleParameters' Meijaard2007WithFeedbackModel (u = +K y here, u = -K x there), the
    distance falling like 1 / omega_c."""
    from bicycleparameters.models import Meijaard2007WithFeedbackModel
    from bicycleparameters.parameter_sets import Meijaard2007ParameterSet

    par = bicycle_file.read_bicycle_file(FILES[name]).parameters
    v = 3.0
    g = dict(k_phi_p=20.0, k_phi_d=5.0, k_delta_p=-3.0, k_delta_d=-1.0)
    K = dict(kTphi_phi=0.0, kTphi_del=0.0, kTphi_phid=0.0, kTphi_deld=0.0, kTdel_phi=-g["k_phi_p"],
             kTdel_del=-g["k_delta_p"], kTdel_phid=-g["k_phi_d"], kTdel_deld=-g["k_delta_d"])
    model = Meijaard2007WithFeedbackModel(Meijaard2007ParameterSet(dict(par, v=v), True))
    A, _ = model.form_state_space_matrices(v=v, **K)
    ref = np.linalg.eigvals(A)
    bike = WhippleModel.from_parameters(par)
    dist = []
    for omega_c in (300.0, 3000.0, 30000.0):
        p = loop.closed_loop_poles(bike, v, RiderModel(RiderGains(**g), omega_c=omega_c), printed.H_FW_EQ_3_1)
        slow = p[np.argsort(np.abs(p))][:4]
        dist.append(_match(slow, ref) / max(1.0, np.abs(ref).max()))
    assert dist[2] < 2e-3, (name, dist)
    assert dist[1] / dist[2] > 5 and dist[0] / dist[1] > 5, (name, dist)


def _lines(path, drop=()):
    return [ln for ln in path.read_text().splitlines() if ln.split("=")[0].strip() not in drop]


def test_rigid_reads_as_bicycleparameters_and_reports_its_split_front_assembly():
    bf = bicycle_file.read_bicycle_file(FILES["Rigid"])
    assert bf.parameters["mH"] == 5.4 and bf.extras["mG"] == 3.6 and bf.extras["mS"] == 2.1
    assert "H read as given" in bf.notes[0] and "mH: 5.7 vs 5.4" in bf.notes[0]
    assert len(bf.uncertainties) == 26 and bf.uncertainties["c"] == pytest.approx(0.000144359307346)


def test_front_assembly_combined_from_handlebar_and_fork(tmp_path):
    """A file with G and S but no H: H is their combination (checked by hand: total mass, centre of
    mass, parallel-axis theorem), the uncertainties propagated."""
    H = ("mH", "xH", "zH", "IHxx", "IHxz", "IHyy", "IHzz")
    path = tmp_path / "RigidsplitBenchmark.txt"
    path.write_text("\n".join(_lines(FILES["Rigid"], drop=H)) + "\n")
    bf = bicycle_file.read_bicycle_file(path)
    e, p = bf.extras, bf.parameters
    assert "combined from the handlebar G and the fork S" in bf.notes[0]
    m = e["mG"] + e["mS"]
    x = (e["mG"] * e["xG"] + e["mS"] * e["xS"]) / m
    z = (e["mG"] * e["zG"] + e["mS"] * e["zS"]) / m
    dxG, dzG, dxS, dzS = e["xG"] - x, e["zG"] - z, e["xS"] - x, e["zS"] - z
    Ixx = e["IGxx"] + e["ISxx"] + e["mG"] * dzG**2 + e["mS"] * dzS**2
    Iyy = e["IGyy"] + e["ISyy"] + e["mG"] * (dxG**2 + dzG**2) + e["mS"] * (dxS**2 + dzS**2)
    Izz = e["IGzz"] + e["ISzz"] + e["mG"] * dxG**2 + e["mS"] * dxS**2
    Ixz = e["IGxz"] + e["ISxz"] - e["mG"] * dxG * dzG - e["mS"] * dxS * dzS
    for k, val in dict(mH=m, xH=x, zH=z, IHxx=Ixx, IHyy=Iyy, IHzz=Izz, IHxz=Ixz).items():
        assert p[k] == pytest.approx(val, rel=1e-12), k
    assert bf.uncertainties["mH"] == pytest.approx(math.hypot(0.01, 0.01), rel=1e-12)
    assert 0 < bf.uncertainties["IHxx"] < 0.01
    # half an extra body, or one body without its partner, is refused with the reason
    path.write_text("\n".join(_lines(FILES["Rigid"], drop=H + ("IGzz",))) + "\n")
    with pytest.raises(BicycleFileError, match=r"part of the extra body G but lacks \['IGzz'\]"):
        bicycle_file.read_bicycle_file(path)
    path.write_text("\n".join(_lines(FILES["Rigid"], drop=H + bicycle_file.EXTRA_BODY_NAMES["S"])) + "\n")
    with pytest.raises(BicycleFileError, match="extra body G without its partner S"):
        bicycle_file.read_bicycle_file(path)


def test_silver_symmetry_keys(tmp_path):
    bf = bicycle_file.read_bicycle_file(FILES["Silver"])
    assert bf.extras == {"IRzz": 0.078, "IFzz": 0.081, "yB": 0.0, "yH": 0.0}
    assert "IRzz = IRxx, IFzz = IFxx, yB = 0, yH = 0 as the Whipple model assumes" in bf.notes
    text = FILES["Silver"].read_text()
    for old, new, match in (("IRzz = 0.078", "IRzz = 0.09", "rear wheel is axisymmetric"),
                            ("yB = 0.0", "yB = 0.05", r"yB = 0.05, but the Whipple model's rear frame")):
        bad = tmp_path / "SilverBenchmark.txt"
        bad.write_text(text.replace(old, new))
        with pytest.raises(BicycleFileError, match=match):
            bicycle_file.read_bicycle_file(bad)


def test_two_mass_skate_refused_with_its_reason(tmp_path):
    path = tmp_path / "TmsBenchmark.txt"
    path.write_text(TMS)
    with pytest.raises(BicycleFileError, match=r"line 5: rR = mR = 0: no rear and no front wheel \(a two-mass "
                                               r"skate.*cannot describe one"):
        bicycle_file.read_bicycle_file(path)


def test_benchmark_round_trip_keeps_working():
    text = bicycle_file.format_benchmark_file(benchmark_parameters(), {"w": 0.002})
    par, unc = bicycle_file.parse_benchmark_text(text)
    assert par == benchmark_parameters() and unc == {"w": 0.002}
    with pytest.raises(BicycleFileError, match="unknown parameter 'IDxx'"):
        bicycle_file.parse_benchmark_text(text + "IDxx = 0.1\n")


def test_describe_names_the_bicycle_or_the_refusal(tmp_path, capsys):
    """``bikeid describe TABLE`` with ``[bicycle] parameters`` any shipped <Name>Benchmark.txt: which
    bicycle it read and how; a two-mass skate: refused, with the reason, exit 1."""
    import shutil

    from bikeid_core import cli
    from bikeid_core.data import table
    from bikeid_core.ident import synthetic

    run = synthetic.simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0},
                                 bicycle="benchmark", remnant_scale=0.0, duration=20.0)
    table.export_run(run, tmp_path / "ride.csv")
    toml = tmp_path / "ride.toml"
    for name in ("Rigid", "Silver", "Browser"):
        shutil.copyfile(FILES[name], tmp_path / f"{name}Benchmark.txt")
        toml.write_text(toml.read_text().replace("ride_bicycle.txt", f"{name}Benchmark.txt")
                        .replace("RigidBenchmark.txt", f"{name}Benchmark.txt")
                        .replace("SilverBenchmark.txt", f"{name}Benchmark.txt"))
        assert cli.main(["describe", str(tmp_path / "ride.csv")]) == 0
        out = capsys.readouterr().out
        assert "the description is valid" in out and f"{name}Benchmark.txt): {name}: the 26 Meijaard" in out
    assert "IRzz = IRxx" not in out and "(26 with a stated uncertainty above 0)" in out
    (tmp_path / "TmsBenchmark.txt").write_text(TMS)
    toml.write_text(toml.read_text().replace("BrowserBenchmark.txt", "TmsBenchmark.txt"))
    assert cli.main(["describe", str(tmp_path / "ride.csv")]) == 1
    err = capsys.readouterr().err
    assert "[bicycle] parameters" in err and "two-mass skate" in err and len(err.strip().splitlines()) == 1
    assert cli.main(["identify", str(tmp_path / "ride.csv"), "--bicycle-uncertainty", "Nobike",
                     "--out", str(tmp_path / "o")]) == 1
    assert "neither auto, off, a bicycle BicycleParameters ships" in capsys.readouterr().err
