"""The parameter table: declared once, read into a frozen Config, changes checked."""

import dataclasses

import pytest

pytestmark = pytest.mark.ros


def test_the_table_matches_the_config_and_the_readme():
    import os
    from dh_kinematics.ros import params
    names = [p.name for p in params.PARAMETERS]
    assert names == [f.name for f in dataclasses.fields(params.Config)]
    readme = open(os.path.join(os.path.dirname(__file__), '..', 'README.md')).read()
    for p in params.PARAMETERS:
        assert f'| `{p.name}` |' in readme, f'{p.name} is not in the README parameter table'
        d = p.descriptor()
        assert d.description and d.read_only == (p.name in ('stream_priority',
                                                            'robot_description_from_topic'))


def test_updated_applies_rclpy_parameters_and_checks_them():
    from rclpy.parameter import Parameter
    from dh_kinematics.ros import params
    c = params.defaults()
    c2 = params.updated(c, [Parameter('publish_tf', value=False),
                            Parameter('joint_name_remap', value=['a:b'])])
    assert (c2.publish_tf, c2.joint_name_remap, c.publish_tf) == (False, ('a:b',), True)
    assert params.changed(c, c2, params.FIXED_FRAME_FIELDS)
    assert not params.changed(c, c2, ('publish_frequency',))
    assert params.changed(None, c, ('publish_frequency',))
    with pytest.raises(ValueError, match='default_ik_timeout 20 s exceeds max_ik_timeout 10 s'):
        params.updated(c, [Parameter('default_ik_timeout', value=20.0)])
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.publish_tf = False
