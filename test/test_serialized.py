"""Pre-serialized outputs: the patched bytes deserialize to the messages the core's FK gives."""

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.transforms import transform_from_position_quaternion

pytestmark = pytest.mark.ros


def _T(pose_like):
    p, o = pose_like
    return transform_from_position_quaternion([p.x, p.y, p.z], [o.x, o.y, o.z, o.w])


@pytest.mark.parametrize('robot,prefix', [('ur5e', ''), ('iiwa14', 'left/'), ('panda', ''),
                                          ('stanford_arm', 'r2/')])
def test_templates_reproduce_the_message_path(robot, prefix):
    from geometry_msgs.msg import PoseArray, PoseStamped
    from rclpy.serialization import deserialize_message
    from tf2_msgs.msg import TFMessage

    from dh_kinematics.ros.node import build_state
    state = build_state(robot, prefix, '', [])
    r = state.robot
    assert state.raw is not None
    rng = np.random.default_rng(5)
    for stamp in ((0, 0), (1_700_000_000, 999_999_999), (-5, 7), (2 ** 31 - 1, 1)):
        q = rng.uniform(r.lower, r.upper)
        raw_tf, raw_poses, raw_ee = state.raw.serialize(q, stamp)
        tf = deserialize_message(raw_tf, TFMessage)
        A = kin.link_transforms(r, q)
        expected = [m for per_joint in state.tf_out for m in per_joint]
        assert [(t.header.frame_id, t.child_frame_id) for t in tf.transforms] == \
            [(m.header.frame_id, m.child_frame_id) for m in expected]
        for t in tf.transforms:
            assert (t.header.stamp.sec, t.header.stamp.nanosec) == stamp
        # every joint's A_i (frame i-1 -> frame i) from the core, and (standard DH) the URDF
        # link of joint i, whose pose in frame i is (Trans_x,a Rot_x,alpha)^-1 (eq. 3.10)
        per = 2 if state.motion_names else 1
        for i, j in enumerate(r.joints):
            t = tf.transforms[per * i].transform
            np.testing.assert_allclose(_T((t.translation, t.rotation)), A[i], atol=1e-12)
            if per == 2:
                t = tf.transforms[2 * i + 1].transform
                ca, sa = np.cos(j.alpha), np.sin(j.alpha)
                F = np.array([[1, 0, 0, j.a], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
                np.testing.assert_allclose(_T((t.translation, t.rotation)) @ F, A[i],
                                           atol=1e-12)
        T_all = kin.forward_kinematics(r, q)
        poses = deserialize_message(raw_poses, PoseArray)
        assert poses.header.frame_id == prefix + r.base_frame
        assert (poses.header.stamp.sec, poses.header.stamp.nanosec) == stamp
        assert len(poses.poses) == len(T_all) - 1
        for pose, T in zip(poses.poses, T_all[1:]):
            np.testing.assert_allclose(_T((pose.position, pose.orientation)), T, atol=1e-12)
        ee = deserialize_message(raw_ee, PoseStamped)
        assert ee.header.frame_id == prefix + r.base_frame
        np.testing.assert_allclose(_T((ee.pose.position, ee.pose.orientation)), T_all[-1],
                                   atol=1e-12)
