"""The services as plain functions: request -> core -> response, no node and no graph."""

import math

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import solve_ik
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import transform_from_position_quaternion
from helpers import twist_by_differences

pytestmark = pytest.mark.ros


def _state(robot='ur5e', **overrides):
    from dh_kinematics.ros import params
    from dh_kinematics.ros.robot_state import build_state
    config = params.defaults(robot_config=robot, **overrides)
    return build_state(config, lambda msg: None), config


def _pose(T):
    from dh_kinematics.ros.conversions import pose_from_matrix
    return pose_from_matrix(T)


def _matrix(p):
    return transform_from_position_quaternion(
        [p.position.x, p.position.y, p.position.z],
        [p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w])


def test_compute_fk_of_every_frame_in_another_frame():
    from dh_kinematics_interfaces.srv import ComputeFK
    from dh_kinematics.ros import services
    state, _ = _state('ur5e', frame_prefix='l/')
    q = np.array([0.3, -1.1, 1.4, -0.2, 0.9, -2.5])
    req = ComputeFK.Request()
    req.header.frame_id = 'l/forearm_link'
    req.robot_state.name = list(state.robot.joint_names)
    req.robot_state.position = q.tolist()
    res = services.compute_fk(state, np.full(6, np.nan), req, ComputeFK.Response(), None)
    T = kin.forward_kinematics(state.robot, q)
    assert res.error_code.val == 1 and list(res.fk_link_names) == list(state.layout.poses)
    for k, p in enumerate(res.pose_stamped, start=1):
        assert p.header.frame_id == 'l/forearm_link'
        # T_k^3 = (T_3^0)^-1 T_k^0 (eq. 3.3), with numpy's general inverse
        np.testing.assert_allclose(_matrix(p.pose), np.linalg.inv(T[3]) @ T[k], atol=1e-12)


def test_compute_fk_jacobian_against_finite_differences_of_fk():
    """J q_dot is the end frame's twist: its linear rows against central differences of the
    tool position, its angular rows against those of the rotation (R_dot R^T = [w]); with
    header.frame_id another frame, both halves in that frame's axes.
    """
    from dh_kinematics_interfaces.srv import ComputeFK
    from dh_kinematics.ros import services
    state, _ = _state('ur5e')
    robot = state.robot
    q = np.array([0.3, -1.1, 1.4, -0.2, 0.9, -2.5])
    qd = np.array([0.2, -0.5, 0.3, 0.8, -0.4, 1.1])
    req = ComputeFK.Request()
    req.robot_state.name = list(robot.joint_names)
    req.robot_state.position = q.tolist()
    req.jacobian = True
    res = services.compute_fk(state, np.full(6, np.nan), req, ComputeFK.Response(), None)
    assert list(res.jacobian_joint_names) == list(robot.joint_names)
    J = np.array(res.jacobian).reshape(6, 6)
    twist = twist_by_differences(robot, q, qd)
    v, w = twist[:3], twist[3:]
    np.testing.assert_allclose(J @ qd, twist, atol=1e-8)
    req.header.frame_id = 'forearm_link'
    res = services.compute_fk(state, np.full(6, np.nan), req, ComputeFK.Response(), None)
    R = kin.forward_kinematics(robot, q)[3][:3, :3]
    np.testing.assert_allclose(np.array(res.jacobian).reshape(6, 6) @ qd,
                               np.concatenate([R.T @ v, R.T @ w]), atol=1e-8)
    req.jacobian = False
    res = services.compute_fk(state, np.full(6, np.nan), req, ComputeFK.Response(), None)
    assert not len(res.jacobian) and not res.jacobian_joint_names


@pytest.mark.parametrize('field,value,code,text', [
    ('header.frame_id', 'odom', -21, "unknown frame 'odom'"),
    ('fk_link_names', ['nope'], -18, "unknown frame 'nope'"),
    ('robot_state.name', ['shoulder_pan_joint'], -17, 'robot_state: name has 1 entries'),
])
def test_compute_fk_errors_name_the_field(field, value, code, text):
    from dh_kinematics_interfaces.srv import ComputeFK
    from dh_kinematics.ros import services
    state, _ = _state()
    req = ComputeFK.Request()
    obj, attr = (req.header, 'frame_id') if field == 'header.frame_id' else \
        (req.robot_state, 'name') if field == 'robot_state.name' else (req, 'fk_link_names')
    setattr(obj, attr, value)
    with pytest.raises(services.RequestError) as e:
        services.compute_fk(state, np.zeros(6), req, ComputeFK.Response(), None)
    assert e.value.code == code and text in str(e.value)


