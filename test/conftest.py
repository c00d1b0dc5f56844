"""pytest configuration: test helpers on the path, an isolated ROS graph, an rclpy node.

With ``DH_KINEMATICS_NO_ROS=1`` every ROS module is made unimportable before any test module
loads, as on a machine without ROS: ``./dev test`` runs ``pytest -m "not ros"`` that way, so
a core test that needs ROS fails instead of passing only because ROS happens to be there.
"""

import importlib.abc
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

#: Top-level modules that come with ROS (rclpy, the message packages, the ROS tooling).
ROS_MODULES = ('rclpy', 'rpyutils', 'rosidl_', 'rmw', 'rcl_', 'ament_', 'builtin_interfaces',
               'geometry_msgs', 'sensor_msgs', 'std_msgs', 'std_srvs', 'tf2_msgs',
               'dh_kinematics_interfaces', 'rcl_interfaces', 'action_msgs',
               'unique_identifier_msgs', 'type_description_interfaces',
               'service_msgs', 'lifecycle_msgs', 'moveit_msgs', 'dh_kinematics.ros')


class _NoRos(importlib.abc.MetaPathFinder):
    """Refuses ROS modules, as if they were not installed."""

    def find_spec(self, name, path=None, target=None):
        if name.startswith(ROS_MODULES):
            raise ModuleNotFoundError(f'No module named {name!r} (DH_KINEMATICS_NO_ROS=1: '
                                      'this test needs ROS; mark it ros)', name=name)
        return None


if os.environ.get('DH_KINEMATICS_NO_ROS') == '1':
    sys.meta_path.insert(0, _NoRos())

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
