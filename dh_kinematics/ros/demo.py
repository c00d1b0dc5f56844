"""Demo joint-state source: publishes :func:`~dh_kinematics.demo_motion.demo_trajectory`."""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

from .stop_signals import ignore_stop_signals
from ..demo_motion import demo_trajectory
from ..robot_yaml import DEFAULT_ROBOT, load_robot


class DemoJointStates(Node):
    """Publishes demo_trajectory on ``joint_states`` at ``rate`` Hz."""

    def __init__(self):
        super().__init__('demo_joint_states')
        self.declare_parameter('robot_config', DEFAULT_ROBOT)
        self.declare_parameter('rate', 50.0)
        self.robot = load_robot(self.get_parameter('robot_config').value)
        self.pub = self.create_publisher(JointState, 'joint_states', 10)
        self.t0 = self.get_clock().now()
        self.create_timer(1.0 / self.get_parameter('rate').value, self._tick)

    def _tick(self):
        now = self.get_clock().now()
        msg = JointState()
        msg.header.stamp = now.to_msg()
        msg.name = list(self.robot.joint_names)
        msg.position = [float(v) for v in demo_trajectory(self.robot,
                                                          (now - self.t0).nanoseconds * 1e-9)]
        self.pub.publish(msg)


def main(args=None):
    """Run the demo publisher until SIGINT."""
    rclpy.init(args=args)
    node = DemoJointStates()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ignore_stop_signals()  # a second Ctrl-C must not break cleanup
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
