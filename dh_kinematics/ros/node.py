"""The dh_kinematics node: a contract over the core, wired from small single-purpose parts.

* :mod:`.params`: the parameter table -> a frozen Config; :meth:`DhKinematicsNode.apply`
  is the one place where a change takes effect;
* :mod:`.robot_state`: robot, joint-state merger, output layout and writer, URDF;
* :mod:`.stream`: joint_states -> newest merged state -> /tf and poses, on its own thread;
* :mod:`.services`, :mod:`.moveit_services`: request -> core -> response, plain functions
  (our SolveIK / ComputeFK, and MoveIt's GetPositionIK / GetPositionFK);
* :mod:`.ik_pool`: numerical IK in worker processes; closed forms answer in the node;
* :mod:`.main`: process set-up, spin, shutdown.

The parameter / topic / service contract is in the README.
"""

from dataclasses import replace

from dh_kinematics_interfaces.msg import KinematicsErrorCode
from dh_kinematics_interfaces.srv import ComputeFK, SolveIK
from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
from moveit_msgs.msg import CollisionObject, RobotState
from moveit_msgs.srv import GetCartesianPath, GetPositionFK, GetPositionIK
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from . import cartesian_path, moveit_services, params, services
from .conversions import transform_stamped
from .ik_pool import IKPool, ShuttingDown, warm_up_timed_out, WorkerDied
from .qos import overridden_qos
from .rclpy_adapter import check_contract
from .robot_state import build_state, waiting_state
from .scene import MessageReader, SceneKeeper
from .services import RequestError
from .stream import NativeStream, POLL_PERIOD
from ..collision import CollisionModelError
from ..ik import solve_closed_form
from ..ik.avoid import filtered
from ..robot import RobotModelError

_NO_ROBOT_STATE = RobotState()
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
# as MoveIt's planning scene monitor subscribes to collision_object
COLLISION_OBJECT_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                                  durability=DurabilityPolicy.VOLATILE,
                                  history=HistoryPolicy.KEEP_LAST)


