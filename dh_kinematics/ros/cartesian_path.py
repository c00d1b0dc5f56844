"""MoveIt's GetCartesianPath over :func:`dh_kinematics.motion.solve_ik_path`.

Semantics as move_group's ``compute_cartesian_path`` (its CartesianPathService capability and
``CartesianInterpolator::computeCartesianPath``):

* ``group_name`` must be the node's ``move_group`` (INVALID_GROUP_NAME);
* ``start_state`` over the latest joint state (as compute_ik's seed); it is echoed in the
  response's ``start_state``;
* ``link_name``: empty or the end frame (INVALID_LINK_NAME for another);
* ``waypoints`` in ``header.frame_id``: empty or the base frame as they are; the link's own
  frame: each waypoint relative to the pose reached at the one before (MoveIt's local
  reference frame); any other known frame taken at the start state (FRAME_TRANSFORM_FAILURE
  for an unknown one);
* ``max_step`` <= 0: FAILURE; no waypoints: SUCCESS with fraction 0 and no trajectory;
* ``jump_threshold`` (relative), ``revolute_jump_threshold``, ``prismatic_jump_threshold``
  (absolute) as MoveIt uses them; ``path_constraints``: its joint constraints bound the joints
  along the path, its position and orientation constraints must hold at every step (as
  move_group passes them to the IK's validity callback: the path ends before the first step
  without a solution meeting them, the message naming them); visibility constraints:
  INVALID_GOAL_CONSTRAINTS, never ignored;
* ``fraction`` as MoveIt computes it, SUCCESS also when it is below 1 (the error message then
  says at which step and why the path stops); the trajectory starts at the start state;
* its timing: :func:`dh_kinematics.motion.path_timing` with ``max_velocity_scaling_factor``
  (not MoveIt's time-optimal one); ``max_cartesian_speed`` is not applied (told once, in the
  log, by the node); ``avoid_collisions``: no collision model (told once).
"""

from array import array

from builtin_interfaces.msg import Duration
from moveit_msgs.msg import MoveItErrorCodes as M
import numpy as np
from trajectory_msgs.msg import JointTrajectoryPoint

from . import moveit_services, services
from .conversions import matrix_from_pose
from .services import Codes, RequestError
from ..kinematics import end_pose, forward_kinematics
from ..motion import MAX_PATH_STEPS, path_timing, solve_ik_path


def _waypoints(state, request, q_start):
    """Return the waypoints as T_base_end (W, 4, 4); RequestError names a bad one."""
    poses = request.waypoints
    T = np.empty((len(poses), 4, 4))
    for k, pose in enumerate(poses):
        try:
            T[k] = matrix_from_pose(pose, f'waypoints[{k}]')
        except ValueError as exc:
            raise RequestError(Codes.INVALID_REQUEST, str(exc)) from None
    frame = request.header.frame_id or state.layout.base
    idx = services.frame_index(state, frame, Codes.FRAME_TRANSFORM_FAILURE)
    end = len(state.robot.frame_names) - 1
    if idx == end:                        # the link's frame: each relative to the one before
        T_prev = end_pose(state.robot, q_start)
        for k in range(len(T)):
            T[k] = T_prev = T_prev @ T[k]
        return T
    if isinstance(idx, tuple):
        raise RequestError(Codes.FRAME_TRANSFORM_FAILURE,
                           f'header.frame_id {frame!r}: a link off the chain; waypoints are '
                           "taken in the chain's frames")
    T_ref = services.frame_in_base(state, forward_kinematics(state.robot, q_start), idx)
    return T_ref @ T


def _trajectory(response, state, robot, Q, scaling):
    """Fill ``response.solution.joint_trajectory`` with Q (K, n), timed."""
    traj = response.solution.joint_trajectory
    traj.header.frame_id = state.layout.base
    traj.joint_names = list(robot.joint_names)
    timing = path_timing(robot, Q, scaling)
    sec, ns = np.divmod(np.round(timing.t * 1e9).astype(np.int64), 10**9)
    traj.points = _points(Q, timing.qd, timing.qdd, sec, ns)


#: The fields of Jazzy's generated JointTrajectoryPoint and Duration (rosidl_generator_py).
_POINT_SLOTS = ['_positions', '_velocities', '_accelerations', '_effort', '_time_from_start',
                '_check_fields']
_DURATION_SLOTS = ['_sec', '_nanosec', '_check_fields']


