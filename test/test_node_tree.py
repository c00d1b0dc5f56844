"""The node as robot_state_publisher (issue 28): robot_description in, the whole tree on /tf.

Real node processes and topics. Oracle: yourdfpy (an independent URDF library that implements
mimic joints) on every URDF that example-robot-data ships, each link's pose chained from the
published /tf and /tf_static as a tf listener would chain them.
"""

from importlib.metadata import distribution
import io

import numpy as np
import pytest

from dh_kinematics.description import description_from_urdf
from dh_kinematics.transforms.homogeneous import transform_from_position_quaternion
from ros_helpers import call, spin_until, start_node, stop

pytestmark = pytest.mark.ros
yourdfpy = pytest.importorskip('yourdfpy')
rclpy = pytest.importorskip('rclpy')


def _ros():
    """The ROS types these tests use (imported here: the module is collected without ROS)."""
    from types import SimpleNamespace
    from dh_kinematics_interfaces.msg import KinematicsErrorCode
    from dh_kinematics_interfaces.srv import ComputeFK, SolveIK
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage
    return SimpleNamespace(
        KinematicsErrorCode=KinematicsErrorCode, ComputeFK=ComputeFK, SolveIK=SolveIK,
        Parameter=Parameter, ParameterType=ParameterType, ParameterValue=ParameterValue,
        SetParameters=SetParameters, DurabilityPolicy=DurabilityPolicy, QoSProfile=QoSProfile,
        ReliabilityPolicy=ReliabilityPolicy, JointState=JointState, String=String,
        TFMessage=TFMessage)


R = _ros()
ROBOTS = distribution('example-robot-data').locate_file(
    'cmeel.prefix/share/example-robot-data/robots')
LATCHED = R.QoSProfile(depth=1, durability=R.DurabilityPolicy.TRANSIENT_LOCAL,
                       reliability=R.ReliabilityPolicy.RELIABLE)
BAXTER = (ROBOTS / 'baxter_description/urdf/baxter.urdf').read_text()


class Listener:
    """/tf and /tf_static as a tf listener keeps them: the latest transform of each child."""

    def __init__(self, node, ns):
        self.node, self.ns = node, ns
        self.tf, self.static, self.static_msgs = [], {}, 0
        node.create_subscription(R.TFMessage, '/tf', self.tf.append, 1000)
        node.create_subscription(R.TFMessage, '/tf_static', self._on_static, LATCHED)
        self.pub = node.create_publisher(R.JointState, f'{ns}/joint_states', 10)
        self.params = node.create_client(R.SetParameters, f'{ns}/dh_kinematics/set_parameters')

    def _on_static(self, msg):
        self.static_msgs += 1
        self.static = {t.child_frame_id: t for t in msg.transforms}   # one message: all

    def set_param(self, name, value):
        v = R.ParameterValue(type=R.ParameterType.PARAMETER_BOOL, bool_value=value) \
            if isinstance(value, bool) else \
            R.ParameterValue(type=R.ParameterType.PARAMETER_STRING, string_value=value)
        req = R.SetParameters.Request(parameters=[R.Parameter(name=name, value=v)])
        return call(self.node, self.params, req, timeout=30).results[0]

    def send(self, names, values, sec):
        js = R.JointState(name=list(names), position=[float(v) for v in values])
        js.header.stamp.sec = sec
        self.pub.publish(js)

    def poses(self, root, sec):
        """Return {link: T in root} chained from the /tf messages stamped sec and /tf_static."""
        edges = {}
        for m in self.tf:
            for t in m.transforms:
                if t.header.stamp.sec == sec:
                    edges[t.child_frame_id] = t
        edges.update(self.static)
        poses, grew = {root: np.eye(4)}, True
        while grew:
            grew = False
            for child, t in edges.items():
                if child not in poses and t.header.frame_id in poses:
                    tr, r = t.transform.translation, t.transform.rotation
                    poses[child] = poses[t.header.frame_id] @ transform_from_position_quaternion(
                        [tr.x, tr.y, tr.z], [r.x, r.y, r.z, r.w])
                    grew = True
        return poses


@pytest.fixture
def listener(rclpy_session):
    node = rclpy.create_node('tree_listener')
    yield lambda ns: Listener(node, ns)
    node.destroy_node()


def _params_file(tmp_path, text, **more):
    import yaml
    params = {'robot_description': text, **more}
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
    return str(path)


