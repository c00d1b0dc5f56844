"""The two writers of the streamed outputs: same bytes on the wire, values from the core."""

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.outputs import output_layout, output_values
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import transform_from_position_quaternion

pytestmark = pytest.mark.ros

ROBOTS = [('ur5e', ''), ('iiwa14', 'left/'), ('panda', ''), ('stanford_arm', 'r2/'),
          ('puma560', ''), ('spong_planar_elbow', 'x/'), ('scara', '')]
STAMPS = ((0, 0), (1_700_000_000, 999_999_999), (-5, 7), (2 ** 31 - 1, 1))


def _T(p, o):
    return transform_from_position_quaternion([p.x, p.y, p.z], [o.x, o.y, o.z, o.w])


def _same_wire_message(msg, raw):
    """raw is msg on the wire: same length, and field by field equal once deserialized.

    Not byte for byte: Fast DDS's serializer leaves CDR alignment padding uninitialized, so
    two serializations of one message may differ there (seen after a frame_id string).
    """
    from rclpy.serialization import deserialize_message, serialize_message
    assert len(serialize_message(msg)) == len(raw)
    assert deserialize_message(raw, type(msg)) == msg


@pytest.mark.parametrize('name,prefix', ROBOTS)
def test_bytes_writer_equals_the_serialized_messages(name, prefix):
    from dh_kinematics.ros.writers import BytesWriter, MessageWriter
    r = load_robot(name)
    layout = output_layout(r, prefix)
    messages, raw = MessageWriter(layout), BytesWriter(layout)
    rng = np.random.default_rng(11)
    for k in range(30):
        q = rng.uniform(np.maximum(r.lower, -4), np.minimum(r.upper, 4))
        stamp = STAMPS[k % len(STAMPS)]
        tf_v, pose_v, twist = output_values(layout, q, rng.uniform(-2, 2, r.n))
        for m, b in zip(messages.write(tf_v, pose_v, stamp), raw.write(tf_v, pose_v, stamp)):
            _same_wire_message(m, b)
        _same_wire_message(messages.twist(twist, stamp), raw.twist(twist, stamp))
        # a partial joint state: only the /tf rows of the known joints
        known = rng.random(r.n) < 0.5
        rows = tuple(np.flatnonzero(known[layout.tf_joint]).tolist())
        m_tf, m_poses, _ = messages.write(tf_v, None, stamp, rows)
        b_tf, b_poses, _ = raw.write(tf_v, None, stamp, rows)
        assert m_poses is None and b_poses is None
        _same_wire_message(m_tf, b_tf)


@pytest.mark.parametrize('name,prefix', ROBOTS)
def test_output_values_are_the_core_fk(name, prefix):
    """/tf rows are A_i (eq. 3.10) and A_i F_i^-1; pose rows T_i^0 (eq. 3.3), by the core."""
    from dh_kinematics.ros.writers import MessageWriter
    r = load_robot(name)
    layout = output_layout(r, prefix)
    q = np.random.default_rng(3).uniform(np.maximum(r.lower, -3), np.minimum(r.upper, 3))
    tf, poses, ee = MessageWriter(layout).write(*output_values(layout, q), (7, 9))
    A, T_all = kin.link_transforms(r, q), kin.forward_kinematics(r, q)
    assert [(t.header.frame_id, t.child_frame_id) for t in tf.transforms] == list(layout.tf)
    per = 1 if r.modified else 2
    for i in range(r.n):
        t = tf.transforms[per * i]
        assert (t.header.frame_id, t.child_frame_id) == (prefix + r.frame_names[i],
                                                         prefix + r.frame_names[i + 1])
        np.testing.assert_allclose(_T(t.transform.translation, t.transform.rotation), A[i],
                                   atol=1e-12)
        if per == 2:
            # the URDF link of joint i: Rot_z,theta Trans_z,d (eq. 3.10's first factors),
            # written here from the DH row, not from the core's F_i
            j = r.joints[i]
            th, d = (j.theta, j.d + q[i]) if j.is_prismatic else (j.theta + q[i], j.d)
            M = np.eye(4)
            M[:2, :2] = [[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]
            M[2, 3] = d
            t = tf.transforms[2 * i + 1]
            assert t.child_frame_id == prefix + r.joints[i].frame + '_joint'
            np.testing.assert_allclose(_T(t.transform.translation, t.transform.rotation), M,
                                       atol=1e-12)
    assert poses.header.frame_id == ee.header.frame_id == prefix + r.base_frame
    assert len(poses.poses) == len(T_all) - 1
    for pose, T in zip(poses.poses, T_all[1:]):
        np.testing.assert_allclose(_T(pose.position, pose.orientation), T, atol=1e-12)
    np.testing.assert_allclose(_T(ee.pose.position, ee.pose.orientation), T_all[-1],
                               atol=1e-12)
    for msg in [poses.poses[-1].orientation, tf.transforms[0].transform.rotation]:
        assert msg.w >= 0                                   # REP 103 canonical sign


def test_a_layout_the_bytes_writer_cannot_patch_falls_back_to_messages_logged(monkeypatch):
    from dh_kinematics.ros import writers
    monkeypatch.setattr(writers, 'serialize_message', lambda msg: b'\x01\x01\x00\x00')
    warnings = []
    w = writers.make_writer(output_layout(load_robot('ur5e')), warnings.append)
    assert isinstance(w, writers.MessageWriter)
    assert len(warnings) == 1 and 'pre-serialized outputs unavailable for ur5e' in warnings[0]
    assert "encapsulation b'\\x01\\x01\\x00\\x00' is not CDR_LE" in warnings[0]
