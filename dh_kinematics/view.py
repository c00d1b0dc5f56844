"""The arm in a browser (viser): its frames, joint sliders for FK, a draggable IK target.

:class:`ArmView` draws a robot in a ``viser`` scene: the links as segments between the frame
origins o_0 .. o_n (and the tool), the frames T_i^0 (eq. 3.3) as axes that a checkbox hides,
one slider per joint (degrees for revolute joints, metres for prismatic ones), and a
transform gizmo at the end frame; a robot imported from a URDF also shows the URDF's meshes.
Dragging the gizmo runs :func:`~dh_kinematics.ik.solve_ik` from the current joints and shows
the answer, or the reason there is none; a dropdown picks among all the closed form's
solutions (those outside the limits marked). FK and IK are the library's; nothing here needs
ROS (``dh-kinematics view``; the node's live joint states with ``--follow``).
"""

import contextlib
import io
import math
import os
import threading
from typing import Optional

import numpy as np

from . import kinematics as kin
from .ik import solve_ik
from .robot import Robot
from .transforms.homogeneous import position_quaternion_from_transform
from .transforms.homogeneous import transform_from_position_quaternion

#: The colour of the links (RGB), for the drawing and the screenshot tests.
LINK_COLOR = (230, 120, 20)
DEG = math.pi / 180


def _wxyz(q_xyzw):
    x, y, z, w = q_xyzw
    return np.array([w, x, y, z])