def test_every_example_robot_data_urdf_on_tf_equals_yourdfpy(listener, tmp_path):
    """One node, started from a params file as a launch file starts it; each URDF set as
    robot_description at run time; every link chained from /tf + /tf_static."""
    ns = '/rsp_all'
    p = start_node('-r', f'__ns:={ns}', '--params-file', _params_file(tmp_path, BAXTER))
    lis = listener(ns)
    rng = np.random.default_rng(280)
    checked = 0
    try:
        assert spin_until(lis.node, lambda: lis.pub.get_subscription_count() > 0, 60)
        for k, path in enumerate(sorted(ROBOTS.rglob('*.urdf'))):
            try:
                ref = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True,
                                         load_collision_meshes=False)
                d = description_from_urdf(path.read_text())
            except Exception:  # noqa: B902 -- those test_tree checks; not an oracle here
                continue
            before = lis.static_msgs
            if not d.tree.static:
                lis.static = {}                # no /tf_static message for this robot
            r = lis.set_param('robot_description', path.read_text())
            assert r.successful, (path.name, r.reason)
            if d.tree.static:
                assert spin_until(lis.node, lambda: lis.static_msgs > before, 20), path.name
            values = rng.uniform(-1.2, 1.2, len(d.tree.variables))
            names, sent = list(d.tree.variables), values     # mimic joints: their leaders'
            sec = 1000 + k
            want = {c for _, c, _ in d.tree.moving}

            def arrived():
                lis.send(names, sent, sec)
                return want <= {t.child_frame_id for m in lis.tf for t in m.transforms
                                if t.header.stamp.sec == sec}
            assert spin_until(lis.node, arrived, 20), path.name
            poses = lis.poses(d.tree.root, sec)
            ref.update_cfg({n: d.tree.value(n, values) for n in ref.actuated_joint_names})
            for link in ref.link_map:
                assert link in poses, (path.name, link)
                err = np.abs(poses[link] - ref.get_transform(link, ref.base_link)).max()
                assert err < 1e-12, (path.name, link, err)
            lis.tf.clear()
            checked += 1
    finally:
        code, _, err = stop(p)
        assert code == 0, err[-3000:]
    assert checked >= 60, checked


def test_a_tree_without_a_tip_publishes_and_poses_and_ik_name_the_tips(listener, tmp_path):
    ns = '/rsp_baxter'
    p = start_node('-r', f'__ns:={ns}', '-p', f'robot_description:={BAXTER}')
    lis = listener(ns)
    node = lis.node
    try:
        assert spin_until(node, lambda: lis.pub.get_subscription_count() > 0, 60)
        assert spin_until(node, lambda: lis.send(['head_pan'], [0.5], 7) or any(
            t.child_frame_id == 'head' for m in lis.tf for t in m.transforms), 20)
        ik = node.create_client(R.SolveIK, f'{ns}/dh_kinematics/solve_ik')
        res = call(node, ik, R.SolveIK.Request())
        assert res.error_code.val == R.KinematicsErrorCode.INVALID_LINK_NAME
        assert 'set tip_link' in res.message and 'right_gripper' in res.message, res.message
        fk = node.create_client(R.ComputeFK, f'{ns}/dh_kinematics/compute_fk')
        res = call(node, fk, R.ComputeFK.Request())
        assert res.error_code.val == R.KinematicsErrorCode.INVALID_LINK_NAME
        # choosing a tip at run time gives poses and IK on that chain
        assert lis.set_param('tip_link', 'right_gripper').successful
        res = call(node, fk, R.ComputeFK.Request(fk_link_names=['right_gripper']))
        assert res.error_code.val == R.KinematicsErrorCode.INVALID_ROBOT_STATE, res.message
    finally:
        code, _, err = stop(p)
        assert code == 0, err
    assert err.count('/tf carries the whole tree') == 1, err       # said once, at start


def _without_mimic(text, joint):
    """The URDF with ``joint``'s ``<mimic>`` removed: yourdfpy then takes its own value."""
    at = text.index(f'<joint name="{joint}"')
    mimic = text.index('<mimic ', at)
    assert mimic < text.index('</joint>', at)
    return text[:mimic] + text[text.index('/>', mimic) + 2:]


