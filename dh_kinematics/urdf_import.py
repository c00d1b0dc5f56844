"""URDF in: the DH table of a URDF's serial chain, by Spong's procedure (sec. 3.2.2).

At q = 0 every movable joint of the chain gives an axis: a point p_k and a unit direction u_k
(the URDF axis, so joint values and signs stay the URDF's). The book's frame assignment:

* standard (Spong): z_{i-1} along the axis of joint i; x_i along the common normal of z_{i-1}
  and z_i, from z_{i-1} to z_i, with o_i where it meets z_i; then a_i, d_i, alpha_i, theta_i
  are read off the frames (eq. 3.10);
* modified (Craig): z_i along the axis of joint i, x_i along the common normal of axes i and
  i + 1, o_i where it meets axis i.

The assignment and its degenerate cases (parallel, intersecting and coincident axes, the
first and last frames) are :mod:`dh_kinematics.geometry`'s. Everything from the base link to
frame 0 goes into ``robot.base``, the rest of the way from frame n to the tip link into
``robot.tool``; a prismatic joint's axis is the line through the joint origin along its
direction.

Fixed joints inside the chain fold into the neighbouring transforms; a continuous joint gets
the limits [-2 pi, 2 pi]. Angles within SNAP_TOL (1e-13) of 0, +-pi/2, +-pi and lengths within
it of 0 are written exactly. The result is a :class:`~dh_kinematics.robot.Robot` whose FK
equals the URDF's (tests: to 1e-12).
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple
import xml.etree.ElementTree as ET

import numpy as np

from .geometry import dh_row, modified_frames, snapped, snapped_matrix, standard_frames
from .robot import Joint, PRISMATIC, REVOLUTE, Robot, RobotModelError
from .transforms.euler import matrix_from_rpy
from .transforms.homogeneous import invert_transform

XACRO_NS = '{http://www.ros.org/wiki/xacro}'
CONTINUOUS_LIMIT = 2 * math.pi
#: The values a DH angle / length of an imported table is written as when within SNAP_TOL.
_ANGLES = (0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi)
_LENGTHS = (0.0,)


class URDFError(RobotModelError):
    """A URDF that cannot be turned into a DH table; the message names the joint or link."""


@dataclass(frozen=True)
class URDFJoint:
    """A joint of a URDF: its type, links, origin T_parent_joint, axis and limits."""

    name: str
    type: str
    parent: str
    child: str
    T_parent_joint: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: Optional[float]
    mimic: Optional[Tuple[str, float, float]]   # (leader joint, multiplier, offset)


def _floats(text, n, what):
    try:
        v = [float(x) for x in (text or '').split()] if text is not None else None
    except ValueError:
        raise URDFError(f'{what}: {text!r} is not {n} numbers') from None
    if v is not None and len(v) != n:
        raise URDFError(f'{what}: {text!r} is not {n} numbers')
    if v is not None and not all(math.isfinite(x) for x in v):
        raise URDFError(f'{what}: {text!r} is not {n} finite numbers')
    return v


def _float_attr(el, name, default, what):
    text = el.get(name)
    if text is None:
        return default
    try:
        v = float(text)
    except ValueError:
        raise URDFError(f'{what} {name}: {text!r} is not a number') from None
    if not math.isfinite(v) and not (name in ('lower', 'upper') and math.isinf(v)):
        raise URDFError(f'{what} {name}: {text!r} is not a finite number')
    return v


def _mimic(j, what):
    m = j.find('mimic')
    if m is None:
        return None
    leader = m.get('joint')
    if not leader:
        raise URDFError(f'{what} mimic: needs joint="..." (the joint it follows)')
    return (leader, _float_attr(m, 'multiplier', 1.0, f'{what} mimic'),
            _float_attr(m, 'offset', 0.0, f'{what} mimic'))


def robot_xml(text, source='<urdf>', error=URDFError):
    """Return the <robot> root element of URDF or SRDF text; ``error`` names what is wrong.

    A document type declaration is refused: a URDF or SRDF has none, and its entities are how
    an XML entity bomb expands a few bytes into gigabytes.
    """
    if '<!DOCTYPE' in text or '<!ENTITY' in text:
        raise error(f'{source}: the XML has a document type declaration (<!DOCTYPE> / '
                    '<!ENTITY>): refused, a URDF or SRDF needs none')
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise error(f'{source}: malformed XML ({exc})') from None
    if root.tag != 'robot':
        raise error(f'{source}: the root element is <{root.tag}>, not <robot>')
    return root


def parse_urdf(text, source='<urdf>'):
    """Return (robot name, {link name}, [URDFJoint]) of URDF text; URDFError if malformed.

    The XML as :func:`robot_xml` takes it (no document type declaration).
    """
    root = robot_xml(text, source)
    for el in root.iter():
        values = [v for v in el.attrib.values() if '${' in v or '$(' in v]
        if el.tag.startswith(XACRO_NS) or values:
            what = el.tag.replace(XACRO_NS, 'xacro:') if not values else repr(values[0])
            raise URDFError(f'{source}: unexpanded xacro ({what}): expand it with xacro, or '
                            'give the .xacro file as robot_config')
    links = {link.get('name') for link in root.findall('link')}
    joints = []
    for j in root.findall('joint'):
        name = j.get('name')
        what = f'{source}: joint {name!r}'
        parent, child = j.find('parent'), j.find('child')
        if parent is None or child is None:
            raise URDFError(f'{what}: needs <parent link=...> and <child link=...>')
        origin = j.find('origin')
        xyz = _floats(origin.get('xyz') if origin is not None else None, 3,
                      f'{what} origin xyz') or [0.0, 0.0, 0.0]
        rpy = _floats(origin.get('rpy') if origin is not None else None, 3,
                      f'{what} origin rpy') or [0.0, 0.0, 0.0]
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = matrix_from_rpy(rpy), xyz
        axis_el = j.find('axis')
        axis = np.array(_floats(axis_el.get('xyz') if axis_el is not None else None, 3,
                                f'{what} axis') or [1.0, 0.0, 0.0])
        jtype = j.get('type')
        limit = j.find('limit')
        lower = upper = 0.0
        velocity = None
        if limit is not None:
            lower = _float_attr(limit, 'lower', 0.0, f'{what} limit')
            upper = _float_attr(limit, 'upper', 0.0, f'{what} limit')
            velocity = _float_attr(limit, 'velocity', 0.0, f'{what} limit') or None   # 0: unset
        if jtype in ('revolute', 'prismatic', 'continuous'):
            nrm = float(np.linalg.norm(axis))
            if not nrm > 0:
                raise URDFError(f'{what}: axis {axis.tolist()} has zero length')
            axis = axis / nrm
        joints.append(URDFJoint(name, jtype, parent.get('link'), child.get('link'), T, axis,
                                lower, upper, velocity, _mimic(j, what)))
    seen, parent_of = set(), {}
    for j in joints:
        if j.name in seen:
            raise URDFError(f'{source}: joint name {j.name!r} appears twice')
        seen.add(j.name)
        for link in (j.parent, j.child):
            if link not in links:
                raise URDFError(f'{source}: joint {j.name!r} names link {link!r}, which the '
                                'URDF does not define')
        if j.child in parent_of:
            raise URDFError(f'{source}: link {j.child!r} is the child of two joints '
                            f'({parent_of[j.child]!r} and {j.name!r}): a URDF is a tree')
        parent_of[j.child] = j.name
    if links and all(link in parent_of for link in links):
        raise URDFError(f'{source}: every link has a parent joint (a loop): no root link')
    return root.get('name') or 'robot', links, joints


def chain(links, joints, base=None, tip=None, source='<urdf>'):
    """Return the joints from link ``base`` to link ``tip`` in order; URDFError if none.

    Defaults: the root link, and the only leaf (with several, the error lists them).
    """
    by_child = {j.child: j for j in joints}
    children = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j.child)
    roots = sorted(link for link in links if link not in by_child)
    base = base or (roots[0] if len(roots) == 1 else None)
    if base is None:
        raise URDFError(f'{source}: several root links ({", ".join(roots)}): give --base')
    for name, what in ((base, 'base'), (tip, 'tip')):
        if name is not None and name not in links:
            raise URDFError(f'{source}: {what} link {name!r} is not in the URDF (links: '
                            f'{", ".join(sorted(links))})')
    if tip is None:
        leaves, todo = [], [base]
        while todo:
            link = todo.pop()
            kids = children.get(link, [])
            if not kids:
                leaves.append(link)
            todo.extend(kids)
        if len(leaves) != 1:
            raise URDFError(f'{source}: the tree below {base!r} branches: give --tip, one of '
                            f'{", ".join(sorted(leaves))}')
        tip = leaves[0]
    out, link = [], tip
    while link != base:
        j = by_child.get(link)
        if j is None:
            raise URDFError(f'{source}: tip link {tip!r} is not below base link {base!r}')
        out.append(j)
        link = j.parent
    out.reverse()
    for j in out:
        if j.type in ('floating', 'planar'):
            raise URDFError(f'{source}: joint {j.name!r} on the chain is {j.type}: only '
                            'revolute, continuous, prismatic and fixed joints have a DH row')
        if j.mimic and j.type != 'fixed':
            raise URDFError(f'{source}: joint {j.name!r} on the chain mimics joint '
                            f'{j.mimic[0]!r}: a DH table has one independent value per joint '
                            '(choose a chain without it)')
        if j.type not in ('revolute', 'continuous', 'prismatic', 'fixed'):
            raise URDFError(f'{source}: joint {j.name!r} has unknown type {j.type!r}')
    return base, tip, out


def robot_from_urdf(text, base=None, tip=None, convention='standard', source='<urdf>',
                    name=None) -> Robot:
    """Return the DH model of the chain from link ``base`` to link ``tip`` of URDF text.

    ``robot.world_frame`` is the base link and ``robot.base`` the transform to DH frame 0;
    ``robot.tool_frame`` is the tip link and ``robot.tool`` frame n -> tip. DH frame i is named
    ``<child link of joint i>_dh`` (``<base>_dh`` for frame 0), which no URDF link can clash
    with unless it already has that name. URDFError names what is wrong.
    """
    return import_urdf(text, base, tip, convention, source, name)[0]


def read_urdf(path, base=None, tip=None) -> Tuple[Robot, 'URDFFrames', str]:
    """Return (robot, :class:`URDFFrames`, the URDF text) of a URDF file's chain.

    ValueError names the path when the file cannot be read; URDFError as import_urdf.
    """
    try:
        with open(path) as f:
            text = f.read()
    except OSError as exc:
        raise ValueError(f'{path}: cannot read the URDF ({exc.strerror})') from None
    robot, frames = import_urdf(text, base=base, tip=tip, source=path)
    return robot, frames, text


def import_urdf(text, base=None, tip=None, convention='standard', source='<urdf>',
                name=None) -> Tuple[Robot, 'URDFFrames']:
    """Return (the robot of :func:`robot_from_urdf`, its :class:`URDFFrames`), parsed once."""
    robot_name, links, joints = parse_urdf(text, source)
    return import_chain(robot_name, links, joints, base, tip, convention, source, name)


def import_chain(robot_name, links, joints, base=None, tip=None, convention='standard',
                 source='<urdf>', name=None) -> Tuple[Robot, 'URDFFrames']:
    """Return :func:`import_urdf`'s (robot, URDFFrames) of a parsed URDF (:func:`parse_urdf`)."""
    if convention not in ('standard', 'modified'):
        raise URDFError(f'convention: {convention!r} is not standard or modified')
    base, tip, path = chain(links, joints, base, tip, source)
    movable = [j for j in path if j.type != 'fixed']
    if not movable:
        raise URDFError(f'{source}: no movable joint between {base!r} and {tip!r}')
    # joint axes at q = 0 in the base link, and the tip
    T, axes = np.eye(4), []
    for j in path:
        T = T @ j.T_parent_joint
        if j.type != 'fixed':
            axes.append((T[:3, 3].copy(), T[:3, :3] @ j.axis))
    T_tip = T
    n = len(movable)
    modified = convention == 'modified'
    # Craig's frame 0 coincides with frame 1 at q = 0
    F = modified_frames(axes) if modified else standard_frames(axes, T_tip)
    rows = [dh_row(F[i], F[i + 1], modified) for i in range(n)]
    frame0, names = f'{base}_dh', [f'{j.child}_dh' for j in movable]
    for nm in [frame0] + names:
        if nm in links:
            raise URDFError(f'{source}: the DH frame name {nm!r} is already a URDF link')
    out = []
    for j, nm, (a, alpha, d, theta) in zip(movable, names, rows):
        prismatic = j.type == 'prismatic'
        lo, hi = (j.lower, j.upper) if j.type != 'continuous' else (-CONTINUOUS_LIMIT,
                                                                    CONTINUOUS_LIMIT)
        out.append(Joint(j.name, PRISMATIC if prismatic else REVOLUTE, snapped(a, _LENGTHS),
                         snapped(alpha, _ANGLES), snapped(d, _LENGTHS),
                         snapped(theta, _ANGLES), lo, hi, nm,
                         j.velocity))
    T_base_0 = snapped_matrix(F[0])
    T_n_tip = snapped_matrix(invert_transform(F[n], check=False) @ T_tip)
    robot = Robot(name or robot_name, convention, tuple(out), base_frame=frame0,
                  world_frame=base, T_world_base=T_base_0, T_n_tool=T_n_tip, tool_frame=tip,
                  source=source, description=f'from {source}: chain {base} -> {tip}')
    return robot, _urdf_frames(joints, path, base, robot)