def _points_fast(Q, QD, QDD, sec, ns):
    """Return JointTrajectoryPoints of our own float64 rows (K, n), their fields set directly.

    The generated constructor's keyword handling and per-field checks are most of the time
    of a 1,000-point path (6.6 against 1.7 ms here); the values are exactly what the fields
    hold (array('d') slices and int), so each message is the one the constructor would make.
    """
    n = Q.shape[1]
    rows = [array('d', np.ascontiguousarray(X, dtype=np.float64).tobytes()) for X in (Q, QD, QDD)]
    q, v, a = rows
    new_point, new_duration = JointTrajectoryPoint.__new__, Duration.__new__
    points = []
    for k, (s, t) in enumerate(zip(sec.tolist(), ns.tolist())):
        d = new_duration(Duration)
        d._check_fields, d._sec, d._nanosec = False, s, t
        p = new_point(JointTrajectoryPoint)
        i, j = k * n, k * n + n
        p._check_fields = False
        p._positions, p._velocities, p._accelerations = q[i:j], v[i:j], a[i:j]
        p._effort, p._time_from_start = array('d'), d
        points.append(p)
    return points


def _points_checked(Q, QD, QDD, sec, ns):
    """Return JointTrajectoryPoints made by their constructor (other generated code)."""
    return [JointTrajectoryPoint(positions=q, velocities=v, accelerations=a,
                                 time_from_start=Duration(sec=s, nanosec=t))
            for q, v, a, s, t in zip(Q.tolist(), QD.tolist(), QDD.tolist(), sec.tolist(),
                                     ns.tolist())]


_points = _points_fast if list(JointTrajectoryPoint.__slots__) == _POINT_SLOTS and \
    list(Duration.__slots__) == _DURATION_SLOTS else _points_checked


def compute_cartesian_path(state, config, latest, request, response, scene_for=None):
    """Fill a GetCartesianPath response; return (response, joint names ignored).

    ``scene_for(q_start)``: (the collision scene, its values vector) of the request's
    ``avoid_collisions``, or (None, None); the path then stops before the first step in
    collision.
    """
    services.require_chain(state, M.INVALID_GROUP_NAME)
    group = moveit_services.group_name(config, state.robot)
    if request.group_name != group:
        raise RequestError(M.INVALID_GROUP_NAME,
                           f'group_name {request.group_name!r}: this node solves group '
                           f'{group!r} (parameter move_group)')
    q_start, ignored = moveit_services.robot_state_q(state, request.start_state, latest,
                                                     'start_state')
    response.start_state.joint_state = services.joint_state(state.robot, q_start)
    services.check_end_link(state, request.link_name, 'link_name')
    if not request.max_step > np.finfo(float).eps:
        raise RequestError(M.FAILURE, f'max_step = {request.max_step}: the longest step '
                           'between consecutive points must be given (> 0, m)')
    if len(request.waypoints) > MAX_PATH_STEPS:
        raise RequestError(M.FAILURE, f'waypoints: {len(request.waypoints)} poses, more than '
                           f'{MAX_PATH_STEPS}')
    robot = moveit_services.bounded_robot(state.robot, request.path_constraints,
                                          pose_constraints=True)
    checks = moveit_services.pose_constraints(state, request.path_constraints,
                                              'path_constraints')
    T = _waypoints(state, request, q_start)
    scene, rest = scene_for(q_start) if scene_for is not None else (None, None)
    if not len(T):
        response.fraction = 0.0
        return moveit_services.set_error(response, Codes.SUCCESS), ignored
    try:
        res = solve_ik_path(robot, T, q_start, max_step=request.max_step,
                            jump_threshold=max(request.jump_threshold, 0.0),
                            revolute_jump_threshold=max(request.revolute_jump_threshold, 0.0),
                            prismatic_jump_threshold=max(request.prismatic_jump_threshold,
                                                         0.0),
                            position_tolerance=config.default_position_tolerance,
                            orientation_tolerance=config.default_orientation_tolerance,
                            constraints=checks, collision=scene, rest=rest)
    except ValueError as exc:
        raise RequestError(M.FAILURE, str(exc)) from None
    _trajectory(response, state, robot, res.q, request.max_velocity_scaling_factor)
    response.fraction = res.fraction
    return moveit_services.set_error(response, Codes.SUCCESS, res.reason), ignored
