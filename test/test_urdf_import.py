"""URDF in (Spong sec. 3.2.2): DH tables whose FK is the URDF's, by round trip and by hand."""

import io
import math
import subprocess
import sys

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import structure
from dh_kinematics.robot_yaml import load_robot, robot_from_yaml_string, robot_to_yaml_string
from dh_kinematics.robot_yaml import shipped_robots
from dh_kinematics.urdf import robot_to_urdf
from dh_kinematics.urdf_import import robot_from_urdf, URDFError

yourdfpy = pytest.importorskip('yourdfpy', reason='yourdfpy is a test dependency')
HP = math.pi / 2


def _urdf_fk(text, q, base, tip, names):
    """The tip in the base link by yourdfpy (an independent URDF library), for joints names."""
    urdf = yourdfpy.URDF.load(io.StringIO(text), build_scene_graph=True, load_meshes=False)
    order = list(urdf.actuated_joint_names)
    cfg = np.zeros(len(order))
    for n, v in zip(names, q):
        cfg[order.index(n)] = v
    urdf.update_cfg(cfg)
    return urdf.get_transform(tip, base)


@pytest.mark.parametrize('convention', ['standard', 'modified'])
@pytest.mark.parametrize('name', shipped_robots())
def test_round_trip_of_every_shipped_robot(name, convention):
    """robot -> urdf -> from-urdf: FK equal to 1e-12 for 1,000 random q; closed forms kept."""
    r = load_robot(name)
    m = robot_from_urdf(robot_to_urdf(r), convention=convention)
    assert m.joint_names == r.joint_names and m.convention == convention
    np.testing.assert_array_equal(m.lower, r.lower)
    np.testing.assert_array_equal(m.upper, r.upper)
    Q = np.random.default_rng(1).uniform(np.maximum(r.lower, -4), np.minimum(r.upper, 4),
                                         size=(1000, r.n))
    T_r = kin.forward_kinematics(r, Q, world=True)[:, -1]
    T_m = kin.forward_kinematics(m, Q, world=True)[:, -1]
    assert np.abs(T_r - T_m).max() < 1e-12
    # and through the YAML text it writes (full precision)
    again = robot_from_yaml_string(robot_to_yaml_string(m))
    assert np.abs(kin.forward_kinematics(again, Q, world=True)[:, -1] - T_m).max() == 0.0
    if convention == 'standard':
        # a closed form survives the round trip (the re-derived table may be one a DH-table
        # family takes first, e.g. the KR5's, which its geometric family solves before)
        assert (structure(m) is None) == (structure(r) is None)


def _link(name):
    return f'<link name="{name}"/>'


def _joint(name, parent, child, xyz='0 0 0', rpy='0 0 0', axis='0 0 1', jtype='revolute',
           extra=''):
    lim = '' if jtype in ('fixed', 'continuous') else \
        '<limit lower="-3" upper="3" effort="1" velocity="2"/>'
    ax = '' if jtype == 'fixed' else f'<axis xyz="{axis}"/>'
    return (f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/>{ax}{lim}{extra}</joint>')


def _robot(*joints):
    links = {'l0'}
    for j in joints:
        links.update(p.split('"')[1] for p in j.split('link=')[1:])
    return '<robot name="hand">' + ''.join(_link(n) for n in sorted(links)) + \
        ''.join(joints) + '</robot>'


def _rows(robot):
    return [(j.a, j.alpha, j.d, j.theta) for j in robot.joints]


def test_parallel_axes_choose_d_zero():
    """Two z axes 0.5 apart (x), the tip 0.3 further: a planar 2R, rows by hand."""
    text = _robot(_joint('j1', 'l0', 'l1', xyz='0 0 0.2'), _joint('j2', 'l1', 'l2', '0.5 0 0'),
                  _joint('t', 'l2', 'tip', '0.3 0 0', jtype='fixed'))
    m = robot_from_urdf(text)
    assert _rows(m) == [(0.5, 0.0, 0.0, 0.0), (pytest.approx(0.3, abs=1e-15), 0.0, 0.0, 0.0)]
    assert structure(m) == 'planar_2r'
    np.testing.assert_array_equal(m.T_world_base[:3, 3], [0, 0, 0.2])   # o_0 on axis 1


def test_intersecting_axes():
    """z then y through one point: x_1 = z_0 x z_1 = -x, alpha_1 = +90 deg (by hand)."""
    text = _robot(_joint('j1', 'l0', 'l1', xyz='0 0 0.3'),
                  _joint('j2', 'l1', 'l2', axis='0 1 0'),
                  _joint('t', 'l2', 'tip', '0 0 0.4', jtype='fixed'))
    m = robot_from_urdf(text)
    a1, alpha1, d1, theta1 = _rows(m)[0]
    assert (a1, alpha1, d1, theta1) == (0.0, HP, 0.0, 0.0)
    np.testing.assert_array_equal(m.T_world_base[:3, 0], [-1, 0, 0])
    # joint 2 moves the tip (0.4 along z) about y: with the tip on z_1's normal plane
    q = np.array([0.3, 0.7])
    T = kin.forward_kinematics(m, q, world=True)[-1]
    np.testing.assert_allclose(T[:3, 3], [0.4 * np.sin(0.7) * np.cos(0.3),
                                          0.4 * np.sin(0.7) * np.sin(0.3),
                                          0.3 + 0.4 * np.cos(0.7)], atol=1e-15)


def test_coincident_axes_and_a_prismatic_joint():
    """Two revolute joints on one line (a = alpha = d = 0), then a prismatic along that line.

    The last frame sits at the tip's origin (0.25 + 0.1 + 0.05 above o_0): d_3 = 0.4 at q = 0.
    """
    text = _robot(_joint('j1', 'l0', 'l1'), _joint('j2', 'l1', 'l2', '0 0 0.25'),
                  _joint('j3', 'l2', 'l3', '0 0 0.1', jtype='prismatic'),
                  _joint('t', 'l3', 'tip', '0 0 0.05', jtype='fixed'))
    m = robot_from_urdf(text)
    assert _rows(m)[:2] == [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)]
    assert m.joints[2].is_prismatic
    assert _rows(m)[2] == (0.0, 0.0, pytest.approx(0.4, abs=1e-15), 0.0)
    T = kin.forward_kinematics(m, [0.2, 0.3, 0.05], world=True)[-1]
    np.testing.assert_allclose(T[:3, 3], [0, 0, 0.45], atol=1e-15)
    np.testing.assert_allclose(T[:3, :3], [[np.cos(0.5), -np.sin(0.5), 0],
                                           [np.sin(0.5), np.cos(0.5), 0], [0, 0, 1]],
                               atol=1e-15)


