"""Robot YAML files: strict loading into a :class:`~dh_kinematics.robot.Robot`, and dumping.

Loading is a pure function of the text. Every problem raises :class:`RobotModelError` whose
message names the file, the joint and the field, e.g.
``ur5e.yaml: joints[2] (elbow_joint): alpha: expected a number, got 'ninety'``.
The schema is documented in ``docs/robot_yaml.md``.
"""

import math
import os
import re
from typing import Union

import numpy as np
import yaml

from .robot import Joint, MODIFIED, PRISMATIC, REVOLUTE, Robot, RobotModelError, STANDARD
from .transforms.euler import matrix_from_rpy
from .transforms.homogeneous import transform_from_rotation_translation
from .transforms.validation import check_transform

LENGTH_UNITS = {'m': 1.0, 'mm': 1e-3}
ANGLE_UNITS = {'rad': 1.0, 'deg': math.pi / 180.0}

ROBOT_KEYS = {'name', 'convention', 'units', 'base_frame', 'world_frame', 'base', 'tool',
              'tool_frame', 'description', 'source'}
JOINT_KEYS = {'name', 'type', 'a', 'alpha', 'd', 'theta', 'limits', 'frame'}
LIMIT_KEYS = {'lower', 'upper', 'velocity'}


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate keys and reads 1e-3 as a number (YAML 1.2 floats)."""


def _no_duplicates(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f'duplicate key {key!r} (first at line {seen[key] + 1})',
                key_node.start_mark)
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _no_duplicates)
_StrictLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list('-+0123456789.'))


class _Ctx:
    """Where we are in the file, for error messages."""

    def __init__(self, source):
        self.source = source

    def fail(self, where, msg):
        raise RobotModelError(f'{self.source}: {where}: {msg}')


def _mapping(ctx, value, where, allowed, required=()):
    if not isinstance(value, dict):
        ctx.fail(where, f'expected a mapping, got {_show(value)}')
    unknown = sorted(set(map(str, value)) - allowed)
    if unknown:
        ctx.fail(where, f'unknown key(s) {", ".join(unknown)} (allowed: '
                        f'{", ".join(sorted(allowed))})')
    missing = [k for k in required if k not in value]
    if missing:
        ctx.fail(where, f'missing required key(s) {", ".join(missing)}')
    return value


def _show(v):
    return f'{v!r} ({type(v).__name__})' if v is not None else 'nothing (null)'


def _number(ctx, value, where, scale=1.0):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        ctx.fail(where, f'expected a number, got {_show(value)}')
    if not math.isfinite(value):
        ctx.fail(where, f'expected a finite number, got {value}')
    return float(value) * scale


def _name(ctx, value, where):
    if not isinstance(value, str) or not value.strip():
        ctx.fail(where, f'expected a non-empty name, got {_show(value)}')
    if not re.fullmatch(r'[A-Za-z_][A-Za-z0-9_/]*', value):
        ctx.fail(where, f'{value!r} is not a valid ROS name (letters, digits, _ and /, not '
                        'starting with a digit)')
    return value


def _choice(ctx, value, where, options):
    if value not in options:
        ctx.fail(where, f'{_show(value)} is not one of {", ".join(map(repr, options))}')
    return value


def _fixed_transform(ctx, value, where, m, rad):
    v = _mapping(ctx, value, where, {'xyz', 'rpy', 'matrix'})
    if 'matrix' in v:
        if 'xyz' in v or 'rpy' in v:
            ctx.fail(where, 'give either matrix or xyz/rpy, not both')
        M = v['matrix']
        if not (isinstance(M, list) and len(M) == 4
                and all(isinstance(r, list) and len(r) == 4 for r in M)):
            ctx.fail(f'{where}.matrix', 'expected a 4 x 4 list of lists')
        T = np.array([[_number(ctx, x, f'{where}.matrix[{r}][{c}]') for c, x in enumerate(row)]
                      for r, row in enumerate(M)])
        T[:3, 3] *= m
        try:
            check_transform(T, name=f'{where}.matrix')
        except ValueError as exc:
            ctx.fail(where, str(exc))
        return T

    def vec3(key):
        x = v.get(key, [0, 0, 0])
        if not (isinstance(x, list) and len(x) == 3):
            ctx.fail(f'{where}.{key}', f'expected a list of 3 numbers, got {_show(x)}')
        return [_number(ctx, e, f'{where}.{key}[{i}]') for i, e in enumerate(x)]

    xyz = np.array(vec3('xyz')) * m
    rpy = np.array(vec3('rpy')) * rad
    return transform_from_rotation_translation(matrix_from_rpy(rpy), xyz, check=False)


def _joint(ctx, i, value, m, rad):
    where = f'joints[{i}]'
    if isinstance(value, dict) and isinstance(value.get('name'), str):
        where += f' ({value["name"]})'
    v = _mapping(ctx, value, where, JOINT_KEYS, ('name', 'type', 'a', 'alpha', 'd', 'theta',
                                                 'limits', 'frame'))
    name = _name(ctx, v['name'], f'{where}: name')
    jtype = _choice(ctx, v['type'], f'{where}: type', (REVOLUTE, PRISMATIC))
    q_scale = m if jtype == PRISMATIC else rad
    lim = _mapping(ctx, v['limits'], f'{where}: limits', LIMIT_KEYS, ('lower', 'upper'))
    lower = _number(ctx, lim['lower'], f'{where}: limits.lower', q_scale)
    upper = _number(ctx, lim['upper'], f'{where}: limits.upper', q_scale)
    if lower > upper:
        ctx.fail(f'{where}: limits', f'lower {lim["lower"]} is above upper {lim["upper"]}')
    velocity = None
    if lim.get('velocity') is not None:
        velocity = _number(ctx, lim['velocity'], f'{where}: limits.velocity', q_scale)
        if velocity <= 0:
            ctx.fail(f'{where}: limits.velocity', f'must be positive, got {lim["velocity"]}')
    return Joint(name=name, type=jtype,
                 a=_number(ctx, v['a'], f'{where}: a', m),
                 alpha=_number(ctx, v['alpha'], f'{where}: alpha', rad),
                 d=_number(ctx, v['d'], f'{where}: d', m),
                 theta=_number(ctx, v['theta'], f'{where}: theta', rad),
                 lower=lower, upper=upper, frame=_name(ctx, v['frame'], f'{where}: frame'),
                 velocity=velocity)


def robot_from_dict(data, source='<dict>'):
    """Build a Robot from the parsed YAML structure; RobotModelError on any defect."""
    ctx = _Ctx(source)
    top = _mapping(ctx, data, 'top level', {'robot', 'joints'}, ('robot', 'joints'))
    r = _mapping(ctx, top['robot'], 'robot', ROBOT_KEYS, ('name', 'convention', 'units'))
    name = _name(ctx, r['name'], 'robot.name')
    convention = _choice(ctx, r['convention'], 'robot.convention', (STANDARD, MODIFIED))
    units = _mapping(ctx, r['units'], 'robot.units', {'length', 'angle'}, ('length', 'angle'))
    m = LENGTH_UNITS[_choice(ctx, units['length'], 'robot.units.length', tuple(LENGTH_UNITS))]
    rad = ANGLE_UNITS[_choice(ctx, units['angle'], 'robot.units.angle', tuple(ANGLE_UNITS))]
    base_frame = _name(ctx, r.get('base_frame', 'base_link'), 'robot.base_frame')
    world_frame = _name(ctx, r.get('world_frame', 'world'), 'robot.world_frame')
    T_base = _fixed_transform(ctx, r['base'], 'robot.base', m, rad) if 'base' in r else None
    T_tool, tool_frame = None, None
    if 'tool' in r:
        T_tool = _fixed_transform(ctx, r['tool'], 'robot.tool', m, rad)
        if 'tool_frame' not in r:
            ctx.fail('robot', 'tool_frame is required when tool is given')
        tool_frame = _name(ctx, r['tool_frame'], 'robot.tool_frame')
    elif 'tool_frame' in r:
        ctx.fail('robot.tool_frame', 'given without a tool transform (add robot.tool)')
    for key in ('description', 'source'):
        if key in r and not isinstance(r[key], str):
            ctx.fail(f'robot.{key}', f'expected text, got {_show(r[key])}')
    joints = top['joints']
    if not isinstance(joints, list) or not joints:
        ctx.fail('joints', f'expected a non-empty list of joints, got {_show(joints)}')
    js = [_joint(ctx, i, j, m, rad) for i, j in enumerate(joints)]
    return Robot(name=name, convention=convention, joints=tuple(js), base_frame=base_frame,
                 world_frame=world_frame, T_world_base=T_base, T_n_tool=T_tool,
                 tool_frame=tool_frame, source=source, description=r.get('description', ''))


def robot_from_yaml_string(text, source='<string>'):
    """Parse YAML text into a Robot (pure function); RobotModelError on any defect."""
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f'line {mark.line + 1}, column {mark.column + 1}' if mark else 'YAML'
        problem = getattr(exc, 'problem', None) or str(exc)
        raise RobotModelError(f'{source}: {where}: invalid YAML: {problem}') from None
    return robot_from_dict(data, source)


def config_dirs():
    """Folders searched for shipped robots, in order (source tree, then installed share/)."""
    here = os.path.dirname(os.path.realpath(__file__))
    dirs = [os.path.join(os.path.dirname(here), 'config')]
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(os.path.join(get_package_share_directory('dh_kinematics'), 'config'))
    except Exception:  # noqa: B902 -- no ament index: plain Python use
        pass
    import site
    import sys
    # pip's data_files: share/ under the environment's prefix, the user base (--user), or
    # beside the package (--target)
    for prefix in (sys.prefix, site.getuserbase(), os.path.dirname(here)):
        dirs.append(os.path.join(prefix, 'share', 'dh_kinematics', 'config'))
    return [d for d in dirs if os.path.isdir(d)]


def shipped_robots():
    """Return the names of the shipped robots (``config/<name>.yaml``), sorted."""
    names = set()
    for d in config_dirs():
        names.update(f[:-5] for f in os.listdir(d) if f.endswith('.yaml') and
                     not f.startswith('params'))
    return sorted(names)


DEFAULT_ROBOT = 'ur5e'


def resolve_robot_path(name_or_path):
    """Return the file of a shipped robot name, or the path itself if it is a file."""
    if os.path.isfile(name_or_path):
        return name_or_path
    for d in config_dirs():
        p = os.path.join(d, f'{name_or_path}.yaml')
        if os.path.isfile(p):
            return p
    raise RobotModelError(f'{name_or_path}: neither a file nor a shipped robot (shipped: '
                          f'{", ".join(shipped_robots())})')


def load_robot(name_or_path: Union[str, os.PathLike] = DEFAULT_ROBOT) -> Robot:
    """Load a robot from a YAML file path or the name of a shipped robot."""
    path = resolve_robot_path(name_or_path)
    try:
        with open(path, encoding='utf-8') as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotModelError(f'{path}: cannot read: {exc}') from None
    return robot_from_yaml_string(text, source=path)


def robot_to_dict(robot):
    """Return the YAML structure of a robot, in SI units (m, rad); loads back to an equal model.

    Fixed transforms are written as ``matrix`` so that they load back bit for bit.
    """
    r = {'name': robot.name, 'convention': robot.convention,
         'units': {'length': 'm', 'angle': 'rad'}, 'base_frame': robot.base_frame}
    if robot.description:
        r['description'] = robot.description
    if robot.T_world_base is not None:
        r['world_frame'] = robot.world_frame
        r['base'] = {'matrix': robot.T_world_base.tolist()}
    if robot.T_n_tool is not None:
        r['tool'] = {'matrix': robot.T_n_tool.tolist()}
        r['tool_frame'] = robot.tool_frame
    joints = []
    for j in robot.joints:
        lim = {'lower': j.lower, 'upper': j.upper}
        if j.velocity is not None:
            lim['velocity'] = j.velocity
        joints.append({'name': j.name, 'type': j.type, 'a': j.a, 'alpha': j.alpha, 'd': j.d,
                       'theta': j.theta, 'limits': lim, 'frame': j.frame})
    return {'robot': r, 'joints': joints}


def robot_to_yaml_string(robot):
    """Return the robot as YAML text (SI units); ``robot_from_yaml_string`` inverts it."""
    return yaml.safe_dump(robot_to_dict(robot), sort_keys=False, default_flow_style=None)
