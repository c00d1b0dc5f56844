"""Cartesian paths (dh_kinematics.motion): interpolation, continuity, fractions, bad input."""

import dataclasses
import math
import re

import numpy as np
import pytest
from test_ik_general_6r import random_arm

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import solve_ik, solve_ik_batch
from dh_kinematics.ik.constraints import OrientationConstraint, PositionConstraint, Region
from dh_kinematics.motion import cartesian_steps, MAX_PATH_STEPS, solve_ik_path
from dh_kinematics.motion.path import _fraction, _relative_jump
from dh_kinematics.robot import Robot
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms.homogeneous import transform_from_rot_z

UR_START = np.array([0.0, -1.2, 1.4, -1.7, -1.57, 0.3])
PANDA_START = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.7])


def _moved(T, d):
    T = T.copy()
    T[:3, 3] += d
    return T


def _check_on_line(robot, res, tol=1e-9):
    """Every returned point's FK is its interpolated target; the first point is the start."""
    E = kin.end_pose(robot, res.q[1:])
    assert np.abs(E - res.T[:len(E)]).max() < tol
    assert robot.within_limits(res.q).all()


def test_steps_are_movegroups_by_hand():
    """0.1 m at max_step 0.03: floor(0.1 / 0.03) + 1 = 4 steps of 0.025 m; a quarter turn at
    max_rotation_step 0.5: floor(1.5708 / 0.5) + 1 = 4 steps of pi/8; a relative jump threshold
    asks for at least 10.
    """
    eye = np.eye(4)
    s = cartesian_steps(eye, _moved(eye, [0.1, 0.0, 0.0])[None], 0.03)
    np.testing.assert_allclose(s.T[:, 0, 3], [0.025, 0.05, 0.075, 0.1], atol=1e-15)
    assert list(s.steps) == [4] and list(s.segment) == [0, 0, 0, 0]
    np.testing.assert_array_equal(s.T[:, :3, :3], np.broadcast_to(np.eye(3), (4, 3, 3)))
    turn = transform_from_rot_z(math.pi / 2)
    s = cartesian_steps(eye, turn[None], 0.03, max_rotation_step=0.5)
    np.testing.assert_allclose(s.T, transform_from_rot_z(np.arange(1, 5) * math.pi / 8),
                               atol=1e-15)
    s = cartesian_steps(eye, np.stack([_moved(eye, [0.01, 0, 0]), _moved(eye, [0.01, 0.05, 0])]),
                        0.03, min_steps=10)
    assert list(s.steps) == [10, 10] and s.segment.tolist() == [0] * 10 + [1] * 10
    np.testing.assert_allclose(s.T[-1, :3, 3], [0.01, 0.05, 0.0], atol=1e-15)


def test_moveits_fraction_and_relative_jump_by_hand():
    """Segments of 4 and 6 steps: 7 steps reached is the first waypoint and half the second
    (1/2 + 3/6 / 2 = 0.75). Steps of summed joint distance 0.1, 0.1, 1.0, 0.1 with factor 2:
    the mean is 0.325, the third step exceeds 0.65, MoveIt keeps 3 states.
    """
    assert _fraction(7, np.array([4, 6])) == 0.75
    assert _fraction(4, np.array([4, 6])) == 0.5
    assert _fraction(10, np.array([4, 6])) == 1.0
    Q = np.cumsum([[0.0, 0.0], [0.05, 0.05], [0.1, 0.0], [0.5, -0.5], [0.0, 0.1]], axis=0)
    assert _relative_jump(Q, 2.0) == 3
    assert _relative_jump(Q, 4.0) is None


