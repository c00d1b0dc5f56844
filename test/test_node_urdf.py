"""The node on a URDF robot (real processes): URDF links on /tf equal the URDF's kinematics."""

import io
import os

import numpy as np
import pytest

from dh_kinematics.transforms import transform_from_position_quaternion
from ros_helpers import call, spin_until, start_node, stop

pytestmark = pytest.mark.ros

yourdfpy = pytest.importorskip('yourdfpy', reason='yourdfpy is a test dependency')


def _ur5_urdf(tmp_path):
    """example-robot-data's UR5 (PyPI), plus a camera fixed to the forearm and a finger."""
    from importlib.metadata import distribution
    root = distribution('example-robot-data').locate_file(
        'cmeel.prefix/share/example-robot-data/robots')
    text = open(root / 'ur_description/urdf/ur5_robot.urdf').read()
    extra = ('<link name="camera"/><joint name="camera_mount" type="fixed">'
             '<parent link="forearm_link"/><child link="camera"/>'
             '<origin xyz="0.1 0.02 0.05" rpy="0.3 0 1.2"/></joint>'
             '<link name="finger"/><joint name="finger_joint" type="prismatic">'
             '<parent link="ee_link"/><child link="finger"/><axis xyz="0 1 0"/>'
             '<limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>')
    text = text.replace('</robot>', extra + '</robot>')
    path = tmp_path / 'ur5_camera.urdf'
    path.write_text(text)
    return str(path), text


def _urdf_at(text, names, q):
    """The URDF in yourdfpy (an independent URDF library) with joints names at q."""
    urdf = yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=True,
                              load_meshes=False)
    order = list(urdf.actuated_joint_names)
    cfg = np.zeros(len(order))
    for n, v in zip(names, q):
        cfg[order.index(n)] = v
    urdf.update_cfg(cfg)
    return urdf


def _tree(messages):
    """child -> (parent, T) from TFMessages, the latest of each."""
    tree = {}
    for m in messages:
        for t in m.transforms:
            tr, r = t.transform.translation, t.transform.rotation
            tree[t.child_frame_id] = (t.header.frame_id, transform_from_position_quaternion(
                [tr.x, tr.y, tr.z], [r.x, r.y, r.z, r.w]))
    return tree


def _in_root(tree, frame):
    T = np.eye(4)
    chain = [frame]
    while frame in tree:
        parent, T_p_f = tree[frame]
        T = T_p_f @ T
        frame = parent
        chain.append(frame)
    return frame, T


def _lookup(tree, target, source):
    """T_target^source: the pose of frame source in frame target, by the two roots."""
    r1, T1 = _in_root(tree, target)
    r2, T2 = _in_root(tree, source)
    assert r1 == r2, (target, r1, source, r2)
    return np.linalg.inv(T1) @ T2


def test_node_on_a_urdf_publishes_its_links(rclpy_session, tmp_path):
    import rclpy
    from dh_kinematics.description import description_from_urdf
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage
    path, text = _ur5_urdf(tmp_path)
    p = start_node('-r', '__ns:=/urdf', '-p', f'robot_config:={path}', '-p', 'tip_link:=tool0')
    node = rclpy.create_node('urdf_client')
    tf, static, desc = [], [], []
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(TFMessage, '/tf', tf.append, 100)
    node.create_subscription(TFMessage, '/tf_static', lambda m: static.append(m) if any(
        t.child_frame_id == 'camera' for t in m.transforms) else None, latched)
    node.create_subscription(String, '/urdf/robot_description', desc.append, latched)
    pub = node.create_publisher(JointState, '/urdf/joint_states', 10)
    names = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
             'wrist_2_joint', 'wrist_3_joint', 'finger_joint']
    q = np.array([0.4, -1.1, 1.3, -0.6, 0.9, -2.0, 0.03])
    try:
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, 60)

        def send():
            js = JointState(name=names, position=q.tolist())
            js.header.stamp = node.get_clock().now().to_msg()
            pub.publish(js)
            got = {t.child_frame_id for m in tf for t in m.transforms}
            return {'wrist_3_link', 'forearm_link', 'finger'} <= got and static and desc
        assert spin_until(node, send, 20)
    finally:
        node.destroy_node()
        code, _, err = stop(p)
        assert code == 0, err
    assert desc[-1].data == text                         # the original file, meshes intact
    urdf = _urdf_at(text, names, q)
    tree = _tree(static + tf)
    for target, source in [('world', 'tool0'), ('base_link', 'wrist_3_link'),
                           ('shoulder_link', 'camera'), ('upper_arm_link', 'ee_link'),
                           ('forearm_link', 'wrist_1_link'), ('tool0', 'base'),
                           ('world', 'finger')]:    # the finger off the chain, as rsp
        T = _lookup(tree, target, source)
        assert np.abs(T - urdf.get_transform(source, target)).max() < 1e-9, (target, source)
    # /tf: the URDF tree alone, as robot_state_publisher (the DH frames only when asked for);
    # /tf_static ties the poses' frame, DH frame 0, to it
    assert not any(t.child_frame_id.endswith('_dh') for m in tf for t in m.transforms)
    frame_0 = description_from_urdf(text, tip_link='tool0').robot.frame_names[0]
    assert [f for f in tree if f.endswith('_dh')] == [frame_0], sorted(tree)
    assert os.path.basename(path) in err          # the log names the file it loaded


