"""``dh-kinematics view --follow``: a running robot's joint states drawn in the browser view."""

import numpy as np

from .conversions import seconds_from_time
from ..joint_state import JointStateMerger

#: Redraws per second at most (a 1 kHz stream is drawn at this rate, the newest state).
RATE = 30.0


def subscribe(node, view, topic='/joint_states'):
    """Subscribe ``node`` to ``topic``: its JointStates merged and drawn in ``view``.

    Messages are merged as the node merges them (partial ones combine, bad ones are skipped
    with a warning); a timer redraws the view :data:`RATE` times a second when a new state was
    merged (joints not known yet stay where they are drawn), so the last one is always drawn.
    """
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState
    merger = JointStateMerger(view.robot, tree=view.tree)
    fresh = [False]

    def on_state(msg):
        res = merger.update(msg.name, msg.position, seconds_from_time(msg.header.stamp))
        if not res.accepted:
            node.get_logger().warning(f'JointState skipped: {res.reason}',
                                      throttle_duration_sec=5.0)
            return
        fresh[0] = True

    def draw():
        if fresh[0]:
            fresh[0] = False
            q = np.array(merger.q)
            view.set_values(np.where(np.isfinite(q), q, view.values))
            view.status.content = f'following {topic}'

    node.create_timer(1.0 / RATE, draw)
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
