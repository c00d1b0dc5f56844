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
  position + tolerance_above); position and orientation constraints are decided as MoveIt
  decides them (:mod:`dh_kinematics.ik.constraints`) on every solution, the answer being the
  first (closest to the seed) that meets them all, else NO_IK_SOLUTION naming the constraints
  no solution meets; visibility constraints (and mesh regions) are refused with
  INVALID_GOAL_CONSTRAINTS, never ignored;
* ``avoid_collisions``: the node has no collision model (the caller is told once, in the log);
* tolerances are the node's defaults (MoveIt's request has none): success only when FK of the
  answer meets them.

Plain functions, as :mod:`.services`; codes are MoveItErrorCodes values (:func:`set_error`).
"""

from dataclasses import replace

from geometry_msgs.msg import Pose
from moveit_msgs.msg import MoveItErrorCodes as M
import numpy as np
from sensor_msgs.msg import JointState

from . import services
from .conversions import matrix_from_pose
from .services import Codes, IKProblem, RequestError
from ..ik import Prefer
from ..ik.constraints import first_satisfying, OrientationConstraint, PositionConstraint, Region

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


def bounded_robot(robot, constraints, pose_constraints=False):
    """Return the robot with limits narrowed by joint constraints.

    RequestError for the kinds not honoured: visibility constraints, and position /
    orientation constraints unless ``pose_constraints`` (the caller then decides them).
    """
    kinds = ('visibility_constraints',) if pose_constraints else (
        'position_constraints', 'orientation_constraints', 'visibility_constraints')
    for kind in kinds:
        if getattr(constraints, kind):
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                               f'constraints.{kind}: not supported (joint_constraints are'
                               f'{"" if kind == "visibility_constraints" else " here"})')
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


#: shape_msgs/SolidPrimitive types the regions may be, with their dimension count.
_SOLIDS = {1: ('box', 3), 2: ('sphere', 1), 3: ('cylinder', 2)}


def _frame_of(state, name, field):
    """Return a chain frame of the node as constraints take it (:data:`constraints.Frame`).

    A DH frame's index, the world frame's fixed pose, or a URDF link as a function of the
    configuration's frames.
    """
    idx = services.frame_index(state, name or state.layout.base, M.INVALID_GOAL_CONSTRAINTS)
    if isinstance(idx, tuple):
        raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                           f'{field} {name!r}: a link off the chain (constraints take the '
                           "chain's frames)")
    if isinstance(idx, str):
        return lambda T_all: services.frame_in_base(state, T_all, idx)
    return services.frame_in_base(state, None, idx) if idx == -1 else idx


def _finite(values, field):
    if not all(np.isfinite(values)):
        raise RequestError(M.INVALID_GOAL_CONSTRAINTS, f'{field}: {list(values)} (not finite)')
    return np.array(values, dtype=float)


def pose_constraints(state, constraints, what='constraints'):
    """Return the position and orientation constraints of a moveit_msgs/Constraints.

    Frames and links are any of the chain's frames (prefixed or not); RequestError
    INVALID_GOAL_CONSTRAINTS names a field that cannot be decided.
    """
    out = []
    for k, pc in enumerate(constraints.position_constraints):
        name = f'{what}.position_constraints[{k}]'
        region = pc.constraint_region
        if region.meshes:
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS, f'{name}.constraint_region.meshes: '
                               'not supported (box, sphere and cylinder primitives are)')
        if not region.primitives or len(region.primitive_poses) != len(region.primitives):
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                               f'{name}.constraint_region: {len(region.primitives)} '
                               f'primitives, {len(region.primitive_poses)} poses (one each, '
                               'at least one)')
        regions = []
        for i, (solid, pose) in enumerate(zip(region.primitives, region.primitive_poses)):
            field = f'{name}.constraint_region.primitives[{i}]'
            kind, count = _SOLIDS.get(solid.type, (None, 0))
            dims = list(solid.dimensions)
            if kind is None or len(dims) != count or not all(np.isfinite(dims)) or \
                    min(dims) < 0:
                raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                                   f'{field}: type {solid.type} with dimensions {dims} (box 1: '
                                   'x, y, z; sphere 2: radius; cylinder 3: height, radius; '
                                   'finite, >= 0)')
            try:
                T = matrix_from_pose(pose, f'{name}.constraint_region.primitive_poses[{i}]')
            except ValueError as exc:
                raise RequestError(M.INVALID_GOAL_CONSTRAINTS, str(exc)) from None
            regions.append(Region(kind, tuple(dims), T))
        offset = pc.target_point_offset
        out.append(PositionConstraint(
            f'{name} (link {pc.link_name!r})', _frame_of(state, pc.link_name,
                                                         f'{name}.link_name'),
            _finite([offset.x, offset.y, offset.z], f'{name}.target_point_offset'),
            tuple(regions), _frame_of(state, pc.header.frame_id, f'{name}.header.frame_id')))
    for k, oc in enumerate(constraints.orientation_constraints):
        name = f'{what}.orientation_constraints[{k}]'
        pose = Pose()
        pose.orientation = oc.orientation
        try:
            R = matrix_from_pose(pose, name)[:3, :3]
        except ValueError as exc:
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS, str(exc)) from None
        tol = _finite([oc.absolute_x_axis_tolerance, oc.absolute_y_axis_tolerance,
                       oc.absolute_z_axis_tolerance], f'{name} tolerances')
        if oc.parameterization not in (oc.XYZ_EULER_ANGLES, oc.ROTATION_VECTOR):
            raise RequestError(M.INVALID_GOAL_CONSTRAINTS,
                               f'{name}.parameterization {oc.parameterization}: 0 '
                               '(XYZ_EULER_ANGLES) or 1 (ROTATION_VECTOR)')
        out.append(OrientationConstraint(
            f'{name} (link {oc.link_name!r})', _frame_of(state, oc.link_name,
                                                         f'{name}.link_name'),
            R, tuple(np.abs(tol)), oc.parameterization == oc.ROTATION_VECTOR,
            _frame_of(state, oc.header.frame_id, f'{name}.header.frame_id')))
    return out


def ik_problem(state, config, latest, request, latest_values=None):
    """Check a GetPositionIK request; return (IKProblem, joint names ignored, constraints).

    ``constraints``: the request's position and orientation constraints (:func:`ik_response`
    chooses the answer that meets them).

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
    robot = bounded_robot(state.robot, r.constraints, pose_constraints=True)
    checks = pose_constraints(state, r.constraints)
    T = services.ik_target(state, pose, seed, 'pose_stamped_vector[0]' if poses else
                           'pose_stamped', _without(r.robot_state.joint_state, ignored),
                           latest_values)
    timeout = services.ik_timeout(config, r.timeout, 'ik_request.timeout')
    return IKProblem(robot, T, seed, timeout, config.default_position_tolerance,
                     config.default_orientation_tolerance, False,
                     Prefer.CLOSEST_TO_SEED), ignored, checks


def ik_response(response, robot, result, constraints=()):
    """Fill a GetPositionIK response from an IKResult; return it.

    With ``constraints``: the first solution (in the result's order, within the limits) that
    meets them all, else NO_IK_SOLUTION naming those no solution meets.
    """
    code = services.STATUS_CODES[result.status]
    q, message = result.q, result.message
    if constraints and result.solutions:
        within = result.within_limits
        within = [True] * len(result.solutions) if within is None else within
        k, why = first_satisfying(robot, result.solutions, within, constraints)
        if k is None:
            code, message = Codes.NO_IK_SOLUTION, f'{len(result.solutions)} solution(s): {why}'
        else:
            code, q = Codes.SUCCESS, result.solutions[k]
    set_error(response, code, message)
    if code == Codes.SUCCESS:
        response.solution.joint_state = services.joint_state(robot, q)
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