def test_services_take_urdf_links_and_a_bad_urdf_keeps_the_old_robot(rclpy_session, tmp_path):
    import rclpy
    from dh_kinematics_interfaces.srv import ComputeFK
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    path, text = _ur5_urdf(tmp_path)
    bad = tmp_path / 'bad.urdf'
    bad.write_text('<robot name="x"><link name="a"/>')
    p = start_node('-r', '__ns:=/urdf2', '-p', f'robot_config:={path}', '-p', 'tip_link:=tool0')
    node = rclpy.create_node('urdf_fk_client')
    fk = node.create_client(ComputeFK, '/urdf2/dh_kinematics/compute_fk')
    sp = node.create_client(SetParameters, '/urdf2/dh_kinematics/set_parameters')
    names = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
             'wrist_2_joint', 'wrist_3_joint']
    q = np.array([0.1, -0.7, 0.9, 0.3, -1.0, 0.5])
    try:
        assert fk.wait_for_service(timeout_sec=60)
        req = ComputeFK.Request(fk_link_names=['camera', 'tool0'])
        req.header.frame_id = 'base_link'
        req.robot_state.name, req.robot_state.position = names, q.tolist()
        res = call(node, fk, req)
        assert res.error_code.val == 1, res.message
        urdf = _urdf_at(text, names, q)
        for link, ps in zip(['camera', 'tool0'], res.pose_stamped):
            o, t = ps.pose.orientation, ps.pose.position
            T = transform_from_position_quaternion([t.x, t.y, t.z], [o.x, o.y, o.z, o.w])
            assert np.abs(T - urdf.get_transform(link, 'base_link')).max() < 1e-9, link
        r = call(node, sp, SetParameters.Request(parameters=[Parameter(
            name='robot_config', value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                      string_value=str(bad)))])).results[0]
        assert not r.successful and 'malformed XML' in r.reason, r.reason
        assert call(node, fk, req).error_code.val == 1          # the old robot serves on
    finally:
        node.destroy_node()
        code, _, err = stop(p)
        assert code == 0, err


def test_the_node_solves_a_calibrated_urdf_in_closed_form(rclpy_session, tmp_path):
    """example-robot-data's UR5 with every joint origin moved as a calibration finds it: SolveIK
    (all solutions) and MoveIt's GetPositionIK answer from the polished closed form, each
    solution at yourdfpy's pose of the calibrated URDF (to the URDF import's 1e-7)."""
    import rclpy
    from dh_kinematics.testing import calibrated_urdf
    from dh_kinematics_interfaces.srv import SolveIK
    from moveit_msgs.srv import GetPositionIK
    _, text = _ur5_urdf(tmp_path)
    text = calibrated_urdf(np.random.default_rng(4), text)
    path = tmp_path / 'ur5_calibrated.urdf'
    path.write_text(text)
    p = start_node('-r', '__ns:=/cal', '-p', f'robot_config:={path}', '-p', 'tip_link:=tool0')
    node = rclpy.create_node('calibrated_ik_client')
    ik = node.create_client(SolveIK, '/cal/dh_kinematics/solve_ik')
    mv = node.create_client(GetPositionIK, '/cal/dh_kinematics/moveit/compute_ik')
    names = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
             'wrist_2_joint', 'wrist_3_joint']
    q = np.array([0.4, -1.1, 1.3, -0.7, 1.1, 0.2])
    T = _urdf_at(text, names, q).get_transform('tool0', 'base_link')
    position = [float(v) for v in T[:3, 3]]
    o = _quaternion(T)
    try:
        assert ik.wait_for_service(timeout_sec=60) and mv.wait_for_service(timeout_sec=30)
        req = SolveIK.Request(all_solutions=True)
        req.target.header.frame_id = 'base_link'
        (req.target.pose.position.x, req.target.pose.position.y,
         req.target.pose.position.z) = position
        (req.target.pose.orientation.x, req.target.pose.orientation.y,
         req.target.pose.orientation.z, req.target.pose.orientation.w) = o
        res = call(node, ik, req)
        assert res.error_code.val == 1 and res.solver == 'analytic:three_parallel+polish', \
            (res.message, res.solver)
        assert len(res.solutions) == 8 and res.position_error < 1e-12
        for js in res.solutions:
            E = _urdf_at(text, list(js.name), np.array(js.position)).get_transform(
                'tool0', 'base_link')
            assert np.abs(E - T).max() < 1e-7
        mreq = GetPositionIK.Request()
        mreq.ik_request.group_name = 'ur5'
        mreq.ik_request.pose_stamped = req.target
        mreq.ik_request.ik_link_name = 'tool0'
        mreq.ik_request.robot_state.joint_state.name = names
        mreq.ik_request.robot_state.joint_state.position = (q + 0.05).tolist()
        mres = call(node, mv, mreq)
        assert mres.error_code.val == 1, mres.error_code.message
        js = mres.solution.joint_state
        got = np.array([dict(zip(js.name, js.position))[n] for n in names])
        # q's own solution, to the URDF import's accuracy (the target is yourdfpy's pose)
        np.testing.assert_allclose(np.angle(np.exp(1j * (got - q))), 0.0, atol=1e-7)
    finally:
        node.destroy_node()
        code, _, err = stop(p)
        assert code == 0, err


def _quaternion(T):
    from dh_kinematics.transforms import quaternion_from_matrix
    return tuple(float(v) for v in quaternion_from_matrix(T[:3, :3]))
