"""Service requests -> core calls -> responses, as plain functions (no node, no graph).

Each function takes the robot state, the node's :class:`~.params.Config` and the latest
joint vector as arguments, so tests call them with request objects alone. A request that
cannot be served raises :class:`RequestError` (an error code and a message naming the field
and value); :func:`set_error` writes a code and message into a response.
"""

from dataclasses import dataclass
import math

from dh_kinematics_interfaces.msg import KinematicsErrorCode
from geometry_msgs.msg import PoseStamped
import numpy as np
from sensor_msgs.msg import JointState

from .conversions import matrix_from_pose, pose_from_matrix, seconds_from_duration
from ..ik import IKStatus, Prefer
from ..kinematics import forward_kinematics, jacobian
from ..outputs import frame_poses, output_values, urdf_link_poses
from ..transforms.homogeneous import invert_transform

Codes = KinematicsErrorCode

#: IK outcomes as KinematicsErrorCode values (MoveIt's where MoveIt has the code).
STATUS_CODES = {
    IKStatus.SUCCESS: Codes.SUCCESS,
    IKStatus.NO_SOLUTION: Codes.NO_IK_SOLUTION,
    IKStatus.TIMED_OUT: Codes.TIMED_OUT,
    IKStatus.JOINT_LIMITS: Codes.JOINT_LIMITS_VIOLATED,
    IKStatus.COLLISION: Codes.NO_IK_SOLUTION,
    IKStatus.INVALID_REQUEST: Codes.INVALID_REQUEST,
}


