"""URDF export of a robot model, so rviz and robot_state_publisher show the same robot.

URDF moves a child link by ``origin * motion(q)`` about an axis through the child's origin.
Craig's modified DH is exactly that form: A_i = [Rot_{x,alpha} Trans_{x,a} Rot_{z,theta}
Trans_{z,d}] * motion about z_i, so joint i links frame i - 1 to frame i directly.
Spong's standard DH (eq. 3.10) moves frame i about z_{i-1}, which in general does not pass
through o_i, so each joint gets a link ``<frame_i>_joint`` that carries the motion:
frame_{i-1} --joint i: Trans_{z,d} Rot_{z,theta}, motion about z--> <frame_i>_joint
--fixed: Trans_{x,a} Rot_{x,alpha}--> frame_i. Link names equal the DH frame names.
"""

import numpy as np

from .kinematics import fixed_link_factors, link_transforms
from .transforms.euler import rpy_from_matrix
from .transforms.homogeneous import invert_transform

#: XML's five special characters and the white space an attribute value must keep.
_ATTRIBUTE_ESCAPES = str.maketrans({'&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;',
                                    "'": '&apos;', '\n': '&#10;', '\r': '&#13;',
                                    '\t': '&#9;'})


def quoteattr(value: str) -> str:
    """Return ``value`` as a quoted XML attribute value.

    xml.sax.saxutils' job, without importing urllib and http.client at every start.
    """
    return '"' + str(value).translate(_ATTRIBUTE_ESCAPES) + '"'


def joint_link_name(robot, i):
    """Name of the URDF link carrying joint i's motion (standard DH only), i = 1..n."""
    return f'{robot.joints[i - 1].frame}_joint'


def _origin(xyz, rpy):
    f = ' '.join(repr(float(v)) for v in xyz)
    r = ' '.join(repr(float(v)) for v in rpy)
    return f'<origin xyz="{f}" rpy="{r}"/>'


def _origin_of(T):
    return _origin(T[:3, 3], rpy_from_matrix(T[:3, :3], check=False))


def _link(name, visual=''):
    return f'  <link name={quoteattr(name)}>{visual}</link>'


def _sphere(radius=0.02):
    return ('<visual><geometry><sphere radius="%g"/></geometry>'
            '<material name="frame"><color rgba="0.2 0.4 0.8 1"/></material></visual>' % radius)


def _segment(p, radius=0.015):
    """Visual cylinder from the link's origin to point p (in the link's frame)."""
    p = np.asarray(p, dtype=float)
    length = float(np.linalg.norm(p))
    if length < 1e-9:
        return ''
    z = p / length
    # rotate the cylinder's z axis onto p: pitch then yaw
    pitch, yaw = np.arccos(np.clip(z[2], -1, 1)), np.arctan2(z[1], z[0])
    return ('<visual>' + _origin(p / 2, (0.0, pitch, yaw)) +
            f'<geometry><cylinder radius="{radius:g}" length="{length!r}"/></geometry>'
            '<material name="link"><color rgba="0.7 0.7 0.7 1"/></material></visual>')


def _joint(name, jtype, parent, child, origin, limit=''):
    axis = '<axis xyz="0 0 1"/>' if jtype != 'fixed' else ''
    return (f'  <joint name={quoteattr(name)} type="{jtype}"><parent link={quoteattr(parent)}/>'
            f'<child link={quoteattr(child)}/>{origin}{axis}{limit}</joint>')


def _limit(j):
    # URDF needs effort and velocity; 0 effort means "not given" for consumers that read it
    v = j.velocity if j.velocity is not None else 0.0
    return f'<limit lower="{j.lower!r}" upper="{j.upper!r}" effort="0" velocity="{v!r}"/>'


def robot_to_urdf(robot):
    """Return URDF text for the robot: one link per DH frame (names from the config).

    Joint types and limits come from the DH table (SI units). Visuals: a sphere at each frame
    origin and a cylinder from each frame's origin to the previous one, drawn in the link in
    which that segment is rigid (the parent frame under Craig's convention, the child under
    Spong's; for a prismatic joint the segment is drawn at q = 0).
    """
    A0 = link_transforms(robot, np.zeros(robot.n))  # A_i(0): URDF origins are at q = 0
    visuals = {name: [_sphere()] for name in robot.frame_names}
    visuals[robot.base_frame] = [_sphere(0.04)]
    F = None if robot.modified else fixed_link_factors(robot)
    joints = []
    if robot.T_world_base is not None:
        visuals[robot.world_frame] = []
        joints.append(_joint(f'{robot.world_frame}_to_{robot.base_frame}', 'fixed',
                             robot.world_frame, robot.base_frame, _origin_of(robot.T_world_base)))
    for i, j in enumerate(robot.joints, start=1):
        parent = robot.frame_names[i - 1]
        jtype = 'prismatic' if j.is_prismatic else 'revolute'
        if robot.modified:
            # A_i(q) = A_i(0) * motion(q): the origin is A_i(0)
            joints.append(_joint(j.name, jtype, parent, j.frame, _origin_of(A0[i - 1]),
                                 _limit(j)))
            visuals[parent].append(_segment(A0[i - 1][:3, 3]))
        else:
            mid = joint_link_name(robot, i)
            visuals[mid] = []
            joints.append(_joint(j.name, jtype, parent, mid,
                                 _origin((0.0, 0.0, j.d), (0.0, 0.0, j.theta)), _limit(j)))
            joints.append(_joint(f'{mid}_to_{j.frame}', 'fixed', mid, j.frame,
                                 _origin_of(F[i - 1])))
            visuals[j.frame].append(_segment(invert_transform(A0[i - 1], check=False)[:3, 3]))
    if robot.tool_frame:
        joints.append(_joint(f'{robot.joints[-1].frame}_to_{robot.tool_frame}', 'fixed',
                             robot.joints[-1].frame, robot.tool_frame,
                             _origin_of(robot.T_n_tool)))
        visuals[robot.tool_frame] = [_sphere(0.01)]
    lines = ['<?xml version="1.0"?>', f'<robot name={quoteattr(robot.name)}>']
    lines += [_link(name, ''.join(v)) for name, v in visuals.items()]
    lines += joints
    lines.append('</robot>')
    return '\n'.join(lines) + '\n'
