"""Smoke test of the ROS set-up: real rclpy, two processes, topics and a service."""

import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.ros

HERE = os.path.dirname(os.path.abspath(__file__))


@pytest.fixture
def peer():
    p = subprocess.Popen([sys.executable, os.path.join(HERE, 'ros_smoke_peer.py')],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == 'ready', p.stderr.read()
    yield p
    p.send_signal(signal.SIGINT)
    assert p.wait(timeout=10) == 0, p.stderr.read()


def test_topics_and_service_across_processes(peer, ros_node):
    import rclpy
    from dh_kinematics_interfaces.msg import KinematicsErrorCode
    from dh_kinematics_interfaces.srv import ComputeFK
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage

    got = {}
    ros_node.create_subscription(JointState, 'smoke/joint_states',
                                 lambda m: got.setdefault('js', m), 10)
    ros_node.create_subscription(TFMessage, 'smoke/tf', lambda m: got.setdefault('tf', m), 10)
    client = ros_node.create_client(ComputeFK, 'smoke/compute_fk')
    assert client.wait_for_service(timeout_sec=10.0)
    req = ComputeFK.Request(fk_link_names=['a', 'b', 'c'])
    req.header.frame_id = 'world'
    future = client.call_async(req)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not (future.done() and 'js' in got and 'tf' in got):
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert list(got['js'].name) == ['j1', 'j2']
    assert list(got['js'].position) == [0.25, -0.5]
    t = got['tf'].transforms[0]
    assert (t.header.frame_id, t.child_frame_id, t.transform.translation.x) == \
        ('base_link', 'link1', 1.5)
    res = future.result()
    assert res.error_code.val == KinematicsErrorCode.SUCCESS
    assert list(res.fk_link_names) == ['a', 'b', 'c']
    assert [p.pose.position.x for p in res.pose_stamped] == [0.0, 1.0, 2.0]
    assert res.pose_stamped[0].header.frame_id == 'world'


def test_tf_message_type_hash_is_jazzys(ros_node):
    """The stand-in (or real) tf2_msgs/TFMessage has the real Jazzy type hash on the wire."""
    from tf2_msgs.msg import TFMessage
    pub = ros_node.create_publisher(TFMessage, 'smoke/tf_hash', 1)
    info = ros_node.get_publishers_info_by_topic('smoke/tf_hash')
    assert str(info[0].topic_type_hash) == \
        'RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087'
    ros_node.destroy_publisher(pub)
