"""Hostile inputs for fuzzing the core and the node: used by the tests and bench/fuzz.py.

Seeded generators only (numpy ``Generator`` in, values out); nothing here checks anything.
"""

import copy
import math

#: Floats that break careless code: signed zeros, extremes, subnormals, NaN, infinities.
HOSTILE = [0.0, -0.0, 1.0, -1.0, math.pi, -math.pi, 1e308, -1e308, 5e-324, -5e-324, 1e-310,
           float('nan'), float('inf'), float('-inf'), 1e6, float(2 ** 53)]


def random_joint_state(rng, robot):
    """Return a hostile JointState as (names, positions): random names, lengths and values."""
    pool = list(robot.joint_names) + ['', 'x', 'gripper', robot.joint_names[0] + ' ', 'é']
    k = int(rng.integers(0, len(pool) + 3))
    names = [pool[int(i)] for i in rng.integers(0, len(pool), k)]
    m = k if rng.random() < 0.8 else int(rng.integers(0, k + 3))
    vals = [HOSTILE[int(i)] if rng.random() < 0.3 else float(rng.normal(0, 3))
            for i in rng.integers(0, len(HOSTILE), m)]
    return names, vals


def random_float(rng):
    """Return a hostile float 30 % of the time, else a normal one."""
    return HOSTILE[int(rng.integers(len(HOSTILE)))] if rng.random() < 0.3 else \
        float(rng.normal(0, 1))


def mutate_robot_dict(rng, data):
    """Apply one random structural mutation to a parsed robot file ``data`` (in place)."""
    values = [None, True, 0, -1, 1e308, float('nan'), float('inf'), 'x', '', [], {}, [1, 2, 3],
              {'a': 1}, 0.5, -360, 1e-300]
    paths = []

    def walk(node, path):
        if isinstance(node, dict):
            for k, v in node.items():
                paths.append(path + [k])
                walk(v, path + [k])
        elif isinstance(node, list):
            for i, v in enumerate(node):
                paths.append(path + [i])
                walk(v, path + [i])
    walk(data, [])
    if not paths:                       # emptied by earlier mutations: give it a key back
        if isinstance(data, dict):
            data['k' + str(rng.integers(100))] = values[rng.integers(len(values))]
        elif isinstance(data, list):
            data.append(values[rng.integers(len(values))])
        return
    path = paths[rng.integers(len(paths))]
    parent = data
    for k in path[:-1]:
        parent = parent[k]
    op = rng.integers(3)
    if op == 0:
        parent[path[-1]] = values[rng.integers(len(values))]
    elif op == 1:
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent['k' + str(rng.integers(100))] = values[rng.integers(len(values))]
    else:
        parent.append(copy.deepcopy(parent[0]) if parent else None)


#: Hostile attribute values for URDF mutations.
URDF_HOSTILE = ('', 'nan', 'inf', '-inf', '1e999', 'x', '1 2', '0 0 0 0', '0 0 0', '-1',
                'none', 'base', '&amp;', ' ', '1e-320')


def mutate_urdf(rng, text):
    """Return URDF ``text`` with one random mutation.

    An attribute replaced, an element dropped or copied, a joint type or a mimic leader
    changed, or the text cut short.
    """
    import xml.etree.ElementTree as ET
    op = int(rng.integers(6))
    if op == 5:
        return text[:int(rng.integers(len(text)))]
    root = ET.fromstring(text)
    nodes = list(root.iter())
    node = nodes[int(rng.integers(len(nodes)))]
    if op == 0 and node.attrib:
        key = sorted(node.attrib)[int(rng.integers(len(node.attrib)))]
        node.set(key, URDF_HOSTILE[int(rng.integers(len(URDF_HOSTILE)))])
    elif op == 1 and node is not root:
        parent = next(p for p in nodes if node in list(p))
        parent.remove(node)
    elif op == 2 and node is not root:
        parent = next(p for p in nodes if node in list(p))
        parent.append(copy.deepcopy(node))
    elif op == 3:
        joints = root.findall('joint')
        if joints:
            kinds = ('revolute', 'continuous', 'prismatic', 'fixed', 'floating', 'planar', 'x')
            kind = kinds[int(rng.integers(len(kinds)))]
            joints[int(rng.integers(len(joints)))].set('type', kind)
    else:
        joints = root.findall('joint')
        if len(joints) > 1:
            a, b = (joints[int(i)] for i in rng.choice(len(joints), 2, replace=False))
            ET.SubElement(a, 'mimic', joint=b.get('name') or '',
                          multiplier=str(rng.normal()), offset=str(rng.normal()))
    return ET.tostring(root, encoding='unicode')


def calibrated_urdf(rng, text, sigma_position=4e-4, sigma_angle=math.radians(0.04)):
    """Return URDF ``text`` with every joint's origin moved as a real arm's differs from its own.

    Each ``<origin>`` of a ``<joint>`` gets N(0, sigma_position) added to x, y, z (m) and is
    turned by N(0, sigma_angle) about each of x, y, z (rad): an arm on the floor, as a
    calibration finds it (Universal Robots ship one per robot: a few tenths of a millimetre,
    some hundredths of a degree per link).
    """
    import xml.etree.ElementTree as ET
    from .transforms.euler import matrix_from_rpy, rpy_from_matrix
    from .transforms.rotations import matrix_from_rot_x, matrix_from_rot_y, matrix_from_rot_z
    root = ET.fromstring(text)
    for joint in root.iter('joint'):
        origin = joint.find('origin')
        if origin is None:
            origin = ET.SubElement(joint, 'origin')
        xyz = [float(v) for v in (origin.get('xyz') or '0 0 0').split()]
        rpy = [float(v) for v in (origin.get('rpy') or '0 0 0').split()]
        a = rng.normal(0.0, sigma_angle, 3)
        R = matrix_from_rpy(rpy) @ matrix_from_rot_x(a[0]) @ matrix_from_rot_y(a[1]) @ \
            matrix_from_rot_z(a[2])
        xyz = [v + rng.normal(0.0, sigma_position) for v in xyz]
        origin.set('xyz', ' '.join(repr(float(v)) for v in xyz))
        origin.set('rpy', ' '.join(repr(float(v)) for v in rpy_from_matrix(R, check=False)))
    return ET.tostring(root, encoding='unicode')