def test_robot_state_publishers_outputs_and_its_mimic_rule(listener, tmp_path):
    """publish_poses:=false: /tf is the URDF's movable joints and /tf_static its fixed ones,
    nothing else, no poses; a mimic joint the JointState names takes the message's value, one
    it leaves out follows its leader (oracle: yourdfpy, the named joint's <mimic> removed).
    Then poses and DH frames switched on at run time."""
    from geometry_msgs.msg import PoseArray, PoseStamped
    ns = '/rsp_same'
    p = start_node('-r', f'__ns:={ns}', '--params-file', _params_file(
        tmp_path, BAXTER, tip_link='right_gripper', publish_poses=False))
    lis = listener(ns)
    node = lis.node
    poses, ends = [], []
    node.create_subscription(PoseArray, f'{ns}/dh_kinematics/poses', poses.append, 10)
    node.create_subscription(PoseStamped, f'{ns}/dh_kinematics/end_effector_pose', ends.append,
                             10)
    d = description_from_urdf(BAXTER, tip_link='right_gripper')
    t = d.tree
    assert {'r_gripper_r_finger_joint', 'l_gripper_r_finger_joint'} <= set(t.mimic)
    values = np.random.default_rng(37).uniform(-0.3, 0.3, len(t.variables))
    values[t.variables.index('r_gripper_l_finger_joint')] = 0.01
    names = list(t.variables) + ['r_gripper_r_finger_joint']   # the left one left out
    sent = list(values) + [-0.015]                              # its leader says -0.01
    moving = {c for _, c, _ in t.moving}

    def tf_of(sec):
        return {x.child_frame_id for m in lis.tf for x in m.transforms
                if x.header.stamp.sec == sec}
    try:
        assert spin_until(node, lambda: lis.pub.get_subscription_count() > 0, 60)
        assert spin_until(node, lambda: lis.send(names, sent, 41) or tf_of(41), 20)
        spin_until(node, lambda: False, 0.5)
        assert tf_of(41) == moving
        assert set(lis.static) == {c for _, c, _ in t.static}
        assert poses == [] and ends == []
        text = _without_mimic(BAXTER, 'r_gripper_r_finger_joint')
        ref = yourdfpy.URDF.load(io.BytesIO(text.encode()), load_meshes=False,
                                 build_scene_graph=True, load_collision_meshes=False)
        cfg = dict(zip(names, sent))
        cfg['l_gripper_r_finger_joint'] = t.with_mimic(values)[
            t.values.index('l_gripper_r_finger_joint')]
        ref.update_cfg({n: cfg[n] for n in ref.actuated_joint_names})
        got = lis.poses(t.root, 41)
        for link in ref.link_map:
            err = np.abs(got[link] - ref.get_transform(link, ref.base_link)).max()
            assert err < 1e-12, (link, err)
        # at run time: the poses, then the DH frames beside the tree
        assert lis.set_param('publish_poses', True).successful
        assert spin_until(node, lambda: lis.send(names, sent, 42) or poses, 20)
        assert lis.set_param('publish_dh_frames', True).successful
        assert spin_until(node, lambda: lis.send(names, sent, 43) or any(
            c.endswith('_dh') for c in tf_of(43)), 20)
        assert moving < tf_of(43)
    finally:
        code, _, err = stop(p)
        assert code == 0, err


@pytest.mark.parametrize('bad, reason', [
    ('<robot name="x"><link name="a"/>', 'malformed XML'),
    (BAXTER.replace('<mimic joint="r_gripper_l_finger_joint"',
                    '<mimic joint="no_such_joint"', 1),
     "mimics joint 'no_such_joint', which the URDF does not define"),
    ('<robot name="x"><link name="a"/><link name="b"/><link name="c"/>'
     '<joint name="p" type="revolute"><parent link="a"/><child link="b"/><mimic joint="q"/>'
     '</joint><joint name="q" type="revolute"><parent link="b"/><child link="c"/>'
     '<mimic joint="p"/></joint></robot>', 'mimic cycle: p -> q -> p'),
    ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;'
     '&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">]><robot name="&c;"/>',
     'document type declaration'),
])
def test_a_bad_description_is_rejected_with_the_reason_and_the_old_robot_kept(
        listener, tmp_path, bad, reason):
    ns = '/rsp_bad'
    p = start_node('-r', f'__ns:={ns}', '--params-file', _params_file(tmp_path, BAXTER))
    lis = listener(ns)
    try:
        assert spin_until(lis.node, lambda: lis.pub.get_subscription_count() > 0, 60)
        r = lis.set_param('robot_description', bad)
        assert not r.successful and reason in r.reason, r.reason
        # still serving the old robot
        assert spin_until(lis.node, lambda: lis.send(['left_s0'], [0.3], 11) or any(
            t.child_frame_id == 'left_upper_shoulder' and t.header.stamp.sec == 11
            for m in lis.tf for t in m.transforms), 20)
    finally:
        code, _, err = stop(p)
        assert code == 0, err


