"""The node as users run it: a real process, real topics and services, checked against the core."""

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.ik.route import structure
from dh_kinematics.robot_yaml import load_robot
from dh_kinematics.transforms import transform_from_position_quaternion
from helpers import twist_by_differences
from ros_helpers import call, numeric_panda, spin_until, start_node, stop

pytestmark = pytest.mark.ros

ROBOT = load_robot('ur5e')
HERE = os.path.dirname(os.path.abspath(__file__))


@pytest.fixture(scope='module')
def node_proc():
    p = start_node('-p', 'robot_config:=ur5e')
    yield p
    code, out, err = stop(p)
    assert code == 0, err
    assert 'Traceback' not in err, err


class Client:
    """A test-side node with subscriptions to everything the node publishes."""

    def __init__(self, ns='/dh_kinematics'):
        import rclpy
        from dh_kinematics_interfaces.srv import ComputeFK, SolveIK
        from geometry_msgs.msg import PoseArray, PoseStamped, TwistStamped
        from rclpy.qos import DurabilityPolicy, QoSProfile
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from tf2_msgs.msg import TFMessage
        self.node = rclpy.create_node('node_test_client')
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.msgs = {k: [] for k in ('tf', 'static', 'poses', 'ee', 'twist', 'description')}
        sub = self.node.create_subscription
        sub(TFMessage, '/tf', self.msgs['tf'].append, 100)
        sub(TFMessage, '/tf_static', self.msgs['static'].append, latched)
        sub(PoseArray, f'{ns}/poses', self.msgs['poses'].append, 10)
        sub(PoseStamped, f'{ns}/end_effector_pose', self.msgs['ee'].append, 10)
        sub(TwistStamped, f'{ns}/end_effector_twist', self.msgs['twist'].append, 100)
        sub(String, 'robot_description', self.msgs['description'].append, latched)
        self.pub = self.node.create_publisher(JointState, 'joint_states', 10)
        self.ik = self.node.create_client(SolveIK, f'{ns}/solve_ik')
        self.fk = self.node.create_client(ComputeFK, f'{ns}/compute_fk')
        self.JointState = JointState

    def clear(self):
        for v in self.msgs.values():
            v.clear()

    def send(self, names, positions, stamp=(5, 250), velocities=()):
        js = self.JointState(name=list(names), position=[float(p) for p in positions],
                             velocity=[float(v) for v in velocities])
        js.header.stamp.sec, js.header.stamp.nanosec = stamp
        self.pub.publish(js)

    def spin_until(self, pred, timeout=10.0):
        return spin_until(self.node, pred, timeout)


@pytest.fixture(scope='module')
def client(node_proc, rclpy_session):
    c = Client()
    assert c.ik.wait_for_service(timeout_sec=20), 'node did not come up'
    assert c.spin_until(lambda: c.pub.get_subscription_count() > 0)
    yield c
    c.node.destroy_node()


def _matrix(pose):
    p, o = pose.position, pose.orientation
    return transform_from_position_quaternion([p.x, p.y, p.z], [o.x, o.y, o.z, o.w])


def _tf_matrix(t):
    tr, r = t.transform.translation, t.transform.rotation
    return transform_from_position_quaternion([tr.x, tr.y, tr.z], [r.x, r.y, r.z, r.w])


STAMP = [100]


def _next_stamp():
    STAMP[0] += 1
    return (STAMP[0], 250)


def _send_and_wait(client, q, names=None):
    client.clear()
    stamp = _next_stamp()
    client.send(names or ROBOT.joint_names, q, stamp)
    ok = client.spin_until(lambda: any(m.header.stamp.sec == stamp[0] for m in
                                       client.msgs['poses']))
    return ok, stamp


def test_joint_state_in_tf_and_poses_out_equal_the_core(client):
    q = np.array([0.3, -1.1, 1.4, -0.2, 0.9, -2.5])
    ok, stamp = _send_and_wait(client, q)
    assert ok, 'no PoseArray received'
    T = kin.forward_kinematics(ROBOT, q)
    poses = [m for m in client.msgs['poses'] if m.header.stamp.sec == stamp[0]][0]
    assert poses.header.frame_id == 'base_link'
    assert poses.header.stamp.nanosec == 250                 # the message's stamp is kept
    assert len(poses.poses) == ROBOT.n + 1                   # frames 1..n, then the tool
    for i, pose in enumerate(poses.poses, start=1):
        assert np.abs(_matrix(pose) - T[i]).max() < 1e-12
    assert client.spin_until(lambda: any(m.header.stamp.sec == stamp[0]
                                         for m in client.msgs['ee']))
    ee = [m for m in client.msgs['ee'] if m.header.stamp.sec == stamp[0]][0]
    assert np.abs(_matrix(ee.pose) - T[-1]).max() < 1e-12
    tf = [m for m in client.msgs['tf'] if m.transforms[0].header.stamp.sec == stamp[0]][0]
    by_child = {t.child_frame_id: t for t in tf.transforms}
    A = kin.link_transforms(ROBOT, q)
    for i in range(ROBOT.n):
        t = by_child[ROBOT.frame_names[i + 1]]
        assert t.header.frame_id == ROBOT.frame_names[i]
        assert np.abs(_tf_matrix(t) - A[i]).max() < 1e-12
    o = poses.poses[0].orientation   # REP 103: x, y, z, w; canonical w >= 0
    assert o.w >= 0 and abs(math.sqrt(o.x ** 2 + o.y ** 2 + o.z ** 2 + o.w ** 2) - 1) < 1e-12


