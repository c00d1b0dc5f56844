"""The browser view (issue 17): the drawing is the core's FK, the target runs the core's IK.

Server-side: frames and links at FK, a dragged target answered with joints whose FK is the
target, the reason when there is none, the solution selector. In a real browser (Debian's
headless chromium through chromedriver, installed by ./dev test): the page shows the arm
(pixels of the link colour), typing a joint value into its slider box moves the drawn arm,
and dragging the gizmo's arrow with the mouse yields joints whose FK is the new target pose.
"""

import math
import os
import shutil
import socket
import time

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import quaternion_from_matrix

viser = pytest.importorskip('viser')
from dh_kinematics.view import LINK_COLOR, serve  # noqa: E402, I100

DOCS = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'docs')


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture
def ur5e_view():
    server, view = serve(load_robot('ur5e'), port=free_port())
    yield server, view
    server.stop()


def _set_target(view, T):
    x, y, z, w = quaternion_from_matrix(T[:3, :3])
    view.target.position, view.target.wxyz = T[:3, 3], (w, x, y, z)


def test_the_drawing_is_fk_and_the_target_is_solved(ur5e_view):
    _, view = ur5e_view
    r = view.robot
    q = np.array([0.3, -1.0, 1.2, -0.5, 0.6, 0.1])
    view.set_q(q)
    T = kin.forward_kinematics(r, q)
    for f, Ti in zip(view.frames, T):
        np.testing.assert_allclose(f.position, Ti[:3, 3], atol=1e-12)
    np.testing.assert_allclose(view.links.points[:, 0], T[:-1, :3, 3], atol=1e-6)
    np.testing.assert_allclose(view.links.points[:, 1], T[1:, :3, 3], atol=1e-6)
    assert [s.value for s in view.sliders] == pytest.approx(np.degrees(q).tolist())
    np.testing.assert_allclose(view.target_pose(), T[-1], atol=1e-12)
    goal = kin.end_pose(r, q + np.array([0.2, -0.1, 0.3, 0.2, -0.4, 0.5]))
    _set_target(view, goal)
    res = view.solve_for_target()
    assert res.success and np.abs(kin.end_pose(r, view.q) - goal).max() < 1e-9
    assert len(view.solutions) == len(view.choice.options) >= 2
    assert 'analytic:three_parallel' in view.status.content
    view._pick(view.choice.options[1])                        # another solution, same pose
    np.testing.assert_array_equal(view.q, view.solutions[1])
    assert np.abs(kin.end_pose(r, view.q) - goal).max() < 1e-9
    far = goal.copy()
    far[:3, 3] = [3.0, 0.0, 0.0]                              # out of reach: the arm stays
    _set_target(view, far)
    before = view.q.copy()
    assert not view.solve_for_target().success
    np.testing.assert_array_equal(view.q, before)
    assert view.status.content.startswith('no IK solution')
    view.target.position = (np.nan, 0.0, 0.0)                # a broken client: named, no crash
    assert view.solve_for_target() is None and 'target' in view.status.content
    np.testing.assert_array_equal(view.q, before)


def _driver(width=1000, height=700):
    if not (shutil.which('chromium') and shutil.which('chromedriver')):
        pytest.skip('chromium / chromedriver not installed (./dev test installs them)')
    webdriver = pytest.importorskip('selenium.webdriver')
    opts = webdriver.ChromeOptions()
    opts.binary_location = shutil.which('chromium')
    for a in ('--headless=new', '--no-sandbox', '--use-angle=swiftshader',
              '--enable-unsafe-swiftshader', f'--window-size={width},{height}',
              '--force-device-scale-factor=1'):
        opts.add_argument(a)
    service = webdriver.ChromeService(executable_path=shutil.which('chromedriver'))
    return webdriver.Chrome(options=opts, service=service)


def _png(driver):
    import io
    from matplotlib.image import imread
    return (imread(io.BytesIO(driver.get_screenshot_as_png()), format='png')[..., :3] * 255) \
        .astype(int)


def _link_pixels(img):
    return np.abs(img - np.array(LINK_COLOR)).max(axis=-1) < 40


def _wait(pred, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.1)
    return pred()


