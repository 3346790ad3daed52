"""Desired-pose interpolation and the orientation error (eqs. 3.3.6, 3.3.11)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from redundancy.compiled.pose import FORM_ANGLE, FORM_SIN, desired_into, orientation_error_into
from redundancy.path import Path
from redundancy.reference.kinematics import rotation
from redundancy.reference.pose import orientation_error


def rand_rot(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def compiled_error(R, Rd, form):
    e = np.zeros(3)
    orientation_error_into(R, Rd, form, e)
    return e


def test_sin_form_is_half_sum_of_cross_products():
    rng = np.random.default_rng(0)
    for _ in range(100):
        R, Rd = rand_rot(rng), rand_rot(rng)
        ref = 0.5 * sum(np.cross(R[:, i], Rd[:, i]) for i in range(3))
        assert np.allclose(compiled_error(R, Rd, FORM_SIN), ref, atol=1e-14)
        assert np.allclose(orientation_error(R, Rd, FORM_SIN), ref, atol=1e-14)


def test_angle_form_axis_and_magnitude():
    rng = np.random.default_rng(1)
    for _ in range(200):
        R = rand_rot(rng)
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        phi = rng.uniform(0, np.pi)
        Rd = rotation(k, phi) @ R  # desired = actual turned about world axis k by phi
        e = compiled_error(R, Rd, FORM_ANGLE)
        assert np.allclose(e, k * phi, atol=1e-7)
        assert np.allclose(orientation_error(R, Rd, FORM_ANGLE), e, atol=1e-7)
        s = compiled_error(R, Rd, FORM_SIN)
        assert np.allclose(s, k * np.sin(phi), atol=1e-12)


def test_zero_iff_orientations_agree():
    rng = np.random.default_rng(2)
    R = rand_rot(rng)
    assert np.allclose(compiled_error(R, R, FORM_ANGLE), 0, atol=1e-15)
    for phi in (1e-9, 1e-4, 1.0, np.pi - 1e-6, np.pi):
        e = compiled_error(R, rotation(np.array([0, 0.6, 0.8]), phi) @ R, FORM_ANGLE)
        assert np.linalg.norm(e) > 0.5 * phi


def test_finite_at_pi():
    rng = np.random.default_rng(3)
    for _ in range(50):
        R = rand_rot(rng)
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        Rd = rotation(k, np.pi) @ R
        for form in (FORM_SIN, FORM_ANGLE):
            assert np.all(np.isfinite(compiled_error(R, Rd, form)))
        e = compiled_error(R, Rd, FORM_ANGLE)
        assert np.isclose(np.linalg.norm(e), np.pi, atol=1e-6)
        assert np.isclose(abs(e @ k), np.pi, atol=1e-6)  # axis up to its sign


def test_linear_mode_is_polar_of_entry_interpolation():
    rng = np.random.default_rng(4)
    R0, R1 = rand_rot(rng), rand_rot(rng)
    path = Path.linear(np.zeros(3), R0, np.ones(3), R1, 2.0, mode="linear")
    for t in np.linspace(0, 2, 11):
        s = t / 2
        M = R0 + s * (R1 - R0)
        u, _, vt = np.linalg.svd(M)
        assert np.allclose(path(t)[1], u @ vt, atol=1e-12)
        assert np.allclose(path(t)[0], s * np.ones(3))


def test_slerp_mode_is_uniform_geodesic():
    rng = np.random.default_rng(5)
    R0, R1 = rand_rot(rng), rand_rot(rng)
    path = Path.linear(np.zeros(3), R0, np.zeros(3), R1, 1.0, mode="slerp")
    total = np.arccos(np.clip((np.trace(R0.T @ R1) - 1) / 2, -1, 1))
    for s in np.linspace(0, 1, 6):
        Rs = path(s)[1]
        ang = np.arccos(np.clip((np.trace(R0.T @ Rs) - 1) / 2, -1, 1))
        assert np.isclose(ang, s * total, atol=1e-9)
    assert np.allclose(path(1.0)[1], R1, atol=1e-12)


def test_desired_rates_match_finite_differences():
    rng = np.random.default_rng(6)
    for mode in ("linear", "slerp"):
        R0, R1 = rand_rot(rng), rand_rot(rng)
        path = Path.waypoints(
            [0, 1.0, 2.5], [np.zeros(3), np.ones(3), [2, 0, 1]], [R0, R1, R0], mode=mode
        )
        h = 1e-6
        for t in (0.1, 0.5, 0.93, 1.7):
            p, R, v, w = path(t)
            pp, Rp, _, _ = path(t + h)
            pm, Rm, _, _ = path(t - h)
            assert np.allclose(v, (pp - pm) / (2 * h), atol=1e-7)
            W = (Rp - Rm) / (2 * h) @ R.T
            assert np.allclose(w, [W[2, 1], W[0, 2], W[1, 0]], atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.5, 3.0), st.integers(0, 1000))
def test_compiled_desired_matches_reference(t, seed):
    rng = np.random.default_rng(seed)
    path = Path.linear(rng.normal(size=3), rand_rot(rng), rng.normal(size=3), rand_rot(rng), 2.0)
    pd, Rd, vd, wd = (np.zeros(3), np.zeros((3, 3)), np.zeros(3), np.zeros(3))
    desired_into(path.segments, t, pd, Rd, vd, wd)
    ref = path(t)
    for a, b in zip((pd, Rd, vd, wd), ref, strict=True):
        assert np.allclose(a, b, atol=1e-13)
