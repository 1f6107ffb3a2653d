"""Human sensor and muscle-activation models of thesis Appendix E (for orientation).

The sensor models of §E-1-1 are those of van der Kooij et al. (1999), based on
Borah et al. (1988), as printed in the thesis: afferent firing rate per unit of the
sensed quantity, as rational transfer functions in ``s`` [rad/s]. The activation
dynamics of eq E-1 is a first-order lag ``1 / (1 + tau_ac s)``; the thesis gives no
value of ``tau_ac``. The total neural delay is 100 ms. The printed models and delay are
the model input here, read from :mod:`bikeid_core.thesis.printed`.
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from bikeid_core import validate
from bikeid_core.thesis import printed

__all__ = ["TAU_NEURAL", "SensorModel", "SENSOR_MODELS", "activation_dynamics",
           "frequency_response", "characteristics", "sensor_responses", "activation_responses"]

#: Total neural time delay of §E-1-1 [s] (printed; model input).
TAU_NEURAL = printed.TAU_NEURAL_E


@dataclass(frozen=True)
class SensorModel:
    """One sensor model of §E-1-1.

    Parameters
    ----------
    name : str
        Sensor name.
    stimulus : str
        Input quantity (the denominator of "afferent fire rate / ...").
    num, den : tuple of float
        Polynomial coefficients in ``s``, highest power first.

    Examples
    --------
    >>> SENSOR_MODELS["otolith"].tf.dcgain()
    np.float64(45.0)
    """

    name: str
    stimulus: str
    num: tuple
    den: tuple

    @property
    def tf(self) -> control.TransferFunction:
        """The model as a python-control transfer function."""
        return control.tf(list(self.num), list(self.den))


#: The sensor models of §E-1-1 as printed (model input), by key.
SENSOR_MODELS = {key: SensorModel(*spec) for key, spec in printed.SENSORS_E_1_1.items()}


def activation_dynamics(tau_ac: float) -> control.TransferFunction:
    """Muscle activation dynamics ``q/e = 1 / (1 + tau_ac s)`` (eq E-1).

    Parameters
    ----------
    tau_ac : float
        Activation time constant [s].

    Returns
    -------
    control.TransferFunction

    Examples
    --------
    >>> activation_dynamics(0.04).poles()
    array([-25.+0.j])
    """
    tau_ac = validate.positive("tau_ac", tau_ac, unit="s")
    return control.tf([1.0], [tau_ac, 1.0])


def frequency_response(sys: control.TransferFunction, omega, tau_d: float = 0.0) -> np.ndarray:
    """Frequency response ``H(j omega) exp(-j omega tau_d)`` (exact delay).

    Parameters
    ----------
    sys : control.TransferFunction
        SISO system.
    omega : array_like
        Angular frequencies [rad/s].
    tau_d : float
        Pure time delay [s], e.g. :data:`TAU_NEURAL`.

    Returns
    -------
    ndarray of complex, shape of ``omega``

    Examples
    --------
    >>> H = frequency_response(control.tf([1.0], [1.0]), [np.pi / 0.1 / 2], 0.1)
    >>> round(float(np.angle(H[0], deg=True)), 6)
    -90.0
    """
    tau_d = validate.real("tau_d", tau_d, 0.0, unit="s")
    w = validate.finite_array("omega", omega)
    return np.asarray(sys(1j * w)).reshape(w.shape) * np.exp(-1j * w * tau_d)


def characteristics(model: SensorModel) -> dict:
    """DC gain, high-frequency gain, poles and zeros of a sensor model.

    Parameters
    ----------
    model : SensorModel

    Returns
    -------
    dict
        ``dc_gain``, ``hf_gain`` (limit ``s -> inf`` of ``H``, or of ``H/s`` when
        ``H`` grows like ``s``: key ``hf_slope``), ``zeros`` and ``poles`` [rad/s].

    Examples
    --------
    >>> characteristics(SENSOR_MODELS["muscle_spindle"])["hf_gain"]
    5.0
    """
    num, den = np.trim_zeros(np.array(model.num, float), "f"), np.trim_zeros(np.array(model.den, float), "f")
    rel = len(num) - len(den)
    return {"dc_gain": float(np.polyval(num, 0.0) / np.polyval(den, 0.0)),
            "hf_gain": float(num[0] / den[0]) if rel == 0 else float("inf") if rel > 0 else 0.0,
            "hf_slope": rel, "zeros": np.roots(num), "poles": np.roots(den)}


def sensor_responses(omega, tau_d: float = 0.0) -> dict:
    """Frequency responses of the §E-1-1 sensor models, optionally with a delay.

    Parameters
    ----------
    omega : array_like, shape (n,)
        Angular frequencies [rad/s].
    tau_d : float, default 0.0
        Pure time delay [s], e.g. :data:`TAU_NEURAL`.

    Returns
    -------
    dict of str to ndarray, shape (n,), complex
        Keyed by sensor name (:attr:`SensorModel.name`).

    Examples
    --------
    >>> abs(sensor_responses([0.0])["otolith"][0])
    np.float64(45.0)
    """
    return {m.name: frequency_response(m.tf, omega, tau_d) for m in SENSOR_MODELS.values()}


def activation_responses(omega, taus, tau_d: float = 0.0) -> dict:
    """Frequency responses of the activation dynamics (eq E-1) for several time constants.

    Parameters
    ----------
    omega : array_like, shape (n,)
        Angular frequencies [rad/s].
    taus : sequence of float
        Activation time constants ``tau_ac`` [s], each > 0.
    tau_d : float, default 0.0
        Pure time delay [s].

    Returns
    -------
    dict of float to ndarray, shape (n,), complex
        Keyed by ``tau_ac`` [s].

    Examples
    --------
    >>> h = activation_responses([25.0], [0.04])
    >>> round(float(abs(h[0.04][0])), 4)
    0.7071
    """
    taus = validate.nonempty("taus", taus)
    return {t: frequency_response(activation_dynamics(t), omega, tau_d) for t in taus}
