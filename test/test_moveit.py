"""MoveIt's GetPositionIK / GetPositionFK against the node, sent as MoveIt's plugin sends them.

``srv_kinematics_plugin/SrvKinematicsPlugin`` (moveit_kinematics, its searchPositionIK) sends:
group_name = the planning group, robot_state = the whole robot's state (robotStateToRobotStateMsg:
every joint of the robot model, the group's set to the seed; a gripper's too), pose_stamped in
the group's base frame, ik_link_name = the tip, avoid_collisions = true, and no timeout (the
node's default applies); it reads error_code.val and solution. Every answer is checked with
the core's FK.
"""

import math

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import transform_from_position_quaternion
from ros_helpers import call, start_node, stop_nodes

pytestmark = pytest.mark.ros

ROBOTS = ('ur5e', 'panda', 'puma560')


@pytest.fixture(scope='module')
def nodes(rclpy_session):
    import rclpy
    from moveit_msgs.srv import GetPositionFK, GetPositionIK
    procs = {name: start_node('-r', f'__ns:=/mv_{name}', '-p', f'robot_config:={name}')
             for name in ROBOTS}
    procs['remapped'] = start_node('-r', '__ns:=/mv_remap', '-r',
                                   '~/moveit/compute_ik:=/mv_remap/compute_ik', '-p',
                                   'robot_config:=ur5e', '-p', 'move_group:=manipulator')
    node = rclpy.create_node('moveit_client')
    clients = {name: (node.create_client(GetPositionIK, f'/mv_{name}/dh_kinematics/moveit/'
                                         'compute_ik'),
                      node.create_client(GetPositionFK, f'/mv_{name}/dh_kinematics/moveit/'
                                         'compute_fk'))
               for name in ROBOTS}
    clients['remapped'] = (node.create_client(GetPositionIK, '/mv_remap/compute_ik'), None)
    for ik, _ in clients.values():
        assert ik.wait_for_service(timeout_sec=60), ik.srv_name
    yield node, clients
    node.destroy_node()
    stop_nodes(procs, warned=ROBOTS)        # every plugin request sets avoid_collisions


def _pose_stamped(T, frame):
    from geometry_msgs.msg import PoseStamped
    from dh_kinematics.ros.conversions import pose_from_matrix
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose = pose_from_matrix(T)
    return p


def plugin_request(robot, T, seed, group=None, timeout=None):
    """A GetPositionIK request exactly as SrvKinematicsPlugin fills it (no timeout)."""
    from moveit_msgs.srv import GetPositionIK
    req = GetPositionIK.Request()
    r = req.ik_request
    r.group_name = group or robot.name
    # the whole robot model's state: the group's joints at the seed, and a gripper's
    r.robot_state.joint_state.name = list(robot.joint_names) + ['gripper_finger_joint']
    r.robot_state.joint_state.position = [float(v) for v in seed] + [0.01]
    r.pose_stamped = _pose_stamped(T, robot.base_frame)
    r.ik_link_name = robot.frame_names[-1]
    r.avoid_collisions = True
    if timeout is not None:          # other clients' requests (the plugin never sets one)
        r.timeout.sec, r.timeout.nanosec = divmod(int(timeout * 1e9), 1_000_000_000)
    return req


def _q(robot, js):
    return np.array([dict(zip(js.name, js.position))[n] for n in robot.joint_names])


@pytest.mark.parametrize('name', ROBOTS)
def test_plugin_requests_for_random_reachable_targets(nodes, name):
    from moveit_msgs.msg import MoveItErrorCodes as M
    node, clients = nodes
    robot = load_robot(name)
    rng = np.random.default_rng(3)
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    for _ in range(15):
        T = kin.end_pose(robot, rng.uniform(lo, hi))
        res = call(node, clients[name][0], plugin_request(robot, T, rng.uniform(lo, hi)))
        assert res.error_code.val == M.SUCCESS, res.error_code.message
        assert res.error_code.source == 'dh_kinematics'
        q = _q(robot, res.solution.joint_state)
        assert robot.within_limits(q)
        T_got = kin.end_pose(robot, q)
        assert np.linalg.norm(T_got[:3, 3] - T[:3, 3]) <= 1e-6
        assert np.arccos(np.clip((np.trace(T_got[:3, :3].T @ T[:3, :3]) - 1) / 2, -1, 1)) \
            <= 1e-6


