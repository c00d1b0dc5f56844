"""A calibrated robot (dh-kinematics calibrate's YAML) served by a real node (issue 40)."""

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from ros_helpers import call, start_node, stop

pytestmark = pytest.mark.ros


def test_the_node_serves_a_calibrated_robot(rclpy_session, tmp_path):
    """dh-kinematics calibrate's YAML as robot_config: the node's SolveIK answers with the
    calibrated closed form (all 8 branches), its FK reaching the target (issue 40)."""
    import rclpy
    from dh_kinematics_interfaces.srv import SolveIK
    from geometry_msgs.msg import PoseStamped
    from dh_kinematics.calibration import calibrate
    from dh_kinematics.calibration.export import calibrated_robot
    from dh_kinematics.calibration.model import ErrorModel, nominal_arm, transform_from_params
    from dh_kinematics.robot_yaml import load_robot, robot_to_yaml_string
    from dh_kinematics.ros.conversions import pose_from_matrix
    nominal = load_robot('ur5e')
    rng = np.random.default_rng(12)
    model = ErrorModel(nominal_arm(nominal), nominal.joint_names, True)
    x = rng.normal(0, 4e-4, model.size)                 # a truth in the model's own errors
    device = transform_from_params(np.r_[rng.normal(0, 1, 3), rng.normal(0, 1, 3)])
    Q = rng.uniform(-2.5, 2.5, (60, 6))
    arm, dq = model.arm_of(x)
    T = device @ arm.forward(Q + dq) @ model.marker_of(x)
    cal = calibrate(nominal, Q, T[:, :3, 3], T[:, :3, :3], folds=0)
    path = tmp_path / 'ur5e_cal.yaml'
    path.write_text(robot_to_yaml_string(calibrated_robot(nominal, cal)))
    r = load_robot(str(path))
    proc = start_node('-r', '__ns:=/cal', '-p', f'robot_config:={path}')
    node = rclpy.create_node('calibrated_client')
    try:
        client = node.create_client(SolveIK, '/cal/dh_kinematics/solve_ik')
        q = np.array([0.4, -1.1, 1.3, -0.6, 0.8, 0.3])
        T_0 = kin.end_pose(r, q)
        req = SolveIK.Request(target=PoseStamped(pose=pose_from_matrix(T_0)),
                              all_solutions=True)
        req.seed.name, req.seed.position = list(r.joint_names), [float(v) for v in q + 0.05]
        res = call(node, client, req, timeout=60)
        assert res.error_code.val == res.error_code.SUCCESS, res.message
        assert res.solver == 'analytic:three_parallel+polish' and len(res.solutions) == 8
        got = np.array(res.solution.position)
        assert np.linalg.norm(kin.end_pose(r, got)[:3, 3] - T_0[:3, 3]) < 1e-9
    finally:
        node.destroy_node()
        code, _, err = stop(proc)
    assert code == 0, err