def test_frames_that_are_not_dh_like_against_a_urdf_library():
    """Axes along y and -x, offsets in all three coordinates, a continuous joint, rpy."""
    text = _robot(
        _joint('j1', 'l0', 'l1', '0.1 -0.2 0.3', '0.1 0.2 0.3', '0 1 0'),
        _joint('j2', 'l1', 'l2', '0.4 0.05 -0.1', '0 1.5707963267948966 0', '-1 0 0',
               jtype='continuous'),
        _joint('f', 'l2', 'l2b', '0.02 0.03 0.04', '0.5 0 0', jtype='fixed'),
        _joint('j3', 'l2b', 'l3', '0 0.3 0', '0 0 0.7', '0 0.6 0.8', jtype='prismatic'),
        _joint('j4', 'l3', 'l4', '0.2 0.1 0', '1 0 0', '0 0 1'),
        _joint('j5', 'l4', 'l5', '0 0 0.15', '0 0 0', '0.6 0 0.8'),
        _joint('t', 'l5', 'tip', '0.05 0 0.1', '0.3 0.2 0.1', jtype='fixed'))
    for convention in ('standard', 'modified'):
        m = robot_from_urdf(text, convention=convention)
        assert m.joints[1].lower == -2 * math.pi and m.joints[1].upper == 2 * math.pi
        rng = np.random.default_rng(4)
        for q in rng.uniform(np.maximum(m.lower, -3), np.minimum(m.upper, 3), size=(50, 5)):
            T_ref = _urdf_fk(text, q, 'l0', 'tip', m.joint_names)
            T = kin.forward_kinematics(m, q, world=True)[-1]
            assert np.abs(T - T_ref).max() < 1e-12, (convention, q)


def test_a_chain_inside_a_tree_needs_a_tip():
    text = _robot(_joint('j1', 'l0', 'l1'), _joint('a', 'l1', 'left', '0.1 0 0', axis='0 1 0'),
                  _joint('b', 'l1', 'right', '-0.1 0 0', axis='0 1 0'))
    with pytest.raises(URDFError, match='branches: give --tip, one of left, right'):
        robot_from_urdf(text)
    m = robot_from_urdf(text, tip='right')
    assert m.joint_names == ('j1', 'b') and m.tool_frame == 'right'


@pytest.mark.parametrize('text,args,message', [
    ('<robot name="x"><link name="a"/>', [], 'malformed XML'),
    (_robot(_joint('j1', 'l0', 'l1'), _joint('m', 'l1', 'l2', extra='<mimic joint="j1"/>')),
     [], "joint 'm' on the chain mimics joint 'j1'"),
    (_robot(_joint('j1', 'l0', 'l1', jtype='floating')), [],
     "joint 'j1' on the chain is floating"),
    (_robot(_joint('j1', 'l0', 'l1', jtype='planar')), [], "joint 'j1' on the chain is planar"),
    (_robot(_joint('j1', 'l0', 'l1')), ['--tip', 'nope'], "tip link 'nope' is not in the URDF"),
    (_robot(_joint('j1', 'l0', 'l1'), _joint('j2', 'l1', 'l2')), ['--base', 'l1', '--tip', 'l0'],
     "tip link 'l0' is not below base link 'l1'"),
    ('<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
     '<child link="ghost"/></joint></robot>', [], "names link 'ghost'"),
])
def test_bad_urdfs_are_one_line_exit_2(tmp_path, text, args, message):
    path = tmp_path / 'bad.urdf'
    path.write_text(text)
    p = subprocess.run([sys.executable, '-m', 'dh_kinematics.cli', 'from-urdf', str(path),
                        *args], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], p.stderr
    assert p.stdout == ''