def _ik_request(T, seed=None, frame=''):
    from dh_kinematics_interfaces.srv import SolveIK
    req = SolveIK.Request()
    req.target.pose = _pose(T)
    req.target.header.frame_id = frame
    if seed is not None:
        req.seed.name = list(load_robot('ur5e').joint_names)
        req.seed.position = [float(v) for v in seed]
    return req


def test_ik_problem_defaults_and_a_target_in_a_moving_frame():
    from dh_kinematics.ik import Prefer
    from dh_kinematics.ros import services
    state, config = _state()
    r = state.robot
    seed = np.array([0.1, -0.5, 0.9, -0.3, 0.4, 0.2])
    T_3_goal = np.eye(4)
    T_3_goal[:3, 3] = [0.1, 0.05, 0.2]
    p = services.ik_problem(state, config, np.full(6, np.nan),
                            _ik_request(T_3_goal, seed, frame='forearm_link'))
    # the target is expressed in frame 3 as it is at the seed
    np.testing.assert_allclose(p.T_0_target, kin.forward_kinematics(r, seed)[3] @ T_3_goal,
                               atol=1e-15)
    assert (p.timeout, p.position_tolerance, p.orientation_tolerance) == (0.05, 1e-6, 1e-6)
    assert p.prefer is Prefer.CLOSEST_TO_SEED and not p.position_only
    # no seed and no joint state yet: the middle of the limits
    p = services.ik_problem(state, config, np.full(6, np.nan), _ik_request(np.eye(4)))
    np.testing.assert_array_equal(p.seed, (r.lower + r.upper) / 2)


@pytest.mark.parametrize('edit,code,text', [
    (lambda r: setattr(r.timeout, 'sec', 11), -10, 'exceeds max_ik_timeout 10 s'),
    (lambda r: setattr(r.timeout, 'sec', -1), -10, 'timeout is negative'),
    (lambda r: setattr(r, 'position_tolerance', math.nan), -10, 'position_tolerance'),
    (lambda r: setattr(r, 'orientation_tolerance', -1.0), -10, 'orientation_tolerance'),
    (lambda r: setattr(r, 'prefer', 7), -10, 'prefer must be 0, 1 or 2, got 7'),
    (lambda r: setattr(r.target.pose.orientation, 'w', 0.5), -10, 'not a unit quaternion'),
    (lambda r: setattr(r.target.pose.position, 'y', math.inf), -10, 'position.y is inf'),
    (lambda r: setattr(r, 'ik_link_name', 'forearm_link'), -18, 'only the end frame'),
    (lambda r: setattr(r.target.header, 'frame_id', 'map'), -21, "unknown frame 'map'"),
])
def test_bad_ik_requests_name_the_field_and_value(edit, code, text):
    from dh_kinematics.ros import services
    state, config = _state()
    req = _ik_request(np.eye(4), seed=np.zeros(6))
    edit(req)
    with pytest.raises(services.RequestError) as e:
        services.ik_problem(state, config, np.zeros(6), req)
    assert e.value.code == code and text in str(e.value), str(e.value)


def test_solve_ik_response_reports_the_core_result():
    from dh_kinematics_interfaces.srv import SolveIK
    from dh_kinematics.ros import services
    state, config = _state()
    q = np.array([0.4, -1.0, 1.3, -0.8, 1.2, 0.5])
    req = _ik_request(kin.end_pose(state.robot, q), seed=q + 0.1)
    req.all_solutions = True
    p = services.ik_problem(state, config, np.zeros(6), req)
    result = solve_ik(p.robot, p.T_0_target, **p.kwargs())
    res = services.solve_ik_response(SolveIK.Response(), state.robot, result, True)
    assert res.error_code.val == 1 and res.solver == 'analytic:three_parallel'
    assert len(res.solutions) == len(res.within_limits) == len(result.solutions) >= 2
    got = np.array(res.solution.position)
    np.testing.assert_allclose(kin.end_pose(state.robot, got), p.T_0_target, atol=1e-9)