def test_the_page_shows_the_arm_the_sliders_move_it_and_dragging_solves_ik(ur5e_view):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    server, view = ur5e_view
    r = view.robot
    driver = _driver()
    try:
        driver.get(f'http://127.0.0.1:{server.get_port()}')
        assert _wait(lambda: _link_pixels(_png(driver)).sum() > 300), 'no arm on the page'
        for close in driver.find_elements(By.CSS_SELECTOR, '.mantine-Notification-closeButton'):
            close.click()                   # the 'software WebGL' notice of headless chromium
        view.set_q([0.3, -1.0, 1.2, -0.5, 0.6, 0.1])
        time.sleep(1.0)
        img = _png(driver)
        assert _link_pixels(img).sum() > 300
        if os.environ.get('DH_KINEMATICS_DOCS_SCREENSHOT'):   # docs/view.png is this one
            with open(os.path.join(DOCS, 'view.png'), 'wb') as f:
                f.write(driver.get_screenshot_as_png())
        # a slider's box: shoulder_pan to 90 deg (from 17) moves the drawn links
        boxes = [b for b in driver.find_elements(By.CSS_SELECTOR, 'input')
                 if b.get_attribute('type') in ('number', 'text') and b.is_displayed()]
        box = boxes[0]
        box.send_keys(Keys.CONTROL, 'a')
        box.send_keys('90' + Keys.ENTER)
        assert _wait(lambda: abs(view.q[0] - math.pi / 2) < 1e-6), view.q
        assert _wait(lambda: (_link_pixels(_png(driver)) != _link_pixels(img)).sum() > 200)
        np.testing.assert_allclose(view.frames[-1].position, kin.end_pose(r, view.q)[:3, 3],
                                   atol=1e-12)
        # drag the gizmo: its arrows start at the tool; grab one a little out along it
        before_q, before_T = view.q.copy(), view.target_pose()
        for axis in range(3):
            start = _screen_point(driver, server, before_T[:3, 3] + 0.75 * view.target_scale *
                                  before_T[:3, axis])
            ActionChains(driver).move_to_element_with_offset(
                driver.find_element(By.TAG_NAME, 'canvas'), *start).click_and_hold() \
                .move_by_offset(25, 25).move_by_offset(10, 10).release().perform()
            if _wait(lambda: np.abs(view.target_pose() - before_T).max() > 1e-4, 3):
                break
        moved = view.target_pose()
        assert np.abs(moved - before_T).max() > 1e-4, 'the drag did not move the target'
        assert _wait(lambda: np.abs(view.q - before_q).max() > 1e-6)
        assert _wait(lambda: np.abs(kin.end_pose(r, view.q) - view.target_pose()).max() < 1e-9)
    finally:
        driver.quit()


def _screen_point(driver, server, p):
    """The canvas offset (x, y) from its centre of the world point p, from the camera."""
    from selenium.webdriver.common.by import By
    client = next(iter(server.get_clients().values()))
    cam = client.camera
    eye, at = np.asarray(cam.position), np.asarray(cam.look_at)
    up = np.asarray(cam.up_direction)
    f = (at - eye) / np.linalg.norm(at - eye)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    d = np.asarray(p) - eye
    x, y, z = d @ s, d @ u, d @ f
    canvas = driver.find_element(By.TAG_NAME, 'canvas')
    h = canvas.size['height']
    t = math.tan(cam.fov / 2)
    return (x / (z * t) * (h / 2), -y / (z * t) * (h / 2))


@pytest.mark.parametrize('args,text', [
    (['view', 'no_such_robot'], 'no_such_robot'),
    (['view', 'ur5e', '--port', '0'], '--port must be 1-65535'),
])
def test_view_command_bad_input_is_one_line_exit_2(capsys, args, text):
    from dh_kinematics import cli
    assert cli.main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and text in err[0], err


