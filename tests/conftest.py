"""Shared test fixtures.

``pulses`` draws a seeded lateral pull-force pulse train; ``synthetic_fir_run`` is a known
linear run (pulses through one impulse response per output) pre-processed and identified by
the FIR estimator; ``bike``/``models``/``small_ms`` are the experiment-design inputs shared by
the design science and report tests (a test module may define its own ``bike``);
``stand_in_105`` is chapter 7's stand-in bicycle of run 105.

``chapter_results(name)`` loads ``results/<name>.json``. When the file is missing the
test is skipped, unless ``BIKEID_REQUIRE_RESULTS=1`` (set by ``make test``, which
executes the notebooks first), in which case it fails. Every test that uses it is marked
``results`` (``make test`` runs those after the notebooks).
"""
import json
import os

import numpy as np
import pytest

from bikeid_core.config import results_dir


@pytest.fixture
def chapter_results():
    def load(name):
        path = results_dir() / f"{name}.json"
        if not path.exists():
            if os.environ.get("BIKEID_REQUIRE_RESULTS", "") == "1":
                pytest.fail(f"{path} missing: the '{name}' notebook did not write its results")
            pytest.skip(f"{path} missing: execute the notebooks first (make test)")
        return json.loads(path.read_text())

    return load


def _pulses(n, rng, spacing=1300, first=1500):
    """Hann pull pulses of 150-280 N and 0.1-0.2 s, about every ``spacing`` samples (seeded)."""
    w = np.zeros(n)
    for s in range(first, n - 1200, spacing):
        s += int(rng.integers(-200, 200))
        L = int(rng.integers(20, 40))
        w[s:s + L] = -rng.uniform(150, 280) * np.hanning(L)
    return w


@pytest.fixture(scope="session")
def pulses():
    """The pulse-train generator ``pulses(n, rng, spacing=1300, first=1500)``."""
    return _pulses


@pytest.fixture(scope="session")
def synthetic_fir_run():
    """``(pre, res)``: a known linear run of 6000 samples at 200 Hz, pre-processed and FIR-identified."""
    from bikeid_core.data.loader import Run
    from bikeid_core.data.preprocess import preprocess
    from bikeid_core.ident import fir

    rng = np.random.default_rng(6)
    n, fs = 6000, 200.0
    w = _pulses(n, rng, spacing=1300, first=1200) + rng.standard_normal(n)
    h = np.exp(-np.arange(300) / 60.0) * np.sin(np.arange(300) / 25.0)
    roll = np.convolve(w, 0.3 * h)[:n] / fs + 1e-3 * rng.standard_normal(n)
    steer = np.convolve(w, h)[:n] / fs + 1e-3 * rng.standard_normal(n)
    pre = preprocess(Run.from_arrays(w, fs=fs, roll=roll, steer=steer))
    return pre, fir.identify_run(pre)


@pytest.fixture(scope="session")
def stand_in_105():
    """Chapter 7's stand-in (``ident.stability.stand_in``) of run 105; skipped without the run."""
    from bikeid_core.data import loader, registry
    from bikeid_core.ident import stability

    if 105 not in registry.available_runs():
        pytest.skip("run 105 not in the data directory")
    return stability.stand_in(loader.load_run(105))


@pytest.fixture(scope="module")
def bike():
    """The section 3-1-2 bicycle (printed matrices)."""
    from bikeid_core.models import whipple

    return whipple.thesis_model()


@pytest.fixture(scope="module")
def models():
    """The three reduced rider models of chapter 5."""
    from bikeid_core.design import reduced

    return reduced.reduced_models()


@pytest.fixture(scope="module")
def small_ms():
    """10 sines 0.2-4 Hz at 25 Hz, 2**12 samples (T = 163.84 s like the book's design)."""
    from bikeid_core.design import signals

    return signals.design_multisine(fs=25.0, N=2**12, n_starts=2)


def pytest_collection_modifyitems(config, items):
    """Mark every test that reads a chapter's results (``chapter_results``) as ``results``:
    ``make test`` runs them after the notebooks that write those files (``-m results``)."""
    for item in items:
        if "chapter_results" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.results)