class RequestError(Exception):
    """A service request that cannot be served: an error code and a message."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


def set_error(response, code, message):
    """Write a code and message into a SolveIK / ComputeFK response; return the response."""
    response.error_code.val = code
    response.message = message
    return response


# -- frames and joint vectors --------------------------------------------------------------
def require_chain(state, code=Codes.INVALID_LINK_NAME):
    """Raise RequestError ``code`` when the robot has no chain (a URDF tree without tip_link)."""
    if state.robot is None:
        raise RequestError(code, state.chain_error)


def frame_index(state, name, code=Codes.INVALID_LINK_NAME):
    """Index into frame_names of a frame given with or without the prefix; -1 = world.

    A URDF link of an imported robot's chain (not a DH frame) comes back as its bare name, a
    link of its tree off the chain as ``('tree', bare name)``.
    """
    layout, robot = state.layout, state.robot
    prefix = layout.prefix
    bare = name[len(prefix):] if prefix and name.startswith(prefix) else name
    if robot.T_world_base is not None and bare == robot.world_frame:
        return -1
    try:
        return robot.frame_names.index(bare)
    except ValueError:
        links = state.layout.urdf.links if state.layout.urdf is not None else frozenset()
        if bare in links:
            return bare
        tree = layout.tree.links if layout.tree is not None else frozenset()
        if bare in tree:
            return ('tree', bare)
        known = (layout.base,) + layout.poses + ((layout.world,) if layout.world else ()) + \
            tuple(prefix + n for n in sorted(links | tree))
        raise RequestError(code, f'unknown frame {name!r} (known: {", ".join(known)})') \
            from None


class TreeLinks:
    """A URDF tree's links in the base frame (DH frame 0) for one value vector ``values``.

    Calling it with a link returns T_0_link; the tree's poses are computed once, on the first
    call. RequestError INVALID_ROBOT_STATE names the joints between the root and the link that
    have no value, FRAME_TRANSFORM_FAILURE a link that a floating or planar joint parts from
    the chain.
    """

    def __init__(self, state, values):
        self.state, self.values = state, values
        self._known = np.isfinite(values)
        tree = state.layout.tree
        # child link -> (parent link, the value slot its joint reads, None if fixed)
        self._parent = {c: (p, None) for p, c, _ in tree.static}
        self._parent.update({c: (p, int(v)) for (p, c, _), v in zip(tree.moving, tree.var)})
        # a mimic joint's slot -> its leader's (what a request would give)
        self._leader = {int(s): int(lead) for s, lead, _, _ in tree.mimic_rows.tolist()}
        self._poses = None

    def __call__(self, link):
        """Return T_0_link."""
        layout, robot = self.state.layout, self.state.robot
        tree, known = layout.tree, self._known
        needed, cur = set(), link
        while cur in self._parent:
            cur, var = self._parent[cur]
            if var is not None and not known[var]:
                needed.add(tree.values[self._leader.get(var, var)])
        if needed:
            raise RequestError(Codes.INVALID_ROBOT_STATE,
                               f'frame {link!r} depends on joint(s) {", ".join(sorted(needed))}'
                               ', which have no position yet (give them in robot_state)')
        if self._poses is None:
            tf, _ = output_values(layout, np.where(known, self.values, 0.0))
            self._poses = frame_poses(layout, tf, layout.prefix + tree.root)
        poses, p = self._poses, layout.prefix
        if p + link not in poses or p + robot.world_frame not in poses:
            raise RequestError(Codes.FRAME_TRANSFORM_FAILURE,
                               f'frame {link!r} is not connected to the base link of the chain '
                               f'{robot.world_frame!r} (a floating or planar joint between)')
        T_root_0 = poses[p + robot.world_frame]
        if robot.T_world_base is not None:
            T_root_0 = T_root_0 @ robot.T_world_base
        return invert_transform(T_root_0, check=False) @ poses[p + link]


def frame_in_base(state, T_all, index, tree_links=None):
    """T of frame ``index`` in the base frame.

    ``index``: -1 the world frame, a DH frame's index, a chain link's name, or ``('tree',
    link)`` (then ``tree_links``, a :class:`TreeLinks`, gives it).
    """
    if isinstance(index, tuple):
        return tree_links(index[1])
    if isinstance(index, str):
        return urdf_link_poses(state.layout, T_all)[index]
    if index == -1:
        return invert_transform(state.robot.T_world_base, check=False)
    return T_all[index]


def joint_vector(state, js, what, latest):
    """Return the full q of a JointState field (empty: the latest joint state); RequestError."""
    if not js.name and not js.position:
        if not np.isfinite(latest).all():
            raise RequestError(Codes.INVALID_ROBOT_STATE,
                               f'{what} is empty and no complete joint state has been '
                               f'received yet (missing: '
                               f'{", ".join(state.merger.chain_missing)})')
        return latest
    merger = state.merger
    # a URDF tree's joints off the chain (and mimic joints) are for tree_values, not q
    names, positions = list(js.name), list(js.position)
    if len(names) == len(positions):
        kept = [(n, p) for n, p in zip(names, positions) if not merger.off_chain(n)]
        names, positions = [n for n, _ in kept], [p for _, p in kept]
    try:
        return merger.joint_vector(names, positions)
    except ValueError as exc:
        raise RequestError(Codes.INVALID_ROBOT_STATE, f'{what}: {exc}') from None


def tree_values(state, js, q, latest_values, what='robot_state'):
    """Return the full value vector: the chain's q, then a URDF tree's other joints.

    Those come from ``js`` where it names them, else from the latest joint state (NaN where
    none yet).
    """
    v = np.full(len(state.merger.names), np.nan)
    if latest_values is not None:
        v[:] = latest_values
    v[:len(q)] = q
    if state.layout.tree is None:
        return v
    try:
        return state.merger.value_vector(js.name, js.position, v)
    except ValueError as exc:
        raise RequestError(Codes.INVALID_ROBOT_STATE, f'{what}: {exc}') from None


def joint_state(robot, q):
    """Return a JointState with the robot's joint names and positions q."""
    js = JointState()
    js.name = list(robot.joint_names)
    js.position = [float(v) for v in q]
    return js


# -- ComputeFK -----------------------------------------------------------------------------
def reference_frame(state, T_all, ref, tree_links=None):
    """T_base_ref of the frame ``ref`` (empty: the base) at the frames T_all.

    RequestError FRAME_TRANSFORM_FAILURE for an unknown frame.
    """
    ref = ref or state.layout.base
    return frame_in_base(state, T_all, frame_index(state, ref, Codes.FRAME_TRANSFORM_FAILURE),
                         tree_links)


