"""The arm in a browser (viser): its frames, joint sliders for FK, a draggable IK target.

:class:`ArmView` draws a robot in a ``viser`` scene: the links as segments between the frame
origins o_0 .. o_n (and the tool), the frames T_i^0 (eq. 3.3) as axes that a checkbox hides,
one slider per joint (degrees for revolute joints, metres for prismatic ones), and a
transform gizmo at the end frame; a robot imported from a URDF also shows the URDF's meshes
and its whole tree (every link joined to its parent, a slider for every joint off the chain
too, mimic joints following their leaders); a URDF tree without a chain has no gizmo.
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
from .meshes import resolve_mesh_path
from .outputs import frame_poses, home_values, output_layout, output_values
from .robot import Robot
from .transforms.homogeneous import position_quaternion_from_transform
from .transforms.homogeneous import transform_from_position_quaternion

#: The colour of the links (RGB), for the drawing and the screenshot tests.
LINK_COLOR = (230, 120, 20)
#: The colour of the URDF tree's links (RGB).
TREE_COLOR = (90, 90, 200)
#: The colour of a link in contact (its collision shapes drawn over it, RGB).
CONTACT_COLOR = (230, 30, 30)
DEG = math.pi / 180


def slider_range(lower, upper, prismatic):
    """Return a joint slider's (min, max, step) in its unit (m, or degrees), as people read them.

    The limits rounded inward to the step (0.1 deg, 1 mm), so the slider never leaves them;
    an unbounded joint gets one turn either way (10 m prismatic).
    """
    if prismatic:
        step, lo, hi = 0.001, max(lower, -10.0), min(upper, 10.0)
    else:
        step, lo, hi = 0.1, max(lower, -2 * math.pi) / DEG, min(upper, 2 * math.pi) / DEG
    lo_r, hi_r = math.ceil(round(lo / step, 6)) * step, math.floor(round(hi / step, 6)) * step
    if lo_r > hi_r:                      # a range narrower than a step: its middle
        lo_r = hi_r = round((lo + hi) / 2 / step) * step
    digits = 3 if prismatic else 1
    return round(lo_r, digits), round(hi_r, digits), step


def _wxyz(q_xyzw):
    x, y, z, w = q_xyzw
    return np.array([w, x, y, z])


class ArmView:
    """A robot drawn in a viser server's scene, with its GUI.

    ``server``: a ``viser.ViserServer``. The scene lives under ``/arm``; the GUI has a slider
    per joint, the frames' checkbox, the IK solutions' dropdown and a status line.
    """

    def __init__(self, server, robot: Optional[Robot], q: Optional[np.ndarray] = None,
                 meshes=None, layout=None, collision=None):
        self.server, self.robot, self.meshes = server, robot, meshes
        self.contacts = ContactOverlay(server, collision) if collision is not None else None
        #: what the view draws: the robot's outputs, a URDF's whole tree among them
        self.layout = layout if layout is not None else output_layout(robot)
        self.tree = self.layout.tree
        self._lock = threading.RLock()
        self._quiet = False                 # True while the view itself moves the sliders
        self.values = home_values(self.layout)
        n = robot.n if robot is not None else 0
        if q is not None:
            self.values[:n] = q
        self.q = self.values[:n].copy()
        self.solutions = []
        scene, gui = server.scene, server.gui
        T_tree, _ = self._tree_points(self.values)
        reach = float(np.linalg.norm(T_tree, axis=-1).max()) if len(T_tree) else 0.0
        if robot is not None:
            reach = max(reach, float(np.linalg.norm(
                kin.forward_kinematics(robot, self.q)[:, :3, 3], axis=-1).max()))
        self.reach = reach = max(reach, 0.2)       # metres from the base to the farthest frame
        self._axes = 0.12 * reach
        self.frames, self.links, self.target = [], None, None
        if robot is not None:
            self.frames = [scene.add_frame(f'/arm/{name}', axes_length=self._axes,
                                           axes_radius=self._axes / 15)
                           for name in robot.frame_names]
            self.links = scene.add_line_segments(
                '/arm/links', self._segments(kin.forward_kinematics(robot, self.q)),
                LINK_COLOR, thickness=reach / 60)
        self.tree_links = None
        if len(T_tree):
            self.tree_links = scene.add_line_segments('/arm/tree', T_tree, TREE_COLOR,
                                                      thickness=reach / 120)
        self.show_frames = gui.add_checkbox('frame axes', initial_value=True)
        self.show_frames.on_update(lambda _: self._set_frames_visible(self.show_frames.value))
        self.sliders = []
        # slider value per joint value: metres for prismatic joints, degrees for revolute ones
        names, lower, upper, prismatic = self._slider_joints()
        self._scales = [1.0 if p else 1 / DEG for p in prismatic]
        for i, (name, scale) in enumerate(zip(names, self._scales)):
            lo, hi, step = slider_range(lower[i], upper[i], prismatic[i])
            unit = 'm' if prismatic[i] else 'deg'
            s = gui.add_slider(f'{name} ({unit})', min=lo, max=hi, step=step,
                               initial_value=min(max(float(self.values[i]) * scale, lo), hi))
            s.on_update(self._slider_moved(i, scale))
            self.sliders.append(s)
        self.status = gui.add_markdown('drag the gizmo at the tool to solve IK' if robot
                                       is not None else 'a URDF tree without a chain: no IK '
                                       '(give --tip-link)')
        self.contact_status = gui.add_markdown('') if collision is not None else None
        self.choice = gui.add_dropdown('IK solution', ['-'], initial_value='-')
        self.choice.on_update(lambda _: self._pick(self.choice.value))
        if robot is not None:
            T_end = kin.end_pose(robot, self.q)
            p, quat = position_quaternion_from_transform(T_end, check=False)
            self.target_scale = 2 * self._axes           # the gizmo's arrows, metres
            self.target = scene.add_transform_controls('/target', scale=self.target_scale,
                                                       position=p, wxyz=_wxyz(quat))
            self.target.on_update(lambda _: self.solve_for_target())
        self.set_values(self.values)

    def _slider_joints(self):
        """Return (names, lower, upper, prismatic) of the slider joints: the tree's variables.

        (A mimic joint follows its leader's slider.)
        """
        robot, tree = self.robot, self.tree
        n = robot.n if robot is not None else 0
        names = list(tree.variables if tree is not None else self.layout.value_names)
        lower = list(robot.lower) if robot is not None else []
        upper = list(robot.upper) if robot is not None else []
        prismatic = [bool(p) for p in robot.is_prismatic] if robot is not None else []
        if tree is not None:
            kinds = {name: int(k) for (_, _, name), k in zip(tree.moving, tree.kind)}
            lower += tree.lower[n:len(names)].tolist()
            upper += tree.upper[n:len(names)].tolist()
            prismatic += [kinds.get(name) == 1 for name in names[n:]]
        return names, lower, upper, prismatic

    # -- drawing ---------------------------------------------------------------------------
    @staticmethod
    def _segments(T):
        """Return the links: segments between consecutive frame origins of T (m, 4, 4)."""
        o = T[:, :3, 3]
        return np.stack([o[:-1], o[1:]], axis=1)

    def _scene_from_root(self, poses):
        """Return T_scene_root: the scene is DH frame 0 with a chain, else the root link."""
        robot = self.robot
        if robot is None:
            return np.eye(4)
        T_root_world = poses.get(robot.world_frame, np.eye(4))
        T_world_0 = robot.T_world_base if robot.T_world_base is not None else np.eye(4)
        return np.linalg.inv(T_root_world @ T_world_0)

    def _tree_points(self, values):
        """Return (the URDF tree's links as segments (k, 2, 3) in the scene, T_scene_root).

        For ``values``; (no segments, None) without a tree.
        """
        tree = self.tree
        if tree is None:
            return np.zeros((0, 2, 3)), None
        poses = frame_poses(self.layout, output_values(self.layout, values)[0], tree.root)
        T = self._scene_from_root(poses)
        edges = [(p, c) for p, c, _ in tree.moving] + [(p, c) for p, c, _ in tree.static]
        seg = [((T @ poses[p])[:3, 3], (T @ poses[c])[:3, 3]) for p, c in edges
               if p in poses and c in poses]
        return np.array(seg).reshape(-1, 2, 3), T

    def _set_frames_visible(self, visible):
        for f in self.frames:
            f.visible = bool(visible)

    def set_q(self, q, move_target=True):
        """Draw the arm at the chain's q (n,), the tree's other joints as they are."""
        q = self.robot.check_joint_vector(np.asarray(q, dtype=float), 'q')
        values = self.values.copy()
        values[:self.robot.n] = q
        self.set_values(values, move_target)

    def set_values(self, values, move_target=True):
        """Draw the robot at ``values`` (the layout's: the chain's q, then the tree's others)."""
        values = np.array(values, dtype=float)
        if values.shape != (self.layout.n_values,) or not np.isfinite(values).all():
            raise ValueError(f'values: expected {self.layout.n_values} finite values, got '
                             f'{values.tolist()}')
        robot = self.robot
        with self._lock:
            self.values = values
            if robot is not None:
                self.q = q = values[:robot.n].copy()
                T = kin.forward_kinematics(robot, q)
                p, quat = position_quaternion_from_transform(T, check=False)
                for f, pi, qi in zip(self.frames, p, quat):
                    f.position, f.wxyz = pi, _wxyz(qi)
                self.links.points = self._segments(T)
            segments, T_scene_root = self._tree_points(values)
            if self.tree_links is not None:
                self.tree_links.points = segments
            if self.meshes is not None:
                self.meshes.set_values(values, T_scene_root)
            if self.contacts is not None:
                pairs = self.contacts.update(values, T_scene_root)
                self.contact_status.content = ('in contact: ' + '; '.join(
                    f'{a} - {b}' for a, b in pairs)) if pairs else 'no contact'
            self._quiet = True
            try:
                for s, scale, v in zip(self.sliders, self._scales, values):
                    s.value = min(max(float(v) * scale, s.min), s.max)
            finally:
                self._quiet = False
            if move_target and robot is not None:
                self.target.position, self.target.wxyz = p[-1], _wxyz(quat[-1])

    def _slider_moved(self, i, scale):
        def moved(_):
            if self._quiet:
                return
            values = self.values.copy()
            values[i] = self.sliders[i].value / scale
            if self.tree is not None:
                values = self.tree.with_mimic(values)
            self.set_values(values)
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


def _trimesh_of(shape):
    """Return a trimesh of a collision :class:`~dh_kinematics.collision.Shape` in its owner."""
    import trimesh
    k, size = shape.kind, shape.size
    if k == 'box':
        m = trimesh.creation.box(extents=size)
    elif k == 'sphere':
        m = trimesh.creation.icosphere(radius=size[0], subdivisions=2)
    elif k in ('cylinder', 'capsule', 'cone'):
        make = {'cylinder': trimesh.creation.cylinder, 'capsule': trimesh.creation.capsule,
                'cone': trimesh.creation.cone}[k]
        m = make(radius=size[0], height=size[1])
    elif k == 'mesh' and shape.vertices is not None:
        m = trimesh.Trimesh(shape.vertices * np.array(size), shape.triangles, process=False)
    elif k == 'mesh':
        m = trimesh.load(shape.mesh, force='mesh')
        m.apply_scale(size)
    else:
        return None                                  # a plane: nothing finite to draw
    m.apply_transform(shape.T)
    return m


class ContactOverlay:
    """The links in contact, their collision shapes drawn over them in CONTACT_COLOR.

    ``scene``: a :class:`~dh_kinematics.collision.CollisionScene`; :meth:`update` checks the
    values and redraws. The drawn links are :attr:`in_contact`.
    """

    def __init__(self, server, scene):
        self.server, self.scene = server, scene
        self.root = server.scene.add_frame('/contacts', show_axes=False)
        self.in_contact, self._handles, self._meshes = set(), {}, {}

    def _mesh(self, link):
        if link not in self._meshes:
            import trimesh
            parts = [m for m in map(_trimesh_of, self.scene.link_shapes.get(link, ())) if m]
            self._meshes[link] = trimesh.util.concatenate(parts) if parts else None
        return self._meshes[link]

    def update(self, values, T_scene_root=None):
        """Check ``values``; draw the links in contact; return the pairs (names) in contact."""
        pairs, links = self.scene.contacts_and_links(values)
        T = np.eye(4) if T_scene_root is None else T_scene_root
        p, quat = position_quaternion_from_transform(T, check=False)
        self.root.position, self.root.wxyz = p, _wxyz(quat)
        for link in set(self._handles) - links:
            self._handles.pop(link).remove()
        poses = self.scene.link_poses.poses(values)
        for link in links:
            m = self._mesh(link)
            if m is None:
                continue
            if link not in self._handles:
                self._handles[link] = self.server.scene.add_mesh_simple(
                    f'/contacts/{link}', np.asarray(m.vertices, np.float32),
                    np.asarray(m.faces, np.uint32), color=CONTACT_COLOR, opacity=0.7)
            pl, ql = position_quaternion_from_transform(
                poses[self.scene.link_poses.index[link]], check=False)
            self._handles[link].position, self._handles[link].wxyz = pl, _wxyz(ql)
        self.in_contact = links
        return pairs


class URDFMeshes:
    """A URDF robot's visual meshes in the scene, posed by the view's joint values.

    The meshes hang under a frame at T_scene_root (the URDF's root link in the scene's frame,
    DH frame 0 with a chain); viser's URDF support (with yourdfpy) poses the links, every
    actuated joint from the view's values by name (mimic joints from their leaders).
    """

    def __init__(self, server, robot: Optional[Robot], urdf_path, tree=None, text=None):
        import yourdfpy
        from viser.extras import ViserUrdf
        self.robot, self.tree = robot, tree
        where = urdf_path or os.path.join(os.getcwd(), 'robot_description.urdf')
        source = urdf_path if text is None else io.StringIO(text)
        self.urdf = yourdfpy.URDF.load(
            source, load_meshes=True, build_scene_graph=True,
            filename_handler=lambda fname: resolve_mesh_path(fname, where))
        T_0_base = np.eye(4) if robot is None or robot.T_world_base is None else \
            np.linalg.inv(robot.T_world_base)
        p, quat = position_quaternion_from_transform(T_0_base, check=False)
        self.root = server.scene.add_frame('/urdf', show_axes=False, position=p,
                                           wxyz=_wxyz(quat))
        self.meshes = ViserUrdf(server, self.urdf, root_node_name='/urdf')
        names = tree.values if tree is not None else robot.joint_names
        self._index = {name: i for i, name in enumerate(names)}

    def _value(self, name, values):
        i = self._index.get(name)
        return float(values[i]) if i is not None else 0.0

    def set_values(self, values, T_scene_root=None):
        """Pose the links at the view's values; move the root to T_scene_root if given."""
        cfg = [self._value(n, values) for n in self.meshes.get_actuated_joint_names()]
        self.meshes.update_cfg(np.array(cfg))
        if T_scene_root is not None:
            p, quat = position_quaternion_from_transform(T_scene_root, check=False)
            self.root.position, self.root.wxyz = p, _wxyz(quat)


def serve(robot: Optional[Robot], host='127.0.0.1', port=8080, q=None, urdf_path=None,
          description=None, collision=None):
    """Start a viser server with the robot's :class:`ArmView`; return (server, view).

    ``urdf_path``: the URDF a robot was imported from, whose meshes are then drawn too
    (:class:`URDFMeshes`). ``description``: a :class:`~dh_kinematics.description.Description`
    (its chain, possibly None, its tree and URDF text), drawn whole. ``collision``: a
    :class:`~dh_kinematics.collision.CollisionScene` of it, whose links in contact are drawn
    in CONTACT_COLOR (:class:`ContactOverlay`) and named in the status line. Raises RuntimeError
    naming the missing package when viser (or, for meshes, yourdfpy) is not installed.
    """
    try:
        import viser
    except ImportError:
        raise RuntimeError('the view needs the viser package: pip install viser') from None
    layout = None
    if description is not None:
        robot = description.robot
        layout = output_layout(robot, '', description.frames, description.tree)
    with contextlib.redirect_stdout(io.StringIO()):     # viser's banner: the caller prints
        server = viser.ViserServer(host=host, port=port, verbose=False)
    server.scene.set_up_direction('+z')
    meshes = None
    if urdf_path is not None or (description is not None and description.urdf):
        try:
            meshes = URDFMeshes(server, robot, urdf_path,
                                description.tree if description is not None else None,
                                description.urdf if description is not None and
                                urdf_path is None else None)
        except ImportError as exc:
            stop(server)
            raise RuntimeError(f'the meshes need yourdfpy: pip install yourdfpy ({exc})') \
                from None
    view = ArmView(server, robot, q, meshes, layout, collision)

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