def test_static_frames_and_robot_description(client):
    assert client.spin_until(lambda: client.msgs['static'] and client.msgs['description'])
    static = client.msgs['static'][-1].transforms
    assert [(t.header.frame_id, t.child_frame_id) for t in static] == [('wrist_3_link', 'tool0')]
    urdf = client.msgs['description'][-1].data
    assert urdf.startswith('<?xml') and '<robot name="ur5e">' in urdf
    assert all(f'<link name="{f}">' in urdf for f in ROBOT.frame_names)


def test_end_effector_twist_against_finite_differences_of_fk(client):
    """A recorded trajectory q(t) = q0 + a sin(w t) with its velocities: each published twist
    is the central difference of the tool's FK along it (linear: of the position; angular:
    R_dot R^T = [w]), in the base frame; a state without velocities publishes no twist.
    """
    q0 = np.array([0.3, -1.1, 1.4, -0.2, 0.9, -2.5])
    a = np.array([0.4, 0.3, -0.5, 0.6, 0.2, -0.7])
    w = 2.0

    def q_of(t):
        return q0 + a * np.sin(w * t)
    client.clear()
    times = np.linspace(0.0, 1.5, 12)
    stamps = []
    for t in times:
        stamp = _next_stamp()
        stamps.append(stamp)
        client.send(ROBOT.joint_names, q_of(t), stamp, a * w * np.cos(w * t))
        client.spin_until(lambda: any(m.header.stamp.sec == stamp[0]
                                      for m in client.msgs['twist']), 5.0)
    got = {m.header.stamp.sec: m for m in client.msgs['twist']}
    assert len(got) >= 10                         # a burst may merge a few
    for t, stamp in zip(times, stamps):
        m = got.get(stamp[0])
        if m is None:
            continue
        assert m.header.frame_id == 'base_link'
        tw = m.twist
        # d/dt FK(q(t)) along the trajectory is the difference along q_dot (the chain rule)
        np.testing.assert_allclose([tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x,
                                    tw.angular.y, tw.angular.z],
                                   twist_by_differences(ROBOT, q_of(t), a * w * np.cos(w * t)),
                                   atol=1e-7)
    ok, stamp = _send_and_wait(client, q0)                  # no velocities
    assert ok and client.spin_until(lambda: any(m.header.stamp.sec == stamp[0]
                                                for m in client.msgs['ee']))
    client.spin_until(lambda: False, 0.3)
    assert not any(m.header.stamp.sec == stamp[0] for m in client.msgs['twist'])


def test_partial_messages_are_merged(client):
    q = np.array([0.1, -0.9, 1.0, 0.4, -0.6, 0.2])
    client.send(ROBOT.joint_names[:3], q[:3], _next_stamp())
    ok, stamp = _send_and_wait(client, q[3:], names=ROBOT.joint_names[3:])
    assert ok
    pose = [m for m in client.msgs['poses'] if m.header.stamp.sec == stamp[0]][0].poses[-1]
    assert np.abs(_matrix(pose) - kin.end_pose(ROBOT, q)).max() < 1e-12


@pytest.mark.parametrize('names,positions', [
    (['shoulder_pan_joint', 'shoulder_pan_joint'], [0.0, 1.0]),     # duplicate names
    (list(ROBOT.joint_names), [0.0] * 5),                          # lengths differ
    (list(ROBOT.joint_names), [0.0, 0.0, float('nan'), 0, 0, 0]),  # NaN
    (list(ROBOT.joint_names), [0.0, float('inf'), 0, 0, 0, 0]),    # inf
    ([], []),                                                      # empty
    (['not_a_joint'], [1.0]),                                      # unknown only
])
def test_bad_joint_states_are_rejected_and_the_node_keeps_serving(client, names, positions):
    q = np.array([0.2, -0.7, 0.5, 0.3, 0.1, 0.0])
    assert _send_and_wait(client, q)[0]
    client.clear()
    bad_stamp = _next_stamp()
    client.send(names, positions, bad_stamp)
    client.spin_until(lambda: False, timeout=0.3)
    # nothing was published for the bad message
    assert not any(m.header.stamp.sec == bad_stamp[0] for m in client.msgs['poses'])
    # and the node still answers correctly
    q2 = q + 0.1
    ok, stamp = _send_and_wait(client, q2)
    assert ok
    pose = [m for m in client.msgs['poses'] if m.header.stamp.sec == stamp[0]][0].poses[-1]
    assert np.abs(_matrix(pose) - kin.end_pose(ROBOT, q2)).max() < 1e-12


