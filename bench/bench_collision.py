"""Benchmark collision checks and collision-aware IK (issue 39), same process, same machine.

* One self-plus-world check of the Panda (example-robot-data's URDF: collision meshes, the
  fingers' boxes; its SRDF's pairs left out) and the UR5 (its meshes, computed pairs) with 10
  boxes around it, against pinocchio + coal (``computeCollisions`` over the same pairs and
  boxes): random in-limit configurations, the same for both, all pairs checked (no stop at
  the first contact) and stopping at the first.
* IK on the UR5 (closed form, 8 branches) with ``collision=`` against without: targets whose
  preferred branch is free, and targets where every branch is checked.

Ratios are peer / ours (> 1: ours faster) and with / without.
"""

import argparse
from importlib.metadata import distribution
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import best_time, fmt_time  # noqa: E402
from dh_kinematics import kinematics as kin  # noqa: E402
from dh_kinematics.collision import collision_scene, make_shape, WorldObject  # noqa: E402
from dh_kinematics.description import load_description  # noqa: E402
from dh_kinematics.ik import solve_ik  # noqa: E402

ERD = str(distribution('example-robot-data').locate_file(
    'cmeel.prefix/share/example-robot-data/robots'))
ROBOTS = {'panda': ('panda_description/urdf/panda.urdf', 'panda_hand',
                    'panda_description/srdf/panda.srdf'),
          'ur5': ('ur_description/urdf/ur5_robot.urdf', 'tool0', None)}


def boxes(rng, k=10):
    """Return k boxes 0.1-0.3 m, 0.5-0.9 m from the base, in any direction above z = 0."""
    out = []
    for _ in range(k):
        d = rng.normal(size=3)
        d[2] = abs(d[2])
        T = np.eye(4)
        T[:3, 3] = d / np.linalg.norm(d) * rng.uniform(0.5, 0.9)
        out.append((T, rng.uniform(0.1, 0.3, 3)))
    return out


def pinocchio_model(urdf, world):
    """Return (model, geometry model with the boxes on the universe, robot geometries)."""
    import coal
    import pinocchio as pin
    model = pin.buildModelFromUrdf(urdf)
    geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION,
                                 package_dirs=[os.path.dirname(os.path.dirname(ERD))])
    n_robot = len(geom.geometryObjects)
    for k, (T, size) in enumerate(world):
        g = pin.GeometryObject(f'box{k}', 0, pin.SE3(T[:3, :3], T[:3, 3]), coal.Box(*size))
        geom.addGeometryObject(g)
    return model, geom, n_robot


def run(quick):
    import pinocchio as pin
    rng = np.random.default_rng(39)
    world = boxes(rng)
    lines = ['| robot | check | dh_kinematics | pinocchio + coal | ratio |',
             '|---|---|---|---|---|']
    for name, (path, tip, srdf) in ROBOTS.items():
        urdf = os.path.join(ERD, path)
        d = load_description(urdf, tip_link=tip)
        scene = collision_scene(d, open(os.path.join(ERD, srdf)).read() if srdf else '',
                                urdf_path=urdf)
        for k, (T, size) in enumerate(world):
            scene.add(WorldObject(f'box{k}', T, (make_shape('box', size),)))
        model, geom, n_robot = pinocchio_model(urdf, world)
        # the same pairs: ours (self, by link name) and every robot geometry against each box
        checked = {frozenset(p) for p in scene.checked_pairs()}
        names = [g.name for g in geom.geometryObjects]
        parent = [model.frames[g.parentFrame].name for g in geom.geometryObjects[:n_robot]]
        for a in range(len(names)):
            for b in range(a + 1, len(names)):
                robot_pair = a < n_robot and b < n_robot
                if (robot_pair and frozenset((parent[a], parent[b])) in checked) or \
                        (a < n_robot <= b):
                    geom.addCollisionPair(pin.CollisionPair(a, b))
        data, gdata = model.createData(), pin.GeometryData(geom)
        tree = d.tree
        lo = np.maximum(tree.lower[:len(tree.variables)], -np.pi)
        hi = np.minimum(tree.upper[:len(tree.variables)], np.pi)
        V = [tree.with_mimic(rng.uniform(lo, hi)) for _ in range(20 if quick else 200)]
        order = [tree.values.index(model.names[j]) for j in range(1, model.njoints)]
        Q = [np.array([v[i] for i in order]) for v in V]
        agree = sum(bool(scene.contacts(v)) == pin.computeCollisions(model, data, geom, gdata,
                                                                     q, False)
                    for v, q in zip(V, Q))
        for first in (False, True):
            def ours():
                for v in V:
                    scene.contacts(v, first=first)

            def theirs():
                for q in Q:
                    pin.computeCollisions(model, data, geom, gdata, q, first)
            t_ours = best_time(ours, repeat=3) / len(V)
            t_pin = best_time(theirs, repeat=3) / len(V)
            lines.append(f'| {name} ({len(checked)} self pairs, 10 boxes) | '
                         f'{"first contact" if first else "all pairs"} | {fmt_time(t_ours)} | '
                         f'{fmt_time(t_pin)} | {t_pin / t_ours:.2f}x |')
        lines.append(f'| {name} | verdicts agree | {agree} of {len(V)} | | |')
    print('\n'.join(lines))
    # IK with and without the filter
    urdf = os.path.join(ERD, ROBOTS['ur5'][0])
    d = load_description(urdf, tip_link='tool0')
    r = d.robot
    scene = collision_scene(d, '', urdf_path=urdf)
    T_table = np.eye(4)
    T_table[2, 3] = -0.055
    scene.add(WorldObject('table', T_table, (make_shape('box', (3.0, 3.0, 0.1)),)))
    cases = {'preferred branch free': [], 'every branch checked': []}
    for _ in range(3000):
        q = rng.uniform(np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi))
        T = kin.end_pose(r, q)
        res = solve_ik(r, T, seed=q, collision=scene)
        if res.success and np.allclose(res.q, q):
            cases['preferred branch free'].append((T, q))
        elif not res.success:
            cases['every branch checked'].append((T, q))
    print('\n| UR5, closed form | without | with collision= | ratio |\n|---|---|---|---|')
    for label, items in cases.items():
        items = items[:20 if quick else 100]

        def plain():
            for T, q in items:
                solve_ik(r, T, seed=q)

        def avoiding():
            for T, q in items:
                solve_ik(r, T, seed=q, collision=scene)
        t0 = best_time(plain, repeat=3) / len(items)
        t1 = best_time(avoiding, repeat=3) / len(items)
        print(f'| {label} ({len(items)} targets) | {fmt_time(t0)} | {fmt_time(t1)} | '
              f'{t1 / t0:.1f}x |')


if __name__ == '__main__':
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true')
    run(ap.parse_args().quick)