def test_a_ur5e_line_at_1_mm_is_solved_on_the_line():
    r = load_robot('ur5e')
    T0 = kin.end_pose(r, UR_START)
    res = solve_ik_path(r, _moved(T0, [0.0, 0.6, -0.4]), UR_START, max_step=0.001)
    assert res.complete and res.fraction == 1.0 and res.waypoints_reached == 1
    assert res.solver == 'closed_form:three_parallel' and len(res.q) == len(res.T) + 1 == 722 + 1
    np.testing.assert_array_equal(res.q[0], UR_START)
    _check_on_line(r, res)
    assert np.abs(np.diff(res.q, axis=0)).max() < 0.01      # 1 mm steps: small joint steps


@pytest.mark.parametrize('name', ['ur5e', 'puma560', 'kuka_kr5', 'stanford_arm', 'scara'])
def test_the_one_call_closed_form_path_is_the_sets_then_the_path(name):
    """closed_form_path (the sets kept in C++) equals path_solutions then continuous_path,
    bit for bit: on short lines, on one of 40,000 steps (past the scratch memory a thread
    keeps), and on a short one again after it (the scratch released and grown again)."""
    from dh_kinematics.ik.route import plan_of
    from dh_kinematics.kernels import ik as _k
    from dh_kinematics.motion.path import _jump_bounds
    robot = load_robot(name)
    plan = plan_of(robot)
    form, jump = plan.form, _jump_bounds(robot, 0.0, 0.0)
    tol = _k.Tolerances(1e-6, 1e-6, False, False, 0.0)
    rng = np.random.default_rng(8)
    for steps in (50, 300, 40_000, 20):
        q0 = np.clip(robot.q_middle + rng.uniform(-0.5, 0.5, robot.n), robot.lower, robot.upper)
        q1 = np.clip(q0 + rng.uniform(-0.4, 0.4, robot.n), robot.lower, robot.upper)
        T = kin.end_pose(robot, q0[None] + np.linspace(0, 1, steps)[:, None] * (q1 - q0))
        T = np.ascontiguousarray(T)
        S, count = _k.path_solutions(form, T, q0, tol, -1, 0.0)
        two = _k.continuous_path(form, S, count, q0, jump)
        one = _k.closed_form_path(form, T, q0, tol, -1, 0.0, jump)
        assert len(two) > 0.9 * steps
        np.testing.assert_array_equal(one, two)


def _folded_elbow_case():
    """A UR5e line tangent, at the folded elbow (theta_3 = pi), to the circle the elbow cannot
    reach inside (radius |a_2| - |a_3|).

    From the start (theta_3 = pi - 0.12) to the tangent point the elbow unfolds towards pi;
    there both elbow branches meet, and after it one returns below pi (the cheaper next step,
    the greedy choice) and the other goes on through it. theta_3's lower limit, just below the
    start, stops the first 5 cm after the tangent point: the greedy path then jumps to the
    other branch, the continuous one changes branch at the tangent point.
    """
    base = load_robot('ur5e')
    q_a = np.array([0.4, -1.0, math.pi, -1.2, 1.3, 0.5])
    F = kin.forward_kinematics(base, q_a)
    u = F[3][:3, 3] - F[1][:3, 3]
    t = np.cross(F[1][:3, 2], u / np.linalg.norm(u))          # in the arm plane, across it
    T_a = kin.end_pose(base, q_a)
    T_b, T_c = _moved(T_a, -0.05 * t), _moved(T_a, 0.2 * t)
    sols = solve_ik(base, T_b, seed=q_a).solutions
    q_start = max((s for s in sols if abs(s[0] - 0.4) < 1e-9 and 0 < s[2] < math.pi),
                  key=lambda s: s[2])
    joints = list(base.joints)
    joints[2] = dataclasses.replace(joints[2], lower=float(q_start[2]) - 0.01, upper=2 * math.pi)
    return Robot('ur5e_elbow_through', base.convention, tuple(joints)), q_start, \
        np.stack([T_a, T_c])


