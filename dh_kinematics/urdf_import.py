"""URDF in: the DH table of a URDF's serial chain, by Spong's procedure (sec. 3.2.2).

At q = 0 every movable joint of the chain gives an axis: a point p_k and a unit direction u_k
(the URDF axis, so joint values and signs stay the URDF's). The book's frame assignment:

* standard (Spong): z_{i-1} along the axis of joint i; x_i along the common normal of z_{i-1}
  and z_i, from z_{i-1} to z_i, with o_i where it meets z_i; then a_i, d_i, alpha_i, theta_i
  are read off the frames (eq. 3.10);
* modified (Craig): z_i along the axis of joint i, x_i along the common normal of axes i and
  i + 1, o_i where it meets axis i.

Degenerate cases, decided the same way every time:

* parallel axes: the common normal through the previous origin (d chosen 0, as the book does);
* intersecting axes: o at the intersection, x = z_{i-1} x z_i (a = 0);
* coincident axes: x kept from the previous frame, o = the previous origin (a = 0, d = 0);
* the direction of each x: the one within 90 degrees of the previous x (|theta offset| <= 90
  deg; a may then be negative, as in the UR table's a_2);
* the last frame (standard): z_n = z_{n-1} (alpha_n = 0) with o_n at the tip's origin as far as
  d_n (along z_{n-1}) and a_n (along x_n, toward the tip) reach; under Craig's convention o_n
  on axis n; the rest of the way to the tip link is ``robot.tool``;
* frame 0 (standard): o_0 and x_0 at the foot and direction of the first common normal, so
  d_1 = theta_1 = 0; everything from the base link to frame 0 goes into ``robot.base``;
* prismatic joints: the axis is the line through the joint origin along its direction.

Fixed joints inside the chain fold into the neighbouring transforms; a continuous joint gets
the limits [-2 pi, 2 pi]. Angles within 1e-13 of 0, +-pi/2, +-pi and lengths within 1e-13 of 0
are written exactly. The result is a :class:`~dh_kinematics.robot.Robot` whose FK equals the
URDF's (tests: to 1e-12).
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple
import xml.etree.ElementTree as ET

import numpy as np

from .robot import Joint, PRISMATIC, REVOLUTE, Robot, RobotModelError
from .transforms.euler import matrix_from_rpy
from .transforms.homogeneous import invert_transform

XACRO_NS = '{http://www.ros.org/wiki/xacro}'
_TOL = 1e-9            # axes this close to parallel / intersecting are treated as such
_SNAP = 1e-13          # values this close to 0, +-pi/2, +-pi (+-1 in matrices) are exact
CONTINUOUS_LIMIT = 2 * math.pi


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


def parse_urdf(text, source='<urdf>'):
    """Return (robot name, {link name}, [URDFJoint]) of URDF text; URDFError if malformed.

    A document type declaration is refused: a URDF has none, and its entities are how an XML
    entity bomb expands a few bytes into gigabytes.
    """
    if '<!DOCTYPE' in text or '<!ENTITY' in text:
        raise URDFError(f'{source}: the XML has a document type declaration (<!DOCTYPE> / '
                        '<!ENTITY>): refused, a URDF needs none')
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFError(f'{source}: malformed XML ({exc})') from None
    if root.tag != 'robot':
        raise URDFError(f'{source}: the root element is <{root.tag}>, not <robot>')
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


def _snap_angle(a):
    for v in (0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi):
        if abs(a - v) < _SNAP:
            return v
    return a


def _snap_length(x):
    return 0.0 if abs(x) < _SNAP else x


def _common_normal(p1, u1, p2, u2, prev_origin, prev_x):
    """Return feet f1 (line 1), f2 (line 2) and the unit direction x of the normal, 1 -> 2."""
    w = np.cross(u1, u2)
    s = float(np.linalg.norm(w))
    if s < _TOL:                              # parallel: the normal through prev_origin
        f1 = p1 + np.dot(prev_origin - p1, u1) * u1
        f2 = p2 + np.dot(f1 - p2, u2) * u2
        d = f2 - f1
        dist = float(np.linalg.norm(d))
        if dist < _TOL:                       # coincident: keep the previous x
            x = prev_x - np.dot(prev_x, u1) * u1
            return f1, f2, x / np.linalg.norm(x)
        return f1, f2, d / dist
    # closest points of two skew lines
    r = p1 - p2
    a, b, c = np.dot(u1, u1), np.dot(u1, u2), np.dot(u2, u2)
    d, e = np.dot(u1, r), np.dot(u2, r)
    den = a * c - b * b
    t1, t2 = (b * e - c * d) / den, (a * e - b * d) / den
    f1, f2 = p1 + t1 * u1, p2 + t2 * u2
    gap = f2 - f1
    if float(np.linalg.norm(gap)) < _TOL:     # intersecting: x = z1 x z2
        # f1 and f2 stay each on its own line: a tiny real gap is kept in a, not lost
        return f1, f2, w / s
    return f1, f2, gap / np.linalg.norm(gap)


def _frame(o, z, x):
    T = np.eye(4)
    y = np.cross(z, x)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, o
    return T


def _signed_angle(u, v, about):
    """Return the angle from u to v about the unit axis ``about`` (both normal to it)."""
    return math.atan2(float(np.dot(np.cross(u, v), about)), float(np.dot(u, v)))


def _params(F_prev, F, modified):
    """Return (a, alpha, d, theta) of the row from frame F_prev to F.

    Standard (eq. 3.10): a and alpha along / about the new x_i, d along z_{i-1}. Modified
    (Craig): a_{i-1} and alpha_{i-1} along / about the old x_{i-1}, d_i along the new z_i.
    """
    xp, zp, op = F_prev[:3, 0], F_prev[:3, 2], F_prev[:3, 3]
    x, z, o = F[:3, 0], F[:3, 2], F[:3, 3]
    x_a, z_d = (xp, z) if modified else (x, zp)
    return (float(np.dot(o - op, x_a)), _signed_angle(zp, z, x_a), float(np.dot(o - op, z_d)),
            _signed_angle(xp, x, z_d))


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
    F = _modified_frames(axes) if modified else _standard_frames(axes, T_tip)
    rows = [_params(F[i], F[i + 1], modified) for i in range(n)]
    frame0, names = f'{base}_dh', [f'{j.child}_dh' for j in movable]
    for nm in [frame0] + names:
        if nm in links:
            raise URDFError(f'{source}: the DH frame name {nm!r} is already a URDF link')
    out = []
    for j, nm, (a, alpha, d, theta) in zip(movable, names, rows):
        prismatic = j.type == 'prismatic'
        lo, hi = (j.lower, j.upper) if j.type != 'continuous' else (-CONTINUOUS_LIMIT,
                                                                    CONTINUOUS_LIMIT)
        out.append(Joint(j.name, PRISMATIC if prismatic else REVOLUTE, _snap_length(a),
                         _snap_angle(alpha), _snap_length(d), _snap_angle(theta), lo, hi, nm,
                         j.velocity))
    T_base_0 = _snapped(F[0])
    T_n_tip = _snapped(invert_transform(F[n], check=False) @ T_tip)
    robot = Robot(name or robot_name, convention, tuple(out), base_frame=frame0,
                  world_frame=base, T_world_base=T_base_0, T_n_tool=T_n_tip, tool_frame=tip,
                  source=source, description=f'from {source}: chain {base} -> {tip}')
    return robot, _urdf_frames(joints, path, base, robot)


def _snapped(T):
    T = T.copy()
    T[np.abs(T) < _SNAP] = 0.0
    for v in (1.0, -1.0):
        T[np.abs(T - v) < _SNAP] = v
    return T


def _standard_frames(axes, T_tip):
    """Return frames 0 .. n (4 x 4, in the base link) of Spong's assignment at q = 0."""
    n = len(axes)
    p0, u0 = axes[0]
    F = [None] * (n + 1)
    if n == 1:
        ref = T_tip[:3, 3]
        x = ref - p0 - np.dot(ref - p0, u0) * u0
        x = x / np.linalg.norm(x) if np.linalg.norm(x) > _TOL else _any_normal(u0)
        F[0] = _frame(p0, u0, x)
    else:
        p1, u1 = axes[1]
        f1, _, x = _common_normal(p0, u0, p1, u1, p0, _any_normal(u0))
        F[0] = _frame(f1, u0, x)                  # d_1 = theta_1 = 0
    for i in range(1, n):
        (pa, ua), (pb, ub) = axes[i - 1], axes[i]
        o_prev, x_prev = F[i - 1][:3, 3], F[i - 1][:3, 0]
        _, f2, x = _common_normal(pa, ua, pb, ub, o_prev, x_prev)
        F[i] = _frame(f2, ub, _toward(x, x_prev))
    # frame n: z_n = z_{n-1} (alpha_n = 0), its origin at the tip's origin where d_n and a_n
    # can put it (the tip in the plane of x_n and z_{n-1}): the UR table's d_6, a planar arm's
    # last a_n
    z, o_prev, x_prev = F[n - 1][:3, 2], F[n - 1][:3, 3], F[n - 1][:3, 0]
    r = T_tip[:3, 3] - o_prev
    d = float(np.dot(r, z))
    radial = r - d * z
    x = radial / np.linalg.norm(radial) if np.linalg.norm(radial) > _TOL else x_prev
    F[n] = _frame(o_prev + d * z + float(np.dot(radial, x)) * x, z, x)
    return F