def test_bytes_that_are_not_a_joint_state_are_logged_and_the_stream_goes_on(rclpy_session):
    """Truncated, a lying name count, another encapsulation, lengths that disagree, NaN: each
    a warning naming the fault (one a kind in 2 s), nothing published for it, the next good
    state streamed."""
    import rclpy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage
    p = start_node('-r', '__ns:=/bad_cdr', '-p', 'robot_config:=ur5e')
    node = rclpy.create_node('bad_cdr_client')
    tf = []
    node.create_subscription(TFMessage, '/tf', tf.append, 100)
    pub = node.create_publisher(JointState, '/bad_cdr/joint_states', 10)

    def state(sec, q, names=ROBOT.joint_names):
        js = JointState(name=list(names), position=[float(v) for v in q])
        js.header.stamp.sec = sec
        return js
    good = serialize_message(state(300, np.zeros(6)))
    assert good[20:24] == (6).to_bytes(4, 'little')       # the name count (empty frame_id)
    bad = [good[:len(good) // 2], serialize_message(state(300, np.zeros(5))),
           good[:20] + (10**6).to_bytes(4, 'little') + good[24:],
           serialize_message(state(300, [0, 0, float('nan'), 0, 0, 0])),
           b'\x00\x07' + good[2:]]
    q = np.array([0.3, -0.4, 0.5, -0.6, 0.7, -0.8])
    try:
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, 60)
        # a good state through first: the node's side of the match is up too (best effort
        # drops what is sent before it)
        assert spin_until(node, lambda: pub.publish(state(299, q)) or any(
            x.header.stamp.sec == 299 for m in tf for x in m.transforms), 20)
        for burst in (bad[0::3], bad[1::3], bad[2::3]):
            for b in burst:              # one of each kind (bytes, merge) a 2 s throttle
                pub.publish(b)
            spin_until(node, lambda: False, 2.2)
        assert not any(x.header.stamp.sec == 300 for m in tf for x in m.transforms)
        assert spin_until(node, lambda: pub.publish(state(301, q)) or any(
            x.header.stamp.sec == 301 for m in tf for x in m.transforms), 20)
        got = {x.child_frame_id: _tf_matrix(x) for m in tf for x in m.transforms
               if x.header.stamp.sec == 301}
        T = kin.forward_kinematics(ROBOT, q)
        assert np.abs(got[ROBOT.frame_names[3]] - np.linalg.inv(T[2]) @ T[3]).max() < 1e-12
        spin_until(node, lambda: False, 0.6)                  # the warnings are polled
    finally:
        node.destroy_node()
        code, _, err = stop(p)
    assert code == 0, err
    for text in ('truncated', 'name: 1000000 names past the end',
                 'encapsulation 0x00 0x07 is not plain CDR',
                 'name has 6 entries but position has 5', "'elbow_joint' is nan"):
        assert text in err, (text, err)
    assert '5 rejected' in err, err


def test_unknown_joint_names_are_ignored_beside_known_ones(client):
    q = np.array([0.5, -0.5, 0.5, -0.5, 0.5, -0.5])
    ok, stamp = _send_and_wait(client, list(q) + [0.7],
                               names=list(ROBOT.joint_names) + ['gripper_finger_joint'])
    assert ok


def test_stamp_going_backwards_is_rejected(client):
    q = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    ok, stamp = _send_and_wait(client, q)
    assert ok
    client.clear()
    client.send(ROBOT.joint_names, q + 0.2, (stamp[0], 100))     # 150 ns older
    client.spin_until(lambda: False, timeout=0.3)
    assert not client.msgs['poses']


def test_positions_outside_limits_are_published_as_received(client):
    q = np.array([0.0, 0.0, 3.5, 0.0, 0.0, 0.0])    # elbow limit is +-pi
    ok, stamp = _send_and_wait(client, q)
    assert ok
    pose = [m for m in client.msgs['poses'] if m.header.stamp.sec == stamp[0]][0].poses[-1]
    assert np.abs(_matrix(pose) - kin.end_pose(ROBOT, q)).max() < 1e-12


def test_zero_stamp_gets_the_node_clock(client):
    client.clear()
    client.send(ROBOT.joint_names, np.zeros(6), (0, 0))
    assert client.spin_until(lambda: client.msgs['poses'])
    now = time.time()
    s = client.msgs['poses'][-1].header.stamp
    assert abs(s.sec + s.nanosec * 1e-9 - now) < 10


def _fk_request(names=(), q=None, frame=''):
    from dh_kinematics_interfaces.srv import ComputeFK
    req = ComputeFK.Request()
    req.header.frame_id = frame
    req.fk_link_names = list(names)
    if q is not None:
        req.robot_state.name = list(ROBOT.joint_names)
        req.robot_state.position = [float(v) for v in q]
    return req


def test_compute_fk_round_trip(client):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    q = np.array([-0.4, -1.2, 0.8, 0.3, 1.1, 0.6])
    res = call(client.node, client.fk, _fk_request(q=q))
    assert res.error_code.val == E.SUCCESS, res.message
    T = kin.forward_kinematics(ROBOT, q)
    assert list(res.fk_link_names) == list(ROBOT.frame_names[1:])
    for i, p in enumerate(res.pose_stamped, start=1):
        assert p.header.frame_id == 'base_link'
        assert np.abs(_matrix(p.pose) - T[i]).max() < 1e-12
    # in another frame: the tool expressed in forearm_link
    res = call(client.node, client.fk, _fk_request(['tool0'], q, frame='forearm_link'))
    assert res.error_code.val == E.SUCCESS
    assert np.abs(_matrix(res.pose_stamped[0].pose) -
                  np.linalg.inv(T[3]) @ T[-1]).max() < 1e-12


