"""Robot YAML loading: shipped files, round trip, and malformed files rejected precisely."""

import copy
import math

import numpy as np
import pytest
import yaml

from dh_kinematics.robot import RobotModelError
from dh_kinematics.robot_yaml import (load_robot, robot_from_dict, robot_from_yaml_string,
                                      robot_to_yaml_string, shipped_robots)
from dh_kinematics.testing import mutate_robot_dict

GOOD = """
robot:
  name: demo
  convention: standard
  units: {length: m, angle: deg}
  base_frame: base_link
  base: {xyz: [0, 0, 0.5], rpy: [0, 0, 90]}
  tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}
  tool_frame: tool0
joints:
  - name: j1
    type: revolute
    a: 0
    alpha: 90
    d: 0.1625
    theta: 0
    limits: {lower: -360, upper: 360, velocity: 180}
    frame: link1
  - name: j2
    type: prismatic
    a: 0.2
    alpha: 0
    d: 0.05
    theta: 30
    limits: {lower: 0, upper: 0.5}
    frame: link2
"""

EXPECTED_ROBOTS = {'spong_planar_elbow', 'spong_cylindrical', 'stanford_arm', 'puma560', 'ur5e',
                   'ur10e', 'panda', 'iiwa14', 'scara'}


def test_every_shipped_robot_loads_and_cites_its_source():
    assert EXPECTED_ROBOTS <= set(shipped_robots())
    for name in EXPECTED_ROBOTS:
        r = load_robot(name)
        assert r.name == name
        text = open(r.source).read()
        assert text.lstrip().startswith('#') and ('Source' in text or 'Spong' in text), name