def test_a_line_past_the_folded_elbow_changes_branch_where_greedy_jumps():
    robot, q_start, waypoints = _folded_elbow_case()
    res = solve_ik_path(robot, waypoints, q_start, max_step=0.001)
    assert res.complete and res.fraction == 1.0, res.reason
    _check_on_line(robot, res)
    assert np.abs(np.diff(res.q, axis=0)).max() < 0.1         # continuous, 1 mm steps
    assert res.q[:, 2].max() > math.pi + 0.3                  # through the folded elbow
    # the greedy choice (each step's solution nearest the previous one) jumps on this line
    greedy = solve_ik_batch(robot, res.T, seeds=q_start[None], path=True)
    assert greedy.success.all()
    assert np.abs(np.diff(np.concatenate([q_start[None], greedy.q]), axis=0)).max() > 1.0


def _off_line_by_numpy(robot, Q, T_all, floor_p=1e-3, floor_o=0.02):
    """The midpoint test written with FK and pose errors (a second method)."""
    from dh_kinematics.ik.pose_error import pose_error
    E = kin.end_pose(robot, 0.5 * (Q[:-1] + Q[1:]))
    T_a, T_b = T_all[:-1], T_all[1:]
    _, step_p, step_o = pose_error(T_a, T_b)
    off_p = np.linalg.norm(E[:, :3, 3] - 0.5 * (T_a[:, :3, 3] + T_b[:, :3, 3]), axis=1)
    off_o = np.minimum(pose_error(E, T_a)[2], pose_error(E, T_b)[2])
    bad = np.flatnonzero((off_p > np.maximum(step_p, floor_p)) |
                         (off_o > np.maximum(step_o, floor_o)))
    return int(bad[0]) if len(bad) else None


@pytest.mark.parametrize('name', ['ur5e', 'puma560', 'panda'])
def test_the_midpoint_test_finds_the_first_step_that_leaves_the_line(name):
    """The native midpoint test against FK and pose errors in numpy, on joint paths whose
    poses are the line's (FK of each row): none leaves it; then one row moved to another
    configuration of nearly the same pose (a branch change) is found at that step."""
    from dh_kinematics.motion.path import _first_off_line
    robot = load_robot(name)
    rng = np.random.default_rng(5)
    for trial in range(20):
        q0 = robot.q_middle + rng.uniform(-0.5, 0.5, robot.n)
        Q = q0 + np.linspace(0.0, 1.0, 60)[:, None] * rng.uniform(-0.05, 0.05, robot.n)
        T_all = kin.end_pose(robot, Q)
        assert _first_off_line(robot, Q, T_all) is None
        assert _off_line_by_numpy(robot, Q, T_all) is None
        k = int(rng.integers(1, 59))
        Q[k:] += rng.choice([-1.0, 1.0], robot.n) * 1.5     # the joints turn, the line does not
        got = _first_off_line(robot, Q, T_all)
        assert got == _off_line_by_numpy(robot, Q, T_all)
        assert got == k - 1, (trial, got, k)


def test_an_unreachable_middle_gives_movegroups_fraction():
    """Three waypoints, the second 3 m away: the first segment is solved, the second up to the
    edge of the reach; the fraction is 1/3 plus the part of the second over 3, the path's end
    on its line, and the break named.
    """
    r = load_robot('ur5e')
    T0 = kin.end_pose(r, UR_START)
    W = np.stack([_moved(T0, [0.0, 0.1, 0.0]), _moved(T0, [0.0, 3.0, 0.0]),
                  _moved(T0, [0.0, 0.1, 0.1])])
    res = solve_ik_path(r, W, UR_START, max_step=0.005)
    steps = cartesian_steps(T0, W, 0.005).steps
    assert res.waypoints_reached == 1 and not res.complete
    k = res.break_step
    assert steps[0] < k < steps[0] + steps[1] and len(res.q) == k + 1
    assert res.fraction == pytest.approx(1 / 3 + (k - steps[0]) / steps[1] / 3, abs=1e-15)
    assert 'step %d' % k in res.reason
    _check_on_line(r, res)
    # the step it stops at is out of reach (no solution at all), the one before it is not
    assert not solve_ik(r, res.T[k]).success and solve_ik(r, res.T[k - 1]).success


