"""The bag command against the live node (issue 17): the same joint states, the same outputs.

The recorded messages of test_bag's scenario (partial ones from two publishers, rejected ones,
a joint the robot does not have) are published to a running node as the very bytes in the
bag; /tf, poses, end_effector_pose and end_effector_twist (most states carry velocities) are
received raw. The offline conversion of the same
bag must give identical messages (values to the bit, frames and stamps) for every joint
state.
"""

import struct

import pytest

from dh_kinematics.bag import convert_bag
from dh_kinematics.robot_yaml import load_robot
from ros_helpers import spin_until, start_node, stop

pytestmark = pytest.mark.ros

pytest.importorskip('rosbags')
from test_bag import read_bag, scenario, TS, write_bag  # noqa: E402, I100

NS = '/bagcmp'
TOPICS = ('/tf', f'{NS}/dh_kinematics/poses', f'{NS}/dh_kinematics/end_effector_pose',
          f'{NS}/dh_kinematics/end_effector_twist')
TYPES = ('tf2_msgs/msg/TFMessage', 'geometry_msgs/msg/PoseArray', 'geometry_msgs/msg/PoseStamped',
         'geometry_msgs/msg/TwistStamped')


def _comparable(m):
    """A joint state the node and a file treat alike (not corrupt, not zero-stamped: the node
    stamps that one with its own clock, the bag command with the recording time).
    """
    _, _, _, raw = m
    return m[1] == '/joint_states' and b'garbage' not in raw and \
        struct.unpack_from('<iI', raw, 4) != (0, 0)


def test_the_node_and_the_bag_command_publish_the_same_outputs(rclpy_session, tmp_path):
    import rclpy
    from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    robot = load_robot('ur5e')
    msgs, _ = scenario(robot, n=150, seed=11)
    msgs = [m for m in msgs if _comparable(m)]
    s = convert_bag(write_bag(tmp_path / 'in', 'mcap', msgs), tmp_path / 'out', robot,
                    node_name=NS + '/dh_kinematics')
    offline = read_bag(tmp_path / 'out')
    assert s.partial == 1 and sum(s.rejected.values()) == 4

    p = start_node('-r', f'__ns:={NS}', '-p', 'robot_config:=ur5e')
    node = rclpy.create_node('bag_compare_client')
    try:
        got = {t: [] for t in TOPICS}
        for topic, msgtype in zip(TOPICS, (TFMessage, PoseArray, PoseStamped, TwistStamped)):
            node.create_subscription(msgtype, topic, got[topic].append, 1000, raw=True)
        pub = node.create_publisher(JointState, f'{NS}/joint_states', QoSProfile(
            depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT))
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, 20), 'no node'
        assert spin_until(node, lambda: all(node.count_publishers(t) for t in TOPICS), 20)
        # the first message until the node's answer arrives (discovery can drop the first
        # best-effort samples); its repeats merge to the same state, the same bytes
        first = msgs[0][3]
        for _ in range(200):
            pub.publish(first)
            if spin_until(node, lambda: got['/tf'], 0.05):
                break
        spin_until(node, lambda: False, 0.2)
        assert got['/tf'] and len(set(map(bytes, got['/tf']))) == 1
        del got['/tf'][1:]
        for _, _, _, raw in msgs[1:]:         # the recorded bytes themselves, 5 ms apart
            pub.publish(raw)
            spin_until(node, lambda: False, 0.005)
        want = {t: [bytes(raw) for _, _, raw in offline[t]] for t in TOPICS}
        spin_until(node, lambda: all(len(got[t]) >= len(want[t]) for t in TOPICS), 10)
    finally:
        node.destroy_node()
        code, _, err = stop(p)
    assert code == 0 and 'Traceback' not in err, err
    for t, msgtype in zip(TOPICS, TYPES):
        assert len(want[t]) > 100
        # the same values to the bit, frames and stamps (CDR padding bytes are the
        # serializer's own: rclpy leaves them as it finds them, rosbags writes zeros)
        assert [_fields(TS.deserialize_cdr(bytes(r), msgtype)) for r in got[t]] == \
            [_fields(TS.deserialize_cdr(r, msgtype)) for r in want[t]], t


def _fields(msg):
    """Every leaf of a decoded message, in order (floats as their bits)."""
    if isinstance(msg, float):
        return struct.pack('<d', msg)
    if isinstance(msg, (int, str)):
        return msg
    if isinstance(msg, (list, tuple)):
        return tuple(_fields(m) for m in msg)
    return tuple((k, _fields(v)) for k, v in vars(msg).items() if k != '__msgtype__')
