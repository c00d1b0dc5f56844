"""The node's collision world: CollisionObject messages in, the scene the IK services read.

Planning-scene semantics, as move_group's ``collision_object`` topic: ADD (replaces an
object of the same id), REMOVE (the id, or every object for an empty id), APPEND (shapes added
to an object, or ADD), MOVE (the object to its new ``pose``). Each object's ``pose`` is in
``header.frame_id``, any frame the node publishes (the root link, a link of the tree at the
latest joint state, the world frame), and its primitives, meshes and planes are posed
relative to it; the world is kept in the URDF's root link. A message that is wrong in any
part (an unknown frame, a NaN dimension, a bad mesh, too many objects) is refused whole with
a log line naming the field and value, and the world stays as it was.

The scene is rebuilt when the robot, ``robot_description_semantic`` or ``collision_padding``
change; the world objects are carried over. A YAML robot has no collision geometry: the
services then say so once and answer without collision checks.
"""

import os
import threading
import time

from geometry_msgs.msg import Pose
from moveit_msgs.msg import CollisionObject
import numpy as np
from shape_msgs.msg import SolidPrimitive

from . import services
from .conversions import matrix_from_pose
from .rclpy_adapter import SubscriptionWaiter
from .services import Codes, RequestError
from ..collision import AttachedObject, collision_scene, CollisionModelError, make_shape
from ..collision import MAX_WORLD_SHAPES, WorldObject
from ..collision.pairs import Cancelled
from ..description import is_urdf_path
from ..kinematics import forward_kinematics
from ..transforms.homogeneous import invert_transform

#: SolidPrimitive types -> our shape kind and the order of its dimensions in the message.
PRIMITIVES = {SolidPrimitive.BOX: ('box', (0, 1, 2)), SolidPrimitive.SPHERE: ('sphere', (0,)),
              SolidPrimitive.CYLINDER: ('cylinder', (SolidPrimitive.CYLINDER_RADIUS,
                                                     SolidPrimitive.CYLINDER_HEIGHT)),
              SolidPrimitive.CONE: ('cone', (SolidPrimitive.CONE_RADIUS,
                                             SolidPrimitive.CONE_HEIGHT))}
#: Seconds a request with avoid_collisions waits for a collision model being built.
BUILD_WAIT = 10.0
#: Seconds a collision_object message waits for it (messages keep their order meanwhile).
MESSAGE_WAIT = 120.0
OPERATIONS = {CollisionObject.ADD: 'ADD', CollisionObject.REMOVE: 'REMOVE',
              CollisionObject.APPEND: 'APPEND', CollisionObject.MOVE: 'MOVE'}


def pose_matrix(pose, field):
    """Return the 4 x 4 of a Pose; an all-zero quaternion is the identity, as in MoveIt."""
    o = pose.orientation
    if o.x == 0.0 and o.y == 0.0 and o.z == 0.0 and o.w == 0.0:
        pose = Pose(position=pose.position)            # the message itself is left as sent
    return matrix_from_pose(pose, field)


def shapes_of(msg, what):
    """Return the Shapes of a CollisionObject, posed in the object's frame."""
    count = len(msg.primitives) + len(msg.meshes) + len(msg.planes)
    if count > MAX_WORLD_SHAPES:                   # refused before any is built
        raise CollisionModelError(f'{what}: {count} shapes, more than the world holds '
                                  f'({MAX_WORLD_SHAPES}, MAX_WORLD_SHAPES)')
    shapes = []
    groups = (('primitives', msg.primitives, msg.primitive_poses),
              ('meshes', msg.meshes, msg.mesh_poses), ('planes', msg.planes, msg.plane_poses))
    for name, items, poses in groups:
        if len(poses) != len(items):
            raise CollisionModelError(f'{what}: {len(items)} {name} but {len(poses)} '
                                      f'{name[:-1]}_poses')
        for k, (item, pose) in enumerate(zip(items, poses)):
            field = f'{what}.{name}[{k}]'
            T = pose_matrix(pose, f'{what}.{name[:-1]}_poses[{k}]')
            if name == 'primitives':
                if item.type not in PRIMITIVES:
                    raise CollisionModelError(f'{field}: type {item.type} is not a box, '
                                              'sphere, cylinder or cone (a prism is not taken)')
                kind, order = PRIMITIVES[item.type]
                dims = list(item.dimensions)
                if len(dims) < len(order):
                    raise CollisionModelError(f'{field}: a {kind} needs {len(order)} '
                                              f'dimensions, got {dims}')
                shapes.append(make_shape(kind, [dims[i] for i in order], T, what=field))
            elif name == 'meshes':
                V = [(p.x, p.y, p.z) for p in item.vertices]
                F = [tuple(t.vertex_indices) for t in item.triangles]
                shapes.append(make_shape('mesh', (1.0, 1.0, 1.0), T, vertices=V,
                                         triangles=F, what=field))
            else:
                shapes.append(make_shape('plane', list(item.coef), T, what=field))
    return tuple(shapes)


