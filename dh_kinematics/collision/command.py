"""``dh-kinematics collide``: the link pairs in contact at joint values, the nearest pair.

ValueError names bad input (the command line answers it with exit status 2).
"""

import json
import math
import sys

import numpy as np

from .load import collision_scene
from .shapes import CollisionModelError
from ..urdf_import import parse_urdf


def scene_for(d, robot, srdf_path, padding, urdf_path):
    """Return the CollisionScene of a description, the SRDF read from ``srdf_path``."""
    if d.tree is None:
        raise ValueError(f'{robot}: a DH table from YAML has no collision geometry; give the '
                         'robot as a .urdf or .xacro')
    srdf = ''
    if srdf_path:
        try:
            with open(srdf_path) as f:
                srdf = f.read()
        except OSError as exc:
            raise ValueError(f'--srdf: cannot read {srdf_path!r} ({exc.strerror})') from None
    try:
        return collision_scene(d, srdf, padding, urdf_path,
                               log=lambda m: print(m, file=sys.stderr))
    except CollisionModelError as exc:
        raise ValueError(str(exc)) from None


def collide(d, scene, values, deg, as_json):
    """Print the pairs in contact and the minimum distance; return 1 in contact, else 0."""
    tree = d.tree
    n = d.robot.n if d.robot is not None else 0
    if values is None or len(values) not in (n, len(tree.variables)):
        raise ValueError(f'--q: give the {n} chain joints or all {len(tree.variables)} '
                         f'joints ({", ".join(tree.variables)}), got '
                         f'{0 if values is None else len(values)} values')
    q = np.array(values, dtype=float)
    if not np.isfinite(q).all():
        raise ValueError(f'--q: values must be finite, got {values}')
    if deg:
        joints = {j.name: j for j in parse_urdf(d.urdf, d.source)[2]}
        prismatic = [joints[name].type == 'prismatic' for name in tree.variables][:len(q)]
        q = np.where(prismatic, q, np.radians(q))
    v = scene.values_for(q)
    contacts = scene.contacts(v)
    nearest = scene.distances(v)
    d_min = nearest[0] if nearest else (math.inf, '', '')
    if as_json:
        print(json.dumps({'contacts': [list(c) for c in contacts], 'min_distance': d_min[0],
                          'nearest': list(d_min[1:])}))
    else:
        for a, b in contacts:
            print(f'contact: {a} - {b}')
        print(f'minimum distance: {d_min[0]:.6f} m ({d_min[1]} - {d_min[2]})' if nearest else
              'minimum distance: no pairs checked')
    return 1 if contacts else 0
