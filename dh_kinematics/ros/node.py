"""The dh_kinematics node: joint states in, every DH frame out as /tf and poses; IK and FK.

A thin layer: it converts messages and calls the core (``robot_yaml``, ``joint_state``,
``kinematics``, ``ik``, ``urdf``). The parameter/topic/service contract is in the README.
"""

import copy
from dataclasses import dataclass, replace
import faulthandler
import gc
import math
import sys
import threading
import traceback
from typing import Optional

from builtin_interfaces.msg import Time
from dh_kinematics_interfaces.msg import KinematicsErrorCode
from dh_kinematics_interfaces.srv import ComputeFK, SolveIK
from geometry_msgs.msg import PoseArray, PoseStamped
import numpy as np
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from .conversions import (matrix_from_pose, pose_from_matrix, seconds_from_duration,
                          seconds_from_time, set_pose_fields, set_transform_fields,
                          transform_stamped)
from .ik_worker import IK_WORKERS, IKWorker, ShuttingDown, warm_up_timed_out
from .serialized import SerializedTemplate, StreamTemplates
from .stop_signals import ignore_stop_signals
from .stream import StreamLoop
from ..ik import IKStatus, Prefer
from ..joint_state import JointStateMerger
from ..kinematics import forward_kinematics, link_transforms, warm_up
from ..robot import RobotModelError
from ..robot_yaml import DEFAULT_ROBOT, load_robot
from ..transforms.homogeneous import invert_transform
from ..urdf import joint_link_name, robot_to_urdf

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST)
# Sensor-data QoS (best effort, volatile) as robot_state_publisher, with a deeper queue than
# the profile's 5: a 1 kHz stream survives a 1 s stall, and a publisher's catch-up burst of up
# to 1000 (the soak's, 212-366 back to back, overflowed a depth of 200; docs/reliability.md).
JOINT_STATE_QOS = QoSProfile(depth=1000, reliability=qos_profile_sensor_data.reliability,
                             durability=qos_profile_sensor_data.durability,
                             history=HistoryPolicy.KEEP_LAST)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)

STATUS_CODES = {
    IKStatus.SUCCESS: KinematicsErrorCode.SUCCESS,
    IKStatus.NO_SOLUTION: KinematicsErrorCode.NO_IK_SOLUTION,
    IKStatus.TIMED_OUT: KinematicsErrorCode.TIMED_OUT,
    IKStatus.JOINT_LIMITS: KinematicsErrorCode.JOINT_LIMITS_VIOLATED,
    IKStatus.INVALID_REQUEST: KinematicsErrorCode.INVALID_REQUEST,
}


