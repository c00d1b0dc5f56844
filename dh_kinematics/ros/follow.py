"""``dh-kinematics view --follow``: a running robot's joint states drawn in the browser view."""

import time

import numpy as np

from ..joint_state import JointStateMerger

#: Redraws per second at most (a 1 kHz stream is drawn at this rate, newest first).
RATE = 30.0


def subscribe(node, view, topic='/joint_states'):
    """Subscribe ``node`` to ``topic``: its JointStates merged and drawn in ``view``.

    Messages are merged as the node merges them (partial ones combine, bad ones are skipped
    with a warning); the view is redrawn at most :data:`RATE` times a second, once every joint
    is known.
    """
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    merger = JointStateMerger(view.robot)
    last = [0.0]

    def on_state(msg):
        res = merger.update(msg.name, msg.position,
                            msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
        if not res.accepted:
            node.get_logger().warning(f'JointState skipped: {res.reason}',
                                      throttle_duration_sec=5.0)
            return
        now = time.monotonic()
        if merger.complete and now - last[0] >= 1.0 / RATE:
            last[0] = now
            view.set_q(np.array(merger.q))
            view.status.content = f'following {topic}'

    return node.create_subscription(JointState, topic, on_state, qos_profile_sensor_data)


def follow(view, topic='/joint_states'):
    """Spin a node that draws ``topic``'s joint states in ``view`` (:func:`subscribe`; blocks)."""
    import rclpy
    rclpy.init()
    node = rclpy.create_node('dh_kinematics_view')
    subscribe(node, view, topic)
    try:
        rclpy.spin(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