class SceneKeeper:
    """The collision scene of the node's robot and its world; thread-safe."""

    def __init__(self, log):
        self.log, self.scene, self.reason = log, None, 'no robot yet'
        self.broken = False          # a URDF robot whose collision model failed to build
        self._lock = threading.Lock()
        self._ready = threading.Event()
        self._generation = 0
        self._source = None          # (state, config) of the robot to build
        self._started = -1           # the generation whose build has started
        self._wanted = False         # a message or a request has asked for collisions

    def rebuild(self, state, config):
        """Take a new robot state: its scene is built (the world objects carried over).

        Built on first use (the first collision_object message or request with
        ``avoid_collisions``), then again at every robot change, on a thread: computing the
        self-collision pairs can take seconds (many links, no SRDF, nothing cached), and a
        node used as robot_state_publisher never pays for it. Messages and requests wait for
        it (:data:`MESSAGE_WAIT`, :data:`BUILD_WAIT`).
        """
        with self._lock:
            self._generation += 1
            self._ready.clear()
            self._source = (state, config)
        if self._wanted:
            self._ensure()

    def _ensure(self):
        """Start the current robot's build if it has not started."""
        with self._lock:
            self._wanted = True
            if self._started == self._generation or self._source is None:
                return
            self._started = generation = self._generation
            state, config = self._source
        threading.Thread(target=self._build, args=(state, config, generation),
                         name='dh_collision_model', daemon=True).start()

    def _build(self, state, config, generation):
        d = state.description
        broken = False
        if d is None or d.tree is None:
            scene, reason = None, (f'{state.name} has no collision geometry (a DH table from '
                                   'YAML): avoid_collisions has nothing to check')
        else:
            path = config.robot_config if not config.robot_description and \
                is_urdf_path(config.robot_config) else None
            try:
                scene = collision_scene(d, config.robot_description_semantic,
                                        config.collision_padding, path, log=self.log.info,
                                        cancelled=lambda: generation != self._generation)
                reason = ''
                self.log.info(f'collision model: {len(scene.geometry_links)} links with '
                              f'geometry, {len(scene.checked_pairs())} self-collision pairs '
                              'checked' + (' (SRDF)' if config.robot_description_semantic
                                           else ''))
            except Cancelled:
                return                                 # a newer robot is being built
            except (CollisionModelError, ValueError) as exc:
                scene, reason, broken = None, f'no collision model: {exc}', True
                self.log.error(reason)
            except Exception as exc:  # noqa: B902 -- the node must keep serving
                scene, reason, broken = None, f'no collision model: {exc!r}', True
                self.log.error(reason)
        with self._lock:
            if generation != self._generation:
                return                                 # a newer robot is being built
            old = self.scene
            if scene is not None and old is not None and old.objects:
                try:
                    scene.set_objects(old.objects)
                except CollisionModelError as exc:
                    self.log.error(f"the world's objects dropped with the new robot: {exc}")
            self.scene, self.reason, self.broken = scene, reason, broken
            self._ready.set()

    def _wait(self, seconds, what):
        self._ensure()
        if not self._ready.wait(seconds):
            raise CollisionModelError(f'{what}: the collision model is still being built '
                                      f'(waited {seconds:g} s)')

    def frame_in_root(self, state, frame, q, field):
        """T_root_frame of a frame the node publishes, moving links at the joints ``q``."""
        scene = self.scene
        layout = state.layout
        bare = frame.lstrip('/')
        root = layout.tree.root
        if bare in (root, layout.prefix + root):
            return np.eye(4)
        if state.robot is None:
            raise RequestError(Codes.FRAME_TRANSFORM_FAILURE, f'{field} {frame!r}: without a '
                               f'chain only the root link {root!r} is taken')
        try:
            idx = services.frame_index(state, bare, Codes.FRAME_TRANSFORM_FAILURE)
        except RequestError as exc:
            raise RequestError(exc.code, f'{field}: {exc}') from None

        def at(q):
            links = services.TreeLinks(state, scene.values_for(q))
            return invert_transform(links(root), check=False) @ services.frame_in_base(
                state, forward_kinematics(state.robot, q), idx, links)
        q0 = np.nan_to_num(q)
        T = at(q0)
        if not np.isfinite(q).all() and not np.allclose(at(q0 + 0.5), T):
            raise RequestError(Codes.FRAME_TRANSFORM_FAILURE, f'{field} {frame!r}: moves with '
                               'joints that have no position yet')
        return T

    def apply(self, state, msg, q):
        """Apply one CollisionObject message; CollisionModelError / RequestError if refused."""
        self._wait(MESSAGE_WAIT, f'collision_object {msg.id!r}')
        scene = self.scene
        if scene is None:
            raise CollisionModelError(f'collision_object {msg.id!r}: refused, {self.reason}')
        op = OPERATIONS.get(msg.operation)
        what = f'collision_object {msg.id!r}'
        if op is None:
            raise CollisionModelError(f'{what}: operation {msg.operation!r} is not ADD (0), '
                                      'REMOVE (1), APPEND (2) or MOVE (3)')
        if op == 'REMOVE':
            return scene.remove(msg.id)
        if not msg.id:
            raise CollisionModelError(f'collision_object: {op} needs an id')
        try:
            T_frame_object = pose_matrix(msg.pose, f'{what}.pose')
        except ValueError as exc:
            raise CollisionModelError(str(exc)) from None
        T = self.frame_in_root(state, msg.header.frame_id, q, f'{what}.header.frame_id') @ \
            T_frame_object
        if op == 'MOVE':
            return scene.move(msg.id, T)
        obj = WorldObject(msg.id, T, shapes_of(msg, what))
        return scene.append(obj) if op == 'APPEND' else scene.add(obj)

    def for_request(self, state, robot_state, q, values, what):
        """Return (the scene with the request's attached objects, the tree's values).

        (None, the reason) for a robot without geometry (a YAML robot); RequestError FAILURE
        naming the cause where a URDF robot's collision model could not be built.
        """
        try:
            self._wait(BUILD_WAIT, 'avoid_collisions')
        except CollisionModelError as exc:
            raise RequestError(Codes.FAILURE, str(exc)) from None
        scene = self.scene
        if scene is None and self.broken:
            raise RequestError(Codes.FAILURE, f'avoid_collisions: {self.reason}')
        if scene is None:
            return None, self.reason
        rest = np.where(np.isfinite(values), values, scene.link_poses.home)
        attached = []
        for k, a in enumerate(robot_state.attached_collision_objects):
            field = f'{what}.attached_collision_objects[{k}]'
            o = a.object
            if a.link_name not in scene.link_poses.index:
                raise RequestError(Codes.INVALID_ROBOT_STATE, f'{field}.link_name '
                                   f'{a.link_name!r} is not a link of the robot')
            try:
                T_root_object = self.frame_in_root(state, o.header.frame_id or a.link_name, q,
                                                   f'{field}.object.header.frame_id') @ \
                    pose_matrix(o.pose, f'{field}.object.pose')
                shapes = shapes_of(o, f'{field}.object')
            except (CollisionModelError, ValueError) as exc:
                raise RequestError(Codes.INVALID_ROBOT_STATE, str(exc)) from None
            T_root_link = scene.link_poses.poses(scene.values_for(q, rest))[
                scene.link_poses.index[a.link_name]]
            attached.append(AttachedObject(o.id or f'attached_{k}', a.link_name,
                                           invert_transform(T_root_link, check=False) @
                                           T_root_object, shapes, tuple(a.touch_links)))
        if attached:
            try:
                scene = scene.with_attached(attached)
            except CollisionModelError as exc:
                raise RequestError(Codes.INVALID_ROBOT_STATE, str(exc)) from None
        return scene, rest