def test_error_codes_name_the_field(nodes):
    from moveit_msgs.msg import (JointConstraint, MoveItErrorCodes as M, PositionConstraint,
                                 VisibilityConstraint)
    node, clients = nodes
    robot = load_robot('ur5e')
    ik = clients['ur5e'][0]
    T = kin.end_pose(robot, np.array([0.4, -1.0, 1.3, -0.8, 1.2, 0.5]))

    def ask(edit):
        req = plugin_request(robot, T, np.zeros(6))
        edit(req.ik_request)
        return call(node, ik, req).error_code
    cases = [
        (lambda r: setattr(r, 'group_name', 'arm'), M.INVALID_GROUP_NAME, "group 'ur5e'"),
        (lambda r: setattr(r.pose_stamped.header, 'frame_id', 'odom'),
         M.FRAME_TRANSFORM_FAILURE, "unknown frame 'odom'"),
        (lambda r: setattr(r, 'ik_link_name', 'forearm_link'), M.INVALID_LINK_NAME,
         "only the end frame 'tool0'"),
        (lambda r: (setattr(r, 'ik_link_names', ['tool0', 'wrist_3_link']),
                    setattr(r, 'pose_stamped_vector', [r.pose_stamped] * 2)),
         M.INVALID_LINK_NAME, '2 tips'),
        (lambda r: setattr(r.pose_stamped.pose.position, 'x', 5.0), M.NO_IK_SOLUTION,
         'beyond the reach'),
        (lambda r: setattr(r.pose_stamped.pose.orientation, 'w', 3.0), M.FAILURE,
         'pose_stamped.pose.orientation is not a unit quaternion'),
        (lambda r: setattr(r.pose_stamped.pose.position, 'z', math.nan), M.FAILURE,
         'pose_stamped.pose.position.z is nan'),
        (lambda r: setattr(r.robot_state.joint_state, 'position', [0.0, math.nan] + [0.0] * 5),
         M.INVALID_ROBOT_STATE, "position of joint 'shoulder_lift_joint' is nan"),
        (lambda r: setattr(r.robot_state.joint_state, 'position', [0.0]),
         M.INVALID_ROBOT_STATE, 'name has 7 entries but position has 1'),
        (lambda r: setattr(r.timeout, 'sec', 60), M.FAILURE, 'exceeds max_ik_timeout'),
        (lambda r: r.constraints.position_constraints.append(PositionConstraint()),
         M.INVALID_GOAL_CONSTRAINTS,
         'constraints.position_constraints[0].constraint_region: 0 primitives'),
        (lambda r: r.constraints.visibility_constraints.append(VisibilityConstraint()),
         M.INVALID_GOAL_CONSTRAINTS, 'constraints.visibility_constraints: not supported'),
        (lambda r: r.constraints.joint_constraints.append(JointConstraint(
            joint_name='nope', tolerance_above=0.1, tolerance_below=0.1)),
         M.INVALID_GOAL_CONSTRAINTS, "unknown joint 'nope'"),
    ]
    for edit, code, text in cases:
        e = ask(edit)
        assert e.val == code and text in e.message, (code, e.val, e.message)
        assert e.source == 'dh_kinematics'


def test_joint_constraints_bound_the_answer_and_unknown_joints_are_ignored(nodes):
    from moveit_msgs.msg import JointConstraint, MoveItErrorCodes as M
    node, clients = nodes
    robot = load_robot('ur5e')
    q0 = np.array([0.4, -1.0, 1.3, -0.8, 1.2, 0.5])
    T = kin.end_pose(robot, q0)
    # the closed form has up to 8 answers; constraints around q0 leave the one at q0
    req = plugin_request(robot, T, -q0)
    for n, v in zip(robot.joint_names, q0):
        req.ik_request.constraints.joint_constraints.append(JointConstraint(
            joint_name=n, position=float(v), tolerance_above=0.05, tolerance_below=0.05))
    # a full robot state with a gripper joint the DH model does not have
    js = req.ik_request.robot_state.joint_state
    js.name, js.position = list(js.name) + ['gripper_finger'], list(js.position) + [0.02]
    res = call(node, clients['ur5e'][0], req)
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    np.testing.assert_allclose(_q(robot, res.solution.joint_state), q0, atol=1e-6)
    # constraints that no answer meets
    req.ik_request.constraints.joint_constraints[1].position = 0.5
    res = call(node, clients['ur5e'][0], req)
    assert res.error_code.val == M.NO_IK_SOLUTION, res.error_code.message


