"""Peer process of test_ros_smoke: publishes a JointState and a TFMessage, serves ComputeFK."""

import sys

from dh_kinematics_interfaces.msg import KinematicsErrorCode
from dh_kinematics_interfaces.srv import ComputeFK
from geometry_msgs.msg import PoseStamped, TransformStamped
import rclpy
from rclpy.executors import ExternalShutdownException
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage


def main():
    rclpy.init()
    node = rclpy.create_node('smoke_peer')
    js_pub = node.create_publisher(JointState, 'smoke/joint_states', 10)
    tf_pub = node.create_publisher(TFMessage, 'smoke/tf', 10)

    def publish():
        js = JointState(name=['j1', 'j2'], position=[0.25, -0.5])
        js.header.stamp = node.get_clock().now().to_msg()
        js_pub.publish(js)
        t = TransformStamped()
        t.header.frame_id, t.child_frame_id = 'base_link', 'link1'
        t.transform.translation.x, t.transform.rotation.w = 1.5, 1.0
        tf_pub.publish(TFMessage(transforms=[t]))

    def serve(request, response):
        # echo: one pose per requested link, x = index, so the caller can check the round trip
        for i, name in enumerate(request.fk_link_names):
            p = PoseStamped()
            p.header.frame_id = request.header.frame_id
            p.pose.position.x = float(i)
            p.pose.orientation.w = 1.0
            response.pose_stamped.append(p)
            response.fk_link_names.append(name)
        response.error_code.val = KinematicsErrorCode.SUCCESS
        return response

    node.create_timer(0.05, publish)
    node.create_service(ComputeFK, 'smoke/compute_fk', serve)
    print('ready', flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