@pytest.mark.parametrize('req_args,code,text', [
    (dict(names=['nope'], q=np.zeros(6)), 'INVALID_LINK_NAME', "unknown frame 'nope'"),
    (dict(q=np.zeros(6), frame='map'), 'FRAME_TRANSFORM_FAILURE', "unknown frame 'map'"),
])
def test_compute_fk_errors(client, req_args, code, text):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    res = call(client.node, client.fk, _fk_request(**req_args))
    assert res.error_code.val == getattr(E, code)
    assert text in res.message


def test_compute_fk_bad_robot_state(client):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    req = _fk_request()
    req.robot_state.name = ['shoulder_pan_joint', 'bogus']
    req.robot_state.position = [0.0, 1.0]
    res = call(client.node, client.fk, req)
    assert res.error_code.val == E.INVALID_ROBOT_STATE and "unknown joint 'bogus'" in res.message
    req.robot_state.name = list(ROBOT.joint_names)
    req.robot_state.position = [0.0] * 5
    res = call(client.node, client.fk, req)
    assert res.error_code.val == E.INVALID_ROBOT_STATE and 'position has 5' in res.message


def _ik_request(T=None, seed=None, **fields):
    from dh_kinematics_interfaces.srv import SolveIK
    req = SolveIK.Request()
    if T is not None:
        req.target.pose = _pose_msg(T)
    if seed is not None:
        req.seed.name = list(ROBOT.joint_names)
        req.seed.position = [float(v) for v in seed]
    for k, v in fields.items():
        setattr(req, k, v)
    return req


def test_solve_ik_round_trip(client):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    q = np.array([0.4, -1.0, 1.3, -0.8, 1.2, 0.5])
    T = kin.end_pose(ROBOT, q)
    req = _ik_request(T, seed=q + 0.2)
    req.timeout.nanosec = 500_000_000
    res = call(client.node, client.ik, req)
    assert res.error_code.val == E.SUCCESS, res.message
    q_sol = np.array(res.solution.position)
    assert list(res.solution.name) == list(ROBOT.joint_names)
    T_sol = kin.end_pose(ROBOT, q_sol)
    assert np.linalg.norm(T_sol[:3, 3] - T[:3, 3]) <= 1e-6
    assert res.position_error <= 1e-6 and res.orientation_error <= 1e-6


def test_solve_ik_unreachable_is_a_failure_within_the_timeout(client):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.5]          # the UR5e reaches about 1 m
    res = call(client.node, client.ik, _ik_request(T, seed=np.zeros(6)))
    assert res.error_code.val == E.NO_IK_SOLUTION
    assert res.position_error > 1.0
    # a closed form is no search: it answers (in microseconds) whatever the timeout; the
    # numerical TIMED_OUT is test_reliability's test_ik_stays_available_under_long_searches
    q = np.array([0.4, -1.0, 1.3, -0.8, 1.2, 0.5])
    req = _ik_request(kin.end_pose(ROBOT, q), seed=-q)
    req.timeout.nanosec = 100_000    # 0.1 ms
    res = call(client.node, client.ik, req)
    assert res.error_code.val == E.SUCCESS and res.solver == 'analytic:three_parallel', res.message


@pytest.mark.parametrize('mutate,text', [
    (lambda r: setattr(r.target.pose.orientation, 'w', 2.0), 'not a unit quaternion'),
    (lambda r: setattr(r.target.pose.position, 'x', float('nan')),
     'target.pose.position.x is nan'),
    (lambda r: setattr(r, 'position_tolerance', -1.0), 'position_tolerance must be >= 0'),
    (lambda r: setattr(r, 'orientation_tolerance', float('inf')), 'orientation_tolerance'),
    (lambda r: setattr(r, 'prefer', 7), 'prefer must be 0, 1 or 2'),
])
def test_solve_ik_malformed_requests(client, mutate, text):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    req = _ik_request(kin.end_pose(ROBOT, np.zeros(6)), seed=np.zeros(6))
    mutate(req)
    res = call(client.node, client.ik, req)
    assert res.error_code.val == E.INVALID_REQUEST, res.message
    assert text in res.message


def test_solve_ik_bad_seed_and_frame(client):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    req = _ik_request(kin.end_pose(ROBOT, np.zeros(6)))
    req.seed.name = list(ROBOT.joint_names[:5])
    req.seed.position = [0.0] * 5
    res = call(client.node, client.ik, req)
    assert res.error_code.val == E.INVALID_ROBOT_STATE, res.message
    req = _ik_request(kin.end_pose(ROBOT, np.zeros(6)), seed=np.zeros(6))
    req.target.header.frame_id = 'odom'
    res = call(client.node, client.ik, req)
    assert res.error_code.val == E.FRAME_TRANSFORM_FAILURE and "'odom'" in res.message


def _set_param(client, name, value):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    cli = client.node.create_client(SetParameters, '/dh_kinematics/set_parameters')
    req = SetParameters.Request()
    v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value) \
        if isinstance(value, float) else \
        ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    req.parameters = [Parameter(name=name, value=v)]
    res = call(client.node, cli, req)
    client.node.destroy_client(cli)
    return res.results[0]