def test_empty_and_diff_states_use_the_latest_or_the_middle(nodes):
    from moveit_msgs.msg import MoveItErrorCodes as M
    node, clients = nodes
    robot = load_robot('panda')
    q = (robot.lower + robot.upper) / 2 + 0.2
    T = kin.end_pose(robot, q)
    req = plugin_request(robot, T, q)
    js = req.ik_request.robot_state.joint_state
    js.name, js.position = [], []                   # no joint state received: the middle
    req.ik_request.robot_state.is_diff = True
    res = call(node, clients['panda'][0], req)
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    np.testing.assert_allclose(kin.end_pose(robot, _q(robot, res.solution.joint_state)), T,
                               atol=1e-6)


def test_the_documented_remap_and_move_group(nodes):
    from moveit_msgs.msg import MoveItErrorCodes as M
    node, clients = nodes
    robot = load_robot('ur5e')
    T = kin.end_pose(robot, np.full(6, 0.3))
    ik = clients['remapped'][0]
    res = call(node, ik, plugin_request(robot, T, np.zeros(6), group='manipulator'))
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    res = call(node, ik, plugin_request(robot, T, np.zeros(6)))
    assert res.error_code.val == M.INVALID_GROUP_NAME
    assert "this node solves group 'manipulator'" in res.error_code.message


def test_get_position_fk_matches_the_core(nodes):
    from moveit_msgs.msg import MoveItErrorCodes as M
    from moveit_msgs.srv import GetPositionFK
    node, clients = nodes
    robot = load_robot('puma560')
    fk = clients['puma560'][1]
    q = np.array([0.3, -0.4, 0.5, -0.6, 0.7, -0.8])
    req = GetPositionFK.Request()
    req.robot_state.joint_state.name = list(robot.joint_names)
    req.robot_state.joint_state.position = q.tolist()
    res = call(node, fk, req)
    assert res.error_code.val == M.SUCCESS
    T_all = kin.forward_kinematics(robot, q)
    assert list(res.fk_link_names) == list(robot.frame_names[1:])
    for p, T in zip(res.pose_stamped, T_all[1:]):
        assert p.header.frame_id == robot.base_frame
        o = p.pose.orientation
        T_got = transform_from_position_quaternion(
            [p.pose.position.x, p.pose.position.y, p.pose.position.z], [o.x, o.y, o.z, o.w])
        np.testing.assert_allclose(T_got, T, atol=1e-12)
    req.fk_link_names = ['nope']
    res = call(node, fk, req)
    assert res.error_code.val == M.INVALID_LINK_NAME and "'nope'" in res.error_code.message
    req.fk_link_names, req.header.frame_id = [], 'map'
    res = call(node, fk, req)
    assert res.error_code.val == M.FRAME_TRANSFORM_FAILURE


def test_one_tip_in_the_vectors_and_a_deadline_in_the_lane(nodes):
    from moveit_msgs.msg import MoveItErrorCodes as M
    node, clients = nodes
    robot = load_robot('panda')
    q = (robot.lower + robot.upper) / 2 - 0.3
    T = kin.end_pose(robot, q)
    req = plugin_request(robot, T, q + 0.1)
    r = req.ik_request
    r.ik_link_names, r.pose_stamped_vector = [r.ik_link_name], [r.pose_stamped]
    r.ik_link_name, r.pose_stamped = '', type(r.pose_stamped)()    # only the vectors
    res = call(node, clients['panda'][0], req)
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    np.testing.assert_allclose(kin.end_pose(robot, _q(robot, res.solution.joint_state)), T,
                               atol=1e-6)
    # a 1 us budget is over before a worker thread takes the search: TIMED_OUT, named
    req = plugin_request(robot, T, q + 0.1)
    req.ik_request.timeout.sec, req.ik_request.timeout.nanosec = 0, 1000
    res = call(node, clients['panda'][0], req)
    assert res.error_code.val == M.TIMED_OUT, res.error_code.message
    assert 'timed out' in res.error_code.message


