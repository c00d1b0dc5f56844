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


#: Jazzy's type hashes (moveit_msgs 2.6.0, object_recognition_msgs 2.0.0).
MOVEIT_HASHES = {
    'moveit_msgs/srv/GetPositionIK':
        'RIHS01_054ed6f6f71a09b01b5246c5d80beb4dacc6f444f58df039849c76292933e9e3',
    'moveit_msgs/srv/GetPositionFK':
        'RIHS01_2f16ec361a135d84b85a29385abeb9eeb025e39c09038bd6b2826645edc7edad',
    'moveit_msgs/srv/GetCartesianPath':
        'RIHS01_b19f501df5d378141d918199894c3ad24533e76021a880b15dc5d62fec8d7b1a',
    'moveit_msgs/msg/RobotTrajectory':
        'RIHS01_af1dc87fb94d13e5f233e9c210d2662fa06143a8b3c6aec47c57ad45074fcce8',
    'moveit_msgs/msg/PositionIKRequest':
        'RIHS01_200709be614f71f4d11d0bdd672785db28d27f7a10b516d9b961706a0c7f6d7d',
    'moveit_msgs/msg/RobotState':
        'RIHS01_7c516dc15713e545cb2836c5ca745fbdcfcc10de4855a41c83e6b4bf1afc3f83',
    'moveit_msgs/msg/MoveItErrorCodes':
        'RIHS01_dcda8a9950cf6dd6ac221c2c0d2509f52f136afa0403dd19beacdf07e83e4a07',
    'object_recognition_msgs/msg/ObjectType':
        'RIHS01_5eb3ee3976403366d7c50d7dbee8bec96b3bced1e752674a7194a35841632134',
}


@pytest.mark.parametrize('name', sorted(MOVEIT_HASHES))
def test_moveit_interface_type_hashes_are_jazzys(name, ros_node):
    """The stand-in (or real) moveit_msgs / object_recognition_msgs types hash as Jazzy's.

    Messages: the hash on the wire (a publisher's endpoint info); services: the hash rosidl
    wrote into the installed interface description.
    """
    import importlib
    import json
    import os
    from ament_index_python.packages import get_package_share_directory
    pkg, kind, type_name = name.split('/')
    if kind == 'msg':
        msg = getattr(importlib.import_module(f'{pkg}.msg'), type_name)
        topic = f'smoke/hash_{type_name}'
        pub = ros_node.create_publisher(msg, topic, 1)
        assert str(ros_node.get_publishers_info_by_topic(topic)[0].topic_type_hash) == \
            MOVEIT_HASHES[name]
        ros_node.destroy_publisher(pub)
    with open(os.path.join(get_package_share_directory(pkg), kind, type_name + '.json')) as f:
        hashes = {h['type_name']: h['hash_string'] for h in json.load(f)['type_hashes']}
    assert hashes[name] == MOVEIT_HASHES[name]


def test_dh_kinematics_is_on_the_path_of_the_sourced_workspace():
    """After sourcing install/setup.bash, ``dh-kinematics`` is a command (no ros2 run)."""
    import shutil
    import subprocess
    from ament_index_python.packages import get_package_prefix
    exe = shutil.which('dh-kinematics')
    assert exe is not None, 'dh-kinematics is not on PATH'
    assert exe.startswith(get_package_prefix('dh_kinematics')), exe
    r = subprocess.run([exe, 'check', 'ur5e'], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and 'analytic IK: three_parallel' in r.stdout, r.stderr