@dataclass(frozen=True)
class URDFFrames:
    """The URDF links of an imported robot, as the node streams them.

    ``moving``: per movable joint of the chain (parent link, child link, joint index j, L, R)
    with T_parent^child(q) = L A_j(q_j) R (L = P_j^-1, R = C_j: the constant transforms from the
    DH frames j-1 and j to the URDF links that carry them). ``static``: (parent, child, T) of
    every fixed joint of the chain and of the links fixed to it (flanges, camera mounts), as
    robot_state_publisher publishes them. The rest of the URDF (joints off the chain) is the
    :class:`~dh_kinematics.tree.Tree`'s.
    """

    moving: Tuple[Tuple[str, str, int, np.ndarray, np.ndarray], ...]
    static: Tuple[Tuple[str, str, np.ndarray], ...]

    @property
    def links(self) -> frozenset:
        """Every URDF link these frames publish."""
        return frozenset(n for p, c, *_ in self.moving + self.static for n in (p, c))


def _urdf_frames(joints, path, base, robot):
    """Return the :class:`URDFFrames` of ``robot``, imported from the chain ``path``."""
    from .kinematics import forward_kinematics
    T_dh = forward_kinematics(robot, np.zeros(robot.n), world=True)    # world = base link
    T_link, T = {base: np.eye(4)}, np.eye(4)
    moving, static, k = [], [], 0
    for j in path:
        T_parent = T
        T = T @ j.T_parent_joint
        T_link[j.child] = T
        if j.type == 'fixed':
            static.append((j.parent, j.child, snapped_matrix(j.T_parent_joint)))
            continue
        # P_j^-1 (parent link -> DH frame j-1) and C_j (DH frame j -> child link)
        L = invert_transform(T_parent, check=False) @ T_dh[k]
        R = invert_transform(T_dh[k + 1], check=False) @ T
        moving.append((j.parent, j.child, k, snapped_matrix(L), snapped_matrix(R)))
        k += 1
    attached, added = set(T_link), True
    while added:                                    # links fixed to the chain, transitively
        added = False
        for j in joints:
            if j.type == 'fixed' and j.parent in attached and j.child not in attached:
                attached.add(j.child)
                static.append((j.parent, j.child, snapped_matrix(j.T_parent_joint)))
                added = True
    return URDFFrames(tuple(moving), tuple(static))
