"""Calibrated arms (issue 38): every link placement of a real arm's URDF moved as on the floor.

The arms are the shipped UR5e, PUMA 560 and KUKA KR5 (spherical wrist, shoulder offset) and
the ABB IRB 140 of test_ik_geometric, each written as a URDF, every joint origin moved by
N(0, 0.4 mm) per axis and turned by N(0, 0.04 deg) about each axis
(:func:`dh_kinematics.testing.calibrated_urdf`), and read back with ``robot_from_urdf``: no
family applies exactly, the arm is near one. Oracles: the targets and every answer's pose come
from yourdfpy on the calibrated URDF (an independent URDF library); the solution set is
compared with a dense multi-start search by the numerical solver (300 random starts per
target). The URDF import's table is some 1e-8 m from its URDF here (nearly parallel axes:
d of tens of metres); poses are held to 1e-12 by the model's own FK.
"""

import io
import math

import numpy as np
import pytest
from test_ik_geometric import abb_irb140

from dh_kinematics.geometry import line_gap, NEAR_ANGLE, NEAR_OFFSET
from dh_kinematics.ik import solve_ik, solve_ik_batch
from dh_kinematics.ik.families import anchored, axes
from dh_kinematics.ik.route import explain, plan_of, structure
from dh_kinematics.kinematics import end_pose
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.testing import calibrated_urdf
from dh_kinematics.urdf import robot_to_urdf
from dh_kinematics.urdf_import import robot_from_urdf
from helpers import multistart_solutions, same_joints

yourdfpy = pytest.importorskip('yourdfpy')

ARMS = [('ur5e', 'three_parallel'), ('puma560', 'wrist_2_3_parallel'),
        ('kuka_kr5', 'wrist_2_3_parallel'), ('abb_irb140', 'wrist_2_3_parallel')]


def _nominal(name):
    return abb_irb140() if name == 'abb_irb140' else load_robot(name)


def _calibrated(name, seed, scale=1.0):
    """Return (robot, yourdfpy model) of arm ``name``'s URDF calibrated with ``seed``."""
    text = calibrated_urdf(np.random.default_rng(seed), robot_to_urdf(_nominal(name)),
                           4e-4 * scale, math.radians(0.04) * scale)
    urdf = yourdfpy.URDF.load(io.StringIO(text), load_meshes=False, build_scene_graph=True)
    return robot_from_urdf(text), urdf


def _pose(robot, urdf, q):
    """Return the end frame of q in DH frame 0, by yourdfpy."""
    urdf.update_cfg(dict(zip([j.name for j in robot.joints], q)))
    T = urdf.get_transform(robot.tool_frame, robot.world_frame)
    return np.linalg.solve(robot.T_world_base, T)


def _assert_reaches(robot, urdf, q, T, tol=1e-12):
    """q reaches T: to 1e-12 by the model's FK (numpy, not the kernels'), and to the URDF
    import's own accuracy by yourdfpy on the URDF (a table read from nearly parallel axes,
    d of tens of metres, is some 1e-8 m from the URDF it came from)."""
    E = end_pose(robot, q)
    assert np.linalg.norm(E[:3, 3] - T[:3, 3]) < tol
    assert np.abs(E[:3, :3] - T[:3, :3]).max() < tol
    E = _pose(robot, urdf, q)
    assert np.linalg.norm(E[:3, 3] - T[:3, 3]) < 1e-7 and np.abs(E - T).max() < 1e-7


def _away_from_the_wrist_singularity(rng, lo, hi, margin=0.2):
    """Return a random configuration with |sin q_5| > margin.

    Near q_5 = 0 the real arm (whose wrist axes miss each other by a calibration's error) has
    solutions the ideal arm has no branch for: more than its 8 (a general 6R arm has up to
    16); there the answers are exact but the set may be short (the README says so).
    """
    while True:
        q = rng.uniform(lo, hi)
        if abs(math.sin(q[4])) > margin:
            return q


@pytest.mark.parametrize('name, fam', ARMS)
def test_a_calibrated_arm_gets_every_solution_in_closed_form_to_1e_12(name, fam):
    """The family's ideal arm, polished: every solution a multi-start search finds (away from
    the wrist singularity), each within 1e-12 of its target; none missing, none wrong."""
    for seed in range(2):
        robot, urdf = _calibrated(name, seed)
        plan = plan_of(robot)
        assert structure(robot) == fam and plan.ideal is not None
        assert plan.solver == f'analytic:{fam}+polish'
        assert 'needs' in dict(explain(robot))[fam]          # not the family itself
        rng = np.random.default_rng(10 + seed)
        lo, hi = np.maximum(robot.lower, -math.pi), np.minimum(robot.upper, math.pi)
        for _ in range(8):
            T = _pose(robot, urdf, _away_from_the_wrist_singularity(rng, lo, hi))
            res = solve_ik(robot, T)
            assert res.success and res.solver == plan.solver
            for q in res.solutions:
                _assert_reaches(robot, urdf, q, T)
            ours = [q for q, ok in zip(res.solutions, res.within_limits) if ok]
            for q in multistart_solutions(robot, T, rng):
                assert any(same_joints(q, s) for s in ours), f'{name}: missed {q}'


