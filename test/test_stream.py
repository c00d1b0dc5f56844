"""Drop accounting of the stream loop: gaps in one publisher's publication sequence numbers."""

import pytest

pytestmark = pytest.mark.ros


class _Publishers:
    def __init__(self, n):
        self.n, self.asked = n, 0

    def __call__(self):
        self.asked += 1
        return self.n


def _gaps(n_publishers):
    from dh_kinematics.ros.stream import SequenceGaps
    count = _Publishers(n_publishers)
    return SequenceGaps(count), count


def test_one_publisher_gaps_are_counted_exactly():
    gaps, count = _gaps(1)
    assert [gaps.missing(s) for s in (1, 2, 3, 7, 8, 10)] == [0, 0, 0, 3, 0, 1]
    assert count.asked == 2                # asked on the irregular numbers only


def test_a_late_start_and_a_restarted_publisher_are_not_drops():
    gaps, count = _gaps(1)
    assert [gaps.missing(s) for s in (5000, 5001, 1, 2, 4)] == [0, 0, 0, 0, 1]
    assert [gaps.missing(s) for s in (None, 9, 10)] == [0, 0, 0]  # no number, then a new start


def test_several_publishers_are_not_counted_and_asked_once_a_second(monkeypatch):
    from dh_kinematics.ros import stream
    now = [100.0]
    monkeypatch.setattr(stream.time, 'monotonic', lambda: now[0])
    gaps, count = _gaps(2)
    interleaved = [s for k in range(1, 50) for s in (k, k + 1000)]
    assert sum(gaps.missing(s) for s in interleaved) == 0
    assert count.asked == 1 and not gaps.single_publisher()
    now[0] += stream.SequenceGaps.RECHECK
    count.n = 1                             # one publisher left: counted again
    assert gaps.missing(1050) == 0 and gaps.missing(1052) == 1 and count.asked == 2


class _Sink:
    """A publisher that keeps what it is given; ``subscribers`` is its subscription count."""

    def __init__(self, subscribers=1):
        self.sent, self.subscribers = [], subscribers

    def publish(self, msg):
        self.sent.append(msg)

    def get_subscription_count(self):
        return self.subscribers


class _Log:
    def __init__(self):
        self.warnings = []

    def warning(self, text, **kwargs):
        self.warnings.append(text)

    error = info = warning


def _twist_streamer(monkeypatch, twist_subscribers):
    from rclpy.clock import Clock
    from dh_kinematics.ros import params, stream
    from dh_kinematics.ros.robot_state import build_state
    now = [0]
    monkeypatch.setattr(stream.time, 'monotonic_ns', lambda: now[0])
    config = params.defaults(robot_config='ur5e')
    state = build_state(config, lambda msg: None)
    sinks = (_Sink(), _Sink(), _Sink(), _Sink(twist_subscribers))
    log = _Log()
    return stream.Streamer(state, config, sinks, log, Clock(), lambda: True), sinks[3], log, now


def _state(sec, q, qd):
    from sensor_msgs.msg import JointState
    from dh_kinematics.robot_yaml import load_robot
    js = JointState(name=list(load_robot('ur5e').joint_names), position=list(q),
                    velocity=list(qd))
    js.header.stamp.sec = sec
    return js


def test_the_twist_is_the_jacobian_times_the_velocities_only_while_subscribed(monkeypatch):
    """Velocities are read, and the twist computed and sent, only while someone reads it.

    Twist oracle: the core's geometric Jacobian times q_dot (the node test checks the twist
    against differences of FK instead). A malformed velocity array is
    not even looked at while nobody subscribes; once someone does, it is warned about once.
    """
    import numpy as np
    from geometry_msgs.msg import TwistStamped
    from rclpy.serialization import deserialize_message
    from dh_kinematics import kinematics as kin
    from dh_kinematics.robot_yaml import load_robot
    from dh_kinematics.ros.stream import TWIST_RECHECK_NS
    robot = load_robot('ur5e')
    q = np.array([0.3, -1.1, 1.4, -0.2, 0.9, -2.5])
    qd = np.array([0.4, 0.3, -0.5, 0.6, 0.2, -0.7])
    streamer, twist, log, now = _twist_streamer(monkeypatch, 0)
    streamer.on_batch([(_state(1, q, qd), {})])
    streamer.on_batch([(_state(2, q, qd[:3]), {})])          # 3 velocities for 6 names
    assert twist.sent == [] and log.warnings == []
    twist.subscribers = 1
    now[0] += TWIST_RECHECK_NS                                 # the stream asks again
    streamer.on_batch([(_state(3, q, qd), {})])
    (sent,) = twist.sent
    msg = deserialize_message(sent, TwistStamped) if isinstance(sent, bytes) else sent
    assert msg.header.stamp.sec == 3 and msg.header.frame_id == robot.base_frame
    got = [msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z,
           msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z]
    np.testing.assert_allclose(got, kin.jacobian(robot, q) @ qd, rtol=0, atol=1e-14)
    streamer.on_batch([(_state(4, q, qd[:3]), {})])
    streamer.on_batch([(_state(5, q, qd[:3]), {})])
    assert len(twist.sent) == 1                                # none for a malformed one
    assert len(log.warnings) == 1 and 'JointState velocity: 3 values for 6 names' in \
        log.warnings[0], log.warnings
