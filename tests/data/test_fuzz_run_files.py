"""Property-based tests: run 105 mutated in every way we could think of.

Property: loading (and pre-processing) a mutated export either raises a clear typed error whose
message names the culprit variable, or gives a valid result (1-D finite float signals of one
length, 200 Hz, finite parameters, a finite pre-processed record) -- never a silent success with
wrong shapes or NaNs -- and nothing outside the example's output folder changes.

Deterministic (``derandomize=True``), no example database on disk (``database=None``), a few
seconds in all.
"""
import functools
import tempfile
from pathlib import Path

import numpy as np
import scipy.io
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bikeid_core import config
from bikeid_core.data import loader, preprocess, registry
from bikeid_core.data.loader import OPTIONAL_SIGNALS, REQUIRED_SIGNALS, RunFileError
from bikeid_core.models import external
from bikeid_core.models.whipple import PARAMETER_NAMES
from bikeid_core.results import to_jsonable

SOURCE = config.repo_root() / "data" / "00105.mat"
FUZZ = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])

SIGNALS = (*REQUIRED_SIGNALS, *OPTIONAL_SIGNALS)
METADATA = ("RunID", "NISampleRate", "NINumSamples", "Duration", "Rider", "DateTime")
VARIABLES = (*SIGNALS, *METADATA, *PARAMETER_NAMES, "YawRate")
OPS = ("drop", "text", "complex", "reshape", "truncate", "scale", "nan", "inf", "contradict",
       "truncate_all")


@functools.lru_cache(maxsize=1)
def _raw105():
    raw = scipy.io.loadmat(SOURCE, squeeze_me=True, chars_as_strings=True)
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _snapshot():
    """Names, sizes and mtimes of what the package could touch outside the output folder."""
    folders = [config.repo_root() / "data", config.shipped_data_dir(), config.results_dir()]
    return {p: (p.stat().st_size, p.stat().st_mtime_ns)
            for f in folders for p in sorted(f.rglob("*")) if p.is_file()}


def _mutate(raw, op, var, k, factor):
    """Apply mutation ``op`` to ``var``; return the new content and the culprit names to expect."""
    content = dict(raw)
    x = content.get(var, np.nan)
    n = raw["RollAngle"].size
    names = {var}
    if op == "drop":
        content.pop(var, None)
    elif op == "text":
        content[var] = "abc" if var != "Rider" else 7.0
    elif op == "complex":
        content[var] = np.asarray(x) + 1j if np.asarray(x).dtype.kind in "iuf" else x
    elif op == "reshape":
        a = np.asarray(x)
        content[var] = a[: a.size // 2 * 2].reshape(-1, 2) if a.size > 1 else np.repeat(a, 3)
    elif op == "truncate":
        a = np.atleast_1d(x)
        content[var] = a[: int(k % max(a.size, 1))]
    elif op == "scale":
        content[var] = np.asarray(x) * factor if np.asarray(x).dtype.kind in "iuf" else x
    elif op in ("nan", "inf") and np.asarray(x).dtype.kind in "iuf":
        a = np.array(x, dtype=float, copy=True)
        a.reshape(-1)[k % a.size] = np.nan if op == "nan" else -np.inf
        content[var] = a if a.ndim else float(a)
    elif op == "contradict":
        content.update({"RunID": {0: 105.9, 1: 106, 2: -1}[k % 3]} if var == "RunID" else {})
        if var == "NISampleRate":
            content[var] = {0: 100, 1: 400, 2: 199.5}[k % 3]
        elif var == "Duration":
            content[var] = {0: 30, 1: 120, 2: 0}[k % 3]
        elif var == "NINumSamples":
            content[var] = {0: 6000, 1: 24000, 2: n - 1}[k % 3]
        elif var not in ("RunID",):
            names = set()
    elif op == "truncate_all":
        m = max(2, int(n * (k % 100) / 100))
        for s in SIGNALS:
            content[s] = raw[s][:m]
        names = {"Duration"}
    return content, names


def _check_valid(run, pre):
    n = run.n_samples
    assert run.fs == loader.SAMPLE_RATE and run.t.shape == (n,)
    for name in ("roll_angle", "steer_angle", "pull_force", "forward_speed",
                 "steer_torque", "roll_rate", "steer_rate"):
        x = getattr(run, name)
        if x is None:
            continue
        assert x.dtype == np.float64 and x.shape == (n,) and np.all(np.isfinite(x)), name
    assert set(run.parameters) == set(PARAMETER_NAMES)
    assert all(isinstance(v, float) and np.isfinite(v) for v in run.parameters.values())
    assert loader.MIN_SPEED <= run.mean_speed <= loader.MAX_SPEED
    assert pre.w.shape == pre.roll.shape == pre.steer.shape == (pre.n_samples,)
    assert np.all(np.isfinite(pre.y)) and np.all(np.isfinite(pre.w))
    assert np.all(np.isfinite(external.lateral_force_map(run.parameters)))


@FUZZ
@given(op=st.sampled_from(OPS), var=st.sampled_from(VARIABLES),
       k=st.integers(min_value=0, max_value=20_000),
       factor=st.sampled_from([-1.0, 0.0, 1e-3, 0.5, 2.0, 1e3, 1e6]))
def test_mutated_run_105_gives_a_named_error_or_a_valid_run(op, var, k, factor):
    content, culprits = _mutate(_raw105(), op, var, k, factor)
    before = _snapshot()
    with tempfile.TemporaryDirectory() as out:
        path = Path(out) / "00105.mat"
        scipy.io.savemat(path, content)
        try:
            run = loader.load_file(path, run_id=105)
            pre = preprocess.preprocess(run)
        except RunFileError as exc:
            msg = str(exc)
            assert str(path) in msg
            assert exc.variable is None or exc.variable in msg
            if culprits:
                assert any(c in msg for c in culprits), (op, var, msg)
            event(f"{op}: error naming {exc.variable}")
        else:
            _check_valid(run, pre)
            event(f"{op}: valid run")
        assert sorted(p.name for p in Path(out).iterdir()) == ["00105.mat"]
    assert _snapshot() == before
    assert registry.sha256(SOURCE) == registry.registry_entry(105).sha256


@FUZZ
@given(st.one_of(st.text(max_size=5), st.floats(allow_nan=True), st.integers(-10, 10**6),
                 st.lists(st.integers(0, 300), max_size=2), st.none(), st.booleans()))
def test_any_run_id_gives_a_named_error_or_run_105(run_id):
    try:
        run = loader.load_run(run_id, data_dir=config.repo_root() / "data")
    except (TypeError, ValueError) as exc:
        assert "run_id" in str(exc)
    except FileNotFoundError as exc:  # a registry run that is not downloaded
        assert "not found: looked for" in str(exc)
    else:
        assert run.run_id == 105


_keys = st.one_of(st.integers(0, 5), st.sampled_from(["0", "1", "2", "a"]))
_values = st.recursive(st.one_of(st.integers(), st.floats(allow_nan=False, allow_infinity=False),
                                 st.text(max_size=3)),
                       lambda inner: st.dictionaries(_keys, inner, max_size=4), max_leaves=10)


@FUZZ
@given(st.dictionaries(_keys, _values, max_size=6))
def test_results_keys_never_collide_silently(data):
    def n_keys(d):
        return sum(1 + n_keys(v) for v in d.values()) if isinstance(d, dict) else 0

    try:
        out = to_jsonable(data)
    except ValueError as exc:
        assert "both become the JSON key" in str(exc)
    else:
        assert n_keys(out) == n_keys(data)  # nothing dropped