@pytest.mark.parametrize('name', [name for name, _ in ARMS])
def test_near_the_wrist_singularity_every_answer_is_still_exact(name):
    """q_5 within 0.05 rad of 0: the real arm's extra solutions may be missed, never a pose
    (each to 1e-10: Newton's steps converge more slowly at the singularity)."""
    robot, urdf = _calibrated(name, 7)
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = rng.uniform(np.maximum(robot.lower, -math.pi), np.minimum(robot.upper, math.pi))
        q[4] = rng.uniform(-0.05, 0.05)
        T = _pose(robot, urdf, q)
        res = solve_ik(robot, T)
        assert res.success and res.solutions
        for s in res.solutions:
            _assert_reaches(robot, urdf, s, T, 1e-10)


def test_the_ideal_arm_is_the_family_and_within_a_calibration_of_the_real_one():
    """The projection: parallel groups exactly parallel, meeting groups through one point,
    the lines moved no more than the deviation says; the lines themselves kept (anchored)."""
    robot, _ = _calibrated('ur5e', 0)
    ideal = plan_of(robot).ideal
    h, r = ideal.axes.h, ideal.axes.r
    for i in (2, 3):
        assert np.linalg.norm(np.cross(h[1], h[i])) < 1e-15
    assert line_gap(r[4], h[4], r[5], h[5]) < 1e-12         # axes 5 and 6 meet
    assert 0.0 < ideal.angle < NEAR_ANGLE and 0.0 < ideal.offset < NEAR_OFFSET
    own = axes(robot)
    real = anchored(own)
    for i in range(6):                                      # anchoring keeps each line
        assert np.linalg.norm(np.cross(own.h[i], real.r[i] - own.r[i])) < 1e-9
        assert math.asin(min(1.0, np.linalg.norm(np.cross(real.h[i], h[i])))) <= \
            ideal.angle + 1e-15
    assert np.abs(r).max() < 2.0                            # the far DH origins brought home


def test_an_arm_beyond_the_near_bounds_is_left_to_the_numerical_solver():
    """Placements moved 25 times a calibration's error: no family is near; numeric answers."""
    robot, urdf = _calibrated('puma560', 3, scale=25.0)
    assert plan_of(robot) is None or plan_of(robot).ideal is None
    T = _pose(robot, urdf, np.array([0.3, -0.6, 0.4, 0.2, 0.7, -0.1]))
    res = solve_ik(robot, T, seed=np.array([0.3, -0.6, 0.4, 0.2, 0.7, -0.1]) + 0.05)
    assert res.success and res.solver.startswith('numeric')


def test_the_batch_and_a_path_use_the_polished_closed_form():
    """solve_ik_batch's answers reach their targets to 1e-12 and are among solve_ik's."""
    robot, urdf = _calibrated('kuka_kr5', 1)
    rng = np.random.default_rng(5)
    lo, hi = np.maximum(robot.lower, -math.pi), np.minimum(robot.upper, math.pi)
    Q = rng.uniform(lo, hi, (40, 6))
    T = np.array([_pose(robot, urdf, q) for q in Q])
    batch = solve_ik_batch(robot, T, seeds=robot.q_mid)
    assert batch.success.all()
    for k in range(len(T)):
        _assert_reaches(robot, urdf, batch.q[k], T[k])
        assert any(same_joints(batch.q[k], s, 1e-9) for s in solve_ik(robot, T[k]).solutions)


def test_a_robot_with_its_compiled_plan_pickles_and_solves_the_same_elsewhere():
    """The plan is derived, not pickled (the IK workers get robots by pickle)."""
    import pickle
    robot, urdf = _calibrated('ur5e', 2)
    T = _pose(robot, urdf, np.array([0.4, -1.1, 1.2, -0.6, 1.0, 0.3]))
    res = solve_ik(robot, T)
    back = pickle.loads(pickle.dumps(robot))
    assert '_ik_plan' not in back.__dict__ and back.name == robot.name
    again = solve_ik(back, T)
    assert again.solver == res.solver == 'analytic:three_parallel+polish'
    np.testing.assert_allclose(again.solution_array, res.solution_array, atol=1e-12)


def test_check_says_how_near_the_family_the_arm_is(tmp_path, capsys):
    """`dh-kinematics check` on a calibrated URDF: the family, near, and by how much."""
    from dh_kinematics.cli import main
    text = calibrated_urdf(np.random.default_rng(1), robot_to_urdf(load_robot('ur5e')))
    path = tmp_path / 'ur5e_calibrated.urdf'
    path.write_text(text)
    assert main(['check', str(path)]) == 0
    ideal = plan_of(robot_from_urdf(text)).ideal
    out = capsys.readouterr().out
    assert (f'analytic IK: three_parallel, near (closed form of the ideal arm, its axes '
            f'{math.degrees(ideal.angle):.3g} deg and {ideal.offset * 1e3:.3g} mm') in out
    assert 'not three_parallel: needs axes 2, 3, 4 parallel' in out
