"""pytest configuration: test helpers on the path, an isolated ROS graph, an rclpy node."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

# One ROS graph per test run: a domain id of our own and localhost-only discovery, set before
# anything starts rclpy so that every subprocess inherits it.
os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


@pytest.fixture(scope='session')
def rclpy_session():
    """Initialize rclpy once for the whole test session."""
    import rclpy
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture
def ros_node(rclpy_session):
    """Yield an rclpy node in this process."""
    import rclpy
    node = rclpy.create_node('dh_kinematics_test_client')
    try:
        yield node
    finally:
        node.destroy_node()