def test_robot_change_at_run_time_validates_first(client, tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('robot: {name: x}\njoints: []\n')
    r = _set_param(client, 'robot_config', str(bad))
    assert not r.successful and 'bad.yaml' in r.reason
    # the old robot still serves
    q = np.array([0.2, -0.3, 0.4, -0.5, 0.6, -0.7])
    assert _send_and_wait(client, q)[0]
    # a good robot is taken, and its description republished
    client.clear()
    r = _set_param(client, 'robot_config', 'ur10e')
    assert r.successful, r.reason
    assert client.spin_until(lambda: client.msgs['description'] and
                             '<robot name="ur10e">' in client.msgs['description'][-1].data)
    ur10 = load_robot('ur10e')
    ok, stamp = _send_and_wait(client, q)
    assert ok
    pose = [m for m in client.msgs['poses'] if m.header.stamp.sec == stamp[0]][0].poses[-1]
    assert np.abs(_matrix(pose) - kin.end_pose(ur10, q)).max() < 1e-12
    assert _set_param(client, 'robot_config', 'ur5e').successful


def test_publish_frequency_caps_the_rate_and_publishes_the_latest(client):
    def stream(n, period):
        client.clear()
        first = STAMP[0] + 1
        t0 = time.monotonic()
        for k in range(n):
            q = np.full(6, 0.001 * k)
            client.send(ROBOT.joint_names, q, _next_stamp())
            client.spin_until(lambda: False, timeout=period)
        elapsed = time.monotonic() - t0
        client.spin_until(lambda: False, timeout=0.3)
        return q, [m for m in client.msgs['poses'] if m.header.stamp.sec >= first], elapsed
    assert _set_param(client, 'publish_frequency', 20.0).successful
    try:
        q, got, elapsed = stream(250, 0.004)
        # 20 Hz over the stream's duration (not one output per input), the last output
        # carrying the latest input
        expected = 20 * elapsed
        assert 0.6 * expected <= len(got) <= 1.3 * expected + 2, (len(got), elapsed)
        assert len(got) < 250 / 2
        assert np.abs(_matrix(got[-1].poses[-1]) - kin.end_pose(ROBOT, q)).max() < 1e-12
        assert got[-1].header.stamp.sec == STAMP[0]
    finally:
        assert _set_param(client, 'publish_frequency', 0.0).successful
    q, got, _ = stream(20, 0.02)              # back to one output per message
    assert len(got) == 20


def test_bad_robot_at_start_is_one_fatal_line_and_exit_1(tmp_path):
    bad = tmp_path / 'broken.yaml'
    bad.write_text('robot:\n  name: x\n  convention: craig\n  units: {length: m, angle: rad}\n'
                   'joints: [{name: j}]\n')
    p = start_node('-p', f'robot_config:={bad}')
    code, out, err = stop(p, timeout=20) if p.wait(timeout=20) is None else (p.returncode,) + \
        p.communicate()
    assert code == 1
    fatal = [ln for ln in err.splitlines() if 'FATAL' in ln]
    assert len(fatal) == 1 and "robot.convention: 'craig'" in fatal[0], err
    assert 'Traceback' not in err


def test_two_robots_side_by_side_under_namespaces(rclpy_session):
    import rclpy
    from geometry_msgs.msg import PoseArray
    from tf2_msgs.msg import TFMessage
    from sensor_msgs.msg import JointState
    procs = [start_node('-r', '__ns:=/left', '-p', 'frame_prefix:=left/', '-p',
                        'robot_config:=ur5e'),
             start_node('-r', '__ns:=/right', '-p', 'frame_prefix:=right/', '-p',
                        'robot_config:=panda')]
    node = rclpy.create_node('two_robot_client')
    try:
        got = {'left': [], 'right': [], 'tf': []}
        node.create_subscription(PoseArray, '/left/dh_kinematics/poses', got['left'].append, 10)
        node.create_subscription(PoseArray, '/right/dh_kinematics/poses', got['right'].append,
                                 10)
        node.create_subscription(TFMessage, '/tf', got['tf'].append, 100)
        pubs = {side: node.create_publisher(JointState, f'/{side}/joint_states', 10)
                for side in ('left', 'right')}
        assert spin_until(node, lambda: all(p.get_subscription_count() for p in pubs.values()),
                          20)
        panda = load_robot('panda')
        qs = {'left': np.full(6, 0.3), 'right': (panda.lower + panda.upper) / 2}
        robots = {'left': ROBOT, 'right': panda}

        def send():
            for side, pub in pubs.items():
                js = JointState(name=list(robots[side].joint_names),
                                position=[float(v) for v in qs[side]])
                js.header.stamp = node.get_clock().now().to_msg()
                pub.publish(js)
            children = {t.child_frame_id for m in got['tf'] for t in m.transforms}
            return bool(got['left'] and got['right']) and \
                {'left/wrist_3_link', 'right/panda_link7'} <= children
        assert spin_until(node, send, 20)
        for side in ('left', 'right'):
            msg = got[side][-1]
            assert msg.header.frame_id == f'{side}/{robots[side].base_frame}'
            assert np.abs(_matrix(msg.poses[-1]) -
                          kin.end_pose(robots[side], qs[side])).max() < 1e-12
    finally:
        node.destroy_node()
        for p in procs:
            code, _, err = stop(p)
            assert code == 0, err


def test_sigint_stops_cleanly(rclpy_session):
    import rclpy
    from dh_kinematics_interfaces.srv import SolveIK
    p = start_node('-r', '__ns:=/sigint')
    node = rclpy.create_node('sigint_client')
    try:
        client = node.create_client(SolveIK, '/sigint/dh_kinematics/solve_ik')
        assert client.wait_for_service(timeout_sec=20), 'node did not come up'
        # an answer, not just a discovered service: the node has finished starting and spins
        # (a SIGINT during its constructor ends it before it has anything to account for)
        q = (ROBOT.lower + ROBOT.upper) / 2
        res = call(node, client, _ik_request(kin.end_pose(ROBOT, q)), timeout=30)
        assert len(res.solution.position) == ROBOT.n
    finally:
        node.destroy_node()
    code, out, err = stop(p)
    assert code == 0, err
    assert 'Traceback' not in err and 'KeyboardInterrupt' not in err, err
    assert ('0 joint_states messages taken, 0 outputs published, 0 skipped for fresher ones, '
            '0 dropped before taken (0 '
            'reported lost by the middleware), 0 rejected; largest backlog 0 (history depth '
            '1000)') in err, err


class _FakeExecutor:
    """An executor whose spin raises like rclpy's when a callback failed (first ``fails``)."""

    def __init__(self, fails, then=None, dies=False):
        self.calls, self.fails, self.then, self.alive, self.dies = 0, fails, then, True, dies
        self.context = self

    def ok(self):
        return self.alive

    def spin(self):
        self.calls += 1
        if self.calls <= self.fails:
            self.alive = not self.dies
            raise RuntimeError(f'failed to send response #{self.calls}')
        if self.then is not None:
            raise self.then
        self.alive = False       # the context shuts down: spin returns


class _Log:
    def __init__(self):
        self.errors = []

    def error(self, msg, **kwargs):
        self.errors.append(msg)


def test_a_callback_exception_is_logged_and_spinning_goes_on():
    from rclpy.executors import ExternalShutdownException
    from dh_kinematics.ros.main import spin
    ex, log = _FakeExecutor(2), _Log()
    spin(ex, log)
    assert ex.calls == 3 and len(log.errors) == 2
    assert 'RuntimeError: failed to send response #2' in log.errors[1]
    with pytest.raises(ExternalShutdownException):
        spin(_FakeExecutor(1, then=ExternalShutdownException()), _Log())
    # raised while the context shuts down (SIGINT racing the wait): a quiet end
    ex, log = _FakeExecutor(1, dies=True), _Log()
    spin(ex, log)
    assert ex.calls == 1 and log.errors == []


def _may_use_sched_fifo():
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except OSError:
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


def test_stream_priority_puts_the_stream_and_receive_threads_under_sched_fifo(rclpy_session):
    import rclpy
    from dh_kinematics.ros.stream import RECEIVE_THREAD, THREAD_NAME, thread_names
    from dh_kinematics_interfaces.srv import SolveIK
    p = start_node('-r', '__ns:=/rt', '-p', 'stream_priority:=7')
    node = rclpy.create_node('rt_client')
    try:
        assert node.create_client(SolveIK, '/rt/dh_kinematics/solve_ik').wait_for_service(
            timeout_sec=20), 'node did not come up'
        time.sleep(0.5)
        threads = {}   # name -> [(rt_priority, policy)]
        for tid, name in thread_names(p.pid).items():
            with open(f'/proc/{p.pid}/task/{tid}/stat') as f:
                fields = f.read().rsplit(')', 1)[1].split()
            threads.setdefault(name, []).append((int(fields[37]), int(fields[38])))
    finally:
        node.destroy_node()
    code, out, err = stop(p)
    assert code == 0, err
    receivers = [n for n in threads if RECEIVE_THREAD.fullmatch(n)]
    assert THREAD_NAME in threads and receivers, threads
    if _may_use_sched_fifo():
        fifo = {n for n, v in threads.items() if (7, os.SCHED_FIFO) in v}
        assert fifo == {THREAD_NAME, *receivers}, threads
        assert all(v == [(7, os.SCHED_FIFO)] for n, v in threads.items() if n in fifo), threads
        assert 'stream thread and middleware receive threads (dds.' in err, err
    else:
        assert all(pol == os.SCHED_OTHER for v in threads.values() for _, pol in v)
        assert 'stream_priority 7: cannot use SCHED_FIFO' in err


def test_launch_file_matches_the_node_contract():
    """What the launch file starts exists: executables, node name, parameters, defaults.

    Read from its syntax tree (launch_ros has no PyPI wheel; with it installed the test
    below also runs it).
    """
    import ast
    from dh_kinematics.ros import params
    root = os.path.dirname(HERE)
    tree = ast.parse(open(os.path.join(root, 'launch', 'dh_kinematics_launch.py')).read())
    setup = open(os.path.join(root, 'setup.py')).read()
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and
             isinstance(n.func, ast.Name)]
    kw = [{k.arg: k.value for k in c.keywords} for c in calls if c.func.id == 'Node']
    assert [ast.literal_eval(k['executable']) for k in kw] == ['dh_kinematics_node',
                                                               'demo_joint_states']
    for k in kw:
        assert f"'{ast.literal_eval(k['executable'])} = " in setup
    assert ast.literal_eval(kw[0]['name']) == 'dh_kinematics'
    declared = {p.name: p.default for p in params.PARAMETERS}
    for d in kw[0]['parameters'].elts:
        for key in d.keys:
            assert ast.literal_eval(key) in declared, ast.literal_eval(key)
    args = {ast.literal_eval(c.args[0]): {k.arg: ast.literal_eval(k.value)
                                          for k in c.keywords}
            for c in calls if c.func.id == 'DeclareLaunchArgument'}
    for name in ('robot_config', 'frame_prefix'):
        assert args[name]['default_value'] == declared[name], name


