"""xacro robots (issue 28): expanded as the ``xacro`` command expands them, errors in one line."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from dh_kinematics import cli
from dh_kinematics.description import load_description
from dh_kinematics.xacro_expand import expand_xacro, parse_xacro_args, XacroError

pytest.importorskip('xacro')
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data')
TWO_ARM = os.path.join(DATA, 'two_arm.urdf.xacro')


def _xacro_command(path, *args):
    exe = shutil.which('xacro') or os.path.join(os.path.dirname(sys.executable), 'xacro')
    return subprocess.run([exe, path, *args], capture_output=True, text=True, check=True).stdout


def test_macros_properties_and_arguments_expand_as_the_xacro_command_does():
    for args in (['reach:=0.9'], ['reach:=1.2', 'upper:=0.5', 'with_gripper:=false']):
        assert expand_xacro(TWO_ARM, args) == _xacro_command(TWO_ARM, *args)


def test_the_expanded_robot_has_the_arguments_values():
    d = load_description(TWO_ARM, tip_link='left_tool', xacro_args=['reach:=1.2',
                                                                    'upper:=0.5'])
    from dh_kinematics.kinematics import end_pose
    # the left arm straight out: base -> shoulder (0, 0.3, 0.1) turned 0.15 rad, then 1.2 m
    T = d.robot.T_world_base @ end_pose(d.robot, np.zeros(2))
    np.testing.assert_allclose(T[:3, 3], [1.2 * np.cos(0.15), 0.3 + 1.2 * np.sin(0.15), 0.1],
                               atol=1e-12)
    assert d.tree.mimic == {'finger_b_joint': (d.tree.variables.index('finger_a_joint'),
                                               -1.0, 0.0)}
    without = load_description(TWO_ARM, xacro_args=['reach:=1', 'with_gripper:=false'])
    assert 'finger_a_joint' not in without.tree.variables


def test_a_missing_argument_and_a_bad_argument_are_one_line_errors():
    with pytest.raises(XacroError) as e:
        expand_xacro(TWO_ARM)
    assert str(e.value) == (f"{TWO_ARM}: xacro: $(arg reach): argument 'reach' not given "
                            '(pass reach:=value)')
    with pytest.raises(XacroError, match="xacro argument 'reach=1' is not 'name:=value'"):
        parse_xacro_args(['reach=1'])
    with pytest.raises(XacroError, match='cannot|No such file'):
        expand_xacro(os.path.join(DATA, 'missing.urdf.xacro'))


def test_every_cli_command_takes_a_xacro_robot_and_its_arguments(capsys, tmp_path):
    assert cli.main(['fk', TWO_ARM, '--tip-link', 'left_tool', '--xacro-arg', 'reach:=0.9',
                     '--q', '0', '0', '--json']) == 0
    assert '"two_arm"' in capsys.readouterr().out
    out = tmp_path / 'left.yaml'
    assert cli.main(['from-urdf', TWO_ARM, '--xacro-arg', 'reach:=0.9', '--tip', 'left_tool',
                     '-o', str(out)]) == 0
    assert out.exists()
    assert cli.main(['check', TWO_ARM, '--xacro-arg', 'reach:=0.9']) == 0
    text = capsys.readouterr().out
    assert 'tip_link (--tip-link), one of finger_a, finger_b, right_tool' in text, text
    assert cli.main(['fk', TWO_ARM, '--q', '0', '0']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "argument 'reach' not given" in err[0], err


@pytest.mark.ros
def test_find_resolves_through_the_ament_index_and_an_unknown_package_is_named(tmp_path):
    from ament_index_python.packages import get_package_share_directory
    share = get_package_share_directory('dh_kinematics')
    text = open(TWO_ARM).read().replace(
        '<link name="base"/>', '<link name="base"><visual><geometry><mesh filename='
        '"$(find dh_kinematics)/meshes/base.stl"/></geometry></visual></link>')
    good = tmp_path / 'found.urdf.xacro'
    good.write_text(text)
    urdf = expand_xacro(str(good), ['reach:=1'])
    assert f'{share}/meshes/base.stl' in urdf and urdf == _xacro_command(str(good), 'reach:=1')
    bad = tmp_path / 'unknown.urdf.xacro'
    bad.write_text(text.replace('$(find dh_kinematics)', '$(find no_such_pkg)'))
    with pytest.raises(XacroError) as e:
        expand_xacro(str(bad), ['reach:=1'])
    assert str(e.value) == (f"{bad}: xacro: $(find no_such_pkg): no package 'no_such_pkg' in "
                            'the ament index (AMENT_PREFIX_PATH)')
