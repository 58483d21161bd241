"""The batch solver: the per-frame maths over whole recordings."""

import numpy as np
from accmocap.mocap import global_from_limb, limb_from_sensor, lowpass_zero_phase, reliability
from accmocap.mocap.solve import SolveBone, solve_frames


def test_equals_the_per_frame_maths_with_twist_and_smoothing():
    rng = np.random.default_rng(9)
    v = rng.normal(size=(300, 15))
    M = limb_from_sensor([0.1, 0.2, -0.9], [0.95, 0.05, 0.1])
    bones = [SolveBone(2, M), SolveBone(-1, np.eye(3)), SolveBone(4, np.eye(3))]
    twist = rng.uniform(-3, 3, size=(300, 3))
    R, rel = solve_frames(v, bones, twist, cutoff_hz=6.0, frame_hz=60.0)
    a = lowpass_zero_phase(v[:, 6:9], 6.0, 60.0) @ M.T
    np.testing.assert_allclose(R[:, 0], global_from_limb(a, twist[:, 0]), atol=1e-12)
    np.testing.assert_allclose(
        R[:, 1, :, 0],
        np.stack([np.cos(twist[:, 1]), np.sin(twist[:, 1]), np.zeros(300)], 1),
        atol=1e-12,
    )
    # the least reliable of the bones' sensors (2 and 4); the bone without a sensor does not count
    want = np.minimum(reliability(v[:, 6:9]), reliability(v[:, 12:15]))
    np.testing.assert_allclose(rel, want, atol=0)