def test_a_numerical_arm_is_seeded_by_the_previous_step():
    r = random_arm(np.random.default_rng(3))
    q0 = np.array([0.3, -0.4, 0.5, 0.2, -0.3, 0.4])
    T0 = kin.end_pose(r, q0)
    res = solve_ik_path(r, _moved(T0, [0.05, 0.0, 0.02]), q0, max_step=0.002)
    assert res.solver == 'numeric'
    assert res.fraction > 0 and len(res.q) > 1
    _check_on_line(r, res, tol=1e-5)
    assert np.abs(np.diff(res.q, axis=0)).max() < 0.2


def test_panda_path_holds_the_free_joint_or_solves_numerically():
    r = load_robot('panda')
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.7])
    T0 = kin.end_pose(r, q0)
    res = solve_ik_path(r, _moved(T0, [0.2, 0.1, -0.1]), q0, max_step=0.002)
    assert res.complete, res.reason
    _check_on_line(r, res, tol=1e-6)
    assert np.abs(np.diff(res.q, axis=0)).max() < 0.1


def _box_up_to(T0, dy, name='box'):
    """A position constraint on the end frame: its origin within dy (m) of T0's along +y."""
    T_box = np.eye(4)
    T_box[:3, 3] = T0[:3, 3] + [0.0, 0.5 * dy - 0.25, 0.0]
    return PositionConstraint(name, -1, np.zeros(3), (Region('box', (1.0, dy + 0.5, 1.0),
                                                             T_box),))


@pytest.mark.parametrize('name', ['ur5e', 'panda', 'random_6r'])
def test_a_path_stops_where_its_position_constraint_ends(name):
    """A 0.19998 m line along +y at max_step 2 mm (floor(99.99) + 1 = 100 steps of 1.9998 mm)
    and a box that ends 0.101 m along it: steps 0-49 (up to 99.99 mm) are inside, step 50
    (101.99 mm) is not: the path stops there, with fraction 0.5 and the constraint named,
    every point inside. Closed form (its sets filtered), 7-DOF (held free joint, then
    numerical) and numerical (a tenth of the scale) alike.
    """
    if name == 'random_6r':
        r, q0 = random_arm(np.random.default_rng(3)), np.array([0.3, -0.4, 0.5, 0.2, -0.3, 0.4])
        dy, step, k = 0.0101, 0.0002, 50              # a short line the random arm reaches
    else:
        r, q0 = load_robot(name), UR_START if name == 'ur5e' else PANDA_START
        dy, step, k = 0.101, 0.002, 50
    T0 = kin.end_pose(r, q0)
    box = _box_up_to(T0, dy)
    res = solve_ik_path(r, _moved(T0, [0.0, 2 * dy * 0.99, 0.0]), q0, max_step=step,
                        constraints=[box])
    assert res.break_step == k and len(res.q) == k + 1, res.reason
    assert res.fraction == pytest.approx(k / len(res.T), abs=1e-12)
    assert res.reason.startswith(f'step {k}: no solution meets box'), res.reason
    y = kin.end_pose(r, res.q[1:])[:, 1, 3] - T0[1, 3]
    assert (y <= dy).all() and res.T[k, 1, 3] - T0[1, 3] > dy
    _check_on_line(r, res, tol=1e-6)


