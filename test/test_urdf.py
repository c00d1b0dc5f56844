"""URDF export, parsed by an independent library (yourdfpy), gives our FK for every frame."""

import io

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.robot_yaml import load_robot, shipped_robots
from dh_kinematics.urdf import robot_to_urdf

yourdfpy = pytest.importorskip('yourdfpy', reason='yourdfpy is a test dependency')


@pytest.mark.parametrize('name', shipped_robots())
def test_urdf_fk_matches_ours(name):
    r = load_robot(name)
    urdf = yourdfpy.URDF.load(io.StringIO(robot_to_urdf(r)), build_scene_graph=True,
                              load_meshes=False)
    assert set(r.frame_names) <= set(urdf.link_map)
    assert [j for j in urdf.actuated_joint_names] == list(r.joint_names)
    for jn, j in zip(r.joint_names, r.joints):
        lim = urdf.joint_map[jn].limit
        assert (lim.lower, lim.upper) == (j.lower, j.upper)
    rng = np.random.default_rng(8)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    for q in rng.uniform(lo, hi, size=(100, r.n)):
        urdf.update_cfg(q)
        T = kin.forward_kinematics(r, q)
        for k, frame in enumerate(r.frame_names):
            T_urdf = urdf.get_transform(frame, r.base_frame)
            assert np.abs(T_urdf - T[k]).max() < 1e-12, (frame, q)
    if r.T_world_base is not None:
        np.testing.assert_allclose(urdf.get_transform(r.base_frame, r.world_frame),
                                   r.T_world_base, atol=1e-15)