def test_the_description_from_the_topic_another_node_publishes(listener, tmp_path):
    ns = '/rsp_topic'
    p = start_node('-r', f'__ns:={ns}', '-p', 'robot_description_from_topic:=true')
    lis = listener(ns)
    node = lis.node
    pub = node.create_publisher(R.String, f'{ns}/robot_description', LATCHED)
    try:
        assert spin_until(node, lambda: lis.pub.get_subscription_count() > 0, 60)
        ik = node.create_client(R.SolveIK, f'{ns}/dh_kinematics/solve_ik')
        res = call(node, ik, R.SolveIK.Request())
        assert 'waiting for' in res.message and 'robot_description' in res.message, res.message
        # a parameter change before the first description keeps waiting (no robot_config)
        assert lis.set_param('frame_prefix', 'tp/').successful
        res = call(node, ik, R.SolveIK.Request())
        assert 'waiting for' in res.message, res.message
        pub.publish(R.String(data=BAXTER))
        assert spin_until(node, lambda: lis.send(['head_pan'], [0.2], 5) or any(
            t.child_frame_id == 'tp/head' for m in lis.tf for t in m.transforms), 30)
        # this node does not publish robot_description itself: only our publisher is there
        assert len(node.get_publishers_info_by_topic(f'{ns}/robot_description')) == 1
        # rejected, Baxter kept (one at a time: the node's reader keeps the last message only,
        # so each gets 2 s to be taken, a loaded machine's first run included)
        for bad in ('<robot name="broken">', ''):
            pub.publish(R.String(data=bad))
            spin_until(node, lambda: False, 2.0)
        lis.tf.clear()
        assert spin_until(node, lambda: lis.send(['head_pan'], [0.4], 6) or any(
            t.child_frame_id == 'tp/head' and t.header.stamp.sec == 6
            for m in lis.tf for t in m.transforms), 20)
    finally:
        code, _, err = stop(p)
        assert code == 0, err
    assert 'robot_description topic: rejected, robot kept' in err and 'malformed XML' in err
    assert 'rejected, robot kept: empty robot description' in err, err


def test_joint_states_qos_is_overridden_the_standard_rclpy_way(rclpy_session):
    ns = '/rsp_qos'
    p = start_node('-r', f'__ns:={ns}', '-p',
                   'qos_overrides./rsp_qos/joint_states.subscription.reliability:=reliable')
    node = rclpy.create_node('qos_probe')
    try:
        topic = f'{ns}/joint_states'
        assert spin_until(node, lambda: node.get_subscriptions_info_by_topic(topic), 60)
        (info,) = node.get_subscriptions_info_by_topic(topic)
        assert info.qos_profile.reliability == R.ReliabilityPolicy.RELIABLE
    finally:
        node.destroy_node()
        code, _, err = stop(p)
        assert code == 0, err
    bad = start_node('-r', '__ns:=/rsp_qos_bad', '-p',
                     'qos_overrides./rsp_qos_bad/joint_states.subscription.reliability:=maybe')
    _, err = bad.communicate(timeout=60)            # it exits by itself
    code = bad.returncode
    assert code == 1 and "reliability: 'maybe' is not one of" in err, err


