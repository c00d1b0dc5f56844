"""Every IK solution of a general 6R arm (issue 16's stretch goal): Raghavan and Roth's method.

Arms are random DH tables (no special structure), standard and modified, some with a tool.
Checks: the generating joints are among the solutions; every solution passes FK; a
multi-start numerical search (a second, independent method) finds no solution the method
missed; arms with special structure or not 6R are refused by name; limits and order.
"""

import numpy as np
import pytest

from dh_kinematics import cli, kinematics as kin
from dh_kinematics.ik import IKStatus, solve_ik_general_6r, solve_ik_numeric, structure
from dh_kinematics.ik.general_6r import general_6r_q
from dh_kinematics.robot import Joint, Robot
from dh_kinematics.robot_yaml import load_robot


def random_arm(rng, modified=False, tool=False, limit=2 * np.pi):
    p = rng.uniform(-1.0, 1.0, (6, 4))
    joints = tuple(Joint(f'j{i}', 'revolute', 0.6 * p[i, 0], np.pi * p[i, 1], 0.6 * p[i, 2],
                         p[i, 3], -limit, limit, f'l{i}') for i in range(6))
    T_tool = None
    if tool:
        T_tool = np.eye(4)
        c, s = np.cos(0.3), np.sin(0.3)
        T_tool[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        T_tool[:3, 3] = [0.02, -0.01, 0.1]
    return Robot('random_6r', 'modified' if modified else 'standard', joints, T_n_tool=T_tool,
                 tool_frame='tool' if tool else None)


# A table found by a seeded random search (a, alpha / pi, d per row; theta offsets 0) and
# joints with 12 real solutions: more than any closed-form family of 6R arms has.
_TWELVE_TABLE = (
    (0.6132839441554259, -0.6562896232062496, 0.7429021124487132),
    (-0.7824385488479229, -0.036148290626857316, -0.2554697611820309),
    (0.6108079864454898, -0.6523841516730655, 0.4899764634690571),
    (-0.4605361558041734, -0.08104843994311017, -0.5044857113234875),
    (0.4575730215235938, 0.3946581739453443, 0.7516045808419813),
    (-0.19626434195656572, -0.3956564498216686, 0.14418311649770654))
_TWELVE_Q = (-2.85445943603144, -1.0846257056092026, -1.0919030712530744,
             0.04585014134913035, -0.07766718735468725, -2.3272477821708795)


def _twelve():
    joints = tuple(Joint(f'j{i}', 'revolute', a, np.pi * alpha, d, 0.0, -2 * np.pi, 2 * np.pi,
                         f'l{i}') for i, (a, alpha, d) in enumerate(_TWELVE_TABLE))
    return Robot('twelve', 'standard', joints), np.array(_TWELVE_Q)


def _wrapped_distance(Q, q):
    return np.abs((Q - q + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)


def test_random_arms_every_solution_checked_the_generating_one_among_them():
    rng = np.random.default_rng(6)
    counts = []
    for k in range(60):
        arm = random_arm(rng, modified=k % 3 == 1, tool=k % 4 == 2)
        assert structure(arm) is None
        q = rng.uniform(-np.pi, np.pi, 6)
        T = kin.end_pose(arm, q)
        res = solve_ik_general_6r(arm, T)
        Q = res.solution_array
        assert res.success and res.solver == 'analytic:general_6r'
        assert _wrapped_distance(Q, q).min() < 1e-7
        assert np.abs(kin.end_pose(arm, Q) - T).max() < 1e-9
        assert len(Q) % 2 == 0 and len(Q) <= 16       # real roots come in pairs here
        assert all(_wrapped_distance(np.delete(Q, i, 0), Q[i]).min() > 1e-6
                   for i in range(len(Q)))             # distinct
        counts.append(len(Q))
    assert max(counts) >= 8 and np.mean(counts) > 3


def test_a_multistart_numerical_search_finds_nothing_the_method_missed():
    """300 numerical solves from random seeds per pose (our LM, an independent method)."""
    rng = np.random.default_rng(8)
    more = 0
    for _ in range(4):
        arm = random_arm(rng)
        T = kin.end_pose(arm, rng.uniform(-np.pi, np.pi, 6))
        ours = solve_ik_general_6r(arm, T).solution_array
        found = []
        for seed in rng.uniform(-np.pi, np.pi, (300, 6)):
            r = solve_ik_numeric(arm, T, seed=seed, position_tolerance=1e-9,
                                 orientation_tolerance=1e-9)
            if r.success and (not found or _wrapped_distance(np.array(found), r.q).min() > 1e-6):
                found.append(r.q)
        assert found
        for q in found:
            assert _wrapped_distance(ours, q).min() < 1e-6
        more += len(ours) > len(found)
    assert more <= 4


def test_a_twelve_solution_pose():
    """A random table found by search with 12 real solutions (more than any special family
    has); each checked, and the numerical search from many seeds finds no other."""
    arm, q = _twelve()
    T = kin.end_pose(arm, q)
    Q = solve_ik_general_6r(arm, T).solution_array
    assert len(Q) == 12 and _wrapped_distance(Q, q).min() < 1e-7
    assert np.abs(kin.end_pose(arm, Q) - T).max() < 1e-9
    rng = np.random.default_rng(12)
    for seed in rng.uniform(-np.pi, np.pi, (400, 6)):
        r = solve_ik_numeric(arm, T, seed=seed, position_tolerance=1e-9,
                             orientation_tolerance=1e-9)
        if r.success:
            assert _wrapped_distance(Q, r.q).min() < 1e-6


def test_a_solution_where_the_first_offset_is_singular_is_found_with_the_next(monkeypatch):
    """theta_3 = pi + the first offset puts a root at x_3 = infinity (a singular leading
    matrix): the next offsets are used, and that solution is among the answers."""
    from dh_kinematics.ik import general_6r
    rng = np.random.default_rng(13)
    arm = random_arm(rng)
    q = rng.uniform(-np.pi, np.pi, 6)
    q[2] = np.pi + general_6r._OFFSETS[0][0] - arm.joints[2].theta
    T = kin.end_pose(arm, q)
    tried = []
    original = general_6r._with_offsets

    def spy(*args):
        tried.append(args[8])
        return original(*args)
    monkeypatch.setattr(general_6r, '_with_offsets', spy)
    Q = solve_ik_general_6r(arm, T).solution_array
    assert tried == list(general_6r._OFFSETS[:2])
    assert _wrapped_distance(Q, q).min() < 1e-7
    assert np.abs(kin.end_pose(arm, Q) - T).max() < 1e-9


@pytest.mark.parametrize('name,why', [('ur5e', 'is a three_parallel arm'),
                                      ('puma560', 'wrist_2_3_parallel'),
                                      ('stanford_arm', '1 prismatic'), ('iiwa14', '7 joints')])
def test_arms_with_special_structure_or_not_6r_are_refused(name, why):
    robot = load_robot(name)
    with pytest.raises(ValueError, match=f'general_6r: .*{why}'):
        general_6r_q(robot, np.eye(4))


def test_special_structure_outside_the_families_is_refused_not_half_solved():
    """A PUMA whose wrist is offset (a_4 = 1 cm): no closed-form family, but axes 2 and 3
    still parallel, where the eigenvalue problem degenerates: a ValueError saying so."""
    import dataclasses
    puma = load_robot('puma560')
    joints = list(puma.joints)
    joints[3] = dataclasses.replace(joints[3], a=0.01)
    arm = dataclasses.replace(puma, joints=tuple(joints))
    assert structure(arm) is None
    with pytest.raises(ValueError, match='special structure'):
        solve_ik_general_6r(arm, kin.end_pose(arm, np.full(6, 0.3)))


def test_limits_flags_order_and_status():
    rng = np.random.default_rng(9)
    arm = random_arm(rng)
    q = rng.uniform(-np.pi, np.pi, 6)
    T = kin.end_pose(arm, q)
    free = solve_ik_general_6r(arm, T, seed=q)
    assert free.within_limits.all() and _wrapped_distance(free.solution_array[0], q) < 1e-7
    d = ((free.solution_array - q) ** 2).sum(axis=1)
    assert (np.diff(d) >= 0).all()                    # nearest the seed first
    # limits around the generating joints only: that one within, the others flagged
    tight = Robot(arm.name, arm.convention, tuple(
        Joint(j.name, j.type, j.a, j.alpha, j.d, j.theta, v - 0.01, v + 0.01, j.frame)
        for j, v in zip(arm.joints, q)))
    res = solve_ik_general_6r(tight, T)
    assert res.success and np.abs(res.q - q).max() < 1e-7
    assert res.within_limits.sum() == 1 and res.within_limits[0]
    away = Robot(arm.name, arm.convention, tuple(
        Joint(j.name, j.type, j.a, j.alpha, j.d, j.theta, v + 0.5, v + 0.6, j.frame)
        for j, v in zip(arm.joints, q)))
    res = solve_ik_general_6r(away, T)
    if not res.within_limits.any():
        assert res.status is IKStatus.JOINT_LIMITS and not res.success
    unreachable = T.copy()
    unreachable[:3, 3] += 10.0
    assert solve_ik_general_6r(arm, unreachable).status is IKStatus.NO_SOLUTION
    bad = T.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match='target'):
        solve_ik_general_6r(arm, bad)
    with pytest.raises(ValueError, match='seed'):
        solve_ik_general_6r(arm, T, seed=[0.0] * 5)


def test_the_cli_prints_every_solution_and_check_points_to_it(tmp_path, capsys):
    rng = np.random.default_rng(10)
    arm = random_arm(rng)
    rows = '\n'.join(f'  - {{name: {j.name}, type: revolute, a: {float(j.a)!r}, '
                     f'alpha: {float(j.alpha)!r}, d: {float(j.d)!r}, theta: {float(j.theta)!r}, '
                     'limits: {lower: -6.2, upper: 6.2}, '
                     f'frame: {j.frame}}}' for j in arm.joints)
    path = tmp_path / 'arm.yaml'
    path.write_text('robot: {name: arm, convention: standard, units: {length: m, angle: rad}}\n'
                    f'joints:\n{rows}\n')
    assert cli.main(['check', str(path)]) == 0
    assert 'ik --general-6r --all' in capsys.readouterr().out
    q = rng.uniform(-np.pi, np.pi, 6)
    T = kin.end_pose(arm, q)
    from dh_kinematics.transforms import quaternion_from_matrix
    quat = quaternion_from_matrix(T[:3, :3])
    args = ['ik', str(path), '--position', *map(repr, T[:3, 3].tolist()), '--quaternion',
            *map(repr, np.asarray(quat).tolist()), '--general-6r', '--all']
    assert cli.main(args) == 0
    out = capsys.readouterr().out.split('\n')
    Q = np.array([[float(v) for v in line.split()] for line in out if line.strip()])
    assert len(Q) == len(solve_ik_general_6r(arm, T).solution_array) >= 2
    assert np.abs(kin.end_pose(arm, Q) - T).max() < 1e-8
    assert cli.main(['ik', 'ur5e', '--position', '0.3', '0.1', '0.4', '--quaternion', '0', '0',
                     '0', '1', '--general-6r']) == 2
    assert 'is a three_parallel arm' in capsys.readouterr().err
