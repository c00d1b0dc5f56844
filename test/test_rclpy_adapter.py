"""The private rclpy API the stream uses: present, working, and loud when it goes away."""

import pytest

pytestmark = pytest.mark.ros


def test_the_contract_holds_for_this_rclpy_and_a_message_is_taken(ros_node):
    import time
    from sensor_msgs.msg import JointState
    from dh_kinematics.ros import rclpy_adapter
    sub = ros_node.create_subscription(JointState, 'adapter_js', lambda m: None, 10)
    rclpy_adapter.check_contract(sub)
    guard = ros_node.create_guard_condition(lambda: None)
    waiter = rclpy_adapter.SubscriptionWaiter(ros_node, sub, guard)
    pub = ros_node.create_publisher(JointState, 'adapter_js', 10)
    deadline = time.monotonic() + 10
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    pub.publish(JointState(name=['j'], position=[1.5]))
    with waiter.held():
        assert waiter.wait(5_000_000_000)
        msg, info = waiter.take()
        assert list(msg.name) == ['j'] and list(msg.position) == [1.5]
        assert info['publication_sequence_number'] == 1 and info['source_timestamp'] > 0
        assert waiter.take() is None
        waiter.serve_events()


def test_a_missing_private_attribute_is_named(monkeypatch):
    from dh_kinematics.ros import rclpy_adapter

    class Handle:
        pass

    class Subscription:           # what a changed rclpy could hand out
        handle = Handle()
        event_handlers = []
    with pytest.raises(rclpy_adapter.RclpyContractError,
                       match='Subscription.handle.take_message is missing'):
        rclpy_adapter.check_contract(Subscription())

    class EventHandler:
        add_to_wait_set = is_ready = callback = __enter__ = __exit__ = None
    Handle.take_message = None
    Subscription.event_handlers = [EventHandler()]
    with pytest.raises(rclpy_adapter.RclpyContractError,
                       match=r'EventHandler\.take_data is missing'):
        rclpy_adapter.check_contract(Subscription())

    class NoWait:
        clear_entities = add_subscription = add_guard_condition = is_ready = None
    monkeypatch.setattr(rclpy_adapter._rclpy, 'WaitSet', NoWait)
    with pytest.raises(rclpy_adapter.RclpyContractError, match=r'WaitSet\.wait is missing'):
        rclpy_adapter.check_contract()


def test_the_verified_rclpy_version_is_the_installed_one():
    from importlib.metadata import PackageNotFoundError, version
    from dh_kinematics.ros.rclpy_adapter import VERIFIED_RCLPY
    try:
        installed = version('ros-rclpy')
    except PackageNotFoundError:          # a system ROS: rclpy is not a pip distribution
        pytest.skip('rclpy from a ROS install, not PyPI')
    assert installed in VERIFIED_RCLPY, (installed, VERIFIED_RCLPY)
