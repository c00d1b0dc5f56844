"""Numerical IK: FK of every answer meets the tolerances; failures are named, never lies."""

import time

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import IKStatus, pose_error, Prefer, solve_ik_numeric
from dh_kinematics.robot_yaml import load_robot, shipped_robots
from dh_kinematics.transforms import matrix_from_axis_angle, rotation_vector_from_matrix

N = 2000


def _sample(robot, rng, n):
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    return rng.uniform(lo, hi, size=(n, robot.n))


@pytest.mark.parametrize('name', shipped_robots())
def test_round_trip_on_2000_random_configurations(name):
    r = load_robot(name)
    rng = np.random.default_rng(sum(map(ord, name)))
    Q, seeds = _sample(r, rng, N), _sample(r, rng, N)
    targets = kin.end_pose(r, Q)
    position_only = r.n < 6
    solved = 0
    for T, seed in zip(targets, seeds):
        res = solve_ik_numeric(r, T, seed=seed, timeout=0.05, position_only=position_only)
        if not res.success:
            assert res.status in (IKStatus.TIMED_OUT, IKStatus.NO_SOLUTION)
            continue
        solved += 1
        # independent check of the claim: FK of the answer, errors computed here
        Ts = kin.end_pose(r, res.q)
        assert np.linalg.norm(Ts[:3, 3] - T[:3, 3]) <= 1e-6
        if not position_only:
            ang = np.linalg.norm(rotation_vector_from_matrix(Ts[:3, :3].T @ T[:3, :3]))
            assert ang <= 1e-6
        assert r.within_limits(res.q)
    assert solved / N >= 0.999, f'{name}: solved {solved} of {N}'


def test_pose_error_definition():
    T = np.eye(4)
    U = np.eye(4)
    U[:3, :3] = matrix_from_axis_angle([0, 0, 1], 0.3)
    U[:3, 3] = [0.3, 0.4, 0.0]
    e, ep, eo = pose_error(T, U)
    np.testing.assert_allclose(e, [0.3, 0.4, 0, 0, 0, 0.3], atol=1e-15)
    assert ep == pytest.approx(0.5) and eo == pytest.approx(0.3)


def test_unreachable_targets_fail_within_the_timeout():
    r = load_robot('ur5e')
    T = np.eye(4)
    T[:3, 3] = [2.0, 0, 0]                       # beyond the reach bound: immediate
    t0 = time.perf_counter()
    res = solve_ik_numeric(r, T, timeout=0.5)
    assert res.status is IKStatus.NO_SOLUTION and time.perf_counter() - t0 < 0.05
    assert 'reach bound' in res.message
    # inside the reach sphere but not reachable with this orientation + limits (panda)
    p = load_robot('panda')
    T = kin.end_pose(p, (p.lower + p.upper) / 2)
    T[:3, 3] = [0.0, 0.0, 1.15]                  # above the shoulder, past full stretch
    t0 = time.perf_counter()
    res = solve_ik_numeric(p, T, timeout=0.02)
    elapsed = time.perf_counter() - t0
    assert not res.success and res.status in (IKStatus.TIMED_OUT, IKStatus.NO_SOLUTION)
    assert elapsed < 0.02 + 0.01, elapsed        # the budget plus a small margin
    assert res.position_error > 1e-3 and res.message


def test_singular_and_boundary_targets():
    r = load_robot('ur5e')
    for q in ([0.3, -1.0, 1.2, -0.5, 0.0, 0.1],      # wrist singular (q5 = 0)
              [0.3, -1.0, 0.0, -0.5, 0.8, 0.1],      # elbow stretched (q3 = 0)
              [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0]):   # upright, singular
        T = kin.end_pose(r, q)
        res = solve_ik_numeric(r, T, seed=np.array(q) + 0.3, timeout=0.2)
        assert res.success, (q, res.message)
        assert np.linalg.norm(kin.end_pose(r, res.q)[:3, 3] - T[:3, 3]) <= 1e-6


def test_solve_types_and_seed_preference():
    r = load_robot('iiwa14')
    q = np.array([0.3, 0.5, -0.2, -1.2, 0.4, 0.9, 0.1])
    T = kin.end_pose(r, q)
    near = solve_ik_numeric(r, T, seed=q + 0.05)
    assert near.success and np.abs(near.q - q).max() < 0.5
    far = solve_ik_numeric(r, T, seed=q, prefer=Prefer.FARTHEST_FROM_LIMITS, timeout=0.05)
    manip = solve_ik_numeric(r, T, seed=q, prefer=Prefer.MANIPULABILITY, timeout=0.05)
    assert far.success and manip.success
    assert len(far.solutions) >= 2      # kept searching the redundant arm's self-motion

    def margin(x):
        return np.min(np.minimum(x - r.lower, r.upper - x) / (r.upper - r.lower))
    assert margin(far.q) >= max(margin(s) for s in far.solutions) - 1e-12
    assert kin.manipulability(r, manip.q) >= max(kin.manipulability(r, s)
                                                 for s in manip.solutions) - 1e-12


@pytest.mark.parametrize('kwargs,match', [
    (dict(position_tolerance=0.0), 'position_tolerance: must be a positive'),
    (dict(orientation_tolerance=-1e-3), 'orientation_tolerance: must be a positive'),
    (dict(timeout=float('nan')), 'timeout: must be a positive'),
    (dict(seed=np.zeros(5)), r'seed: expected 6 joint values for ur5e .* got shape \(5,\)'),
    (dict(seed=[0, 0, np.nan, 0, 0, 0]), 'seed: contains NaN'),
])
def test_bad_arguments(kwargs, match):
    r = load_robot('ur5e')
    with pytest.raises(ValueError, match=match):
        solve_ik_numeric(r, kin.end_pose(r, np.zeros(6)), **kwargs)


@pytest.mark.parametrize('T,match', [
    (np.diag([1.0, 1.0, 1.0, 2.0]), 'last row'),
    (np.full((4, 4), np.nan), 'NaN'),
    (np.eye(3), r'expected shape \(\.\.\., 4, 4\)'),
])
def test_bad_targets(T, match):
    with pytest.raises(ValueError, match=match):
        solve_ik_numeric(load_robot('ur5e'), T)