#: nice value of the collision_object thread (the IK workers' short lane has 5, the long 15).
READER_NICE = 10
#: Messages the collision_object thread takes at most before applying them (its queue's
#: depth is 1000).
BATCH = 1000
#: Under sustained traffic the thread applies what has queued at most this often (s); a
#: message after a quiet spell is applied at once. Each wake of the thread costs ~0.5-1 ms
#: of CPU here, the messages after the first in a wake a tenth of that, and MOVEs of one
#: object merge: 100 MOVEs a second cost the stream's p99 less as 10 wakes than as 100.
APPLY_PERIOD = 0.1


def _valid_pose(pose):
    try:
        pose_matrix(pose, 'pose')
    except ValueError:
        return False
    return True


def coalesced(messages):
    """Return ``messages`` (CollisionObject, in arrival order) less the MOVEs made moot.

    A MOVE of an object is dropped when a later MOVE of the same object in the same frame
    follows with no other message of that object (or a REMOVE of everything) between: the
    later pose is the one the world ends with. A MOVE whose pose is not a valid pose is
    kept, to be refused with its message. Returns (kept, number dropped).
    """
    kept, moved_later = [], set()
    for m in reversed(messages):
        op = m.operation
        if op == CollisionObject.MOVE:
            key = (m.id, m.header.frame_id)
            if key in moved_later and _valid_pose(m.pose):
                continue
            moved_later = {k for k in moved_later if k[0] != m.id} | {key}
        elif op == CollisionObject.REMOVE and not m.id:
            moved_later.clear()
        else:
            moved_later = {k for k in moved_later if k[0] != m.id}
        kept.append(m)
    kept.reverse()
    return kept, len(messages) - len(kept)


