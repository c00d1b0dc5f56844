"""MoveIt's GetCartesianPath against the node, sent as MoveGroupInterface sends it.

``MoveGroupInterface::computeCartesianPath`` (moveit_ros_planning_interface) fills:
start_state (the considered start state, or ``is_diff = true`` for the current one),
group_name, header.frame_id = the pose reference frame (the planning frame by default),
waypoints, max_step, jump_threshold, path_constraints, avoid_collisions (true by default),
link_name = the end-effector link, and the velocity / acceleration scaling factors. Every
returned point is checked with the core's FK against the straight line.
"""

import math

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.robot_yaml import load_robot
from ros_helpers import call, start_node, stop_nodes

pytestmark = pytest.mark.ros

UR_START = np.array([0.0, -1.9, 2.0, -1.7, -1.57, 0.3])


@pytest.fixture(scope='module')
def path_nodes(rclpy_session):
    import rclpy
    from moveit_msgs.srv import GetCartesianPath
    procs = {'ur5e': start_node('-r', '__ns:=/cp_ur5e', '-p', 'robot_config:=ur5e'),
             'remapped': start_node('-r', '__ns:=/cp_remap', '-r',
                                    '~/moveit/compute_cartesian_path:=/cp_remap/'
                                    'compute_cartesian_path', '-p', 'robot_config:=panda',
                                    '-p', 'move_group:=panda_arm')}
    node = rclpy.create_node('cartesian_path_client')
    clients = {'ur5e': node.create_client(
        GetCartesianPath, '/cp_ur5e/dh_kinematics/moveit/compute_cartesian_path'),
        'remapped': node.create_client(GetCartesianPath, '/cp_remap/compute_cartesian_path')}
    for c in clients.values():
        assert c.wait_for_service(timeout_sec=60), c.srv_name
    yield node, clients
    node.destroy_node()
    stop_nodes(procs, warned=['ur5e'])      # MoveGroupInterface sets avoid_collisions


def move_group_request(robot, waypoints, q_start=None, step=0.001, group=None, frame=None):
    """A GetCartesianPath request as MoveGroupInterface::computeCartesianPath fills it."""
    from moveit_msgs.srv import GetCartesianPath
    from dh_kinematics.ros.conversions import pose_from_matrix
    req = GetCartesianPath.Request()
    if q_start is None:
        req.start_state.is_diff = True                  # the current state
    else:                                               # the whole robot model's state
        req.start_state.joint_state.name = list(robot.joint_names) + ['gripper_finger_joint']
        req.start_state.joint_state.position = [float(v) for v in q_start] + [0.01]
    req.group_name = group or robot.name
    req.header.frame_id = robot.base_frame if frame is None else frame
    req.waypoints = [pose_from_matrix(T) for T in waypoints]
    req.max_step = step
    req.jump_threshold = 0.0
    req.avoid_collisions = True
    req.link_name = robot.frame_names[-1]
    req.max_velocity_scaling_factor = 0.1
    req.max_acceleration_scaling_factor = 0.1
    return req


def _moved(T, d):
    T = T.copy()
    T[:3, 3] += d
    return T


def _points(res):
    return np.array([p.positions for p in res.solution.joint_trajectory.points])


def test_a_line_is_followed_as_move_group_answers(path_nodes):
    from moveit_msgs.msg import MoveItErrorCodes as M
    node, clients = path_nodes
    robot = load_robot('ur5e')
    T0 = kin.end_pose(robot, UR_START)
    T1 = _moved(T0, [0.0, 0.3, -0.2])
    res = call(node, clients['ur5e'], move_group_request(robot, [T1], UR_START))
    assert res.error_code.val == M.SUCCESS and res.error_code.source == 'dh_kinematics'
    assert res.fraction == 1.0
    traj = res.solution.joint_trajectory
    assert list(traj.joint_names) == list(robot.joint_names)
    assert traj.header.frame_id == 'base_link'
    assert list(res.start_state.joint_state.name) == list(robot.joint_names)
    np.testing.assert_allclose(res.start_state.joint_state.position, UR_START)
    Q = _points(res)
    np.testing.assert_allclose(Q[0], UR_START)
    # 0.36 m at 1 mm: floor(360.6) + 1 = 361 steps after the start
    assert len(Q) == 1 + 361
    E = kin.end_pose(robot, Q)
    d = (T1[:3, 3] - T0[:3, 3]) / np.linalg.norm(T1[:3, 3] - T0[:3, 3])
    rel = E[:, :3, 3] - T0[:3, 3]
    off_line = np.linalg.norm(rel - (rel @ d)[:, None] * d, axis=1)
    assert off_line.max() < 1e-9 and np.abs(E[:, :3, :3] - T0[:3, :3]).max() < 1e-9
    np.testing.assert_allclose(E[-1], T1, atol=1e-9)
    assert np.abs(np.diff(Q, axis=0)).max() < 0.02
    # timed within the velocity limits at the request's scaling (0.1)
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec
                  for p in traj.points])
    assert t[0] == 0.0 and (np.diff(t) > 0).all()
    v_max = np.array([j.velocity for j in robot.joints]) * 0.1
    assert (np.abs(np.diff(Q, axis=0)) / np.diff(t)[:, None] <= v_max * (1 + 1e-6)).all()