def test_units_are_converted_to_si():
    r = robot_from_yaml_string(GOOD)
    j1, j2 = r.joints
    assert j1.alpha == pytest.approx(math.pi / 2) and j1.upper == pytest.approx(2 * math.pi)
    assert j1.velocity == pytest.approx(math.pi)
    assert j2.theta == pytest.approx(math.pi / 6)
    assert j2.upper == 0.5  # prismatic limits are lengths
    # exact cos/sin for the book's twist angles
    assert tuple(r.params[0, 1:3]) == (0.0, 1.0)
    mm = robot_from_yaml_string(GOOD.replace('length: m', 'length: mm'))
    assert mm.joints[0].d == pytest.approx(0.1625e-3)
    assert mm.T_n_tool[2, 3] == pytest.approx(1e-4)
    np.testing.assert_allclose(r.T_world_base[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
                               atol=1e-16)
    rad = robot_from_yaml_string(GOOD.replace('angle: deg', 'angle: rad'))
    assert rad.joints[1].theta == 30.0


def test_yaml_1_2_floats_and_matrix_form():
    text = GOOD.replace('d: 0.1625', 'd: 1e-3').replace(
        'tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}',
        'tool: {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]}')
    r = robot_from_yaml_string(text)
    assert r.joints[0].d == 1e-3
    assert r.T_n_tool[2, 3] == 0.1


@pytest.mark.parametrize('name', sorted(EXPECTED_ROBOTS))
def test_round_trip_dump_and_load(name):
    r = load_robot(name)
    r2 = robot_from_yaml_string(robot_to_yaml_string(r))
    assert r2.joints == r.joints
    assert r2.frame_names == r.frame_names
    assert (r.name, r.convention, r.base_frame) == (r2.name, r2.convention, r2.base_frame)
    for a, b in ((r.T_n_tool, r2.T_n_tool), (r.T_world_base, r2.T_world_base)):
        assert (a is None and b is None) or np.array_equal(a, b)
    np.testing.assert_array_equal(r.params, r2.params)


def _set(path, value):
    def f(d):
        node = d
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    return f


def _delete(path):
    def f(d):
        node = d
        for k in path[:-1]:
            node = node[k]
        del node[path[-1]]
    return f


# (id, mutation of the parsed GOOD file, regex the error message must match)
MALFORMED = [
    ('unknown-top-key', _set(['extra'], 1), r'top level: unknown key\(s\) extra'),
    ('no-robot', _delete(['robot']), r'top level: missing required key\(s\) robot'),
    ('no-joints', _delete(['joints']), r'missing required key\(s\) joints'),
    ('joints-empty', _set(['joints'], []), r'joints: expected a non-empty list'),
    ('joints-mapping', _set(['joints'], {'a': 1}),
     r'joints: expected a non-empty list'),
    ('robot-not-mapping', _set(['robot'], 'ur5'), r'robot: expected a mapping'),
    ('unknown-robot-key', _set(['robot', 'colour'], 'red'), r'robot: unknown key\(s\) colour'),
    ('no-name', _delete(['robot', 'name']), r'robot: missing required key\(s\) name'),
    ('bad-name', _set(['robot', 'name'], '3d printer'), r'robot.name: .* not a valid ROS name'),
    ('no-convention', _delete(['robot', 'convention']), r'missing required key\(s\) convention'),
    ('bad-convention', _set(['robot', 'convention'], 'craig'),
     r"robot.convention: 'craig' \(str\) is not one of 'standard', 'modified'"),
    ('no-units', _delete(['robot', 'units']), r'missing required key\(s\) units'),
    ('bad-length-unit', _set(['robot', 'units', 'length'], 'inch'),
     r"robot.units.length: 'inch' \(str\) is not one of 'm', 'mm'"),
    ('bad-angle-unit', _set(['robot', 'units', 'angle'], 'grad'),
     r'robot.units.angle: .*grad'),
    ('units-extra', _set(['robot', 'units', 'time'], 's'), r'robot.units: unknown key'),
    ('tool-without-frame', _delete(['robot', 'tool_frame']),
     r'tool_frame is required when tool is given'),
    ('frame-without-tool', _delete(['robot', 'tool']), r'robot.tool_frame: given without'),
    ('tool-matrix-and-xyz', _set(['robot', 'tool', 'matrix'], np.eye(4).tolist()),
     r'either matrix or xyz/rpy'),
    ('tool-bad-matrix', _set(['robot', 'tool'], {'matrix': (2 * np.eye(4)).tolist()}),
     r'robot.tool: robot.tool.matrix.*not a (rotation matrix|homogeneous transform)'),
    ('tool-matrix-shape', _set(['robot', 'tool'], {'matrix': [[1, 0], [0, 1]]}),
     r'robot.tool.matrix: expected a 4 x 4'),
    ('base-xyz-short', _set(['robot', 'base', 'xyz'], [0, 0]),
     r'robot.base.xyz: expected a list of 3 numbers'),
    ('base-rpy-text', _set(['robot', 'base', 'rpy'], [0, 'x', 0]),
     r"robot.base.rpy\[1\]: expected a number, got 'x'"),
    ('base-unknown', _set(['robot', 'base', 'quat'], [0, 0, 0, 1]), r'robot.base: unknown key'),
    ('joint-not-mapping', _set(['joints', 0], 'j1'), r'joints\[0\]: expected a mapping'),
    ('joint-unknown-key', _set(['joints', 1, 'offset'], 0),
     r'joints\[1\] \(j2\): unknown key\(s\) offset'),
    ('joint-missing-alpha', _delete(['joints', 0, 'alpha']),
     r'joints\[0\] \(j1\): missing required key\(s\) alpha'),
    ('joint-missing-frame', _delete(['joints', 1, 'frame']),
     r'joints\[1\] \(j2\): missing required key\(s\) frame'),
    ('joint-missing-limits', _delete(['joints', 0, 'limits']),
     r'missing required key\(s\) limits'),
    ('joint-bad-type', _set(['joints', 0, 'type'], 'spherical'),
     r"joints\[0\] \(j1\): type: 'spherical' \(str\) is not one of 'revolute', 'prismatic'"),
    ('joint-text-number', _set(['joints', 0, 'alpha'], 'ninety'),
     r"joints\[0\] \(j1\): alpha: expected a number, got 'ninety' \(str\)"),
    ('joint-bool-number', _set(['joints', 0, 'a'], True), r'a: expected a number, got True'),
    ('joint-null-number', _set(['joints', 0, 'd'], None), r'd: expected a number, got nothing'),
    ('joint-list-number', _set(['joints', 1, 'theta'], [1]), r'theta: expected a number'),
    ('joint-inf', _set(['joints', 0, 'd'], float('inf')), r'd: expected a finite number, got inf'),
    ('joint-nan', _set(['joints', 1, 'a'], float('nan')), r'a: expected a finite number, got nan'),
    ('limits-reversed', _set(['joints', 0, 'limits'], {'lower': 10, 'upper': -10}),
     r'joints\[0\] \(j1\): limits: lower 10 is above upper -10'),
    ('limits-missing-upper', _set(['joints', 0, 'limits'], {'lower': 0}),
     r'limits: missing required key\(s\) upper'),
    ('limits-unknown', _set(['joints', 0, 'limits', 'effort'], 5), r'limits: unknown key'),
    ('velocity-negative', _set(['joints', 0, 'limits', 'velocity'], -1),
     r'limits.velocity: must be positive'),
    ('duplicate-joint-name', _set(['joints', 1, 'name'], 'j1'),
     r"joint names must be unique, repeated: \['j1'\]"),
    ('duplicate-frame-name', _set(['joints', 1, 'frame'], 'link1'),
     r"frame names must be unique, repeated: \['link1'\]"),
    ('frame-equals-base', _set(['joints', 0, 'frame'], 'base_link'),
     r'frame names must be unique'),
    ('tool-frame-equals-link', _set(['robot', 'tool_frame'], 'link2'),
     r'frame names must be unique'),
    ('empty-joint-name', _set(['joints', 0, 'name'], ''), r'name: expected a non-empty name'),
    ('numeric-frame-name', _set(['joints', 0, 'frame'], 5), r'frame: expected a non-empty name'),
    ('description-not-text', _set(['robot', 'description'], 5),
     r'robot.description: expected'),
]


@pytest.mark.parametrize('case,mutate,match', MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_file_is_rejected_with_a_specific_message(case, mutate, match):
    data = yaml.safe_load(GOOD)
    mutate(data)
    with pytest.raises(RobotModelError, match=match) as info:
        robot_from_yaml_string(yaml.safe_dump(data), source='bad.yaml')
    assert str(info.value).startswith('bad.yaml: ')


@pytest.mark.parametrize('text,match', [
    ('robot: [unclosed', r'line 1, column \d+: invalid YAML'),
    (GOOD.replace('  base_frame: base_link\n', '  base_frame: a\n  base_frame: b\n'),
     r"duplicate key 'base_frame'"),
    (GOOD.replace('    alpha: 90\n', '    alpha: 90\n    alpha: 0\n', 1),
     r"duplicate key 'alpha'"),
    ('', r'top level: expected a mapping, got nothing'),
    ('- 1\n- 2\n', r'top level: expected a mapping'),
    ('\tjoints: 1', r'invalid YAML'),
])
def test_unparsable_text(text, match):
    with pytest.raises(RobotModelError, match=match):
        robot_from_yaml_string(text, source='x.yaml')


def test_missing_file_and_unknown_robot():
    with pytest.raises(RobotModelError, match=r'neither a file nor a shipped robot .*ur5e'):
        load_robot('no_such_robot')


def test_fuzzed_mutations_raise_only_the_documented_error():
    rng = np.random.default_rng(42)
    base = yaml.safe_load(GOOD)
    outcomes = {'ok': 0, 'rejected': 0}
    for _ in range(3000):
        data = copy.deepcopy(base)
        for _ in range(rng.integers(1, 4)):
            try:
                mutate_robot_dict(rng, data)
            except (KeyError, IndexError, TypeError):
                break
        try:
            r = robot_from_dict(data, source='fuzz.yaml')
        except RobotModelError as exc:
            assert str(exc).startswith('fuzz.yaml: ')
            outcomes['rejected'] += 1
        else:
            outcomes['ok'] += 1
            assert np.isfinite(r.params).all()
            assert all(j.lower <= j.upper for j in r.joints)
    assert outcomes['rejected'] > 1000 and outcomes['ok'] > 10, outcomes


def test_a_pickled_robot_stays_immutable():
    import pickle
    r = pickle.loads(pickle.dumps(load_robot('ur5e')))
    for a in (r.params, r.kernel_pack, r.lower, r.upper, r.is_prismatic, r.T_n_tool):
        assert not a.flags.writeable
    np.testing.assert_array_equal(r.kernel_pack, load_robot('ur5e').kernel_pack)
