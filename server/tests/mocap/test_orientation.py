"""Orientation as the shortest rotation to gravity, and the twist (DESIGN.md section 2, item 3)."""

import numpy as np
import pytest
from accmocap.mocap import global_from_limb, inclination_deg, twist_at
from accmocap.mocap.orientation import rot_z

G = np.array([0.0, 0.0, -1.0])


def test_takes_the_reading_to_gravity_and_is_a_rotation():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(500, 3)) * rng.uniform(0.2, 3.0, size=(500, 1))
    R = global_from_limb(a)
    u = a / np.linalg.norm(a, axis=1, keepdims=True)
    np.testing.assert_allclose(
        np.einsum("nij,nj->ni", R, u), np.broadcast_to(G, u.shape), atol=1e-12
    )
    np.testing.assert_allclose(
        np.einsum("nji,njk->nik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_shortest_rotation_angle_is_the_inclination_and_axis_horizontal():
    rng = np.random.default_rng(6)
    a = rng.normal(size=(200, 3))
    R = global_from_limb(a)
    angle = np.degrees(np.arccos(np.clip((np.trace(R, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    np.testing.assert_allclose(angle, inclination_deg(a), atol=1e-6)
    # the rotation axis is horizontal: R leaves a horizontal vector (the axis) unchanged
    axis = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1)
    assert np.all(np.abs(axis[:, 2]) < 1e-12)


def test_no_flip_near_the_antipode():
    # Approaching straight up (a_limb = -g) along one azimuth, the rotation converges (to the
    # half turn about that azimuth's horizontal axis) with no sign flip and no loss of accuracy.
    for phi in (0.0, 0.7, -2.5):
        c, s = np.cos(phi), np.sin(phi)
        limit = 2 * np.outer([-s, c, 0], [-s, c, 0]) - np.eye(3)  # half turn about (-s, c, 0)
        for eps in (1e-3, 1e-6, 1e-9, 1e-12, 1e-15):
            u = np.array([eps * c, eps * s, 1.0])
            R = global_from_limb(u)
            np.testing.assert_allclose(R @ u / np.linalg.norm(u), G, atol=1e-12)
            np.testing.assert_allclose(R, limit, atol=3 * eps)
    assert np.all(np.isfinite(global_from_limb([[0, 0, 1.0], [0, 0, 1e-300], [0, 0, -1.0]])))
    # exactly at the antipode any horizontal axis is shortest: the x axis keeps the heading
    np.testing.assert_allclose(global_from_limb([0.0, 0.0, 1.0]), np.diag([1.0, -1.0, -1.0]))
    np.testing.assert_allclose(global_from_limb([0.0, 0.0, -3.0]), np.eye(3), atol=0)
    np.testing.assert_allclose(global_from_limb([0.0, 0.0, 0.0]), np.eye(3), atol=0)


def test_bone_direction_is_the_first_column():
    # a limb whose z axis points up and bone along x: hangs horizontally, heading +x
    np.testing.assert_allclose(global_from_limb([0, 0, -1.0])[:, 0], [1, 0, 0], atol=1e-12)
    # pose V: gravity along the bone: the bone points down
    np.testing.assert_allclose(global_from_limb([1.0, 0, 0])[:, 0], [0, 0, -1], atol=1e-12)


def test_twist_turns_about_the_vertical_only():
    rng = np.random.default_rng(7)
    a = rng.normal(size=(50, 3))
    theta = rng.uniform(-np.pi, np.pi, size=50)
    R0 = global_from_limb(a)
    R = global_from_limb(a, theta)
    np.testing.assert_allclose(R, rot_z(theta) @ R0, atol=1e-12)
    # inclination of the bone (its z component) is unchanged by the twist
    np.testing.assert_allclose(R[:, 2, :], R0[:, 2, :], atol=1e-12)


def test_twist_keys_interpolate_the_short_way_across_180():
    kt = [0.0, 1.0, 2.0]
    kv = np.radians([170.0, -170.0, -150.0])
    t = np.linspace(0, 2, 201)
    th = np.degrees(twist_at(kt, kv, t))
    step = np.abs(((np.diff(th) + 180) % 360) - 180)
    assert step.max() < 1.0  # no 340 degree swing
    assert th[0] == pytest.approx(170.0) and th[100] == pytest.approx(-170.0)
    assert th[-1] == pytest.approx(-150.0)
    assert twist_at(kt, kv, [-5.0])[0] == pytest.approx(np.radians(170.0))
    np.testing.assert_allclose(twist_at([], [], [1.0, 2.0]), 0.0)