def _frames(state, q, values):
    """Return (the chain's frames T_all at q, the tree's links at ``values`` or None)."""
    tree_links = TreeLinks(state, values) if state.layout.tree is not None and \
        values is not None else None
    return forward_kinematics(state.robot, q), tree_links


def jacobian_in(state, q, ref, values=None):
    """Return J(q) (6, n) of the end frame's origin in the axes of frame ``ref``."""
    T_all, tree_links = _frames(state, q, values)
    R = reference_frame(state, T_all, ref, tree_links)[:3, :3]
    J = jacobian(state.robot, q)
    return np.concatenate([R.T @ J[:3], R.T @ J[3:]])


def fk_poses(state, q, ref, names, stamp, values=None):
    """Return PoseStamped of the frames ``names`` (empty: all) in frame ``ref`` for q.

    ``ref`` empty: the base. RequestError FRAME_TRANSFORM_FAILURE for an unknown ``ref``,
    INVALID_LINK_NAME for an unknown name; frame names with or without the prefix. A URDF
    tree's links off the chain take their joints from ``values`` (:func:`tree_values`).
    """
    T_all, tree_links = _frames(state, q, values)
    ref = ref or state.layout.base
    T_ref_inv = invert_transform(reference_frame(state, T_all, ref, tree_links), check=False)
    prefix = state.layout.prefix
    out = []
    for name in names or state.layout.poses:
        T = T_ref_inv @ frame_in_base(state, T_all, frame_index(state, name), tree_links)
        p = PoseStamped()
        p.header.stamp = stamp
        p.header.frame_id = ref if ref.startswith(prefix) else prefix + ref
        p.pose = pose_from_matrix(T)
        out.append((name, p))
    return out


def compute_fk(state, latest, request, response, stamp, latest_values=None):
    """Fill a ComputeFK response: poses of fk_link_names in header.frame_id.

    ``latest_values``: every merged value (a URDF tree's joints off the chain too), for the
    tree's links.
    """
    require_chain(state)
    q = joint_vector(state, request.robot_state, 'robot_state', latest)
    values = tree_values(state, request.robot_state, q, latest_values)
    for name, p in fk_poses(state, q, request.header.frame_id, list(request.fk_link_names),
                            stamp, values):
        response.pose_stamped.append(p)
        response.fk_link_names.append(name)
    if request.jacobian:
        response.jacobian = jacobian_in(state, q, request.header.frame_id, values).ravel().tolist()
        response.jacobian_joint_names = list(state.robot.joint_names)
    response.error_code.val = Codes.SUCCESS
    return response


# -- SolveIK -------------------------------------------------------------------------------
@dataclass(frozen=True)
class IKProblem:
    """A checked IK request: the arguments of :func:`dh_kinematics.ik.solve_ik`."""

    robot: object
    T_0_target: np.ndarray
    seed: np.ndarray
    timeout: float
    position_tolerance: float
    orientation_tolerance: float
    position_only: bool
    prefer: Prefer
    collision: object = None        # a CollisionScene (avoid_collisions), or None
    rest: object = None             # its values vector for the joints off the chain
    all_free: bool = False          # every collision-free solution (SolveIK all_solutions)

    def kwargs(self):
        """Keyword arguments of solve_ik (all but robot and target)."""
        kw = dict(seed=self.seed, timeout=self.timeout,
                  position_tolerance=self.position_tolerance,
                  orientation_tolerance=self.orientation_tolerance,
                  position_only=self.position_only, prefer=self.prefer)
        if self.collision is not None:
            kw.update(collision=self.collision, rest=self.rest, all_free=self.all_free)
        return kw


def ik_timeout(config, duration, field='timeout'):
    """Seconds of a request's Duration (0: the default); RequestError beyond the limits."""
    timeout = seconds_from_duration(duration)
    if duration.sec < 0 or not math.isfinite(timeout):
        raise RequestError(Codes.INVALID_REQUEST, f'{field} is negative ({timeout} s)')
    timeout = timeout or config.default_ik_timeout
    if timeout > config.max_ik_timeout:
        raise RequestError(Codes.INVALID_REQUEST,
                           f'{field} {timeout:g} s exceeds max_ik_timeout '
                           f'{config.max_ik_timeout:g} s (a parameter of the node)')
    return timeout


