"""MoveIt's GetPositionIK / GetPositionFK, over the same core and checks as SolveIK / ComputeFK.

Semantics as move_group's ``compute_ik`` / ``compute_fk`` (what MoveIt's service-based
kinematics plugin ``srv_kinematics_plugin/SrvKinematicsPlugin`` and pymoveit2 send):

* ``group_name`` must be the node's ``move_group`` (default: the robot's name);
* the seed is ``robot_state.joint_state`` over the latest joint state (joints it does not name
  come from there, else from the middle of the limits; an ``is_diff`` state is exactly that),
  and names the robot does not have (a gripper's, say) are ignored;
* one tip: ``ik_link_name`` (or a single ``ik_link_names`` / ``pose_stamped_vector`` entry),
  empty or the end frame;
* ``constraints``: joint constraints narrow the joint limits (position - tolerance_below,
  position + tolerance_above); position, orientation and visibility constraints are refused
  with INVALID_GOAL_CONSTRAINTS, never ignored;
* ``avoid_collisions``: the node has no collision model (the caller is told once, in the log);
* tolerances are the node's defaults (MoveIt's request has none): success only when FK of the
  answer meets them.

Plain functions, as :mod:`.services`; codes are MoveItErrorCodes values (:func:`set_error`).
"""

from dataclasses import replace

from moveit_msgs.msg import MoveItErrorCodes as M
import numpy as np
from sensor_msgs.msg import JointState

from . import services
from .services import Codes, IKProblem, RequestError
from ..ik import Prefer

#: KinematicsErrorCode values as MoveItErrorCodes values (the same number where MoveIt has the
#: code; MoveIt has no INVALID_REQUEST and no JOINT_LIMITS_VIOLATED).
TO_MOVEIT = {Codes.SUCCESS: M.SUCCESS, Codes.FAILURE: M.FAILURE, Codes.TIMED_OUT: M.TIMED_OUT,
             Codes.INVALID_REQUEST: M.FAILURE,
             Codes.INVALID_ROBOT_STATE: M.INVALID_ROBOT_STATE,
             Codes.INVALID_LINK_NAME: M.INVALID_LINK_NAME,
             Codes.FRAME_TRANSFORM_FAILURE: M.FRAME_TRANSFORM_FAILURE,
             Codes.NO_IK_SOLUTION: M.NO_IK_SOLUTION,
             Codes.JOINT_LIMITS_VIOLATED: M.NO_IK_SOLUTION}
#: ``error_code.source`` of every answer.
SOURCE = 'dh_kinematics'


def group_name(config, robot):
    """Return the planning group the node answers to: ``move_group``, else the robot name."""
    return config.move_group or robot.name


def set_error(response, code, message=''):
    """Fill a response's MoveItErrorCodes (code, message, source); return the response.

    ``code`` is a KinematicsErrorCode value (mapped by :data:`TO_MOVEIT`) or a MoveIt-only code.
    """
    e = response.error_code
    e.val = TO_MOVEIT.get(code, code)
    e.message = message
    e.source = SOURCE
    return response


def _without(js, ignored):
    """Return JointState ``js`` without the entries of the names ``ignored``."""
    if not ignored:
        return js
    drop = set(ignored)
    kept = [(n, p) for n, p in zip(js.name, js.position) if n not in drop]
    return JointState(name=[n for n, _ in kept], position=[float(p) for _, p in kept])


def robot_state_q(state, robot_state, latest, what='robot_state'):
    """Return (q, names ignored) of a moveit_msgs/RobotState over the latest joint state."""
    js = robot_state.joint_state
    names, positions = list(js.name), list(js.position)
    if len(positions) != len(names):
        raise RequestError(Codes.INVALID_ROBOT_STATE,
                           f'{what}.joint_state: name has {len(names)} entries but position '
                           f'has {len(positions)}')
    q = np.array(latest if np.isfinite(latest).all() else state.robot.q_middle, dtype=float)
    known = state.merger.index_of
    # a URDF tree's joints off the chain are used by compute_fk (services.tree_values)
    ignored = [n for n in names if known(n) is None and not state.merger.off_chain(n)]
    kept = [(n, p) for n, p in zip(names, positions) if known(n) is not None]
    if kept:
        try:
            q = state.merger.joint_vector([n for n, _ in kept], [p for _, p in kept], q)
        except ValueError as exc:
            raise RequestError(Codes.INVALID_ROBOT_STATE, f'{what}.joint_state: {exc}') \
                from None
    return q, ignored