class ArmView:
    """A robot drawn in a viser server's scene, with its GUI.

    ``server``: a ``viser.ViserServer``. The scene lives under ``/arm``; the GUI has a slider
    per joint, the frames' checkbox, the IK solutions' dropdown and a status line.
    """

    def __init__(self, server, robot: Robot, q: Optional[np.ndarray] = None, meshes=None):
        self.server, self.robot, self.meshes = server, robot, meshes
        self._lock = threading.RLock()
        self._quiet = False                 # True while the view itself moves the sliders
        self.q = np.array(robot.q_home if q is None else q, dtype=float)
        self.solutions = []
        reach = float(np.linalg.norm(kin.forward_kinematics(robot, self.q)[:, :3, 3],
                                     axis=-1).max())
        self.reach = reach = max(reach, 0.2)       # metres from the base to the farthest frame
        self._axes = 0.12 * reach
        scene, gui = server.scene, server.gui
        self.frames = [scene.add_frame(f'/arm/{name}', axes_length=self._axes,
                                       axes_radius=self._axes / 15)
                       for name in robot.frame_names]
        self.links = scene.add_line_segments(
            '/arm/links', self._segments(kin.forward_kinematics(robot, self.q)), LINK_COLOR,
            thickness=reach / 60)
        self.show_frames = gui.add_checkbox('frame axes', initial_value=True)
        self.show_frames.on_update(lambda _: self._set_frames_visible(self.show_frames.value))
        self.sliders = []
        # slider value per joint value: metres for prismatic joints, degrees for revolute ones
        self._scales = [1.0 if j.is_prismatic else 1 / DEG for j in robot.joints]
        for i, (j, scale) in enumerate(zip(robot.joints, self._scales)):
            unit = 'm' if j.is_prismatic else 'deg'
            lo, hi = (max(j.lower, -10.0), min(j.upper, 10.0)) if j.is_prismatic else \
                (max(j.lower, -2 * math.pi), min(j.upper, 2 * math.pi))
            s = gui.add_slider(f'{j.name} ({unit})', min=lo * scale, max=hi * scale,
                               step=0.001 if j.is_prismatic else 0.1,
                               initial_value=float(np.clip(self.q[i], lo, hi)) * scale)
            s.on_update(self._slider_moved(i, scale))
            self.sliders.append(s)
        self.status = gui.add_markdown('drag the gizmo at the tool to solve IK')
        self.choice = gui.add_dropdown('IK solution', ['-'], initial_value='-')
        self.choice.on_update(lambda _: self._pick(self.choice.value))
        T_end = kin.end_pose(robot, self.q)
        p, quat = position_quaternion_from_transform(T_end, check=False)
        self.target_scale = 2 * self._axes           # the gizmo's arrows, metres
        self.target = scene.add_transform_controls('/target', scale=self.target_scale,
                                                   position=p, wxyz=_wxyz(quat))
        self.target.on_update(lambda _: self.solve_for_target())
        self.set_q(self.q)

    # -- drawing ---------------------------------------------------------------------------
    @staticmethod
    def _segments(T):
        """Return the links: segments between consecutive frame origins of T (m, 4, 4)."""
        o = T[:, :3, 3]
        return np.stack([o[:-1], o[1:]], axis=1)

    def _set_frames_visible(self, visible):
        for f in self.frames:
            f.visible = bool(visible)

    def set_q(self, q, move_target=True):
        """Draw the arm at q (n,): frames, links, sliders, and the target at the end frame."""
        q = self.robot.check_joint_vector(np.asarray(q, dtype=float), 'q')
        with self._lock:
            self.q = q.copy()
            T = kin.forward_kinematics(self.robot, q)
            p, quat = position_quaternion_from_transform(T, check=False)
            for f, pi, qi in zip(self.frames, p, quat):
                f.position, f.wxyz = pi, _wxyz(qi)
            self.links.points = self._segments(T)
            if self.meshes is not None:
                self.meshes.set_q(q)
            self._quiet = True
            try:
                for s, scale, v in zip(self.sliders, self._scales, q):
                    s.value = min(max(float(v) * scale, s.min), s.max)
            finally:
                self._quiet = False
            if move_target:
                self.target.position, self.target.wxyz = p[-1], _wxyz(quat[-1])

    def _slider_moved(self, i, scale):
        def moved(_):
            if self._quiet:
                return
            q = self.q.copy()
            q[i] = self.sliders[i].value / scale
            self.set_q(q)
            self.status.content = 'FK of the sliders'
        return moved

    # -- IK --------------------------------------------------------------------------------
    def target_pose(self):
        """Return the gizmo's pose T (4, 4) in the base frame (ValueError if it is none)."""
        p, wxyz = np.asarray(self.target.position, float), np.asarray(self.target.wxyz, float)
        if not (np.isfinite(p).all() and np.isfinite(wxyz).all() and np.linalg.norm(wxyz) > 0):
            raise ValueError(f'target: the gizmo is at position {p.tolist()}, orientation '
                             f'(w, x, y, z) {wxyz.tolist()}: not a pose')
        w, x, y, z = wxyz / np.linalg.norm(wxyz)
        return transform_from_position_quaternion(p, [x, y, z, w], check=False)

    def solve_for_target(self, timeout=0.05):
        """Solve IK for the gizmo's pose from the current joints; draw the answer.

        Returns the :class:`~dh_kinematics.ik.IKResult` (None for a target that is not a
        pose); on failure the arm stays and the status line says why.
        """
        with self._lock:
            try:
                T = self.target_pose()
                res = solve_ik(self.robot, T, seed=self.q, timeout=timeout)
            except ValueError as exc:        # a gizmo pose that is not a transform (NaN)
                self.status.content = f'no IK solution: {exc}'
                return None
            if not res.success:
                self.status.content = f'no IK solution: {res.message} ' \
                    f'(position error {res.position_error:.3g} m)'
                return res
            self.solutions = [np.array(s) for s in res.solutions] or [res.q]
            flags = res.within_limits or [True] * len(self.solutions)
            labels = [f'{k + 1} of {len(self.solutions)}' + ('' if ok else ' (outside limits)')
                      for k, ok in enumerate(flags)]
            answer = next((k for k, sol in enumerate(self.solutions)
                           if np.array_equal(sol, res.q)), 0)
            self._quiet = True
            try:
                self.choice.options = labels
                self.choice.value = labels[answer]      # the answer: the first within limits
            finally:
                self._quiet = False
            self.set_q(res.q, move_target=False)
            self.status.content = f'{res.solver}: {len(self.solutions)} solution(s), ' \
                f'{sum(flags)} within the limits, position error {res.position_error:.2g} m'
            return res

    def _pick(self, label):
        if self._quiet or ' of ' not in str(label):
            return
        k = int(str(label).split(' of ')[0]) - 1
        if 0 <= k < len(self.solutions):
            self.set_q(self.solutions[k], move_target=False)


