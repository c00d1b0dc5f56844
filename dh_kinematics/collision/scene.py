"""The collision scene: the robot's links, the pairs checked, the world, attached objects.

What MoveIt's planning scene decides for IK, over coal: a joint vector is in collision when a
checked pair of shapes is closer than the padding (``collision_padding``, MoveIt's link
padding; 0: touching or overlapping). Checked are

* the robot's links against each other, except the pairs the SRDF (or the computed
  defaults, :mod:`.pairs`) disables;
* the robot's links against every world object (``moveit_msgs/CollisionObject``);
* objects attached to a link against the robot (except that link and its ``touch_links``)
  and the world.

A compiled bounding-sphere test (``native/spheres.hpp``) culls the pairs far apart; coal
decides the rest. The world
and the attached objects are immutable snapshots: an operation that fails leaves the scene
as it was, and a check never sees half an update.
"""

from dataclasses import dataclass
import itertools
import math
import threading
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from .links import LinkPoses
from .shapes import coal_geometry, CollisionModelError, require_coal, Shape
from ..kernels.collision import near_pairs as _near_pairs

#: Most world objects a scene holds (each may have many shapes); more are refused.
MAX_WORLD_OBJECTS = 1000
#: Most shapes of all world and attached objects together.
MAX_WORLD_SHAPES = 10000
#: A scene's version (each commit takes one), and the scenes unpickled in this process by it.
_versions = itertools.count()
_built: Dict[tuple, 'CollisionScene'] = {}


@dataclass(frozen=True)
class WorldObject:
    """A world object: its shapes, posed in the root link (T_root_object @ shape.T)."""

    id: str
    T_root_object: np.ndarray
    shapes: Tuple[Shape, ...]


@dataclass(frozen=True)
class AttachedObject:
    """An object carried by ``link``: shapes posed in the link; it may touch ``touch_links``."""

    id: str
    link: str
    T_link_object: np.ndarray
    shapes: Tuple[Shape, ...]
    touch_links: Tuple[str, ...] = ()


def _placed(shape, M):
    """Return (coal object at M, its bounding sphere's centre in its own frame, radius)."""
    import coal
    g = coal_geometry(shape)
    obj = coal.CollisionObject(g, coal.Transform3s(M[:3, :3], M[:3, 3]))
    c = np.asarray(g.aabb_center, dtype=float)
    r = float(g.aabb_radius)
    if not (math.isfinite(r) and np.all(np.isfinite(c))):
        c, r = np.zeros(3), math.inf                   # a plane: always checked
    return obj, c, r


def _placed_world(o):
    """Return the rows of ``_world`` of object ``o``: (id, coal object, centre in root, r)."""
    rows = []
    for s in o.shapes:
        M = o.T_root_object @ s.T
        obj, c, r = _placed(s, M)
        rows.append((o.id, obj, M[:3, :3] @ c + M[:3, 3], r))
    return tuple(rows)