def bounded_robot(robot, constraints):
    """Return the robot with limits narrowed by joint constraints; RequestError for others."""
    for kind in ('position_constraints', 'orientation_constraints', 'visibility_constraints'):
        if getattr(constraints, kind):
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                               f'constraints.{kind}: not supported (joint_constraints are)')
    if not constraints.joint_constraints:
        return robot
    joints = list(robot.joints)
    for c in constraints.joint_constraints:
        try:
            i = robot.joint_names.index(c.joint_name)
        except ValueError:
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                               f'constraints.joint_constraints: unknown joint '
                               f'{c.joint_name!r} (joints: {", ".join(robot.joint_names)})') \
                from None
        values = (c.position, c.tolerance_above, c.tolerance_below)
        if not all(np.isfinite(values)) or c.tolerance_above < 0 or c.tolerance_below < 0:
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                               f'constraints.joint_constraints[{c.joint_name!r}]: position '
                               f'{c.position}, tolerances {c.tolerance_above} / '
                               f'{c.tolerance_below} (finite, tolerances >= 0)')
        j = joints[i]
        lo, hi = max(j.lower, c.position - c.tolerance_below), \
            min(j.upper, c.position + c.tolerance_above)
        if lo > hi:
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                               f'constraints.joint_constraints[{c.joint_name!r}]: '
                               f'[{c.position - c.tolerance_below:g}, '
                               f'{c.position + c.tolerance_above:g}] is outside the joint '
                               f'limits [{j.lower:g}, {j.upper:g}]')
        joints[i] = replace(j, lower=lo, upper=hi)
    return replace(robot, joints=tuple(joints))


def ik_problem(state, config, latest, request, latest_values=None):
    """Check a GetPositionIK request; return (IKProblem, joint names ignored).

    ``latest_values``: every merged value, for a target in a URDF tree's link off the chain.
    """
    services.require_chain(state, M.INVALID_GROUP_NAME)
    r = request.ik_request
    group = group_name(config, state.robot)
    if r.group_name != group:
        raise RequestError(M.INVALID_GROUP_NAME,
                           f'group_name {r.group_name!r}: this node solves group {group!r} '
                           '(parameter move_group)')
    tips, poses = list(r.ik_link_names), list(r.pose_stamped_vector)
    if len(tips) > 1 or len(poses) > 1:
        raise RequestError(Codes.INVALID_LINK_NAME,
                           f'{max(len(tips), len(poses))} tips (ik_link_names / '
                           'pose_stamped_vector): this node solves for one, the end frame '
                           f'{state.layout.poses[-1]!r}')
    link = tips[0] if tips else r.ik_link_name
    pose = poses[0] if poses else r.pose_stamped
    services.check_end_link(state, link, 'ik_link_names[0]' if tips else 'ik_link_name')
    seed, ignored = robot_state_q(state, r.robot_state, latest, 'ik_request.robot_state')
    robot = bounded_robot(state.robot, r.constraints)
    T = services.ik_target(state, pose, seed, 'pose_stamped_vector[0]' if poses else
                           'pose_stamped', _without(r.robot_state.joint_state, ignored),
                           latest_values)
    timeout = services.ik_timeout(config, r.timeout, 'ik_request.timeout')
    return IKProblem(robot, T, seed, timeout, config.default_position_tolerance,
                     config.default_orientation_tolerance, False,
                     Prefer.CLOSEST_TO_SEED), ignored


def ik_response(response, robot, result):
    """Fill a GetPositionIK response from an IKResult; return it."""
    code = services.STATUS_CODES[result.status]
    set_error(response, code, result.message)
    if code == Codes.SUCCESS:
        response.solution.joint_state = services.joint_state(robot, result.q)
    return response


def compute_fk(state, latest, request, response, stamp, latest_values=None):
    """Fill a GetPositionFK response; return (response, joint names ignored)."""
    services.require_chain(state, Codes.INVALID_LINK_NAME)
    q, ignored = robot_state_q(state, request.robot_state, latest)
    js = request.robot_state.joint_state
    values = services.tree_values(state, _without(js, ignored), q, latest_values,
                                  'robot_state.joint_state')
    for name, p in services.fk_poses(state, q, request.header.frame_id,
                                     list(request.fk_link_names), stamp, values):
        response.pose_stamped.append(p)
        response.fk_link_names.append(name)
    set_error(response, Codes.SUCCESS)
    return response, ignored
