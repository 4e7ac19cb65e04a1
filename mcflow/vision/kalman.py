"""Kalman filter of an LCAT's second-order motion (paper Sec. 3.1).

The state is, per LCAT parameter, (value, velocity, acceleration) per frame: the four parameters
follow independent constant-acceleration models driven by white jerk. The parameters are the
centred form of :func:`mcflow.vision.lcat.to_centered` ``(log s, theta, cx, cy)``: the translation
of the feature's own centre rather than of the origin, so that a spinning feature's translation
stays smooth, and log scale so that the model is symmetric in growing and shrinking.

The measurement noise grows steeply as the likelihood ``L`` of the measurement falls
(``R = R0 L^-gamma``, gamma = 6: 64 times the variance per halving of ``L``): a confident
measurement is followed closely, one at the occlusion threshold (``L = 0.5``) counts for little
and an occluded one is all but ignored, so the filter coasts on its prediction.
"""

from __future__ import annotations

import numpy as np

# State transition of one parameter over one frame: x += v + a/2, v += a.
_F = np.array([[1.0, 1.0, 0.5], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])
# How a unit jerk held over one frame enters (x, v, a).
_G = np.array([1.0 / 6.0, 0.5, 1.0])

# Defaults for (log s, theta [rad], cx [px], cy [px]).
JERK_STD = np.array([0.01, 0.02, 2.0, 2.0])
MEAS_STD = np.array([0.004, 0.004, 0.25, 0.25])


class LcatKalman:
    """Constant-acceleration Kalman filter over the centred LCAT parameters.

    Parameters
    ----------
    q0 : (4,) initial parameters ``(log s, theta, cx, cy)`` (known exactly: the outline frame).
    jerk_std : (4,) process noise, the std of the per-frame jerk of each parameter.
    meas_std : (4,) measurement std at likelihood 1.
    gamma : exponent of the measurement-noise growth with ``1 / L``.
    init_std : (3,) initial std of (value, velocity, acceleration) relative to ``meas_std`` and
        ``jerk_std``: the value is known, velocity and acceleration are not.
    """

    def __init__(self, q0, jerk_std=JERK_STD, meas_std=MEAS_STD, gamma: float = 6.0,
                 init_std=(1.0, 30.0, 10.0)):
        self.gamma = float(gamma)
        q0 = np.asarray(q0, np.float64)
        self.jerk_std = np.asarray(jerk_std, np.float64)
        self.meas_std = np.asarray(meas_std, np.float64)
        self.x = np.zeros((4, 3))
        self.x[:, 0] = q0
        scale = np.stack([self.meas_std, self.jerk_std, self.jerk_std], axis=1) * np.asarray(init_std)
        self.P = np.zeros((4, 3, 3))
        self.P[:, [0, 1, 2], [0, 1, 2]] = scale ** 2
        self._Q = (self.jerk_std ** 2)[:, None, None] * np.outer(_G, _G)[None]

    @property
    def value(self) -> np.ndarray:
        """(4,) current estimate of the parameters."""
        return self.x[:, 0].copy()

    @property
    def velocity(self) -> np.ndarray:
        """(4,) current per-frame rate of the parameters."""
        return self.x[:, 1].copy()

    def predict(self) -> np.ndarray:
        """Advance one frame; returns the predicted (4,) parameters."""
        self.x = self.x @ _F.T
        self.P = _F[None] @ self.P @ _F.T[None] + self._Q
        return self.value

    def update(self, z, likelihood: float = 1.0) -> np.ndarray:
        """Fuse a measurement ``z`` (4,) of confidence ``likelihood`` in (0, 1]; returns the estimate.

        The rotation is unwrapped onto the branch nearest the prediction first, so theta may grow
        past pi (a rolling ball).
        """
        z = np.asarray(z, np.float64).copy()
        z[1] = self.x[1, 0] + (z[1] - self.x[1, 0] + np.pi) % (2 * np.pi) - np.pi
        lik = float(np.clip(likelihood, 1e-6, 1.0))
        r = self.meas_std ** 2 * lik ** -self.gamma
        s = self.P[:, 0, 0] + r                      # innovation variance per parameter
        k = self.P[:, :, 0] / s[:, None]             # (4, 3) gains
        self.x = self.x + k * (z - self.x[:, 0])[:, None]
        self.P = self.P - k[:, :, None] * self.P[:, 0, None, :]
        return self.value

    def innovation_std(self) -> np.ndarray:
        """(4,) std of the predicted value (before a measurement): how far the truth may be."""
        return np.sqrt(self.P[:, 0, 0])