class CollisionScene:
    """The robot's collision model and its world; see the module docstring.

    ``link_poses``: the robot's :class:`~.links.LinkPoses`; ``link_shapes``: {link: [Shape]}
    in the link frames (:func:`~.shapes.link_shapes_from_urdf`); ``disabled``: {frozenset of
    two links: reason} not checked; ``padding``: metres.
    """

    def __init__(self, link_poses: LinkPoses, link_shapes: Dict[str, List[Shape]],
                 disabled: Optional[Dict[frozenset, str]] = None, padding: float = 0.0):
        coal = require_coal()
        if not (isinstance(padding, (int, float)) and math.isfinite(padding) and padding >= 0):
            raise CollisionModelError(f'collision_padding: {padding!r} must be a finite '
                                      'length >= 0 (metres)')
        unknown = sorted(set(link_shapes) - set(link_poses.links))
        if unknown:
            raise CollisionModelError(f'link_shapes: {unknown[0]!r} is not a link of the '
                                      'tree')
        self.link_poses, self.link_shapes = link_poses, dict(link_shapes)
        self.disabled = dict(disabled or {})
        self.padding = float(padding)
        self._request = coal.CollisionRequest()
        self._request.security_margin = self.padding
        self._result = coal.CollisionResult()
        self._lock = threading.Lock()
        # the robot's shapes: (link index, local pose, coal object, centre, radius)
        self._robot = []
        for link in link_poses.links:
            for shape in self.link_shapes.get(link, ()):
                obj, c, r = _placed(shape, shape.T)
                self._robot.append((link_poses.index[link], shape.T, obj, c, r, link))
        self.geometry_links = tuple(dict.fromkeys(s[5] for s in self._robot))
        self._self_pairs = self._robot_pairs()
        self._world: Tuple[tuple, ...] = ()     # (object id, coal object, centre in root, r)
        self._carried: Tuple[tuple, ...] = ()   # as _robot, the object last
        self._objects: Dict[str, WorldObject] = {}
        self._attached: Dict[str, AttachedObject] = {}
        self._world_of: Dict[str, tuple] = {}   # id: (its WorldObject, its _world rows)
        self._pairs = self._candidate_pairs()
        self._index_movers()
        self._index_world()
        self._key = (id(self), next(_versions))

    def _robot_pairs(self):
        pairs = []
        for a, b in itertools.combinations(range(len(self._robot)), 2):
            la, lb = self._robot[a][5], self._robot[b][5]
            if la != lb and frozenset((la, lb)) not in self.disabled:
                pairs.append((a, b))
        return np.array(pairs, dtype=np.int64).reshape(-1, 2)

    # -- pickling: to the IK worker processes, rebuilt there once per scene version ---------

    def __getstate__(self):
        return {'spec': (self.link_poses.description, self.link_shapes, self.disabled,
                         self.padding), 'objects': self._objects, 'attached': self._attached,
                'key': self._key}

    def __setstate__(self, state):
        key = state['key']
        built = _built.get(key)
        if built is None:
            description, shapes, disabled, padding = state['spec']
            built = CollisionScene(LinkPoses(description), shapes, disabled, padding)
            built._commit(state['objects'], state['attached'])
            built._key = key
            if len(_built) >= 8:
                _built.clear()
            _built[key] = built
        self.__dict__.update(built.__dict__)

    # -- the world ---------------------------------------------------------------------------

    @property
    def objects(self) -> Dict[str, WorldObject]:
        """The world objects by id (a copy)."""
        return dict(self._objects)

    @property
    def attached(self) -> Dict[str, AttachedObject]:
        """The attached objects by id (a copy)."""
        return dict(self._attached)

    def _count(self, objects, attached):
        n = sum(len(o.shapes) for o in objects.values()) + \
            sum(len(o.shapes) for o in attached.values())
        if len(objects) > MAX_WORLD_OBJECTS:
            raise CollisionModelError(f'collision_object: the world holds at most '
                                      f'{MAX_WORLD_OBJECTS} objects (MAX_WORLD_OBJECTS); '
                                      f'{len(objects)} refused')
        if n > MAX_WORLD_SHAPES:
            raise CollisionModelError(f'collision_object: the world holds at most '
                                      f'{MAX_WORLD_SHAPES} shapes (MAX_WORLD_SHAPES); {n} '
                                      'refused')

    def _commit(self, objects, attached=None):
        """Make ``objects`` and ``attached`` the scene's, in one step under the lock.

        An object the scene already holds, the same instance, keeps its placed shapes (a MOVE
        places the moved object's alone); the checked pairs are rebuilt only when the
        number of world shapes or the attached objects change.
        """
        attached = self._attached if attached is None else attached
        self._count(objects, attached)
        kept, world_of = self._world_of, {}
        for o in objects.values():
            old = kept.get(o.id)
            world_of[o.id] = old if old is not None and old[0] is o else (o, _placed_world(o))
        world = tuple(e for _, entries in world_of.values() for e in entries)
        carried = self._carried if attached is self._attached else self._placed_carried(attached)
        same_layout = carried is self._carried and len(world) == len(self._world)
        with self._lock:
            self._objects, self._attached = dict(objects), dict(attached)
            self._world_of, self._world, self._carried = world_of, world, carried
            if not same_layout:
                self._pairs = self._candidate_pairs()
                self._index_movers()
            self._index_world()
            self._key = (id(self), next(_versions))

    def _placed_carried(self, attached):
        """Return the attached objects' shapes placed on their links (as ``_robot``'s rows)."""
        placed = []
        for o in attached.values():
            if o.link not in self.link_poses.index:
                raise CollisionModelError(f'attached object {o.id!r}: link_name {o.link!r} is '
                                          'not a link of the robot')
            for s in o.shapes:
                T_link_shape = o.T_link_object @ s.T
                obj, c, r = _placed(s, T_link_shape)
                placed.append((self.link_poses.index[o.link], T_link_shape, obj, c, r, o))
        return tuple(placed)

    def set_objects(self, objects: Dict[str, WorldObject]):
        """Replace the world's objects by ``objects`` ({id: WorldObject}) in one step."""
        self._commit(dict(objects))

    def add(self, obj: WorldObject):
        """ADD: the object, replacing one of the same id."""
        self._commit({**self._objects, obj.id: obj})

    def append(self, obj: WorldObject):
        """APPEND: shapes added to an object of that id (its pose kept), else ADD."""
        old = self._objects.get(obj.id)
        if old is None:
            return self.add(obj)
        T_old_new = np.linalg.inv(old.T_root_object) @ obj.T_root_object
        moved = tuple(Shape(s.kind, s.size, T_old_new @ s.T, s.mesh, s.vertices, s.triangles)
                      for s in obj.shapes)
        self._commit({**self._objects, obj.id: WorldObject(obj.id, old.T_root_object,
                                                           old.shapes + moved)})

    def move(self, object_id: str, T_root_object: np.ndarray):
        """MOVE: the object of that id to a new pose, its shapes with it."""
        old = self._objects.get(object_id)
        if old is None:
            raise CollisionModelError(f'collision_object: MOVE of {object_id!r}, which the '
                                      'world does not have')
        self._commit({**self._objects,
                      object_id: WorldObject(object_id, np.asarray(T_root_object, float),
                                             old.shapes)})

    def remove(self, object_id: str = ''):
        """REMOVE: the object of that id; every world object when ``object_id`` is ''."""
        if object_id and object_id not in self._objects:
            raise CollisionModelError(f'collision_object: REMOVE of {object_id!r}, which the '
                                      'world does not have')
        self._commit({k: v for k, v in self._objects.items() if object_id and k != object_id})

    def with_attached(self, objects: Sequence[AttachedObject]) -> 'CollisionScene':
        """Return a copy of the scene with ``objects`` attached too (for one request)."""
        other = object.__new__(CollisionScene)
        other.__dict__.update(self.__dict__)        # the robot's coal objects and their lock
        other._commit(self._objects, {**self._attached, **{o.id: o for o in objects}})
        return other

    # -- checks ------------------------------------------------------------------------------

    def _index_movers(self):
        """Index the shapes that move with the links (robot, attached) for the compiled test.

        Their links, local poses, bounding-sphere centres and radii.
        """
        movers = self._robot + list(self._carried)
        self._movers = [m[2] for m in movers]
        self._link_of = np.array([m[0] for m in movers], dtype=np.int64)
        self._local = np.array([m[1] for m in movers], dtype=float).reshape(-1, 4, 4)
        self._centre = np.array([m[3] for m in movers], dtype=float).reshape(-1, 3)
        self._mover_radius = np.array([m[4] for m in movers], dtype=float)

    def _index_world(self):
        """Index the world's shapes after the movers: coal objects, centres in root, radii."""
        self._objects_all = self._movers + [w[1] for w in self._world]
        self._world_centre = np.array([w[2] for w in self._world], dtype=float).reshape(-1, 3)
        self._radius = np.concatenate([self._mover_radius,
                                       np.array([w[3] for w in self._world], dtype=float)])

    def _place(self, values, pairs):
        """Return (the carried shapes' poses (m, 4, 4), the near pairs of ``pairs``).

        Near: their bounding spheres come within the padding; one compiled call after the
        links' poses.
        """
        return _near_pairs(self.link_poses.poses(values), self._link_of, self._local,
                           self._centre, self._world_centre, self._radius, pairs,
                           self.padding)

    def _candidate_pairs(self):
        """Every checked pair as (a, b) over robot, attached, world shapes (in that order)."""
        nr, na, nw = len(self._robot), len(self._carried), len(self._world)
        pairs = [self._self_pairs]
        if nw:
            pairs.append(np.array([(a, nr + na + w) for a in range(nr) for w in range(nw)],
                                  dtype=np.int64).reshape(-1, 2))
        for k, (_, _, _, _, _, o) in enumerate(self._carried):
            allowed = {o.link, *o.touch_links}
            rows = [(a, nr + k) for a in range(nr) if self._robot[a][5] not in allowed]
            rows += [(nr + k, nr + na + w) for w in range(nw)]
            pairs.append(np.array(rows, dtype=np.int64).reshape(-1, 2))
        return np.concatenate(pairs) if pairs else np.zeros((0, 2), np.int64)

    def _name(self, k):
        nr, na = len(self._robot), len(self._carried)
        if k < nr:
            return f'link {self._robot[k][5]!r}'
        if k < nr + na:
            return f'attached object {self._carried[k - nr][5].id!r}'
        return f'object {self._world[k - nr - na][0]!r}'

    def _placed_objects(self, pairs, M):
        """Set the transforms of the carried shapes that ``pairs`` name; return every object."""
        import coal
        objs, m = self._objects_all, len(M)
        for k in np.unique(pairs).tolist():
            if k < m:
                objs[k].setTransform(coal.Transform3s(M[k, :3, :3], M[k, :3, 3]))
        return objs

    def _hits(self, values, first):
        import coal
        M, near = self._place(values, self._pairs)
        objs = self._placed_objects(near, M)
        out, res, req = [], self._result, self._request
        for a, b in near.tolist():
            res.clear()
            if coal.collide(objs[a], objs[b], req, res):
                out.append((a, b))
                if first:
                    break
        return out

    def contacts(self, values, first: bool = False) -> List[Tuple[str, str]]:
        """Return the pairs in collision at ``values`` (the tree's values vector) by name.

        Names read ``link 'forearm'``, ``object 'table'``, ``attached object 'tool'``.
        ``first``: stop at the first pair found.
        """
        with self._lock:
            return [(self._name(a), self._name(b)) for a, b in self._hits(values, first)]

    def contacts_and_links(self, values) -> Tuple[List[Tuple[str, str]], set]:
        """Return (:meth:`contacts`, the robot links in any of them) at ``values``."""
        nr = len(self._robot)
        with self._lock:
            hits = self._hits(values, False)
            return ([(self._name(a), self._name(b)) for a, b in hits],
                    {self._robot[k][5] for pair in hits for k in pair if k < nr})

    def link_contacts(self, values) -> set:
        """Return {frozenset((link, link))} of the robot's own pairs in collision."""
        nr = len(self._robot)
        with self._lock:
            return {frozenset((self._robot[a][5], self._robot[b][5]))
                    for a, b in self._hits(values, False) if a < nr and b < nr}

    def in_collision(self, values) -> Optional[str]:
        """Return None when ``values`` are collision-free, else 'A hits B' naming one pair."""
        hit = self.contacts(values, first=True)
        return f'{hit[0][0]} hits {hit[0][1]}' if hit else None

    def distances(self, values) -> List[Tuple[float, str, str]]:
        """Return (distance, A, B) of every checked pair at ``values``, nearest first.

        A distance is 0 or less for shapes in contact (coal's signed distance where it has
        one); the padding is not subtracted.
        """
        import coal
        with self._lock:
            M, _ = self._place(values, self._pairs[:0])
            objs = self._placed_objects(self._pairs, M)
            out = []
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            for a, b in self._pairs.tolist():
                res.clear()
                coal.distance(objs[a], objs[b], req, res)
                out.append((float(res.min_distance), self._name(a), self._name(b)))
        return sorted(out)

    def values_for(self, q, rest=None) -> np.ndarray:
        """Return the tree's values vector of the chain's joints ``q`` (others from ``rest``)."""
        return self.link_poses.values_for(q, rest)

    def checked_pairs(self) -> Iterable[Tuple[str, str]]:
        """Return the robot's link pairs that are checked against each other."""
        return sorted({tuple(sorted((self._robot[a][5], self._robot[b][5])))
                       for a, b in self._self_pairs.tolist()})
