"""Collision shapes: what a URDF's ``<collision>`` elements and a world object are made of.

A :class:`Shape` is plain data (kind, dimensions, pose in its owner's frame, a mesh's file or
its vertices and triangles), checked when it is made, so that a bad dimension is refused with
its field named before any geometry exists; :func:`coal_geometry` turns it into coal's
geometry (meshes as bounding-volume hierarchies, loaded once per file and scale). Sizes are
SI: metres, as URDF and shape_msgs write them.
"""

from dataclasses import dataclass
import math
import os
import threading
from typing import Dict, List, Optional, Tuple

import numpy as np

from ..meshes import resolve_mesh_path
from ..transforms.euler import matrix_from_rpy
from ..urdf_import import _floats, robot_xml, URDFError

#: Shape kinds and the dimensions each takes (URDF's and shape_msgs/SolidPrimitive's order).
DIMENSIONS = {'box': ('x', 'y', 'z'), 'sphere': ('radius',), 'cylinder': ('radius', 'length'),
              'cone': ('radius', 'length'), 'capsule': ('radius', 'length'),
              'mesh': ('scale x', 'scale y', 'scale z'), 'plane': ('a', 'b', 'c', 'd')}


class CollisionModelError(ValueError):
    """A collision shape that cannot be built; the message names the field and the value."""


@dataclass(frozen=True, eq=False)
class Shape:
    """One collision shape.

    Attributes
    ----------
    kind : str
        A key of :data:`DIMENSIONS`.
    size : tuple of float
        Its dimensions (:data:`DIMENSIONS`); a mesh's scale; a plane's a x + b y + c z + d = 0.
    T : ndarray (4, 4)
        Pose in the owner's frame (the link, or the object).
    mesh : str
        A mesh's file ('' for inline vertices).
    vertices, triangles : ndarray (V, 3) float, (F, 3) int, or None
        An inline mesh (shape_msgs/Mesh).

    """

    kind: str
    size: Tuple[float, ...]
    T: np.ndarray
    mesh: str = ''
    vertices: Optional[np.ndarray] = None
    triangles: Optional[np.ndarray] = None


