"""``view --follow`` / ``./dev run``'s view: a node's joint states drawn in the browser view."""

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.robot_yaml import load_robot
from ros_helpers import spin_until

pytestmark = pytest.mark.ros
pytest.importorskip('viser')


def test_followed_joint_states_are_merged_and_drawn(ros_node):
    from sensor_msgs.msg import JointState
    from dh_kinematics.ros.follow import subscribe
    from dh_kinematics.view import serve
    from test_view import free_port
    robot = load_robot('ur5e')
    server, view = serve(robot, port=free_port())
    try:
        subscribe(ros_node, view, '/follow_test/joint_states')
        pub = ros_node.create_publisher(JointState, '/follow_test/joint_states', 10)
        assert spin_until(ros_node, lambda: pub.get_subscription_count() > 0)
        q = np.array([0.4, -0.9, 1.1, -0.3, 0.7, 0.2])
        # two partial messages (two publishers), then the view shows the merged state
        for names, values in ((robot.joint_names[:3], q[:3]), (robot.joint_names[3:], q[3:])):
            pub.publish(JointState(name=list(names), position=[float(v) for v in values]))
        assert spin_until(ros_node, lambda: np.abs(view.q - q).max() < 1e-12, 10), view.q
        np.testing.assert_allclose(view.frames[-1].position, kin.end_pose(robot, q)[:3, 3],
                                   atol=1e-12)
        assert view.status.content == 'following /follow_test/joint_states'
    finally:
        server.stop()