class MessageReader:
    """The collision_object subscription served in order by a thread of its own.

    Not by the executor: rclpy's MultiThreadedExecutor spins on a ready subscription whose
    callback group is busy, and at 100 messages a second that took a whole core. Here one
    thread waits on the subscription (rclpy's rcl wait set, :mod:`.rclpy_adapter`), takes
    every queued message deserialized and hands each to ``callback``, in arrival order; a
    MOVE made moot by a later one in the same take is counted (``merged``), not applied
    (:func:`coalesced`). Under sustained traffic it takes them at most every
    :data:`APPLY_PERIOD`.

    The thread runs at nice :data:`READER_NICE`, below the stream's thread, and under load
    the MOVEs queued meanwhile are merged, so the world it applies stays the latest. Not
    SCHED_IDLE: that kept the stream's p99 nearer its own (0.44-0.67 against 0.33-0.38 ms
    at 1 kHz with 100 MOVEs a second), but beside one busy core it held world updates back
    for seconds (bench/README.md).
    """

    def __init__(self, node, subscription, callback, name='dh_collision_objects'):
        self._callback = callback
        self._guard = node.create_guard_condition(lambda: None)
        self._waiter = SubscriptionWaiter(node, subscription, self._guard)
        self.taken = self.merged = 0
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def _loop(self):
        try:       # below the stream's thread: a burst of world updates waits for a core
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), READER_NICE)
        except OSError:
            pass                           # a system that refuses it: the default priority
        last = -APPLY_PERIOD
        stopping = self._stopping
        with self._waiter.held():
            while not stopping.is_set():
                if not self._waiter.wait(100_000_000):
                    continue
                # sustained traffic: let it queue until a period since the last batch
                if stopping.wait(max(0.0, last + APPLY_PERIOD - time.monotonic())):
                    break
                last = time.monotonic()
                batch = []
                while len(batch) < BATCH:
                    taken = self._waiter.take(raw=False)
                    if taken is None:
                        break
                    batch.append(taken[0])
                kept, merged = coalesced(batch)
                self.taken += len(batch)
                self.merged += merged
                for msg in kept:
                    if stopping.is_set():
                        break
                    self._callback(msg)

    def summary(self):
        """Return the accounting line logged at shutdown."""
        return (f'{self.taken} collision_object messages taken, {self.merged} MOVEs merged '
                'into a later one')

    def stop(self):
        """End the thread (idempotent)."""
        if not self._stopping.is_set():
            self._stopping.set()
            self._guard.trigger()
            self._thread.join(5)