def test_cli_writes_a_yaml_that_check_reports_with_its_family(tmp_path):
    urdf = tmp_path / 'puma.urdf'
    urdf.write_text(robot_to_urdf(load_robot('puma560')))
    out = tmp_path / 'puma.yaml'
    run = [sys.executable, '-m', 'dh_kinematics.cli']
    p = subprocess.run(run + ['from-urdf', str(urdf), '-o', str(out)], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    p = subprocess.run(run + ['check', str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and 'analytic IK: wrist_2_3_parallel' in p.stdout, p.stdout


def _third_party(rel):
    """A URDF shipped by example-robot-data (PyPI), which no one here wrote."""
    from importlib.metadata import distribution
    root = distribution('example-robot-data').locate_file(
        'cmeel.prefix/share/example-robot-data/robots')
    with open(root / rel) as f:
        return f.read()


@pytest.mark.parametrize('rel,base,tip,n,family', [
    ('panda_description/urdf/panda.urdf', None, 'panda_link8', 7, None),     # 7-DOF
    ('xarm_description/urdf/xarm7.urdf', None, None, 7, None),
    ('so_arm_description/urdf/so100.urdf', None, 'gripper', 5, None),       # 5-DOF
    ('ur_description/urdf/ur5_robot.urdf', None, 'tool0', 6, 'three_parallel'),
    # Jaco 2, 6 DOF with a spherical wrist: its 10-digit angles leave the twists 5e-12 rad off
    # 90 deg, which moves none of the axes the family reads
    ('kinova_description/robots/kinova.urdf', None, 'j2s6s200_end_effector', 6,
     'wrist_2_3_parallel'),
    ('z1_description/urdf/z1.urdf', None, None, 7, None),
    # one arm of a two-arm robot: a chain inside a tree
    ('baxter_description/urdf/baxter.urdf', None, 'left_gripper', 7, None),
    ('double_pendulum_description/urdf/double_pendulum_continuous.urdf', None, None, 2, None),
])
@pytest.mark.parametrize('convention', ['standard', 'modified'])
def test_third_party_urdfs_against_a_urdf_library(rel, base, tip, n, family, convention):
    text = _third_party(rel)
    m = robot_from_urdf(text, base=base, tip=tip, convention=convention, source=rel)
    assert m.n == n
    if convention == 'standard':
        assert structure(m) == family
    urdf = yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=True,
                              load_meshes=False)
    order = list(urdf.actuated_joint_names)
    rng = np.random.default_rng(6)
    for q in rng.uniform(np.maximum(m.lower, -np.pi), np.minimum(m.upper, np.pi), size=(30, n)):
        cfg = np.zeros(len(order))
        for name, v in zip(m.joint_names, q):
            cfg[order.index(name)] = v
        urdf.update_cfg(cfg)
        T_ref = urdf.get_transform(m.tool_frame, m.world_frame)
        T = kin.forward_kinematics(m, q, world=True)[-1]
        assert np.abs(T - T_ref).max() < 1e-12, (rel, q)


def test_the_worked_example_in_the_docs_holds():
    import os
    root = os.path.join(os.path.dirname(__file__), '..')
    text = open(os.path.join(root, 'docs', 'examples', 'elbow.urdf')).read()
    m = robot_from_urdf(text)
    assert _rows(m) == [(0.0, HP, 0.0, 0.0), (-0.4, 0.0, 0.0, 0.0), (0.35, 0.0, 0.0, math.pi)]
    np.testing.assert_array_equal(m.T_world_base, [[-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0.4],
                                                   [0, 0, 0, 1]])
    np.testing.assert_array_equal(m.T_n_tool, [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0],
                                               [0, 0, 0, 1]])
    doc = open(os.path.join(root, 'docs', 'robot_yaml.md')).read()
    block = doc[doc.index('```yaml\nrobot:\n  name: elbow'):].split('```')[1][len('yaml\n'):]
    documented = robot_from_yaml_string(block)
    q = np.array([0.3, -0.5, 1.1])
    assert np.abs(kin.forward_kinematics(documented, q, world=True) -
                  kin.forward_kinematics(m, q, world=True)).max() < 1e-15
    # and the URDF itself (yourdfpy) agrees
    T_ref = _urdf_fk(text, q, 'base_link', 'tool', m.joint_names)
    assert np.abs(kin.forward_kinematics(m, q, world=True)[-1] - T_ref).max() < 1e-12