def test_current_state_link_frame_and_remapped_name(path_nodes):
    """``is_diff`` with no joint state received: the middle of the limits. Waypoints in the
    link's own frame: each relative to the pose reached before (0.1 m along the tool's z, then
    0.05 m along its x). The remapped node answers for group panda_arm.
    """
    from moveit_msgs.msg import MoveItErrorCodes as M
    node, clients = path_nodes
    robot = load_robot('ur5e')
    q_mid = robot.q_middle
    W = [_moved(np.eye(4), [0.0, 0.0, 0.1]), _moved(np.eye(4), [0.05, 0.0, 0.0])]
    res = call(node, clients['ur5e'], move_group_request(robot, W, frame='tool0', step=0.01))
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    np.testing.assert_allclose(res.start_state.joint_state.position, q_mid)
    T_end = kin.end_pose(robot, q_mid) @ W[0] @ W[1]
    if res.fraction == 1.0:
        np.testing.assert_allclose(kin.end_pose(robot, _points(res)[-1]), T_end, atol=1e-9)
    else:                       # the middle of the limits may be near a limit: named
        assert 'step' in res.error_code.message
    panda = load_robot('panda')
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.7])
    T0 = kin.end_pose(panda, q0)
    res = call(node, clients['remapped'], move_group_request(
        panda, [_moved(T0, [0.1, 0.0, 0.0])], q0, step=0.005, group='panda_arm'))
    assert res.error_code.val == M.SUCCESS and res.fraction == 1.0, res.error_code.message
    np.testing.assert_allclose(kin.end_pose(panda, _points(res)[-1]),
                               _moved(T0, [0.1, 0.0, 0.0]), atol=1e-6)


def test_an_unreachable_middle_and_bad_requests_keep_the_node_serving(path_nodes):
    from moveit_msgs.msg import JointConstraint, MoveItErrorCodes as M, VisibilityConstraint
    node, clients = path_nodes
    robot = load_robot('ur5e')
    T0 = kin.end_pose(robot, UR_START)
    far = [_moved(T0, [0.0, 0.1, 0.0]), _moved(T0, [0.0, 3.0, 0.0]), T0]
    res = call(node, clients['ur5e'], move_group_request(robot, far, UR_START, step=0.005))
    assert res.error_code.val == M.SUCCESS and 1 / 3 < res.fraction < 2 / 3
    assert 'step' in res.error_code.message
    E = kin.end_pose(robot, _points(res))
    assert np.abs(E[:, :3, :3] - T0[:3, :3]).max() < 1e-9

    def ask(edit, waypoints=(T0,)):
        req = move_group_request(robot, [_moved(waypoints[0], [0, 0.05, 0])], UR_START)
        edit(req)
        return call(node, clients['ur5e'], req, timeout=60.0).error_code

    def many(r):
        from geometry_msgs.msg import Pose
        r.waypoints = [Pose() for _ in range(200_001)]
    cases = [
        (lambda r: setattr(r, 'group_name', 'arm'), M.INVALID_GROUP_NAME, "group 'ur5e'"),
        (lambda r: setattr(r, 'link_name', 'forearm_link'), M.INVALID_LINK_NAME,
         "link_name 'forearm_link'"),
        (lambda r: setattr(r.header, 'frame_id', 'odom'), M.FRAME_TRANSFORM_FAILURE,
         "unknown frame 'odom'"),
        (lambda r: setattr(r, 'max_step', 0.0), M.FAILURE, 'max_step = 0.0'),
        (lambda r: setattr(r.waypoints[0].position, 'y', math.nan), M.FAILURE,
         'waypoints[0].position.y is nan'),
        (lambda r: setattr(r.waypoints[0].orientation, 'w', 2.0), M.FAILURE,
         'waypoints[0].orientation is not a unit quaternion'),
        (lambda r: setattr(r, 'max_step', 1e-9), M.FAILURE, 'more than 200000'),
        (many, M.FAILURE, 'waypoints: 200001 poses, more than 200000'),
        (lambda r: r.path_constraints.visibility_constraints.append(VisibilityConstraint()),
         M.INVALID_GOAL_CONSTRAINTS, 'visibility_constraints: not supported'),
        (lambda r: r.path_constraints.joint_constraints.append(JointConstraint(
            joint_name='nope', tolerance_above=0.1, tolerance_below=0.1)),
         M.INVALID_GOAL_CONSTRAINTS, "unknown joint 'nope'"),
        (lambda r: setattr(r.start_state.joint_state, 'position', [0.0, math.nan] + [0.0] * 5),
         M.INVALID_ROBOT_STATE, "'shoulder_lift_joint' is nan"),
    ]
    for edit, code, text in cases:
        e = ask(edit)
        assert e.val == code and text in e.message, (code, e.val, e.message)
    # joint constraints bound the path: elbow held within 0.01 rad of its start; no waypoints
    req = move_group_request(robot, [_moved(T0, [0.0, 0.1, 0.0])], UR_START)
    req.path_constraints.joint_constraints.append(JointConstraint(
        joint_name='elbow_joint', position=float(UR_START[2]), tolerance_above=0.01,
        tolerance_below=0.01))
    res = call(node, clients['ur5e'], req)
    assert res.error_code.val == M.SUCCESS and res.fraction < 1.0
    assert (np.abs(_points(res)[:, 2] - UR_START[2]) <= 0.01 + 1e-12).all()
    req = move_group_request(robot, [], UR_START)
    res = call(node, clients['ur5e'], req)
    assert res.error_code.val == M.SUCCESS and res.fraction == 0.0
    assert not res.solution.joint_trajectory.points