class StreamNode(Node):
    """The node that carries the joint_states subscription and the streamed outputs.

    It has no parameter or type-description services; its one subscription is served by the
    compiled :class:`~.stream.NativeStream` thread, not by an executor. Topic names come
    resolved from the owner; global ROS arguments (remaps) are not applied twice.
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
        check_contract()
        log = self.get_logger()
        self.config = params.declare(self)
        self._description_text = ''            # the last robot_description topic message
        self._state = self._build(self.config)
        warm_up_timed_out(self._state.robot)   # the node's own TIMED_OUT answers
        self.scene = SceneKeeper(log)
        joint_states = self.resolve_topic_name('joint_states')
        joint_state_qos = overridden_qos(self, joint_states, JOINT_STATE_QOS)
        self._pool = IKPool()
        try:
            self._start(log, joint_states, joint_state_qos)
        except BaseException:   # Ctrl-C or an error while starting: no IK worker outlives it
            self._pool.shutdown()
            raise

    def _start(self, log, joint_states, joint_state_qos):
        """Create the stream, its outputs and the services (the constructor's second half)."""
        # The joint-state -> /tf path runs on its own node and a compiled thread (StreamNode,
        # NativeStream): rclpy's executors cost ~0.25-1 ms of Python per callback, more than
        # the whole message. Names are resolved here, so remaps apply.
        self.io = StreamNode(self)
        outputs = (self.io.create_publisher(TFMessage, '/tf', TF_QOS),
                   self.io.create_publisher(PoseArray, self.resolve_topic_name('~/poses'), 10),
                   self.io.create_publisher(
                       PoseStamped, self.resolve_topic_name('~/end_effector_pose'), 10),
                   self.io.create_publisher(
                       TwistStamped, self.resolve_topic_name('~/end_effector_twist'), 10))
        self._pub_static = self.create_publisher(TFMessage, '/tf_static', LATCHED)
        if not self.config.robot_description_from_topic:
            self._pub_description = self.create_publisher(String, 'robot_description', LATCHED)
        sub = self.io.create_subscription(
            JointState, joint_states, lambda msg: None, joint_state_qos,
            event_callbacks=SubscriptionEventCallbacks(message_lost=self._on_lost))
        self.stream = NativeStream(self.io, sub, outputs, self.get_clock(), log,
                                   self._warn_lost, priority=self.config.stream_priority,
                                   max_batch=joint_state_qos.depth)
        self.apply(None, self.config)
        self.create_timer(POLL_PERIOD, self.stream.poll,
                          callback_group=MutuallyExclusiveCallbackGroup())
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._log_robot(self._state, 'robot')
        if self.config.robot_description_from_topic:
            self.create_subscription(String, 'robot_description', self._on_description,
                                     LATCHED, callback_group=MutuallyExclusiveCallbackGroup())
        # on the stream's node, served in order by a thread of its own (scene.MessageReader)
        self.objects = MessageReader(self.io, self.io.create_subscription(
            CollisionObject, self.resolve_topic_name('collision_object'), lambda msg: None,
            COLLISION_OBJECT_QOS), self._on_collision_object)
        # last: a client that sees the services finds the node fully constructed. IK handlers
        # are coroutines: one waiting for a worker holds no executor thread.
        self.create_service(SolveIK, '~/solve_ik', self._on_solve_ik,
                            callback_group=ReentrantCallbackGroup())
        self.create_service(ComputeFK, '~/compute_fk', self._on_compute_fk,
                            callback_group=MutuallyExclusiveCallbackGroup())
        # MoveIt's types under names of their own: move_group's /compute_ik and /compute_fk
        # may run in the same stack (remap to them where there is no move_group)
        self.create_service(GetPositionIK, '~/moveit/compute_ik', self._on_moveit_ik,
                            callback_group=ReentrantCallbackGroup())
        self.create_service(GetPositionFK, '~/moveit/compute_fk', self._on_moveit_fk,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_service(GetCartesianPath, '~/moveit/compute_cartesian_path',
                            self._on_cartesian_path,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self._warned = set()

    def _build(self, config, text=None):
        """Return the robot state of ``config`` and a topic's description ``text``.

        ``text`` None: the last description taken from the topic, if any.
        """
        text = self._description_text if text is None else text
        if config.robot_description_from_topic and not config.robot_description and not text:
            return waiting_state(config, 'no robot yet: waiting for '
                                 f'{self.resolve_topic_name("robot_description")}')
        return build_state(config, self.get_logger().warning, text)

    def _candidate(self, config, what, text=None):
        """Return (the new robot state, None), or (None, the reason it is rejected), logged."""
        try:
            state = self._build(config, text)
            warm_up_timed_out(state.robot)
            return state, None
        except (RobotModelError, ValueError) as exc:
            reason = str(exc)
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            reason = repr(exc)
        self.get_logger().error(f'{what} rejected, robot kept: {reason}')
        return None, reason

    def _log_robot(self, state, what):
        """Log which robot runs: its chain and frames, its tree, or why it has no chain."""
        r, layout, log = state.robot, state.layout, self.get_logger()
        tree = layout.tree
        if r is not None:
            log.info(f'{what} {r.name} ({r.n} joints, {r.convention} DH) from {r.source}; '
                     f'frames {", ".join((layout.base,) + layout.poses)}')
        if tree is not None:
            log.info(f'{what} tree from {state.source}: {len(tree.variables)} joint values '
                     f'({len(tree.mimic)} mimic joints), {len(layout.tf)} transforms on /tf, '
                     f'{len(layout.static)} on /tf_static')
        if r is None:
            log.warning(f'{state.source}: {state.chain_error}; /tf carries the whole tree')

    def _on_description(self, msg):
        """Take a robot_description topic message: the new robot, or rejected (the old kept)."""
        if not msg.data.strip():        # not "no description yet": a bad one, refused
            self.get_logger().error('robot_description topic: rejected, robot kept: empty '
                                    'robot description')
            return
        state, _ = self._candidate(self.config, 'robot_description topic:', msg.data)
        if state is None:
            return
        self._description_text = msg.data
        self._swap(state)
        self._publish_fixed(state, self.config)

    def _swap(self, state):
        self._state = state
        self.stream.set(state, self.config)
        self._log_robot(state, 'robot now')
        self.scene.rebuild(state, self.config)

    def _on_collision_object(self, msg):
        """Take a CollisionObject: the world changed, or refused whole (the world kept)."""
        state = self._state
        try:
            self.scene.apply(state, msg, self.latest_q(state))
        except (CollisionModelError, RequestError, ValueError) as exc:
            self.get_logger().error(f'{exc} (the world is kept as it was)')
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            self.get_logger().error(f'collision_object {msg.id!r}: internal error {exc!r} '
                                    '(the world is kept as it was)')

    def _on_lost(self, info):
        self.stream.lost_event(info)

    def _warn_lost(self, info):
        # best-effort input the transport dropped (a starved receive thread, a full queue)
        self.get_logger().warning(
            f'joint_states: the middleware lost {info.total_count_change} ({info.total_count} '
            'in total); the machine may be overloaded', throttle_duration_sec=5.0)

    def latest_values(self, state):
        """Return a copy of every merged value of ``state`` (a URDF tree's too; NaN: none yet)."""
        with state.merger.locked():
            return state.merger.q.copy()

    def latest_q(self, state):
        """Return a copy of the merged joint vector of ``state`` (NaN where not received yet)."""
        return self.latest_values(state)[:state.merger.n_chain]

    # -- parameters ------------------------------------------------------------------------
    def _on_set_parameters(self, parameters):
        try:
            new = params.updated(self.config, parameters)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return self.apply(self.config, new)

    def apply(self, old, new):
        """Make Config ``new`` take effect after ``old`` (None: at start); the only place.

        A robot-related change builds the new robot state first and is rejected whole (the
        old robot kept) if it fails. The fixed frames are republished whenever the robot,
        prefix, tool or ``publish_tf`` change.
        """
        state = self._state
        if old is not None and params.changed(old, new, params.ROBOT_FIELDS):
            state, reason = self._candidate(new, 'parameter change')
            if state is None:
                return SetParametersResult(successful=False, reason=reason)
        self.config = new
        if state is not self._state:
            self._swap(state)
        else:
            self.stream.set(state, new)
            if params.changed(old, new, params.COLLISION_FIELDS):
                self.scene.rebuild(state, new)
        if params.changed(old, new, params.FIXED_FRAME_FIELDS):
            self._publish_fixed(state, new)
        return SetParametersResult(successful=True)

    def _publish_fixed(self, state, config):
        """Publish robot_description and all fixed frames in one /tf_static message."""
        if not config.robot_description_from_topic and state.urdf:
            self._pub_description.publish(String(data=state.urdf))
        if not config.publish_tf:
            return
        stamp = self.get_clock().now().to_msg()
        fixed = state.layout.static + (state.layout.pose_static if config.publish_poses else ())
        static = [transform_stamped(T, parent, child, stamp) for parent, child, T in fixed]
        if static:
            self._pub_static.publish(TFMessage(transforms=static))

    # -- services --------------------------------------------------------------------------
    def _failed(self, response, exc, set_error=services.set_error):
        """Answer a request that raised: its error code, or FAILURE naming the cause.

        ``set_error(response, code, message)`` writes them in the response's own form (ours,
        or MoveIt's :func:`.moveit_services.set_error`).
        """
        if isinstance(exc, RequestError):
            self.get_logger().warning(f'request refused: {exc}', throttle_duration_sec=1.0)
            return set_error(response, exc.code, str(exc))
        if isinstance(exc, (ShuttingDown, WorkerDied)):
            return set_error(response, KinematicsErrorCode.FAILURE, str(exc))
        message = f'internal error: {exc!r}'
        self.get_logger().error(message)
        return set_error(response, KinematicsErrorCode.FAILURE, message)

    def _on_compute_fk(self, request, response):
        state = self._state
        try:
            return services.compute_fk(state, self.latest_q(state), request, response,
                                       self.get_clock().now().to_msg(),
                                       self.latest_values(state))
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            return self._failed(response, exc)

    async def _solve(self, p):
        """Return the IKResult of an IKProblem: a closed form here, a search in the pool.

        With a collision scene the closed form's branches are filtered here; a 7-DOF arm's
        free joint and the numerical solver search in the pool until one is collision-free.
        """
        # a closed form answers in microseconds: here, without a worker
        result = solve_closed_form(p.robot, p.T_0_target, p.seed, p.position_tolerance,
                                   p.orientation_tolerance, p.position_only, p.prefer)
        if result is not None and p.collision is not None:
            result = filtered(p.robot, p.T_0_target, result, p.collision, p.rest, p.all_free)
        if result is None:
            result = await self._solve_in_pool(p)
        return result

    def _scene_for(self, state, avoid, robot_state, q, values, what):
        """Return (the collision scene, its values vector) when ``avoid``, else (None, None).

        A robot without geometry is told once that ``avoid_collisions`` checks nothing.
        """
        if not avoid:
            return None, None
        scene, rest = self.scene.for_request(state, robot_state, q, values, what)
        if scene is None:
            self._warn_once('avoid_collisions', f'avoid_collisions: {rest}')
            return None, None
        return scene, rest

    async def _on_solve_ik(self, request, response):
        state = self._state
        try:
            p = services.ik_problem(state, self.config, self.latest_q(state), request,
                                    self.latest_values(state))
            scene, rest = self._scene_for(state, request.avoid_collisions, _NO_ROBOT_STATE,
                                          p.seed, services.tree_values(
                                              state, request.seed, p.seed,
                                              self.latest_values(state)), 'seed')
            p = replace(p, collision=scene, rest=rest, all_free=request.all_solutions)
            return services.solve_ik_response(response, state.robot, await self._solve(p),
                                              request.all_solutions)
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            return self._failed(response, exc)

    def _warn_once(self, key, message):
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(message)

    def _ignored(self, names):
        for n in names:
            self._warn_once(('joint', n), f'MoveIt robot_state: ignoring joint {n!r} (not in '
                            f'robot {self._state.name})')

    async def _on_moveit_ik(self, request, response):
        state = self._state
        try:
            p, ignored, checks = moveit_services.ik_problem(
                state, self.config, self.latest_q(state), request,
                self.latest_values(state))
            self._ignored(ignored)
            r = request.ik_request
            scene, rest = self._scene_for(state, r.avoid_collisions, r.robot_state, p.seed,
                                          services.tree_values(state, r.robot_state.joint_state,
                                                               p.seed,
                                                               self.latest_values(state)),
                                          'ik_request.robot_state')
            p = replace(p, collision=scene, rest=rest)
            return moveit_services.ik_response(response, state.robot, await self._solve(p),
                                               checks)
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            return self._failed(response, exc, moveit_services.set_error)

    def _on_moveit_fk(self, request, response):
        state = self._state
        try:
            response, ignored = moveit_services.compute_fk(
                state, self.latest_q(state), request, response,
                self.get_clock().now().to_msg(), self.latest_values(state))
            self._ignored(ignored)
            return response
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            return self._failed(response, exc, moveit_services.set_error)

    def _on_cartesian_path(self, request, response):
        state = self._state
        try:
            if request.max_cartesian_speed > 0.0:
                self._warn_once('max_cartesian_speed', 'GetCartesianPath max_cartesian_speed: '
                                'not applied (the path is timed by the joint velocity limits)')
            response, ignored = cartesian_path.compute_cartesian_path(
                state, self.config, self.latest_q(state), request, response,
                lambda q: self._path_scene(state, request, q))
            self._ignored(ignored)
            return response
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            return self._failed(response, exc, moveit_services.set_error)

    def _path_scene(self, state, request, q_start):
        """Return (scene, rest) of a GetCartesianPath request (:meth:`_scene_for`)."""
        return self._scene_for(state, request.avoid_collisions, request.start_state, q_start,
                               services.tree_values(state, request.start_state.joint_state,
                                                    q_start, self.latest_values(state)),
                               'start_state')

    def _solve_in_pool(self, problem):
        """Return an rclpy Future of the pool's answer: awaiting it holds no executor thread."""
        future = Future(executor=self.executor)
        # with a done callback, the pool thread's set_result wakes the executor to resume us
        future.add_done_callback(lambda _: None)

        def done(outcome):
            if isinstance(outcome, BaseException):
                future.set_exception(outcome)
            else:
                future.set_result(outcome)
        self._pool.submit(problem, done)
        return future

    def shutdown_ik(self):
        """Stop the IK workers (requests in them are answered 'shutting down')."""
        self._pool.shutdown()

    def destroy_node(self):
        """Stop the collision_object thread, then destroy the node."""
        if hasattr(self, 'objects'):
            self.objects.stop()
        return super().destroy_node()