class RequestError(Exception):
    """A service request that cannot be served: an error code and a message."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


@dataclass
class RobotState:
    """Everything derived from one robot configuration; swapped whole on a parameter change."""

    robot: object
    merger: JointStateMerger
    prefix: str
    tf_names: tuple          # prefixed frame names: base, frame 1..n, tool
    world: Optional[str]     # prefixed world frame, if the robot has a base transform
    motion_names: tuple      # prefixed URDF motion links (standard DH), else ()
    F_inv: np.ndarray        # (n, 4, 4): (Trans_x,a Rot_x,alpha)^-1 per joint (standard DH)
    urdf: str
    # Messages built once per robot and refilled for every output (frame ids never change).
    tf_out: list = None      # per joint: [T_{i-1}^i] or [T_{i-1}^i, motion link] TransformStamped
    poses_out: PoseArray = None
    # The same three outputs pre-serialized (see .serialized); None: publish messages.
    raw: Optional[StreamTemplates] = None


def parse_remap(entries):
    """Parse ``['incoming:model', ...]`` into a dict; ValueError names a bad entry."""
    out = {}
    for e in entries or []:
        src, sep, dst = e.partition(':')
        if not sep or not src or not dst:
            raise ValueError(f"joint_name_remap entry {e!r} is not 'incoming_name:model_name'")
        out[src] = dst
    return out


def build_state(robot_config, prefix, tool_frame, remap):
    """Load and check a robot with the given options; RobotModelError / ValueError if bad."""
    robot = load_robot(robot_config)
    if tool_frame:
        if robot.T_n_tool is None:
            raise ValueError(f'tool_frame {tool_frame!r}: robot {robot.name} has no tool '
                             'transform to name (add robot.tool to its YAML file)')
        robot = replace(robot, tool_frame=tool_frame)
    merger = JointStateMerger(robot, parse_remap(remap))
    names = tuple(prefix + n for n in robot.frame_names)
    F_inv = np.zeros((robot.n, 4, 4))
    motion = ()
    if not robot.modified:
        motion = tuple(prefix + joint_link_name(robot, i) for i in range(1, robot.n + 1))
        for i, j in enumerate(robot.joints):
            ca, sa = math.cos(j.alpha), math.sin(j.alpha)
            F = np.array([[1, 0, 0, j.a], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1.0]])
            F_inv[i] = invert_transform(F, check=False)
    world = prefix + robot.world_frame if robot.T_world_base is not None else None
    # load every kernel now: one first used while serving would stall /tf while it loads (or,
    # with a cold numba cache, compiles for seconds)
    warm_up(robot)
    warm_up_timed_out(robot)   # the node's own IK answers (IK itself runs in the workers)
    matrix_from_pose(pose_from_matrix(invert_transform(np.eye(4), check=False)))  # services
    tf_out = []
    for i in range(robot.n):
        per_joint = [transform_stamped(np.eye(4), names[i], names[i + 1], None)]
        if motion:
            per_joint.append(transform_stamped(np.eye(4), names[i], motion[i], None))
        tf_out.append(per_joint)
    poses_out = PoseArray(poses=[pose_from_matrix(np.eye(4)) for _ in names[1:]])
    poses_out.header.frame_id = names[0]
    state = RobotState(robot, merger, prefix, names, world, motion, F_inv, robot_to_urdf(robot),
                       tf_out, poses_out)
    _add_templates(state)
    return state


def _fill_transforms(msg, values, stamps):
    for t, v, (sec, nsec) in zip(msg.transforms, values.tolist(), stamps):
        t.header.stamp = Time(sec=sec, nanosec=nsec)
        tr, r = t.transform.translation, t.transform.rotation
        tr.x, tr.y, tr.z, r.x, r.y, r.z, r.w = v


def _fill_poses(msg, values, stamps):
    msg.header.stamp = Time(sec=stamps[0][0], nanosec=stamps[0][1])
    for pose, v in zip(msg.poses if hasattr(msg, 'poses') else [msg.pose], values.tolist()):
        pos, o = pose.position, pose.orientation
        pos.x, pos.y, pos.z, o.x, o.y, o.z, o.w = v


def _tf_transforms(state, q):
    """Return the /tf transforms in tf_out order: A_i and (standard DH) its URDF link."""
    A = link_transforms(state.robot, q)
    if state.motion_names:
        A = np.stack([A, A @ state.F_inv], axis=1).reshape(-1, 4, 4)
    return A


def _add_templates(state):
    """Pre-serialize /tf, ~/poses and ~/end_effector_pose; left None where that fails."""
    tfs = [copy.deepcopy(m) for per_joint in state.tf_out for m in per_joint]
    ee = PoseStamped()
    ee.header.frame_id = state.poses_out.header.frame_id
    try:
        state.raw = StreamTemplates(
            state.robot, state.F_inv, bool(state.motion_names),
            SerializedTemplate(TFMessage(transforms=tfs), _fill_transforms, len(tfs), len(tfs)),
            SerializedTemplate(copy.deepcopy(state.poses_out), _fill_poses,
                               len(state.poses_out.poses), 1),
            SerializedTemplate(ee, _fill_poses, 1, 1))
    except ValueError:
        state.raw = None
        return
    # compile (first run) or load the output kernel now: on the first message it stalled the
    # stream for 1.6 s and lost 1,433 joint states (soak with a cold numba cache)
    state.raw.serialize(np.clip(np.zeros(state.robot.n), state.robot.lower, state.robot.upper),
                        (0, 0))


def _descriptor(description, read_only=False, lo=None, hi=None, ptype=None):
    d = ParameterDescriptor(description=description, read_only=read_only)
    if ptype is not None:
        d.type = ptype
    if isinstance(lo, int):
        d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
    elif lo is not None:
        d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    return d


class StreamNode(Node):
    """The node that carries the joint_states subscription and the streamed outputs.

    It has no parameter or type-description services; its one subscription is served by a
    :class:`~.stream.StreamLoop` thread, not by an executor. Topic names come resolved from
    the owner; global ROS arguments (remaps) are not applied twice.
    """

    def __init__(self, owner):
        super().__init__(owner.get_name() + '_stream', namespace=owner.get_namespace(),
                         context=owner.context, start_parameter_services=False,
                         use_global_arguments=False, enable_rosout=False,
                         parameter_overrides=[Parameter('start_type_description_service',
                                                        value=False)])


class DhKinematicsNode(Node):
    """Publishes every DH frame of one robot from joint states; serves IK and FK."""

    def __init__(self, **kwargs):
        super().__init__('dh_kinematics', **kwargs)
        P = ParameterType
        self.declare_parameter('robot_config', DEFAULT_ROBOT, _descriptor(
            'Robot YAML file path, or the name of a shipped robot (config/<name>.yaml). A '
            'change at run time is validated first; a bad robot is rejected and the old kept.'))
        self.declare_parameter('frame_prefix', '', _descriptor(
            'Prefix for every published frame name (e.g. "left/"), as robot_state_publisher.'))
        self.declare_parameter('publish_tf', True, _descriptor(
            'Publish /tf and /tf_static (poses and robot_description are always published).'))
        self.declare_parameter('publish_frequency', 0.0, _descriptor(
            'Largest output rate in Hz; 0 publishes on every joint state message.', lo=0.0,
            hi=10000.0))
        self.declare_parameter('ignore_timestamp', False, _descriptor(
            'Stamp outputs with the node clock instead of the JointState stamp, and accept '
            'stamps that go backwards.'))
        self.declare_parameter('joint_name_remap', Parameter.Type.STRING_ARRAY, _descriptor(
            "Incoming joint names mapped to the model's, as 'incoming:model' entries.",
            ptype=P.PARAMETER_STRING_ARRAY))
        self.declare_parameter('tool_frame', '', _descriptor(
            "Name of the tool frame, overriding the robot file's tool_frame."))
        self.declare_parameter('default_ik_timeout', 0.05, _descriptor(
            'IK time budget in seconds when a request gives none.', lo=1e-6, hi=3600.0))
        self.declare_parameter('default_position_tolerance', 1e-6, _descriptor(
            'IK position tolerance in metres when a request gives none.', lo=1e-12, hi=1.0))
        self.declare_parameter('default_orientation_tolerance', 1e-6, _descriptor(
            'IK orientation tolerance in radians when a request gives none.', lo=1e-12, hi=3.2))
        self.declare_parameter('stream_priority', 0, _descriptor(
            'SCHED_FIFO priority (1-99) of the joint_states -> /tf thread and the '
            "middleware's receive threads, like the thread_priority of ros2_control (needs "
            'CAP_SYS_NICE or an rtprio limit); 0: normal scheduling.',
            read_only=True, lo=0, hi=99))

        self._lock = threading.Lock()
        self._state = build_state(*self._state_params())
        self._ik_worker = IKWorker()
        # read on every message: kept in attributes, updated by _on_set_parameters
        self._publish_tf = self.get_parameter('publish_tf').value
        self._ignore_timestamp = self.get_parameter('ignore_timestamp').value
        self._warned_zero_stamp = False
        self._warned_unknown = set()
        self._pending = None  # stamp of data not yet published (publish_frequency > 0)
        #: joint_states messages taken, outputs published; joint_states messages dropped
        #: before the node took them (publication sequence gaps of a single publisher), and
        #: those the middleware itself reports lost. Logged at shutdown.
        self.counts = {'joint_states': 0, 'outputs': 0, 'dropped': 0, 'lost': 0}

        # reentrant: concurrent IK requests run side by side in the worker processes instead
        # of queueing behind a long one (each request's timeout is then its own)
        self._cb_ik = ReentrantCallbackGroup()
        self._cb_fk = MutuallyExclusiveCallbackGroup()
        # The joint-state -> /tf path runs on its own node and thread (StreamNode, StreamLoop):
        # rclpy's MultiThreadedExecutor costs ~1 ms per callback, which alone would cap the
        # output below 1 kHz. Names are resolved here, so remaps apply.
        self.io = StreamNode(self)
        self._pub_tf = self.io.create_publisher(TFMessage, '/tf', TF_QOS)
        self._pub_static = self.create_publisher(TFMessage, '/tf_static', LATCHED)
        self._pub_poses = self.io.create_publisher(PoseArray, self.resolve_topic_name('~/poses'),
                                                   10)
        self._pub_ee = self.io.create_publisher(
            PoseStamped, self.resolve_topic_name('~/end_effector_pose'), 10)
        self._pub_description = self.create_publisher(String, 'robot_description', LATCHED)
        sub = self.io.create_subscription(
            JointState, self.resolve_topic_name('joint_states'), self._on_joint_state,
            JOINT_STATE_QOS,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self._on_joint_states_lost))
        self.stream = StreamLoop(self.io, sub, self._on_joint_state, self._on_timer,
                                 priority=self.get_parameter('stream_priority').value,
                                 on_dropped=self._on_joint_states_dropped)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._set_rate(self.get_parameter('publish_frequency').value)
        self._publish_fixed(self._state)
        r = self._state.robot
        self.get_logger().info(f'robot {r.name} ({r.n} joints, {r.convention} DH) from '
                               f'{r.source}; frames {", ".join(self._state.tf_names)}')
        # last: a client that sees the services finds the node fully constructed
        self.create_service(SolveIK, '~/solve_ik', self._on_solve_ik, callback_group=self._cb_ik)
        self.create_service(ComputeFK, '~/compute_fk', self._on_compute_fk,
                            callback_group=self._cb_fk)

    # -- parameters ------------------------------------------------------------------------
    def _param(self, name, overrides=None):
        if overrides and name in overrides:
            return overrides[name]
        try:
            return self.get_parameter(name).value
        except ParameterUninitializedException:  # a STRING_ARRAY declared without a default
            return None

    def _state_params(self, overrides=None):
        return (self._param('robot_config', overrides), self._param('frame_prefix', overrides),
                self._param('tool_frame', overrides),
                self._param('joint_name_remap', overrides) or [])

    def _on_set_parameters(self, params):
        changes = {p.name: p.value for p in params}
        if {'robot_config', 'frame_prefix', 'tool_frame', 'joint_name_remap'} & set(changes):
            try:
                state = build_state(*self._state_params(changes))
            except (RobotModelError, ValueError) as exc:
                self.get_logger().error(f'parameter change rejected, robot kept: {exc}')
                return SetParametersResult(successful=False, reason=str(exc))
            with self._lock:
                self._state = state
            self._publish_fixed(state)
            self.get_logger().info(f'robot now {state.robot.name} from {state.robot.source}')
        if 'publish_frequency' in changes:
            self._set_rate(changes['publish_frequency'])
        self._publish_tf = changes.get('publish_tf', self._publish_tf)
        self._ignore_timestamp = changes.get('ignore_timestamp', self._ignore_timestamp)
        return SetParametersResult(successful=True)

    def _set_rate(self, hz):
        self.stream.set_period(1.0 / hz if hz > 0 else 0.0)

    # -- publishing ------------------------------------------------------------------------
    def _publish_fixed(self, state):
        """Publish robot_description and all fixed frames in one /tf_static message."""
        self._pub_description.publish(String(data=state.urdf))
        if not self.get_parameter('publish_tf').value:  # not cached yet during __init__
            return
        r, stamp = state.robot, self.get_clock().now().to_msg()
        static = []
        if r.T_world_base is not None:
            static.append(transform_stamped(r.T_world_base, state.world, state.tf_names[0],
                                            stamp))
        if r.T_n_tool is not None:
            static.append(transform_stamped(r.T_n_tool, state.tf_names[r.n],
                                            state.tf_names[r.n + 1], stamp))
        if static:
            self._pub_static.publish(TFMessage(transforms=static))

    def _publish(self, state, stamp):
        robot, merger = state.robot, state.merger
        known = np.isfinite(merger.q)
        self.counts['outputs'] += 1
        if known.all() and state.raw is not None:
            tf, poses, ee = state.raw.serialize(merger.q, (stamp.sec, stamp.nanosec))
            if self._publish_tf:
                self._pub_tf.publish(tf)
            self._pub_poses.publish(poses)
            self._pub_ee.publish(ee)
            return
        q = np.where(known, merger.q, 0.0)
        if self._publish_tf:
            A = _tf_transforms(state, q)
            per = 2 if state.motion_names else 1
            idx = np.flatnonzero(np.repeat(known, per))
            msgs = [m for i in np.flatnonzero(known) for m in state.tf_out[i]]
            set_transform_fields(msgs, A[idx], stamp)
            self._pub_tf.publish(TFMessage(transforms=msgs))
        if not known.all():
            self.get_logger().warning(f'waiting for joint(s) {", ".join(merger.missing)} '
                                      'before publishing poses', throttle_duration_sec=5.0)
            return
        poses = state.poses_out
        set_pose_fields(poses.poses, forward_kinematics(robot, q)[1:])
        poses.header.stamp = stamp
        self._pub_poses.publish(poses)
        self._pub_ee.publish(PoseStamped(header=poses.header, pose=poses.poses[-1]))

    def _on_timer(self):
        try:
            with self._lock:
                state, stamp, self._pending = self._state, self._pending, None
            if stamp is not None:
                self._publish(state, stamp)
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            self._stream_error('publishing failed', exc)

    def _on_joint_state(self, msg):
        self.counts['joint_states'] += 1
        try:
            self._handle_joint_state(msg)
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            self._stream_error('joint state not processed', exc)

    def _stream_error(self, what, exc):
        # after Ctrl-C the publishers are invalid before the stream thread stops: not an error
        if self.context.ok():
            self.get_logger().error(f'{what}: {exc!r}', throttle_duration_sec=5.0)

    def _on_joint_states_lost(self, info):
        # best-effort input the transport dropped (a starved receive thread, a full queue);
        # the same messages show up as a sequence gap (_on_joint_states_dropped) when taken
        self.counts['lost'] = info.total_count
        self.get_logger().warning(
            f'joint_states: the middleware lost {info.total_count_change} '
            f'({info.total_count} in total); the machine may be overloaded',
            throttle_duration_sec=5.0)

    def _on_joint_states_dropped(self, n):
        c = self.counts
        c['dropped'] += n
        self.get_logger().warning(
            f'joint_states: {n} messages dropped before the node took them ({c["dropped"]} in '
            'total), no output for them; the machine may be overloaded, or the publisher '
            'bursts beyond the history depth', throttle_duration_sec=5.0)

    def _handle_joint_state(self, msg):
        log = self.get_logger()
        stamp = msg.header.stamp
        if self._ignore_timestamp:
            stamp = self.get_clock().now().to_msg()
        elif stamp.sec == 0 and stamp.nanosec == 0:
            stamp = self.get_clock().now().to_msg()
            if not self._warned_zero_stamp:
                self._warned_zero_stamp = True
                log.warning('JointState with a zero stamp: stamping with the node clock '
                            '(set ignore_timestamp to silence this)')
        with self._lock:
            state = self._state
            res = state.merger.update(msg.name, msg.position, seconds_from_time(stamp))
            if res.accepted and self.stream.period > 0:
                self._pending = stamp
        for n in res.unknown:
            if n not in self._warned_unknown:
                self._warned_unknown.add(n)
                log.warning(f'ignoring joint {n!r}: robot {state.robot.name} has no such joint')
        if not res.accepted:
            log.warning(f'JointState rejected: {res.reason}', throttle_duration_sec=2.0)
            return
        if res.clock_reset:
            log.warning('JointState stamp jumped back: treating it as a clock reset')
        if res.out_of_limits:
            log.warning(f'joint position(s) outside the limits (published as received): '
                        f'{", ".join(res.out_of_limits)}', throttle_duration_sec=5.0)
        if self.stream.period == 0:
            self._publish(state, stamp)

    # -- services --------------------------------------------------------------------------
    def _frame_index(self, state, name, code=KinematicsErrorCode.INVALID_LINK_NAME):
        """Index into frame_names of a frame given with or without the prefix; -1 = world."""
        bare = name[len(state.prefix):] if state.prefix and name.startswith(state.prefix) \
            else name
        if state.robot.T_world_base is not None and bare == state.robot.world_frame:
            return -1
        try:
            return state.robot.frame_names.index(bare)
        except ValueError:
            known = list(state.tf_names) + ([state.world] if state.world else [])
            raise RequestError(code, f'unknown frame {name!r} (known: {", ".join(known)})') \
                from None

    def _frame_in_base(self, state, T_all, index):
        if index == -1:
            return invert_transform(state.robot.T_world_base, check=False)
        return T_all[index]

    def _joint_vector(self, state, js, what):
        with self._lock:
            latest = state.merger.q.copy()
        if not js.name and not js.position:
            if not np.isfinite(latest).all():
                raise RequestError(KinematicsErrorCode.INVALID_ROBOT_STATE,
                                   f'{what} is empty and no complete joint state has been '
                                   f'received yet (missing: {", ".join(state.merger.missing)})')
            return latest
        try:
            return state.merger.joint_vector(js.name, js.position)
        except ValueError as exc:
            raise RequestError(KinematicsErrorCode.INVALID_ROBOT_STATE, f'{what}: {exc}') \
                from None

    def _serve(self, fn, request, response):
        try:
            fn(request, response)
        except RequestError as exc:
            response.error_code.val = exc.code
            response.message = str(exc)
            self.get_logger().warning(f'request refused: {exc}', throttle_duration_sec=1.0)
        except ShuttingDown as exc:
            response.error_code.val = KinematicsErrorCode.FAILURE
            response.message = str(exc)
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            response.error_code.val = KinematicsErrorCode.FAILURE
            response.message = f'internal error: {exc!r}'
            self.get_logger().error(response.message)
        return response

    def _on_compute_fk(self, request, response):
        return self._serve(self._compute_fk, request, response)

    def _compute_fk(self, request, response):
        state = self._state
        q = self._joint_vector(state, request.robot_state, 'robot_state')
        T_all = forward_kinematics(state.robot, q)
        ref = request.header.frame_id or state.tf_names[0]
        T_ref = self._frame_in_base(state, T_all, self._frame_index(
            state, ref, KinematicsErrorCode.FRAME_TRANSFORM_FAILURE))
        T_ref_inv = invert_transform(T_ref, check=False)
        names = list(request.fk_link_names) or list(state.tf_names[1:])
        stamp = self.get_clock().now().to_msg()
        for name in names:
            T = T_ref_inv @ self._frame_in_base(state, T_all, self._frame_index(state, name))
            p = PoseStamped()
            p.header.stamp = stamp
            p.header.frame_id = ref if ref.startswith(state.prefix) else state.prefix + ref
            p.pose = pose_from_matrix(T)
            response.pose_stamped.append(p)
            response.fk_link_names.append(name)
        response.error_code.val = KinematicsErrorCode.SUCCESS

    def _on_solve_ik(self, request, response):
        return self._serve(self._solve_ik, request, response)

    def _solve_ik(self, request, response):
        state = self._state
        robot = state.robot
        bad = KinematicsErrorCode.INVALID_REQUEST
        if request.ik_link_name and self._frame_index(state, request.ik_link_name) != \
                len(robot.frame_names) - 1:
            raise RequestError(KinematicsErrorCode.INVALID_LINK_NAME,
                               f'ik_link_name {request.ik_link_name!r}: only the end frame '
                               f'{state.tf_names[-1]!r} can be solved for')
        try:
            seed = self._joint_vector(state, request.seed, 'seed')
        except RequestError:
            if request.seed.name or request.seed.position:
                raise
            seed = (robot.lower + robot.upper) / 2  # nothing received yet
        try:
            T_f_target = matrix_from_pose(request.target.pose, 'target.pose')
        except ValueError as exc:
            raise RequestError(bad, str(exc)) from None
        frame = request.target.header.frame_id or state.tf_names[0]
        idx = self._frame_index(state, frame, KinematicsErrorCode.FRAME_TRANSFORM_FAILURE)
        T_0_target = self._frame_in_base(state, forward_kinematics(robot, seed), idx) @ T_f_target
        timeout = seconds_from_duration(request.timeout)
        if request.timeout.sec < 0 or not math.isfinite(timeout):
            raise RequestError(bad, f'timeout is negative ({timeout} s)')
        timeout = timeout or self.get_parameter('default_ik_timeout').value
        tols = []
        for field, default in (('position_tolerance', 'default_position_tolerance'),
                               ('orientation_tolerance', 'default_orientation_tolerance')):
            v = getattr(request, field)
            if not math.isfinite(v) or v < 0:
                raise RequestError(bad, f'{field} must be >= 0 (0 = default), got {v}')
            tols.append(v or self.get_parameter(default).value)
        if request.prefer not in (0, 1, 2):
            raise RequestError(bad, f'prefer must be 0, 1 or 2, got {request.prefer}')
        res = self._ik_worker.solve(robot, T_0_target, seed=seed, timeout=timeout,
                                    position_tolerance=tols[0], orientation_tolerance=tols[1],
                                    position_only=request.position_only,
                                    prefer=Prefer(request.prefer))
        response.error_code.val = STATUS_CODES[res.status]
        response.message = res.message
        response.solver = res.solver
        response.position_error = float(res.position_error)
        response.orientation_error = float(res.orientation_error)
        response.solution = self._joint_state(robot, res.q)
        if request.all_solutions:
            response.solutions = [self._joint_state(robot, s) for s in res.solutions]
            response.within_limits = [bool(b) for b in res.within_limits]

    @staticmethod
    def _joint_state(robot, q):
        js = JointState()
        js.name = list(robot.joint_names)
        js.position = [float(v) for v in q]
        return js


def main(args=None):
    """Run the node until SIGINT / SIGTERM; exit status 1 with one fatal line on a bad robot."""
    faulthandler.enable()  # a crash prints every thread's Python stack
    rclpy.init(args=args)
    # The stream thread must get the GIL within ~0.1 ms when a service thread runs Python
    # (the default switch interval is 5 ms, which would show up in the /tf latency).
    sys.setswitchinterval(1e-4)
    executor = MultiThreadedExecutor(num_threads=2 + IK_WORKERS)
    try:
        node = DhKinematicsNode()
    except (RobotModelError, ValueError) as exc:
        rclpy.logging.get_logger('dh_kinematics').fatal(f'cannot start: {exc}')
        rclpy.try_shutdown()
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):   # Ctrl-C while starting
        rclpy.try_shutdown()
        return 0
    try:
        executor.add_node(node)
        # Everything loaded so far (rclpy, numba, numpy: ~1.4e5 objects) is permanent:
        # without this a full collection walks it all, a 38 ms pause (measured) in /tf.
        gc.collect()
        gc.freeze()
        node.stream.start()
        spin(executor, node.get_logger())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # A second Ctrl-C (or SIGTERM after SIGINT) can still land in the few bytecodes before
        # ignore_stop_signals takes over: every step is idempotent, so cleanup starts again.
        while True:
            try:
                _shutdown(node, executor)
                break
            except KeyboardInterrupt:
                continue
    return 0


def spin(executor, logger):
    """Spin until shutdown; an exception escaping a callback is logged and spinning goes on.

    rclpy's executors re-raise a callback's exception from ``spin``: a failed ``send_response``
    to a vanished client, say, would otherwise end the node. An exception once the context is
    shut down ends spinning quietly: the shutdown raced the executor.
    """
    while executor.context.ok():
        try:
            executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except Exception:  # noqa: B902 -- the node keeps serving
            if not executor.context.ok():
                return   # raised by the shutdown itself (a signal racing the executor's wait)
            logger.error(f'callback failed, still serving:\n{traceback.format_exc()}',
                         throttle_duration_sec=1.0)


def _shutdown(node, executor):
    ignore_stop_signals()
    # Stop the publishing thread first, then the services; destroy the nodes only once no
    # executor can touch them (destroying entities under a waiting executor can crash).
    node._ik_worker.shutdown()
    stream_stopped = node.stream.shutdown(timeout=10)
    # the stream node's logger: no rosout, whose publisher Ctrl-C has already invalidated
    c = node.counts
    node.io.get_logger().info(
        f'{c["joint_states"]} joint_states messages taken, {c["outputs"]} outputs published, '
        f'{c["dropped"]} dropped before taken ({c["lost"]} reported lost by the middleware); '
        f'largest backlog {node.stream.max_backlog} (history depth {JOINT_STATE_QOS.depth})')
    executor.shutdown(timeout_sec=10)
    if stream_stopped:
        node.io.destroy_node()  # destroy_node is idempotent
        node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