@pytest.mark.skipif(subprocess.run([sys.executable, '-c', 'import launch_ros'],
                                   capture_output=True).returncode != 0,
                    reason='launch_ros is not installed (it is not on PyPI); the launch file '
                           'is exercised where a real ROS install provides it')
def test_launch_file_starts_the_node():
    from launch import LaunchDescription  # noqa: F401
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        'dh_launch', os.path.join(os.path.dirname(HERE), 'launch', 'dh_kinematics_launch.py'))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ld = mod.generate_launch_description()
    assert ld.entities


def test_documented_ik_client_example(client):
    """docs/examples/ik_client.py runs against the node and its answer reaches the target."""
    ex = os.path.join(os.path.dirname(HERE), 'docs', 'examples', 'ik_client.py')
    r = subprocess.run([sys.executable, ex, '0.4', '0.2', '0.3'], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    q = [float(ln.split('=')[1].split()[0]) for ln in r.stdout.splitlines() if ' rad' in ln and
         '=' in ln]
    T = kin.end_pose(ROBOT, q)
    np.testing.assert_allclose(T[:3, 3], [0.4, 0.2, 0.3], atol=1e-6)
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-6)   # tool z points down


def test_slow_ik_call_does_not_stall_tf(rclpy_session, tmp_path):
    """While an IK call spends its whole 1.5 s budget, joint states still come out as /tf."""
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    from dh_kinematics_interfaces.srv import SolveIK
    path = numeric_panda(tmp_path)                # no closed form: the search takes its budget
    p = start_node('-r', '__ns:=/stall', '-p', f'robot_config:={path}')
    panda = load_robot(path)
    c = Client(ns='/stall/dh_kinematics')
    c.pub = c.node.create_publisher(c.JointState, '/stall/joint_states', 10)
    c.ik = c.node.create_client(SolveIK, '/stall/dh_kinematics/solve_ik')
    try:
        assert c.ik.wait_for_service(timeout_sec=20)
        assert c.spin_until(lambda: c.pub.get_subscription_count() > 0)
        q = (panda.lower + panda.upper) / 2
        # a first, quick call: the IK worker process has started and loaded its kernels
        warm = SolveIK.Request()
        warm.target.pose = _pose_msg(kin.end_pose(panda, q))
        assert call(c.node, c.ik, warm, timeout=30).error_code.val == E.SUCCESS
        # PREFER_MANIPULABILITY keeps searching a redundant arm's solutions until the deadline
        req = SolveIK.Request(prefer=SolveIK.Request.PREFER_MANIPULABILITY)
        T = kin.end_pose(panda, q)
        req.target.pose = _pose_msg(T)
        req.timeout.sec, req.timeout.nanosec = 1, 500_000_000
        future = c.ik.call_async(req)
        t0 = time.monotonic()
        got = []
        while not future.done() and time.monotonic() - t0 < 10:
            stamp = _next_stamp()
            c.clear()
            c.send(panda.joint_names, q, stamp)
            if c.spin_until(lambda: any(m.transforms and m.transforms[0].header.stamp.sec ==
                                        stamp[0] for m in c.msgs['tf']), timeout=0.5):
                got.append(time.monotonic() - t0)
        elapsed = time.monotonic() - t0
        res = future.result()
        # the promise is an answer within the budget: the best solution found by then, or,
        # on a machine loaded enough that the search (nice 15) found none, TIMED_OUT
        assert res.error_code.val in (E.SUCCESS, E.TIMED_OUT), res.message
        assert elapsed >= 1.4                       # the call really took its budget
        during = [s for s in got if s < elapsed - 0.05]
        assert len(during) >= 3, got                # /tf answered all along
        assert max(np.diff([0.0] + during)) < 0.6
    finally:
        c.node.destroy_node()
        code, _, err = stop(p)
        assert code == 0, err


