"""A fitted arm as a robot the node loads: its URDF, and the DH table read from it.

The zero offsets are folded into the axes first: joint j's line at q = 0 becomes
exp(xi_1 dq_1) ... exp(xi_{j-1} dq_{j-1}) applied to it, and M likewise after all of them, so
that the arm's zero is the measured joints' zero. Each joint then gets a URDF frame on its line
(z along it), the device frame is the root link (``world_frame``), the end frame and the
marker follow by fixed joints; the DH table is read from that URDF by Spong's frame
assignment (:mod:`dh_kinematics.urdf_import`), whose FK equals the URDF's.
"""

import numpy as np

from .fit import Calibration
from .model import Arm
from ..geometry import any_normal
from ..robot import Robot
from ..transforms.euler import rpy_from_matrix
from ..urdf import quoteattr
from ..urdf_import import robot_from_urdf


def folded(arm: Arm, dq) -> Arm:
    """Return the arm whose q = 0 is ``arm``'s q = dq (the zero offsets in the axes)."""
    h, r = arm.h.copy(), arm.r.copy()
    T = np.eye(4)
    for i in range(len(arm.kinds)):
        h[i] = T[:3, :3] @ arm.h[i]
        r[i] = T[:3, :3] @ arm.r[i] + T[:3, 3]
        step = Arm(arm.h[i:i + 1], arm.r[i:i + 1], arm.kinds[i], np.eye(4))
        T = T @ step.forward(np.array([[dq[i]]]))[0]
    return Arm(h, r, arm.kinds, T @ arm.M)


def _origin(T):
    xyz = ' '.join(repr(float(v)) for v in T[:3, 3])
    rpy = ' '.join(repr(float(v)) for v in rpy_from_matrix(T[:3, :3], check=False))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def calibrated_urdf(nominal: Robot, cal: Calibration, world: str = 'device') -> str:
    """Return the URDF of the fitted arm.

    Its root is ``world`` (the device), its joints are named as ``nominal``'s, then come the
    end frame and the marker (``marker``) by fixed joints.
    """
    arm, dq = cal.model.arm_of(cal.x)
    arm = folded(arm, dq)
    T_device_0 = cal.device_ref @ cal.model.device_of(cal.x)
    T_end_marker = cal.marker_ref @ cal.model.marker_of(cal.x)
    base = nominal.base_frame
    lines = [f'<robot name={quoteattr(nominal.name + "_calibrated")}>',
             f'  <link name={quoteattr(world)}/>', f'  <link name={quoteattr(base)}/>',
             f'  <joint name="{base}_mount" type="fixed"><parent link={quoteattr(world)}/>'
             f'<child link={quoteattr(base)}/>{_origin(T_device_0)}</joint>']
    F_prev, parent = np.eye(4), base
    for i, j in enumerate(nominal.joints):
        F = np.eye(4)
        z = arm.h[i] / np.linalg.norm(arm.h[i])
        x = any_normal(z)
        F[:3, :3] = np.column_stack([x, np.cross(z, x), z])
        F[:3, 3] = arm.r[i] if arm.kinds[i] == 'R' else F_prev[:3, 3]
        kind = 'prismatic' if j.is_prismatic else 'revolute'
        child = f'{j.frame}_axis'
        lines += [f'  <link name={quoteattr(child)}/>',
                  f'  <joint name={quoteattr(j.name)} type="{kind}"><parent '
                  f'link={quoteattr(parent)}/><child link={quoteattr(child)}/>'
                  f'{_origin(np.linalg.inv(F_prev) @ F)}<axis xyz="0 0 1"/>'
                  f'<limit lower="{j.lower!r}" upper="{j.upper!r}" effort="0" '
                  f'velocity="{j.velocity or 1.0!r}"/></joint>']
        F_prev, parent = F, child
    end = nominal.tool_frame or nominal.frame_names[-1]
    lines += [f'  <link name={quoteattr(end)}/>', '  <link name="marker"/>',
              f'  <joint name="{end}_fixed" type="fixed"><parent link={quoteattr(parent)}/>'
              f'<child link={quoteattr(end)}/>{_origin(np.linalg.inv(F_prev) @ arm.M)}'
              '</joint>',
              f'  <joint name="marker_fixed" type="fixed"><parent link={quoteattr(end)}/>'
              f'<child link="marker"/>{_origin(T_end_marker)}</joint>', '</robot>']
    return '\n'.join(lines) + '\n'


def calibrated_robot(nominal: Robot, cal: Calibration, world: str = 'device') -> Robot:
    """Return the fitted arm as a DH robot, in the nominal's convention, its joint names.

    ``world_frame`` is the device, ``base`` device -> frame 0, ``tool`` frame n -> marker.
    """
    text = calibrated_urdf(nominal, cal, world)
    return robot_from_urdf(text, base=world, tip='marker', convention=nominal.convention,
                           source='calibrated', name=nominal.name + '_calibrated')