def _modified_frames(axes):
    """Return frames 0 .. n of Craig's assignment at q = 0 (frame 0 = frame 1)."""
    n = len(axes)
    F = [None] * (n + 1)
    prev_o, prev_x = axes[0][0], _any_normal(axes[0][1])
    for i in range(n):
        p, u = axes[i]
        if i + 1 < n:
            f1, _, x = _common_normal(p, u, axes[i + 1][0], axes[i + 1][1], prev_o, prev_x)
        else:                                     # last axis: the previous x, through it
            f1 = p + np.dot(prev_o - p, u) * u
            x = prev_x - np.dot(prev_x, u) * u
            x = x / np.linalg.norm(x) if np.linalg.norm(x) > _TOL else _any_normal(u)
        x = _toward(x, prev_x) if i else x
        F[i + 1] = _frame(f1, u, x)
        prev_o, prev_x = f1, x
    F[0] = F[1].copy()
    return F


def _toward(x, x_prev):
    """Return x or -x, whichever is within 90 degrees of x_prev (|theta offset| <= 90 deg).

    The common normal's line is fixed by the axes; its direction is free (a negative a is a
    valid DH length), and this choice gives the tables people write (UR: a_2 < 0).
    """
    return -x if float(np.dot(x, x_prev)) < -1e-12 else x


def _any_normal(u):
    """Return a unit vector perpendicular to u: the base x axis made perpendicular, else y."""
    for e in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        v = e - np.dot(e, u) * u
        if np.linalg.norm(v) > 0.1:
            return v / np.linalg.norm(v)
    raise AssertionError('unreachable')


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
            static.append((j.parent, j.child, _snapped(j.T_parent_joint)))
            continue
        # P_j^-1 (parent link -> DH frame j-1) and C_j (DH frame j -> child link)
        L = invert_transform(T_parent, check=False) @ T_dh[k]
        R = invert_transform(T_dh[k + 1], check=False) @ T
        moving.append((j.parent, j.child, k, _snapped(L), _snapped(R)))
        k += 1
    attached, added = set(T_link), True
    while added:                                    # links fixed to the chain, transitively
        added = False
        for j in joints:
            if j.type == 'fixed' and j.parent in attached and j.child not in attached:
                attached.add(j.child)
                static.append((j.parent, j.child, _snapped(j.T_parent_joint)))
                added = True
    return URDFFrames(tuple(moving), tuple(static))