def _pose_msg(T):
    from dh_kinematics.ros.conversions import pose_from_matrix
    return pose_from_matrix(T)


def _set_parameter_on(node, service, name, value):
    """Set one parameter of a node through its set_parameters service; return the result."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    cli = node.create_client(SetParameters, service)
    kinds = {bool: ('PARAMETER_BOOL', 'bool_value'), float: ('PARAMETER_DOUBLE', 'double_value'),
             str: ('PARAMETER_STRING', 'string_value')}
    kind, field = kinds[type(value)]
    v = ParameterValue(type=getattr(ParameterType, kind), **{field: value})
    res = call(node, cli, SetParameters.Request(parameters=[Parameter(name=name, value=v)]))
    node.destroy_client(cli)
    return res.results[0]


def test_tf_static_follows_publish_tf_and_the_tool_frame(rclpy_session):
    """publish_tf false -> true publishes /tf_static then (it never did); a new tool name too."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from tf2_msgs.msg import TFMessage
    p = start_node('-r', '__ns:=/static', '-p', 'robot_config:=ur5e', '-p', 'publish_tf:=false',
                   '-p', 'frame_prefix:=s/')
    node = rclpy.create_node('static_client')
    static = []
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    # /tf_static is global: keep only this node's frames (other test nodes latch theirs)
    node.create_subscription(TFMessage, '/tf_static', lambda m: static.append(m) if any(
        t.child_frame_id.startswith('s/') for t in m.transforms) else None, latched)
    service = '/static/dh_kinematics/set_parameters'
    try:
        from dh_kinematics_interfaces.srv import SolveIK
        # the parameter services exist from the node's first line; solve_ik is created last,
        # once the node is fully built and about to spin
        assert node.create_client(SolveIK, '/static/dh_kinematics/solve_ik').wait_for_service(
            timeout_sec=60)
        spin_until(node, lambda: False, 1.0)
        assert static == []                          # off: nothing latched
        assert _set_parameter_on(node, service, 'publish_tf', True).successful
        assert spin_until(node, lambda: static, 10)
        pairs = [(t.header.frame_id, t.child_frame_id) for t in static[-1].transforms]
        assert pairs == [('s/wrist_3_link', 's/tool0')]
        T = _tf_matrix(static[-1].transforms[0])
        assert np.abs(T - ROBOT.T_n_tool).max() < 1e-12
        static.clear()
        assert _set_parameter_on(node, service, 'tool_frame', 'gripper').successful
        assert spin_until(node, lambda: static, 10)
        assert [(t.header.frame_id, t.child_frame_id) for t in static[-1].transforms] == \
            [('s/wrist_3_link', 's/gripper')]
        # an inconsistent change is refused whole, naming both values
        r = _set_parameter_on(node, service, 'default_ik_timeout', 20.0)
        assert not r.successful and 'max_ik_timeout 10 s' in r.reason, r.reason
    finally:
        node.destroy_node()
        code, _, err = stop(p)
        assert code == 0, err


