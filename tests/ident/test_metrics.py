"""Tests of bikeid_core.ident.metrics: VAF (eq 4-23), remnant (eq 4-37), remnant spectrum."""
import numpy as np
import pytest

from bikeid_core.ident import metrics


def test_vaf_and_remnant():
    y = np.array([[1.0, 2.0], [-1.0, 0.0], [2.0, -2.0]])
    assert metrics.vaf(y, y).tolist() == [100.0, 100.0]
    assert metrics.vaf(y, np.zeros_like(y)).tolist() == [0.0, 0.0]
    assert metrics.vaf(y[:, 0], y[:, 0] + 1.0) == pytest.approx(100 * (1 - 3 / 6))
    assert metrics.vaf(y[:, 0], y[:, 0] + 1.0, remove_mean=True) == pytest.approx(100.0)
    with pytest.raises(ValueError, match="shape"):
        metrics.vaf(y, y[:, 0])
    with pytest.raises(ValueError, match="all-zero"):
        metrics.vaf(np.zeros(3), np.ones(3))
    np.testing.assert_array_equal(metrics.remnant(np.array([3.0, 2.0]), np.array([2.0, 2.0])), [1.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        metrics.remnant(y, y[:, 0])
    with pytest.raises(ValueError, match="y_hat must be finite"):
        metrics.remnant(y[:, 0], np.r_[1.0, np.nan, 0.0])


def test_remnant_spectrum_integrates_to_variance():
    rng = np.random.default_rng(4)
    v = rng.standard_normal((8192, 2)) * [1.0, 3.0]
    f, p = metrics.remnant_spectrum(v, 200.0, nperseg=1024)
    var = np.sum(p, axis=0) * (f[1] - f[0])
    np.testing.assert_allclose(var, [1.0, 9.0], rtol=0.1)


def test_bad_input_refused():
    with pytest.raises(ValueError, match="fs must be in"):
        metrics.remnant_spectrum(np.ones(64), -1.0)
    with pytest.raises(ValueError, match="v must be finite"):
        metrics.remnant_spectrum(np.r_[np.ones(63), np.inf], 200.0)