def resolve_mesh_path(uri, urdf_path):
    """Return the file of a URDF mesh ``uri`` (package://, file:// or relative).

    ``package://PKG/rest`` is looked for in a directory named PKG above the URDF file (a
    description package's own layout), then in the share directories of AMENT_PREFIX_PATH and
    ROS_PACKAGE_PATH; the URI unchanged when none has it.
    """
    here = os.path.dirname(os.path.abspath(urdf_path))
    if uri.startswith('file://'):
        return uri[len('file://'):]
    if not uri.startswith('package://'):
        return uri if os.path.isabs(uri) else os.path.join(here, uri)
    pkg, _, rest = uri[len('package://'):].partition('/')
    d = here
    while True:
        if os.path.basename(d) == pkg and os.path.exists(os.path.join(d, rest)):
            return os.path.join(d, rest)
        parent = os.path.dirname(d)
        if parent == d:
            break
        d = parent
    roots = [os.path.join(p, 'share') for p in os.environ.get('AMENT_PREFIX_PATH', '').split(
        os.pathsep) if p] + [p for p in os.environ.get('ROS_PACKAGE_PATH', '').split(os.pathsep)
                             if p]
    for root in roots:
        if os.path.exists(os.path.join(root, pkg, rest)):
            return os.path.join(root, pkg, rest)
    return uri


class URDFMeshes:
    """A URDF robot's visual meshes in the scene, posed by the view's joints.

    The meshes hang under a frame at T_base_0^-1 (the URDF's base link seen from DH frame 0,
    the scene's frame); viser's URDF support (with yourdfpy) poses the links, the view's q
    mapped to the URDF's actuated joints by name.
    """

    def __init__(self, server, robot: Robot, urdf_path):
        import yourdfpy
        from viser.extras import ViserUrdf
        self.robot = robot
        self.urdf = yourdfpy.URDF.load(
            urdf_path, load_meshes=True, build_scene_graph=True,
            filename_handler=lambda fname: resolve_mesh_path(fname, urdf_path))
        T_0_base = np.eye(4) if robot.T_world_base is None else \
            np.linalg.inv(robot.T_world_base)
        p, quat = position_quaternion_from_transform(T_0_base, check=False)
        server.scene.add_frame('/urdf', show_axes=False, position=p, wxyz=_wxyz(quat))
        self.meshes = ViserUrdf(server, self.urdf, root_node_name='/urdf')
        self._index = {name: i for i, name in enumerate(robot.joint_names)}

    def set_q(self, q):
        """Pose the links at the view's q (URDF joints off the chain stay at 0)."""
        cfg = [float(q[self._index[n]]) if n in self._index else 0.0
               for n in self.meshes.get_actuated_joint_names()]
        self.meshes.update_cfg(np.array(cfg))


def serve(robot: Robot, host='127.0.0.1', port=8080, q=None, urdf_path=None):
    """Start a viser server with the robot's :class:`ArmView`; return (server, view).

    ``urdf_path``: the URDF a robot was imported from, whose meshes are then drawn too
    (:class:`URDFMeshes`). Raises RuntimeError naming the missing package when viser (or,
    for meshes, yourdfpy) is not installed.
    """
    try:
        import viser
    except ImportError:
        raise RuntimeError('the view needs the viser package: pip install viser') from None
    with contextlib.redirect_stdout(io.StringIO()):     # viser's banner: the caller prints
        server = viser.ViserServer(host=host, port=port, verbose=False)
    server.scene.set_up_direction('+z')
    meshes = None
    if urdf_path is not None:
        try:
            meshes = URDFMeshes(server, robot, urdf_path)
        except ImportError as exc:
            stop(server)
            raise RuntimeError(f'the meshes need yourdfpy: pip install yourdfpy ({exc})') \
                from None
    view = ArmView(server, robot, q, meshes)

    @server.on_client_connect
    def _(client):                      # look at the arm from its front, a little above it
        r = view.reach
        client.camera.position = (1.4 * r, -1.4 * r, 1.0 * r)
        client.camera.look_at = (0.0, 0.0, 0.25 * r)
    return server, view


def stop(server):
    """Stop a server of :func:`serve` (without viser's own line about it)."""
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()