def test_timeout_above_max_ik_timeout_is_refused(client):
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    req = _ik_request(kin.end_pose(ROBOT, np.zeros(6)), seed=np.zeros(6))
    req.timeout.sec = 11
    res = call(client.node, client.ik, req)
    assert res.error_code.val == E.INVALID_REQUEST
    assert 'timeout 11 s exceeds max_ik_timeout 10 s' in res.message, res.message


# Axes 1 and 2 meeting (a shoulder point) and a spherical wrist, axes 2 and 3 not parallel
# (hand-made): no DH-table family's, so the geometric kernel, which reads the axes, serves it
SHOULDER_WRIST = """robot:
  name: shoulder_wrist
  convention: standard
  units: {length: m, angle: deg}
joints:
  - {name: joint1, type: revolute, a: 0, alpha: -90, d: 0.4, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link1}
  - {name: joint2, type: revolute, a: 0, alpha: 90, d: 0.15, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link2}
  - {name: joint3, type: revolute, a: 0.5, alpha: 90, d: 0, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link3}
  - {name: joint4, type: revolute, a: 0, alpha: -90, d: 0.4, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link4}
  - {name: joint5, type: revolute, a: 0, alpha: 90, d: 0, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link5}
  - {name: joint6, type: revolute, a: 0, alpha: 0, d: 0.1, theta: 0,
     limits: {lower: -180, upper: 180}, frame: link6}
"""


@pytest.mark.parametrize('robot_name,solver,q', [
    ('shoulder_wrist', 'analytic:wrist_1_2_intersecting', [0.3, -0.5, 0.8, 0.4, 0.6, -0.2]),
    ('panda', 'analytic:base_wrist_5_6_intersecting', [0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4]),
])
def test_the_node_serves_the_geometric_closed_forms(rclpy_session, tmp_path, robot_name, solver,
                                                    q):
    """SolveIK with all_solutions on an arm with a shoulder point and a spherical wrist
    (geometric family, answered in the node) and a Panda (its free joint searched in the IK
    worker): every solution reaches the target.
    """
    from dh_kinematics_interfaces.msg import KinematicsErrorCode as E
    from dh_kinematics_interfaces.srv import SolveIK
    config = robot_name
    if robot_name == 'shoulder_wrist':
        config = tmp_path / 'shoulder_wrist.yaml'
        config.write_text(SHOULDER_WRIST)
        assert structure(load_robot(config)) == 'wrist_1_2_intersecting'
    robot = load_robot(config)
    p = start_node('-r', f'__ns:=/geo_{robot_name}', '-p', f'robot_config:={config}')
    c = Client(ns=f'/geo_{robot_name}/dh_kinematics')
    cli = c.node.create_client(SolveIK, f'/geo_{robot_name}/dh_kinematics/solve_ik')
    try:
        assert cli.wait_for_service(timeout_sec=30)
        T = kin.end_pose(robot, q)
        req = SolveIK.Request(all_solutions=True)
        req.target.pose = _pose_msg(T)
        req.seed.name = list(robot.joint_names)
        req.seed.position = [float(v) + 0.1 for v in q]
        req.timeout.nanosec = 500_000_000
        res = call(c.node, cli, req, timeout=30)
        assert res.error_code.val == E.SUCCESS, res.message
        assert res.solver == solver and len(res.solutions) >= 2
        for js in res.solutions:
            P = kin.end_pose(robot, np.array(js.position))
            assert np.abs(P - T).max() < 1e-9
    finally:
        c.node.destroy_node()
        code, _, err = stop(p)
    assert code == 0, err
