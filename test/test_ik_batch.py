"""Batch IK: many targets in one call; every success verified here with FK."""

import numpy as np
import pytest
from test_ik_geometric import (base_wrist_4_5, base_wrist_5_6, base_wrist_slanted,
                               kr5_slanted_wrist, kr5_uneven_wrist, modified, no_offset,
                               shoulder_arm, shoulder_slanted, ur3_flange)

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import solve_ik, solve_ik_batch, structure
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import rotation_vector_from_matrix


@pytest.mark.parametrize('name', ['ur5e', 'panda', 'puma560', 'iiwa14'])
def test_workspace_sample(name):
    r = load_robot(name)
    rng = np.random.default_rng(4)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    Q = rng.uniform(lo, hi, (500, r.n))
    T = kin.end_pose(r, Q)
    res = solve_ik_batch(r, T, seeds=rng.uniform(lo, hi, (500, r.n)))
    assert res.q.shape == (500, r.n) and res.success.shape == (500,)
    assert res.success.mean() >= 0.99, res.success.mean()
    Ts = kin.end_pose(r, res.q[res.success])
    assert np.linalg.norm(Ts[:, :3, 3] - T[res.success, :3, 3], axis=1).max() <= 1e-6
    R = np.swapaxes(Ts[:, :3, :3], 1, 2) @ T[res.success, :3, :3]
    assert np.linalg.norm(rotation_vector_from_matrix(R), axis=1).max() <= 1e-6
    assert r.within_limits(res.q[res.success]).all()
    # the flag never lies: failures really miss the tolerance or the limits
    bad = ~res.success
    if bad.any():
        miss = (res.position_error[bad] > 1e-6) | (res.orientation_error[bad] > 1e-6) | \
            ~r.within_limits(res.q[bad])
        assert miss.all()
    # reproducible
    again = solve_ik_batch(r, T[:20], seeds=np.full(r.n, 0.1))
    np.testing.assert_array_equal(again.q, solve_ik_batch(r, T[:20], seeds=np.full(r.n, 0.1)).q)


@pytest.mark.parametrize('name', ['ur5e', 'puma560', 'kuka_kr5', 'stanford_arm', 'scara',
                                  'spong_cylindrical', 'spong_planar_elbow'])
def test_batch_answer_is_solve_ik_answer(name):
    # two paths to one answer: the batch's kernel shifts all candidates at once and checks
    # the closest first; solve_ik shifts, checks and orders every solution
    r = load_robot(name)
    assert structure(r) is not None
    rng = np.random.default_rng(9)
    lo, hi = np.maximum(r.lower, -2 * np.pi), np.minimum(r.upper, 2 * np.pi)
    T = kin.end_pose(r, rng.uniform(lo, hi, (300, r.n)))
    seeds = rng.uniform(lo, hi, (300, r.n))
    batch = solve_ik_batch(r, T, seeds=seeds)
    shifted = 0
    for k in range(300):
        one = solve_ik(r, T[k], seed=seeds[k])
        assert batch.success[k] == (one.success and one.solver.startswith('analytic'))
        if batch.success[k]:
            np.testing.assert_array_equal(batch.q[k], one.q)
            shifted += bool(np.any(np.abs(one.q) > np.pi))
    assert batch.success.mean() > 0.5
    if name in ('ur5e', 'kuka_kr5', 'puma560'):      # limits beyond +-pi: some answers shifted
        assert shifted > 0


def test_cartesian_path_follows_one_branch():
    r = load_robot('panda')
    q0 = np.array([0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.5])
    T0 = kin.end_pose(r, q0)
    P = np.repeat(T0[None], 300, axis=0)
    P[:, 1, 3] += np.linspace(0.0, 0.15, 300)           # 15 cm along y, 0.5 mm steps
    res = solve_ik_batch(r, P, seeds=q0, path=True)
    assert res.success.all()
    assert np.abs(np.diff(res.q, axis=0)).max() < 0.05  # continuous joints, no branch jumps
    assert np.abs(res.q[0] - q0).max() < 1e-3


def test_position_only_for_a_planar_arm():
    r = load_robot('spong_planar_elbow')
    Q = np.random.default_rng(2).uniform(-3, 3, (200, 2))
    res = solve_ik_batch(r, kin.end_pose(r, Q), position_only=True)
    assert res.success.mean() >= 0.99


@pytest.mark.parametrize('kwargs,match', [
    (dict(T=np.eye(4)), r'expected shape \(N, 4, 4\)'),
    (dict(T=np.full((3, 4, 4), np.nan)), 'NaN'),
    (dict(seeds=np.zeros(5)), r'seeds: expected shape'),
    (dict(position_tolerance=0.0), 'position_tolerance: must be a positive'),
])
def test_bad_input(kwargs, match):
    r = load_robot('ur5e')
    T = kwargs.pop('T', kin.end_pose(r, np.zeros((3, 6))))
    with pytest.raises(ValueError, match=match):
        solve_ik_batch(r, T, **kwargs)


