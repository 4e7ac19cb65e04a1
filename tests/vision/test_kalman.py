"""The LCAT Kalman filter: second-order motion, likelihood-weighted measurements, unwrapping."""

import numpy as np

from mcflow.vision.kalman import LcatKalman


def _parabola(t):
    return np.array([0.01 * t, 0.05 * t, 100 + 3.0 * t, 50 + 0.5 * t * t])


def test_constant_acceleration_is_predicted_exactly_after_training():
    kf = LcatKalman(_parabola(0))
    for t in range(1, 30):
        kf.predict()
        kf.update(_parabola(t), 1.0)
    pred = kf.predict()
    assert np.allclose(pred, _parabola(30), atol=[1e-3, 1e-3, 0.05, 0.05])
    assert np.allclose(kf.velocity[2:], [3.0, 30.0], atol=0.1)


def test_coasting_without_measurements_follows_the_model():
    kf = LcatKalman(_parabola(0))
    for t in range(1, 20):
        kf.predict()
        kf.update(_parabola(t), 1.0)
    for t in range(20, 26):   # "occluded": no usable measurement
        kf.predict()
        kf.update(_parabola(t) + [0, 0, 80.0, -80.0], 1e-4)
    assert np.allclose(kf.value[2:], _parabola(25)[2:], atol=0.5)


def test_measurement_noise_grows_as_likelihood_falls():
    shifts = []
    for lik in (1.0, 0.7, 0.5, 0.2):
        kf = LcatKalman(np.zeros(4))
        for _ in range(15):   # a settled filter, at rest
            kf.predict()
            kf.update(np.zeros(4), 1.0)
        kf.predict()
        shifts.append(kf.update([0, 0, 10.0, 0], lik)[2])
    assert shifts[0] > 8.0 and all(a > b for a, b in zip(shifts, shifts[1:]))
    assert shifts[-1] < 0.05


def test_rotation_is_unwrapped_across_pi():
    kf = LcatKalman(np.zeros(4))
    for t in range(1, 40):   # 0.3 rad per frame: passes pi at t ~ 10, measured wrapped
        kf.predict()
        kf.update([0, np.angle(np.exp(1j * 0.3 * t)), 0, 0], 1.0)
    assert abs(kf.value[1] - 0.3 * 39) < 1e-2