def ik_tolerances(config, position, orientation):
    """Return the request's tolerances (0: the defaults); RequestError for negative or NaN."""
    tols = []
    for field, v, default in (('position_tolerance', position,
                               config.default_position_tolerance),
                              ('orientation_tolerance', orientation,
                               config.default_orientation_tolerance)):
        if not math.isfinite(v) or v < 0:
            raise RequestError(Codes.INVALID_REQUEST,
                               f'{field} must be >= 0 (0 = default), got {v}')
        tols.append(v or default)
    return tols


def ik_seed(state, js, latest):
    """Return the seed of a request: its joint state, else the latest one, else the middle."""
    try:
        return joint_vector(state, js, 'seed', latest)
    except RequestError:
        if js.name or js.position:
            raise
        return state.robot.q_middle          # nothing received yet


def ik_target(state, pose_stamped, seed, field='target', js=None, latest_values=None):
    """T_0_target of a PoseStamped in any known frame; RequestError names a bad field.

    A URDF tree's link off the chain takes its joints from the JointState ``js`` of the
    request, else from ``latest_values`` (:func:`tree_values`).
    """
    try:
        T_f_target = matrix_from_pose(pose_stamped.pose, f'{field}.pose')
    except ValueError as exc:
        raise RequestError(Codes.INVALID_REQUEST, str(exc)) from None
    frame = pose_stamped.header.frame_id or state.layout.base
    idx = frame_index(state, frame, Codes.FRAME_TRANSFORM_FAILURE)
    # a frame that moves (frame i of the arm) is taken at the seed, as MoveIt does; a URDF
    # tree's link off the chain at the request's or the latest joint state
    tree_links = None
    if isinstance(idx, tuple):
        tree_links = TreeLinks(state, tree_values(state, js if js is not None else JointState(),
                                                  seed, latest_values))
    return frame_in_base(state, forward_kinematics(state.robot, seed), idx, tree_links) @ \
        T_f_target


def check_end_link(state, name, field='ik_link_name'):
    """Raise RequestError unless ``name`` is empty or the end frame (all IK solves for)."""
    robot = state.robot
    if name and frame_index(state, name) != len(robot.frame_names) - 1:
        raise RequestError(Codes.INVALID_LINK_NAME,
                           f'{field} {name!r}: only the end frame {state.layout.poses[-1]!r} '
                           'can be solved for')


def ik_problem(state, config, latest, request, latest_values=None):
    """Check a SolveIK request; return its :class:`IKProblem` or raise RequestError.

    ``latest_values``: every merged value, for a target in a URDF tree's link off the chain.
    """
    require_chain(state)
    check_end_link(state, request.ik_link_name)
    seed = ik_seed(state, request.seed, latest)
    T_0_target = ik_target(state, request.target, seed, 'target', request.seed, latest_values)
    timeout = ik_timeout(config, request.timeout)
    tol_p, tol_o = ik_tolerances(config, request.position_tolerance,
                                 request.orientation_tolerance)
    if request.prefer not in (0, 1, 2):
        raise RequestError(Codes.INVALID_REQUEST,
                           f'prefer must be 0, 1 or 2, got {request.prefer}')
    return IKProblem(state.robot, T_0_target, seed, timeout, tol_p, tol_o,
                     bool(request.position_only), Prefer(request.prefer))


def solve_ik_response(response, robot, result, all_solutions):
    """Fill a SolveIK response from an IKResult; return the response."""
    response.error_code.val = STATUS_CODES[result.status]
    response.message = result.message
    response.solver = result.solver
    response.position_error = float(result.position_error)
    response.orientation_error = float(result.orientation_error)
    response.solution = joint_state(robot, result.q)
    if all_solutions:
        response.solutions = [joint_state(robot, s) for s in result.solutions]
        response.within_limits = [bool(b) for b in result.within_limits]
    return response