def _sphere_at(link, frame, p, radius):
    from moveit_msgs.msg import PositionConstraint
    from shape_msgs.msg import SolidPrimitive
    from geometry_msgs.msg import Pose
    c = PositionConstraint()
    c.header.frame_id, c.link_name = frame, link
    c.constraint_region.primitives = [SolidPrimitive(type=SolidPrimitive.SPHERE,
                                                     dimensions=[radius])]
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = map(float, p)
    c.constraint_region.primitive_poses = [pose]
    return c


def test_position_and_orientation_constraints_choose_the_solution(nodes):
    """Of a pose's 8 UR5e solutions, a sphere of 1 mm around another solution's elbow (the
    forearm link's origin) makes that solution the answer, though the seed is nearest the
    first; an orientation constraint on the wrist_1 link does the same; a sphere that no
    elbow reaches, or an end-frame orientation other than the target's, gives NO_IK_SOLUTION
    naming the constraint.
    """
    from moveit_msgs.msg import MoveItErrorCodes as M, OrientationConstraint
    from dh_kinematics.ik import solve_ik
    from dh_kinematics.transforms import quaternion_from_matrix
    node, clients = nodes
    robot = load_robot('ur5e')
    ik = clients['ur5e'][0]
    q = np.array([0.4, -1.0, 1.3, -0.8, 1.2, 0.5])
    T = kin.end_pose(robot, q)
    S = solve_ik(robot, T, seed=q).solutions
    other = S[5]
    F = kin.forward_kinematics(robot, other)
    F0 = kin.forward_kinematics(robot, S[0])           # the unconstrained answer's frames
    assert np.linalg.norm(F0[3][:3, 3] - F[3][:3, 3]) > 0.1
    assert np.arccos(np.clip((np.trace(F0[4][:3, :3].T @ F[4][:3, :3]) - 1) / 2, -1, 1)) > 0.1
    req = plugin_request(robot, T, q)
    req.ik_request.constraints.position_constraints = [_sphere_at('forearm_link', 'base_link',
                                                                  F[3][:3, 3], 1e-3)]
    res = call(node, ik, req)
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    got = _q(robot, res.solution.joint_state)
    assert np.linalg.norm(kin.forward_kinematics(robot, got)[3][:3, 3] - F[3][:3, 3]) <= 1e-3
    assert np.abs(kin.end_pose(robot, got) - T).max() < 1e-6
    oc = OrientationConstraint()
    oc.header.frame_id, oc.link_name = 'base_link', 'wrist_1_link'
    x, y, z, w = quaternion_from_matrix(F[4][:3, :3])
    oc.orientation.x, oc.orientation.y, oc.orientation.z, oc.orientation.w = x, y, z, w
    oc.absolute_x_axis_tolerance = oc.absolute_y_axis_tolerance = 1e-3
    oc.absolute_z_axis_tolerance = 1e-3
    req = plugin_request(robot, T, q)
    req.ik_request.constraints.orientation_constraints = [oc]
    res = call(node, ik, req)
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    got = _q(robot, res.solution.joint_state)
    R = kin.forward_kinematics(robot, got)[4][:3, :3]
    assert np.arccos(np.clip((np.trace(R.T @ F[4][:3, :3]) - 1) / 2, -1, 1)) < 2e-3
    req = plugin_request(robot, T, q)
    req.ik_request.constraints.position_constraints = [_sphere_at('forearm_link', 'base_link',
                                                                  [3.0, 0.0, 0.0], 0.1)]
    e = call(node, ik, req).error_code
    assert e.val == M.NO_IK_SOLUTION and \
        "no solution meets constraints.position_constraints[0] (link 'forearm_link')" in \
        e.message, e.message
    oc.link_name = 'tool0'
    req = plugin_request(robot, T, q)
    req.ik_request.constraints.orientation_constraints = [oc]
    e = call(node, ik, req).error_code
    assert e.val == M.NO_IK_SOLUTION and 'orientation_constraints[0]' in e.message, e.message