def make_shape(kind, size, T=None, mesh='', vertices=None, triangles=None, what='shape'):
    """Return a checked :class:`Shape`; CollisionModelError naming ``what`` and the value."""
    if kind not in DIMENSIONS:
        raise CollisionModelError(f'{what}: unknown shape {kind!r} (one of '
                                  f'{", ".join(DIMENSIONS)})')
    names = DIMENSIONS[kind]
    size = tuple(float(v) for v in size)
    if len(size) != len(names):
        raise CollisionModelError(f'{what}: a {kind} takes {len(names)} dimensions '
                                  f'({", ".join(names)}), got {list(size)}')
    for name, v in zip(names, size):
        if not math.isfinite(v) or (kind != 'plane' and not v > 0):
            raise CollisionModelError(f'{what}: {kind} {name} = {v}: must be a finite '
                                      f'{"number" if kind == "plane" else "positive length"}')
    if kind == 'plane' and not any(size[:3]):
        raise CollisionModelError(f'{what}: plane normal (a, b, c) = (0, 0, 0)')
    T = np.eye(4) if T is None else np.array(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise CollisionModelError(f'{what}: pose is not a finite 4x4 transform: {T.tolist()}')
    if kind == 'mesh':
        if vertices is None and not mesh:
            raise CollisionModelError(f'{what}: a mesh needs a file or vertices and triangles')
        if vertices is not None:
            vertices = np.array(vertices, dtype=float).reshape(-1, 3)
            triangles = np.array(triangles, dtype=np.int64).reshape(-1, 3)
            if not np.all(np.isfinite(vertices)):
                raise CollisionModelError(f'{what}: mesh vertices are not all finite')
            if len(triangles) == 0 or triangles.min() < 0 or \
                    triangles.max() >= len(vertices):
                raise CollisionModelError(f'{what}: mesh triangles index vertices outside '
                                          f'0..{len(vertices) - 1} (or there are none)')
        elif not os.path.isfile(mesh):
            raise CollisionModelError(f'{what}: mesh file {mesh!r} does not exist')
    return Shape(kind, size, T, mesh, vertices, triangles)


def _origin(el, what):
    origin = el.find('origin')
    xyz = _floats(origin.get('xyz') if origin is not None else None, 3, f'{what} origin xyz')
    rpy = _floats(origin.get('rpy') if origin is not None else None, 3, f'{what} origin rpy')
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = matrix_from_rpy(rpy or [0.0, 0.0, 0.0]), xyz or [0.0, 0.0, 0.0]
    return T


def _urdf_geometry(geometry, T, urdf_path, what):
    for el in geometry:
        if el.tag == 'box':
            return make_shape('box', _floats(el.get('size'), 3, f'{what} box size'), T,
                              what=what)
        if el.tag == 'sphere':
            return make_shape('sphere', [_number(el, 'radius', what)], T, what=what)
        if el.tag in ('cylinder', 'capsule'):
            return make_shape(el.tag, [_number(el, 'radius', what), _number(el, 'length', what)],
                              T, what=what)
        if el.tag == 'mesh':
            uri = el.get('filename') or ''
            if not uri:
                raise CollisionModelError(f'{what}: <mesh> has no filename')
            scale = _floats(el.get('scale'), 3, f'{what} mesh scale') or [1.0, 1.0, 1.0]
            path = resolve_mesh_path(uri, urdf_path)
            if not os.path.isfile(path):
                raise CollisionModelError(f'{what}: mesh {uri!r} not found (looked for {path!r};'
                                          ' package:// is searched above the URDF and in '
                                          'AMENT_PREFIX_PATH / ROS_PACKAGE_PATH)')
            return make_shape('mesh', scale, T, mesh=path, what=what)
        raise CollisionModelError(f'{what}: unknown geometry <{el.tag}>')
    raise CollisionModelError(f'{what}: <geometry> is empty')


def _number(el, name, what):
    v = _floats(el.get(name), 1, f'{what} {el.tag} {name}')
    if v is None:
        raise CollisionModelError(f'{what}: <{el.tag}> needs {name}="..."')
    return v[0]


def link_shapes_from_urdf(text, urdf_path=None, source='<urdf>') -> Dict[str, List[Shape]]:
    """Return {link: [Shape]} of every ``<collision>`` of a URDF (poses in the link frame).

    ``urdf_path``: the URDF's file, where relative and ``package://`` meshes are looked for
    (the working directory when None, as for a ``robot_description`` string). Links without
    ``<collision>`` are left out. CollisionModelError (or URDFError) names the link.
    """
    root = robot_xml(text, source)
    where = urdf_path or os.path.join(os.getcwd(), 'robot_description.urdf')
    out: Dict[str, List[Shape]] = {}
    for link in root.findall('link'):
        name = link.get('name')
        for k, c in enumerate(link.findall('collision')):
            what = f'{source}: link {name!r} collision {k}'
            geometry = c.find('geometry')
            if geometry is None:
                raise CollisionModelError(f'{what}: no <geometry>')
            try:
                shape = _urdf_geometry(geometry, _origin(c, what), where, what)
            except URDFError as exc:
                raise CollisionModelError(str(exc)) from None
            out.setdefault(name, []).append(shape)
    return out


def require_coal():
    """Return the coal module; CollisionModelError saying how to install it when missing."""
    try:
        import coal
    except ImportError as exc:
        raise CollisionModelError(f'collision checking needs the coal package (pip install '
                                  f'coal): {exc}') from None
    return coal


_meshes: Dict[tuple, object] = {}
_meshes_lock = threading.Lock()


def _mesh_geometry(shape):
    import coal
    if shape.vertices is not None:
        V = shape.vertices * np.array(shape.size)
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(shape.triangles), len(V))
        model.addVertices(V)
        model.addTriangles(shape.triangles)
        model.endModel()
        return model
    key = (shape.mesh, shape.size, os.path.getmtime(shape.mesh))
    with _meshes_lock:
        model = _meshes.get(key)
    if model is None:
        try:
            model = coal.MeshLoader().load(shape.mesh, np.array(shape.size))
        except Exception as exc:            # assimp's errors come as RuntimeError / ValueError
            raise CollisionModelError(f'mesh {shape.mesh!r} does not load: {exc}') from None
        if getattr(model, 'num_tris', 0) == 0:
            raise CollisionModelError(f'mesh {shape.mesh!r} has no triangles')
        with _meshes_lock:
            _meshes[key] = model
    return model


def coal_geometry(shape: Shape):
    """Return the coal geometry of a :class:`Shape` in its own frame, its local AABB computed.

    Cylinders, cones and capsules lie along their z axis, centred, as in URDF and
    shape_msgs; a plane is coal's ``Plane`` (a x + b y + c z = -d, both sides in contact).
    """
    import coal
    k, s = shape.kind, shape.size
    if k == 'box':
        g = coal.Box(*s)
    elif k == 'sphere':
        g = coal.Sphere(s[0])
    elif k == 'cylinder':
        g = coal.Cylinder(s[0], s[1])
    elif k == 'cone':
        g = coal.Cone(s[0], s[1])
    elif k == 'capsule':
        g = coal.Capsule(s[0], s[1])
    elif k == 'plane':
        n = np.array(s[:3])
        g = coal.Plane(n / np.linalg.norm(n), -s[3] / np.linalg.norm(n))
    else:
        g = _mesh_geometry(shape)
    g.computeLocalAABB()
    return g
