"""Draw an arm in 3-D with matplotlib: links, joint axes and every frame's axes (as ch. 3)."""

import numpy as np

from .kinematics import forward_kinematics


def plot_robot(robot, q, path, title=None, axis_length=None):
    """Save a picture of ``robot`` at ``q`` to ``path`` (png, pdf, svg ... by extension).

    Links are the segments between consecutive frame origins o_0 .. o_n (and the tool);
    each frame gets its x (red), y (green) and z (blue) axes; each joint's axis (z_{i-1} under
    the standard convention, z_i under the modified one) is drawn as a thick grey segment.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    T = forward_kinematics(robot, q, world=True)
    o = T[:, :3, 3]
    span = float(np.ptp(o, axis=0).max()) or 1.0
    L = axis_length or 0.12 * span
    fig = plt.figure(figsize=(7, 7))
    ax = fig.add_subplot(projection='3d')
    ax.plot(o[:, 0], o[:, 1], o[:, 2], '-', color='0.25', lw=4, solid_capstyle='round',
            label='links')
    ax.scatter(o[:, 0], o[:, 1], o[:, 2], color='k', s=18, depthshade=False)
    for i in range(robot.n):
        f = i + 1 if robot.modified else i
        c, z = o[f], T[f, :3, 2]
        seg = np.array([c - 0.6 * L * z, c + 0.6 * L * z])
        ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color='0.6', lw=7, alpha=0.6,
                label='joint axes' if i == 0 else None)
    for k, name in enumerate(robot.frame_names):
        for a, col in enumerate('rgb'):
            d = T[k, :3, a] * L
            ax.quiver(*o[k], *d, color=col, lw=1.5, arrow_length_ratio=0.2)
        ax.text(*(o[k] + 0.03 * span), f'{k}' if k <= robot.n else name, fontsize=8)
    mid, half = (o.max(0) + o.min(0)) / 2, 0.6 * span + L
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_zlabel('z (m)')
    qs = ', '.join(f'{v:.2f}' for v in q)
    ax.set_title(title or f'{robot.name}: q = ({qs}); x red, y green, z blue')
    ax.legend(loc='upper left')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