def test_a_met_constraint_leaves_the_path_as_it_is_and_an_unmet_one_names_itself():
    """An orientation constraint the line keeps (a translation): the very same path. One the
    tool never meets (a quarter turn away): no step. A sphere around another branch's elbow at
    the first step: some solutions meet it, none continuous with the start.
    """
    r = load_robot('ur5e')
    T0 = kin.end_pose(r, UR_START)
    line = _moved(T0, [0.0, 0.2, -0.1])
    free = solve_ik_path(r, line, UR_START, max_step=0.002)
    keep = OrientationConstraint('level', -1, T0[:3, :3], (0.01, 0.01, 0.01))
    res = solve_ik_path(r, line, UR_START, max_step=0.002, constraints=[keep])
    assert res.complete and free.complete
    np.testing.assert_array_equal(res.q, free.q)
    turned = OrientationConstraint('turned', -1, T0[:3, :3] @ transform_from_rot_z(1.5)[:3, :3],
                                   (0.1, 0.1, 0.1))
    res = solve_ik_path(r, line, UR_START, max_step=0.002, constraints=[keep, turned])
    assert res.break_step == 0 and res.fraction == 0.0
    assert res.reason == 'step 0: no solution meets turned', res.reason
    sols = solve_ik(r, free.T[0], seed=UR_START).solutions
    other = max(sols, key=lambda s: abs(s[1] - UR_START[1]))     # the other elbow branch
    elbow = kin.forward_kinematics(r, other)[3][:3, 3]
    assert np.linalg.norm(elbow - kin.forward_kinematics(r, UR_START)[3][:3, 3]) > 0.1
    sphere = PositionConstraint('elbow', 3, np.zeros(3),
                                (Region('sphere', (1e-3,), _moved(np.eye(4), elbow)),))
    res = solve_ik_path(r, line, UR_START, max_step=0.002, constraints=[sphere])
    assert res.break_step == 0
    assert re.fullmatch(r'step 0: [1-4] of its 8 solutions meet the constraints, none of them '
                        r'continuous with the previous step within the bounds', res.reason)


@pytest.mark.parametrize('kwargs, match', [
    ({'max_step': 0.0}, 'max_step = 0.0: expected > 0'),
    ({'max_step': float('nan')}, 'max_step = nan'),
    ({'jump_threshold': -1.0}, 'jump_threshold = -1.0'),
    ({'max_step': 1e-9}, f'more than {MAX_PATH_STEPS}'),
    ({'q_start': np.zeros(5)}, 'q_start: expected 6 joint values'),
    ({'q_start': np.full(6, np.nan)}, "q_start: joint 'shoulder_pan_joint' is nan"),
    ({'waypoints': np.full((4, 4), np.nan)}, 'waypoints'),
    ({'waypoints': np.broadcast_to(np.eye(4), (MAX_PATH_STEPS + 1, 4, 4))}, 'more than'),
])
def test_bad_input_is_refused_naming_the_field(kwargs, match):
    r = load_robot('ur5e')
    args = {'waypoints': _moved(kin.end_pose(r, UR_START), [0, 0.1, 0]), 'q_start': UR_START}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        solve_ik_path(r, **args)


def test_timing_by_hand():
    """Limits 0.5 and 1.0 rad/s: steps (0.1, 0.05) and (0.2, 0) take max(0.2, 0.05) = 0.2 s and
    0.4 s; the middle velocity is the central difference (0.3, 0.05) / 0.6; scaling 0.5 doubles
    every time, scaling 0 (outside (0, 1]) is 1.
    """
    from dh_kinematics.motion import path_timing
    base = load_robot('spong_planar_elbow')
    joints = [dataclasses.replace(j, velocity=v) for j, v in zip(base.joints, (0.5, 1.0))]
    r = Robot('timed', base.convention, tuple(joints))
    Q = np.array([[0.0, 0.0], [0.1, 0.05], [0.3, 0.05]])
    t, qd, qdd = path_timing(r, Q)
    np.testing.assert_allclose(t, [0.0, 0.2, 0.6], atol=1e-15)
    np.testing.assert_allclose(qd, [[0, 0], [0.5, 0.05 / 0.6], [0, 0]], atol=1e-15)
    np.testing.assert_allclose(qdd[1:], [qd[1] / 0.2, -qd[1] / 0.4], atol=1e-12)
    assert not qdd[0].any()
    np.testing.assert_allclose(path_timing(r, Q, 0.5).t, [0.0, 0.4, 1.2], atol=1e-15)
    np.testing.assert_array_equal(path_timing(r, Q, 0.0).t, t)