def test_fk_services_give_every_link_of_the_tree(listener, tmp_path):
    """ComputeFK and MoveIt's GetPositionFK on a finger (off the chain, a mimic joint) in the
    chain's base frame, against yourdfpy; a finger with no joint state is a named error."""
    from moveit_msgs.srv import GetPositionFK
    from dh_kinematics.description import load_description
    path = str(ROBOTS / 'baxter_description/urdf/baxter.urdf')
    ns = '/rsp_fk'
    p = start_node('-r', f'__ns:={ns}', '-p', f'robot_description:={BAXTER}', '-p',
                   'tip_link:=right_gripper')
    lis = listener(ns)
    node = lis.node
    d = load_description(path, tip_link='right_gripper')
    arm = list(d.robot.joint_names)
    q = np.linspace(-0.5, 0.5, len(arm))
    try:
        fk = node.create_client(R.ComputeFK, f'{ns}/dh_kinematics/compute_fk')
        req = R.ComputeFK.Request(fk_link_names=['r_gripper_r_finger'])
        req.robot_state.name, req.robot_state.position = arm, q.tolist()
        res = call(node, fk, req, timeout=60)
        assert res.error_code.val == R.KinematicsErrorCode.INVALID_ROBOT_STATE
        assert 'r_gripper_l_finger_joint' in res.message, res.message
        req.robot_state.name = arm + ['r_gripper_l_finger_joint']
        req.robot_state.position = q.tolist() + [0.01]
        res = call(node, fk, req)
        assert res.error_code.val == R.KinematicsErrorCode.SUCCESS, res.message
        ref = yourdfpy.URDF.load(path, load_meshes=False, build_scene_graph=True,
                                 load_collision_meshes=False)
        cfg = dict(zip(arm, q))
        cfg['r_gripper_l_finger_joint'] = 0.01
        ref.update_cfg({n: cfg.get(n, 0.0) if n not in d.tree.mimic else
                        d.tree.value(n, np.array([cfg.get(v, 0.0) for v in d.tree.variables]))
                        for n in ref.actuated_joint_names})
        T_base = ref.get_transform('r_gripper_r_finger', d.robot.world_frame)
        want = np.linalg.inv(d.robot.T_world_base) @ T_base
        pose = res.pose_stamped[0].pose
        got = transform_from_position_quaternion(
            [pose.position.x, pose.position.y, pose.position.z],
            [pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w])
        assert np.abs(got - want).max() < 1e-12
        mv = node.create_client(GetPositionFK, f'{ns}/dh_kinematics/moveit/compute_fk')
        mreq = GetPositionFK.Request(fk_link_names=['r_gripper_r_finger'])
        js = mreq.robot_state.joint_state
        # the mimic entry's own value (as the stream takes it, and as move_group's
        # RobotState keeps a mimic value set after its leader's): the finger 5 mm along its
        # prismatic axis y from where its leader puts it; a joint the robot lacks ignored
        js.name = arm + ['r_gripper_l_finger_joint', 'r_gripper_r_finger_joint', 'not_ours']
        js.position = q.tolist() + [0.01, -0.015, 1.0]
        mres = call(node, mv, mreq)
        assert mres.error_code.val == 1, mres.error_code.message
        mp = mres.pose_stamped[0].pose.position
        moved = want[:3, 3] + want[:3, :3] @ np.array([0.0, -0.005, 0.0])
        assert np.abs(np.array([mp.x, mp.y, mp.z]) - moved).max() < 1e-12
    finally:
        code, _, err = stop(p)
        assert code == 0, err


def test_an_ik_target_in_a_link_off_the_chain(listener):
    """Baxter's right arm solved for a target given in its torso frame (fixed, off the chain)
    and in its head (moving: known once a joint state names head_pan)."""
    from dh_kinematics.description import load_description
    from dh_kinematics.kinematics import end_pose
    from dh_kinematics.ros.conversions import pose_from_matrix
    path = str(ROBOTS / 'baxter_description/urdf/baxter.urdf')
    d = load_description(path, tip_link='right_gripper')
    ref = yourdfpy.URDF.load(path, load_meshes=False, build_scene_graph=True,
                             load_collision_meshes=False)
    ns = '/rsp_ik'
    p = start_node('-r', f'__ns:={ns}', '-p', f'robot_description:={BAXTER}', '-p',
                   'tip_link:=right_gripper')
    lis = listener(ns)
    node = lis.node
    q = np.array([0.3, -0.4, 0.2, 0.9, -0.3, 0.6, 0.1])
    T_base_goal = d.robot.T_world_base @ end_pose(d.robot, q)       # in the base link
    try:
        ik = node.create_client(R.SolveIK, f'{ns}/dh_kinematics/solve_ik')
        for frame, head_pan in (('torso', None), ('head', 0.4)):
            if head_pan is not None:
                req = R.SolveIK.Request()
                req.target.header.frame_id = frame
                res = call(node, ik, req, timeout=60)
                assert res.error_code.val == R.KinematicsErrorCode.INVALID_ROBOT_STATE
                assert 'head_pan' in res.message, res.message
                assert spin_until(node, lambda: lis.send(['head_pan'], [head_pan], 3) or any(
                    t.child_frame_id == 'head' for m in lis.tf for t in m.transforms), 20)
                ref.update_cfg({n: head_pan if n == 'head_pan' else 0.0
                                for n in ref.actuated_joint_names})
            T_frame = ref.get_transform(frame, d.robot.world_frame)
            req = R.SolveIK.Request()
            req.target.header.frame_id = frame
            req.target.pose = pose_from_matrix(np.linalg.inv(T_frame) @ T_base_goal)
            req.seed.name, req.seed.position = list(d.robot.joint_names), (q + 0.05).tolist()
            res = call(node, ik, req, timeout=60)
            assert res.error_code.val == R.KinematicsErrorCode.SUCCESS, (frame, res.message)
            got = d.robot.T_world_base @ end_pose(d.robot, np.array(res.solution.position))
            assert np.abs(got - T_base_goal).max() < 1e-5, frame
    finally:
        code, _, err = stop(p)
        assert code == 0, err