def test_view_command_takes_a_urdf_and_names_a_bad_one(tmp_path, capsys):
    from dh_kinematics import cli
    bad = tmp_path / 'bad.urdf'
    bad.write_text('<robot name="x"><link name="a"/><joint name="j" type="fixed">'
                   '<parent link="a"/><child link="b"/></joint></robot>')
    assert cli.main(['view', str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'bad.urdf' in err[0], err


def test_a_robot_from_a_urdf_is_drawn_from_its_dh_frames():
    from dh_kinematics.urdf_import import import_urdf
    with open(os.path.join(DOCS, 'examples', 'elbow.urdf')) as f:
        robot, _ = import_urdf(f.read(), source='elbow.urdf')
    server, view = serve(robot, port=free_port())
    try:
        q = np.full(robot.n, 0.4)
        view.set_q(q)
        for f, T in zip(view.frames, kin.forward_kinematics(robot, q)):
            np.testing.assert_allclose(f.position, T[:3, 3], atol=1e-12)
    finally:
        server.stop()


def test_a_urdf_robot_shows_its_meshes_posed_by_the_view(tmp_path):
    """The UR5 of example-robot-data (its meshes by package://): yourdfpy, which poses the
    meshes, puts the tool where the DH chain says, for the view's joints.
    """
    pytest.importorskip('yourdfpy')
    from importlib.metadata import distribution
    from dh_kinematics.urdf_import import import_urdf
    root = distribution('example-robot-data').locate_file(
        'cmeel.prefix/share/example-robot-data/robots')
    path = str(root / 'ur_description' / 'urdf' / 'ur5_robot.urdf')
    with open(path) as f:
        robot, _ = import_urdf(f.read(), tip='tool0', source=path)
    server, view = serve(robot, port=free_port(), urdf_path=path)
    try:
        assert view.meshes is not None and len(view.meshes.urdf.scene.geometry) > 5
        q = np.array([0.4, -1.1, 1.3, -0.6, 0.8, 0.3])
        view.set_q(q)
        T_urdf = view.meshes.urdf.get_transform('tool0', robot.world_frame)
        T_dh = robot.T_world_base @ kin.end_pose(robot, q)
        np.testing.assert_allclose(T_urdf, T_dh, atol=1e-9)
    finally:
        server.stop()
    assert 'example-robot-data' in path


def test_slider_limits_are_rounded_inward_as_people_read_them():
    from dh_kinematics.view import slider_range
    # the KUKA's -166.003062 deg: within the limits, to 0.1 deg
    assert slider_range(math.radians(-166.003062), math.radians(166.003062), False) == \
        (-166.0, 166.0, 0.1)
    assert slider_range(-0.0412, 0.0399, True) == (-0.041, 0.039, 0.001)
    assert slider_range(-math.inf, math.inf, False) == (-360.0, 360.0, 0.1)
    assert slider_range(0.10004, 0.10006, True)[:2] == (0.1, 0.1)   # narrower than a step


def test_a_urdf_tree_is_drawn_whole_with_a_slider_per_joint(tmp_path):
    """Baxter with its right arm as the chain: the tree's segments join every link to its
    parent where yourdfpy puts them; the finger sliders move the fingers, mimic ones too."""
    yourdfpy = pytest.importorskip('yourdfpy')
    from importlib.metadata import distribution
    from dh_kinematics.description import load_description
    path = str(distribution('example-robot-data').locate_file(
        'cmeel.prefix/share/example-robot-data/robots/baxter_description/urdf/baxter.urdf'))
    d = load_description(path, tip_link='right_gripper')
    server, view = serve(d.robot, port=free_port(), description=d)
    try:
        t = d.tree
        assert [s.label.split(' (')[0] for s in view.sliders] == list(t.variables)
        values = np.random.default_rng(3).uniform(-0.5, 0.5, len(t.variables))
        values[t.variables.index('r_gripper_l_finger_joint')] = 0.01
        values = t.with_mimic(values)             # the sliders' mimic joints follow leaders
        view.set_values(values)
        ref = yourdfpy.URDF.load(path, load_meshes=False, build_scene_graph=True,
                                 load_collision_meshes=False)
        ref.update_cfg({n: t.value(n, values) for n in ref.actuated_joint_names})
        # the scene is DH frame 0: T_scene_root = (T_root_base T_base_0)^-1
        T_root_base = ref.get_transform(d.robot.world_frame, ref.base_link)
        T_scene_root = np.linalg.inv(T_root_base @ d.robot.T_world_base)
        got = np.asarray(view.tree_links.points[:, 1], dtype=float)   # viser keeps float32
        for _, child, _ in t.moving:
            p = (T_scene_root @ ref.get_transform(child, ref.base_link))[:3, 3]
            assert np.linalg.norm(got - p, axis=1).min() < 1e-6, child
        # the chain's frames are the DH FK of the arm's values
        for f, T in zip(view.frames, kin.forward_kinematics(d.robot, values[:d.robot.n])):
            np.testing.assert_allclose(f.position, T[:3, 3], atol=1e-12)
    finally:
        server.stop()