def test_path_constraints_hold_at_every_point(path_nodes):
    """move_group checks path_constraints at every IK solution of the path: a 0.2 m line at
    max_step 2 mm along +y (MoveIt: floor(0.2 / 0.002) + 1 = 101 steps of 0.2 / 101 m) leaves
    a box on the tool 0.1015 m along it: step k (0-based) is at (k + 1) 0.2 / 101, the first
    outside k = 51, so 51 steps are solved (fraction 51 / 101, the constraint named); with an
    orientation constraint the line keeps, the whole line; a mesh region is refused, naming
    the field.
    """
    from moveit_msgs.msg import MoveItErrorCodes as M, OrientationConstraint, \
        PositionConstraint
    from shape_msgs.msg import Mesh, SolidPrimitive
    from dh_kinematics.ros.conversions import pose_from_matrix
    node, clients = path_nodes
    robot = load_robot('ur5e')
    T0 = kin.end_pose(robot, UR_START)
    req = move_group_request(robot, [_moved(T0, [0.0, 0.2, 0.0])], UR_START, step=0.002)
    box = PositionConstraint(link_name='tool0', weight=1.0)
    box.header.frame_id = 'base_link'
    box.constraint_region.primitives.append(SolidPrimitive(type=SolidPrimitive.BOX,
                                                           dimensions=[1.0, 0.601, 1.0]))
    centre = np.eye(4)                            # the box's axes: the base frame's
    centre[:3, 3] = T0[:3, 3] + [0.0, -0.199, 0.0]
    box.constraint_region.primitive_poses.append(pose_from_matrix(centre))
    req.path_constraints.position_constraints.append(box)
    res = call(node, clients['ur5e'], req)
    k = math.ceil(0.1015 * 101 / 0.2) - 1
    assert k == 51 and res.error_code.val == M.SUCCESS
    assert res.fraction == pytest.approx(k / 101, abs=1e-12)
    assert res.error_code.message == \
        f"step {k}: no solution meets path_constraints.position_constraints[0] (link 'tool0')"
    E = kin.end_pose(robot, _points(res))
    assert len(E) == k + 1 and (E[:, 1, 3] - T0[1, 3] <= 0.1015).all()
    level = OrientationConstraint(link_name='tool0', absolute_x_axis_tolerance=0.01,
                                  absolute_y_axis_tolerance=0.01,
                                  absolute_z_axis_tolerance=0.01, weight=1.0)
    level.header.frame_id = 'base_link'
    level.orientation = pose_from_matrix(T0).orientation
    req.path_constraints.position_constraints.clear()
    req.path_constraints.orientation_constraints.append(level)
    res = call(node, clients['ur5e'], req)
    assert res.error_code.val == M.SUCCESS and res.fraction == 1.0, res.error_code.message
    box.constraint_region.meshes.append(Mesh())
    req.path_constraints.position_constraints.append(box)
    res = call(node, clients['ur5e'], req)
    assert res.error_code.val == M.INVALID_GOAL_CONSTRAINTS
    assert 'path_constraints.position_constraints[0].constraint_region.meshes' in \
        res.error_code.message


def test_points_made_directly_equal_the_constructors():
    """The trajectory's points skip the generated constructor: the same messages, the same
    bytes on the wire (and that fast path is the one taken with Jazzy's generated code).
    """
    from rclpy.serialization import serialize_message
    from dh_kinematics.ros import cartesian_path as cp
    assert cp._points is cp._points_fast
    Q = np.array([[0.1, -2.0, 3.5], [1.0, 2.0, -0.0]])
    QD = np.array([[0.0, 1e-300, -0.5], [np.pi, 0.25, 1e9]])
    QDD = np.array([[7.0, 8.0, -9.25], [0.0, -1e-9, 5.0]])
    sec, ns = np.array([3, 2**31 - 1]), np.array([999_999_999, 0])
    fast = cp._points_fast(Q, QD, QDD, sec, ns)
    made = cp._points_checked(Q, QD, QDD, sec, ns)
    assert len(fast) == 2 and fast == made
    assert [serialize_message(p) for p in fast] == [serialize_message(p) for p in made]