def test_the_batch_takes_the_next_solution_where_the_closest_fails_its_check():
    """A position tolerance at the median of the answers' own errors (a few 1e-16 m): about
    half of the closest solutions fail their FK check, and the batch's kernel then takes the
    next closest that passes. solutions(), which checks and orders every candidate with the
    same FK check, gives the same answer bit for bit, and no answer at all where none passes.
    """
    from dh_kinematics import _native
    from dh_kinematics.ik.route import plan_of
    r = load_robot('kuka_kr5')
    form = plan_of(r).form
    rng = np.random.default_rng(21)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    T = kin.end_pose(r, rng.uniform(lo, hi, (300, r.n)))
    seeds = rng.uniform(lo, hi, (300, r.n))
    loose = _native.solutions_batch(form, T, seeds, (1e-9, 1.0, False, False, 0.0), False)
    assert loose[1].all()
    tol = float(np.median(loose[2]))
    assert 0.0 < tol < 1e-15
    Q, ok, ep = _native.solutions_batch(form, T, seeds, (tol, 1.0, False, False, 0.0),
                                        False)[:3]
    moved = 0
    for k in range(300):
        Qs, eps, _, inside = _native.solutions(form, T[k], seeds[k],
                                               (tol, 1.0, False, False, 0.0))
        assert ok[k] == inside.any()
        if ok[k]:
            i = int(np.argmax(inside))
            np.testing.assert_array_equal(Q[k], Qs[i])
            assert ep[k] == eps[i] <= tol
            moved += not np.array_equal(Q[k], loose[0][k])
    assert ok.sum() > 150 and moved > 10            # the fallback ran, and often


@pytest.mark.parametrize('make', [lambda: load_robot('kuka_kr5'), lambda: load_robot('puma560'),
                                  no_offset, lambda: modified(no_offset()),
                                  lambda: modified(load_robot('kuka_kr5')), kr5_slanted_wrist,
                                  lambda: modified(kr5_slanted_wrist()), kr5_uneven_wrist,
                                  lambda: load_robot('ur5e'), ur3_flange,
                                  lambda: modified(load_robot('ur5e')),
                                  lambda: load_robot('stanford_arm'), shoulder_arm,
                                  shoulder_slanted, base_wrist_4_5, base_wrist_5_6,
                                  base_wrist_slanted])
def test_four_targets_at_a_time_give_the_answers_one_by_one(make):
    """The batch runs its families four targets at a time (native/ik/batch.hpp:
    wrist_2_3_parallel, wrist_1_2_intersecting, three_parallel and the two read from the end);
    its answers and errors are solve_ik's bit for bit, with lanes of
    every kind side by side: random targets, a wrist singularity (q_5 = 0) and wrists near
    one (the general wrist's form there, lane by lane), the wrist centre on axis 1 (where the
    table allows: q_1 is the seed's), targets out of reach, in every position of a group.
    """
    r = make()
    assert structure(r) in ('wrist_2_3_parallel', 'three_parallel', 'wrist_1_2_intersecting',
                            'base_wrist_4_5_parallel', 'base_wrist_5_6_intersecting')
    rng = np.random.default_rng(17)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    Q = rng.uniform(lo, hi, (40, r.n))
    Q[5, 4], Q[11, 4], Q[12, 4], Q[25, 4] = 0.0, 0.3, 1e-6, 0.35
    if r.name.startswith('no_offset'):
        Q[9] = Q[14] = [0.0, -np.pi / 2, np.pi / 2, 0.3, 0.5, 0.1]   # forearm along axis 1
    T = kin.end_pose(r, Q)
    T[[2, 7, 20, 31], :3, 3] += 10.0                               # out of reach
    seeds = rng.uniform(lo, hi, (40, r.n))
    for order in (np.arange(40), rng.permutation(40)):
        b = solve_ik_batch(r, T[order], seeds=seeds[order])
        for j, k in enumerate(order):
            one = solve_ik(r, T[k], seed=seeds[k])
            analytic = one.success and one.solver.startswith('analytic')
            assert b.success[j] == analytic, k
            if analytic:
                np.testing.assert_array_equal(b.q[j], one.q)
                assert (b.position_error[j], b.orientation_error[j]) == \
                    (one.position_error, one.orientation_error)
        assert not b.success[np.isin(order, [2, 7, 20, 31])].any()
    if r.name.startswith('no_offset'):
        assert abs(solve_ik(r, T[9], seed=seeds[9]).q[0] - seeds[9][0]) < 1e-12
