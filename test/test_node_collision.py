"""avoid_collisions through a real node (issue 39): CollisionObject messages, MoveIt requests.

The node runs example-robot-data's UR5 URDF (its collision meshes by package://) with its
SRDF as ``robot_description_semantic``; a table (a box) is added, moved and removed over the
``collision_object`` topic as MoveIt's scripts publish it. The expected answers come from the
library on the same URDF and the same objects (whose collision verdicts test_collision.py
checks against coal on independently placed meshes).
"""

from importlib.metadata import distribution
import math
import os
import re
import time

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.collision import collision_scene, make_shape, WorldObject
from dh_kinematics.description import load_description
from dh_kinematics.ik import IKStatus, solve_ik
from ros_helpers import call, start_node, stop

pytestmark = pytest.mark.ros
pytest.importorskip('coal')

ERD = str(distribution('example-robot-data').locate_file(
    'cmeel.prefix/share/example-robot-data/robots'))
UR5 = os.path.join(ERD, 'ur_description', 'urdf', 'ur5_robot.urdf')
SRDF = os.path.join(ERD, 'ur_description', 'srdf', 'ur5.srdf')
NS = '/col'
#: The SRDF above leaves out ee_link (its 1 cm box, fixed to wrist_3_link): that pair is
#: always in contact, as MoveIt too would find it; the Setup Assistant marks it Adjacent.
SRDF_TEXT = open(SRDF).read().replace(
    '</robot>', '<disable_collisions link1="wrist_3_link" link2="ee_link" reason="Adjacent"/>'
    '</robot>')
TABLE = (0.0, 0.0, -0.055, 3.0, 3.0, 0.1)        # centre, size: a top 5 mm below the base


def _T(x, y, z):
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


@pytest.fixture(scope='module')
def setup(rclpy_session, tmp_path_factory):
    import rclpy
    from moveit_msgs.msg import CollisionObject
    from moveit_msgs.srv import GetCartesianPath, GetPositionIK
    from dh_kinematics_interfaces.srv import SolveIK
    import yaml
    params = tmp_path_factory.mktemp('col') / 'params.yaml'
    params.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'robot_config': UR5, 'tip_link': 'tool0',
        'robot_description_semantic': SRDF_TEXT}}}))
    proc = start_node('-r', f'__ns:={NS}', '--params-file', str(params))
    node = rclpy.create_node('collision_client')
    pub = node.create_publisher(CollisionObject, f'{NS}/collision_object', 10)
    ik = node.create_client(GetPositionIK, f'{NS}/dh_kinematics/moveit/compute_ik')
    solve = node.create_client(SolveIK, f'{NS}/dh_kinematics/solve_ik')
    path = node.create_client(GetCartesianPath,
                              f'{NS}/dh_kinematics/moveit/compute_cartesian_path')
    assert ik.wait_for_service(timeout_sec=60)
    d = load_description(UR5, tip_link='tool0')
    scene = collision_scene(d, SRDF_TEXT, urdf_path=UR5)
    yield node, proc, pub, (ik, solve, path), d, scene
    node.destroy_node()
    code, _, err = stop(proc)
    assert code == 0, err
    # the refused messages named what was wrong, and the node kept serving
    assert "header.frame_id: unknown frame 'nowhere'" in err, err
    assert 'box x = nan' in err, err
    # the burst's MOVEs queued while the thread waited out its period, and merged
    merged = re.search(r'(\d+) collision_object messages taken, (\d+) MOVEs merged', err)
    assert merged and int(merged.group(2)) > 0, err


def _object(op, oid, frame='world', box=None, pose=(0.0, 0.0, 0.0)):
    from moveit_msgs.msg import CollisionObject
    from shape_msgs.msg import SolidPrimitive
    from geometry_msgs.msg import Pose
    m = CollisionObject()
    m.header.frame_id, m.id, m.operation = frame, oid, op
    m.pose.position.x, m.pose.position.y, m.pose.position.z = pose
    m.pose.orientation.w = 1.0
    if box is not None:
        prim = SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(box[3:]))
        p = Pose()
        p.position.x, p.position.y, p.position.z = box[:3]   # orientation left all zero
        m.primitives, m.primitive_poses = [prim], [p]
    return m


def _ik_request(robot, T, seed, avoid, attached=()):
    from moveit_msgs.srv import GetPositionIK
    from geometry_msgs.msg import PoseStamped
    from dh_kinematics.ros.conversions import pose_from_matrix
    req = GetPositionIK.Request()
    r = req.ik_request
    r.group_name = robot.name
    r.robot_state.joint_state.name = list(robot.joint_names)
    r.robot_state.joint_state.position = [float(v) for v in seed]
    r.robot_state.attached_collision_objects = list(attached)
    r.pose_stamped = PoseStamped(pose=pose_from_matrix(T))
    r.pose_stamped.header.frame_id = robot.base_frame
    r.ik_link_name = robot.frame_names[-1]
    r.avoid_collisions = avoid
    return req


def _q(robot, js):
    return np.array([dict(zip(js.name, js.position))[n] for n in robot.joint_names])


def _case(d, scene):
    """A target whose preferred solution hits the table while another branch is clear."""
    r = d.robot
    rng = np.random.default_rng(5)
    with_table = _with_table(scene)
    for _ in range(500):
        q = rng.uniform(np.maximum(r.lower, -math.pi), np.minimum(r.upper, math.pi))
        T = kin.end_pose(r, q)
        plain = solve_ik(r, T, seed=q)
        if with_table.in_collision(with_table.values_for(q)) is None:
            continue
        avoided = solve_ik(r, T, seed=q, collision=with_table)
        if plain.success and avoided.success and np.allclose(plain.q, q):
            return q, T, plain.q, avoided.q
    raise AssertionError('no case found')


def _with_table(scene, box=TABLE):
    s = scene.with_attached([])
    s.add(WorldObject('table', np.eye(4), (make_shape('box', box[3:], _T(*box[:3])),)))
    return s


def _tool_in_root(scene, q):
    return scene.link_poses.poses(scene.values_for(q))[scene.link_poses.index['tool0']][:3, 3]


def _until(node, client, request, check, timeout=15.0):
    """Call until ``check(response)`` holds (the node takes topic messages asynchronously)."""
    deadline = time.monotonic() + timeout
    while True:
        res = call(node, client, request)
        if check(res) or time.monotonic() > deadline:
            return res
        time.sleep(0.1)


def test_compute_ik_avoids_the_table_then_the_moved_and_removed_table(setup):
    from moveit_msgs.msg import CollisionObject as C, MoveItErrorCodes as M
    node, proc, pub, (ik, _, _), d, scene = setup
    r = d.robot
    q, T, plain, avoided = _case(d, scene)
    deadline = time.monotonic() + 20
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    pub.publish(_object(C.ADD, 'table', box=TABLE))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: np.allclose(_q(r, res.solution.joint_state), avoided, atol=1e-9))
    assert res.error_code.val == M.SUCCESS, res.error_code.message
    np.testing.assert_allclose(_q(r, res.solution.joint_state), avoided, atol=1e-9)
    # avoid_collisions false: the preferred solution, through the table
    res = call(node, ik, _ik_request(r, T, q, False))
    np.testing.assert_allclose(_q(r, res.solution.joint_state), plain, atol=1e-9)
    # bad messages are refused whole: the table stays where it is
    pub.publish(_object(C.MOVE, 'table', frame='nowhere'))
    pub.publish(_object(C.ADD, 'table', box=(0, 0, 0, float('nan'), 1.0, 1.0)))
    time.sleep(0.5)
    res = call(node, ik, _ik_request(r, T, q, True))
    np.testing.assert_allclose(_q(r, res.solution.joint_state), avoided, atol=1e-9)
    # MOVE the table 5 m away (the pose of the object; its shapes follow): the plain answer
    pub.publish(_object(C.MOVE, 'table', pose=(5.0, 0.0, 0.0)))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: np.allclose(_q(r, res.solution.joint_state), plain, atol=1e-9))
    np.testing.assert_allclose(_q(r, res.solution.joint_state), plain, atol=1e-9)
    pub.publish(_object(C.MOVE, 'table', pose=(0.0, 0.0, 0.0)))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: np.allclose(_q(r, res.solution.joint_state), avoided, atol=1e-9))
    np.testing.assert_allclose(_q(r, res.solution.joint_state), avoided, atol=1e-9)
    pub.publish(_object(C.REMOVE, 'table'))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: np.allclose(_q(r, res.solution.joint_state), plain, atol=1e-9))
    np.testing.assert_allclose(_q(r, res.solution.joint_state), plain, atol=1e-9)


def test_every_branch_colliding_answers_no_ik_solution_naming_a_pair(setup):
    """A floor box around the whole arm's reach from z = 0.05: every branch hits it."""
    from moveit_msgs.msg import CollisionObject as C, MoveItErrorCodes as M
    node, proc, pub, (ik, solve, _), d, scene = setup
    r = d.robot
    q = np.array([0.3, -1.2, 1.4, -0.5, 1.1, 0.2])
    T = kin.end_pose(r, q)
    floor = (0.0, 0.0, 0.55, 3.0, 3.0, 1.0)
    expected = solve_ik(r, T, seed=q, collision=_with_table(scene, floor))
    assert expected.status is IKStatus.COLLISION
    pub.publish(_object(C.ADD, 'floor', box=floor))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: res.error_code.val == M.NO_IK_SOLUTION)
    assert res.error_code.val == M.NO_IK_SOLUTION
    assert "hits object 'floor'" in res.error_code.message
    from dh_kinematics_interfaces.srv import SolveIK
    from geometry_msgs.msg import PoseStamped
    from dh_kinematics.ros.conversions import pose_from_matrix
    req = SolveIK.Request(target=PoseStamped(pose=pose_from_matrix(T)), avoid_collisions=True)
    req.seed.name, req.seed.position = list(r.joint_names), [float(v) for v in q]
    out = call(node, solve, req)
    assert out.error_code.val == out.error_code.NO_IK_SOLUTION and 'floor' in out.message
    req.avoid_collisions = False
    out = call(node, solve, req)
    assert out.error_code.val == out.error_code.SUCCESS
    pub.publish(_object(C.REMOVE, 'floor'))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: res.error_code.val == M.SUCCESS)
    assert res.error_code.val == M.SUCCESS


def test_a_burst_of_moves_ends_where_the_last_one_put_the_object(setup):
    """ADD far away, eight MOVEs far away published at once, then a MOVE onto the arm (the
    floor box of the test above, by its pose): the node ends with the last pose (every
    branch hits it), and the earlier MOVEs are merged (counted in the shutdown line)."""
    from moveit_msgs.msg import CollisionObject as C, MoveItErrorCodes as M
    node, proc, pub, (ik, _, _), d, scene = setup
    r = d.robot
    q = np.array([0.3, -1.2, 1.4, -0.5, 1.1, 0.2])
    T = kin.end_pose(r, q)
    box = (0.0, 0.0, 0.0, 3.0, 3.0, 1.0)                 # posed by the object's pose
    pub.publish(_object(C.ADD, 'burst', box=box, pose=(0.0, 0.0, 30.0)))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: res.error_code.val == M.SUCCESS)
    for k in range(8):
        pub.publish(_object(C.MOVE, 'burst', pose=(0.0, 0.0, 20.0 + k)))
    pub.publish(_object(C.MOVE, 'burst', pose=(0.0, 0.0, 0.55)))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: res.error_code.val == M.NO_IK_SOLUTION)
    assert res.error_code.val == M.NO_IK_SOLUTION
    assert "hits object 'burst'" in res.error_code.message
    pub.publish(_object(C.REMOVE, 'burst'))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: res.error_code.val == M.SUCCESS)
    assert res.error_code.val == M.SUCCESS


def test_an_attached_object_in_robot_state_is_checked(setup):
    """A 0.6 m box carried by tool0 reaches the table where the bare arm does not."""
    from moveit_msgs.msg import (AttachedCollisionObject, CollisionObject as C,
                                 MoveItErrorCodes as M)
    node, proc, pub, (ik, _, _), d, scene = setup
    r = d.robot
    q = np.array([0.0, -1.4, 1.6, -1.8, -1.5, 0.0])      # the tool pointing down
    T = kin.end_pose(r, q)
    p = _tool_in_root(scene, q)
    table = (p[0], p[1], p[2] - 0.3, 0.3, 0.3, 0.1)      # its top 25 cm below the tool
    pub.publish(_object(C.ADD, 'table', box=table))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: res.error_code.val == M.SUCCESS)
    assert res.error_code.val == M.SUCCESS
    a = AttachedCollisionObject(link_name='tool0', touch_links=['wrist_3_link', 'ee_link'])
    a.object = _object(C.ADD, 'stick', frame='tool0', box=(0.0, 0.0, 0.3, 0.05, 0.05, 0.6))
    carried = _with_table(scene, table)
    from dh_kinematics.collision import AttachedObject
    stick = AttachedObject('stick', 'tool0', np.eye(4),
                           (make_shape('box', [0.05, 0.05, 0.6], _T(0.0, 0.0, 0.3)),),
                           ('wrist_3_link', 'ee_link'))
    expected = solve_ik(r, T, seed=q, collision=carried.with_attached([stick]))

    def as_expected(res):          # once the node has the table (taken asynchronously)
        if not expected.success:
            return res.error_code.val == M.NO_IK_SOLUTION
        return res.error_code.val == M.SUCCESS and np.allclose(
            _q(r, res.solution.joint_state), expected.q, atol=1e-9)
    res = _until(node, ik, _ik_request(r, T, q, True, [a]), as_expected)
    if expected.success:
        np.testing.assert_allclose(_q(r, res.solution.joint_state), expected.q, atol=1e-9)
        assert carried.in_collision(carried.values_for(q)) is None
    else:
        assert res.error_code.val == M.NO_IK_SOLUTION
        assert "attached object 'stick'" in res.error_code.message
    assert carried.with_attached([stick]).in_collision(carried.values_for(q)) is not None
    pub.publish(_object(C.REMOVE, 'table'))


def test_a_cartesian_path_stops_before_the_table(setup):
    from moveit_msgs.msg import CollisionObject as C, MoveItErrorCodes as M
    from moveit_msgs.srv import GetCartesianPath
    from dh_kinematics.motion import solve_ik_path
    from dh_kinematics.ros.conversions import pose_from_matrix
    node, proc, pub, (ik, _, path), d, scene = setup
    r = d.robot
    q0 = np.array([0.0, -1.4, 1.6, -1.8, -1.5, 0.0])
    T0 = kin.end_pose(r, q0)
    p = _tool_in_root(scene, q0)
    table = (p[0], p[1], p[2] - 0.3, 0.3, 0.3, 0.1)      # its top 25 cm below the tool
    down = T0.copy()
    down[:3, 3] += (r.T_world_base[:3, :3].T if r.T_world_base is not None else np.eye(3)) @ \
        np.array([0.0, 0.0, -0.4])                       # 40 cm down the root's z
    expected = solve_ik_path(r, down[None], q0, max_step=0.01,
                             collision=_with_table(scene, table),
                             rest=scene.values_for(q0))
    assert 0 < expected.fraction < 1 and 'hits' in expected.reason
    pub.publish(_object(C.ADD, 'table', box=table))
    req = GetCartesianPath.Request(group_name=r.name, max_step=0.01, avoid_collisions=True,
                                   link_name=r.frame_names[-1], waypoints=[pose_from_matrix(down)])
    req.header.frame_id = r.base_frame
    req.start_state.joint_state.name = list(r.joint_names)
    req.start_state.joint_state.position = [float(v) for v in q0]
    res = _until(node, path, req, lambda res: res.fraction < 1)
    assert res.error_code.val == M.SUCCESS
    assert res.fraction == pytest.approx(expected.fraction)
    req.avoid_collisions = False
    assert call(node, path, req).fraction == pytest.approx(1.0)
    pub.publish(_object(C.REMOVE, 'table'))


def test_a_message_of_too_many_shapes_is_refused_and_the_world_kept(setup):
    """10^5 primitives in one message (the world holds 10,000 shapes): refused before any is
    built, the table added before it still answers."""
    from moveit_msgs.msg import CollisionObject as C, MoveItErrorCodes as M
    from shape_msgs.msg import SolidPrimitive
    from geometry_msgs.msg import Pose
    node, proc, pub, (ik, _, _), d, scene = setup
    r = d.robot
    q, T, plain, avoided = _case(d, scene)
    pub.publish(_object(C.ADD, 'table', box=TABLE))
    res = _until(node, ik, _ik_request(r, T, q, True),
                 lambda res: np.allclose(_q(r, res.solution.joint_state), avoided, atol=1e-9))
    flood = _object(C.ADD, 'flood')
    pose = Pose()
    pose.orientation.w = 1.0
    flood.primitives = [SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[0.01])] * 100_000
    flood.primitive_poses = [pose] * 100_000
    pub.publish(flood)
    time.sleep(1.0)
    res = call(node, ik, _ik_request(r, T, q, True))
    assert res.error_code.val == M.SUCCESS
    np.testing.assert_allclose(_q(r, res.solution.joint_state), avoided, atol=1e-9)
    pub.publish(_object(C.REMOVE, 'table'))


def test_a_urdf_whose_mesh_is_missing_answers_avoid_collisions_with_the_cause(
        rclpy_session, tmp_path):
    """The UR5's URDF copied away from its meshes: the node runs (FK, IK), and a request with
    avoid_collisions is answered FAILURE naming the missing mesh, never without the check."""
    import rclpy
    from moveit_msgs.msg import MoveItErrorCodes as M
    from moveit_msgs.srv import GetPositionIK
    path = tmp_path / 'ur5_moved.urdf'
    path.write_text(open(UR5).read())
    proc = start_node('-r', '__ns:=/col_broken', '-p', f'robot_config:={path}', '-p',
                      'tip_link:=tool0')
    node = rclpy.create_node('collision_broken_client')
    try:
        ik = node.create_client(GetPositionIK, '/col_broken/dh_kinematics/moveit/compute_ik')
        assert ik.wait_for_service(timeout_sec=60)
        d = load_description(str(path), tip_link='tool0')
        q = np.array([0.3, -1.2, 1.4, -0.5, 1.1, 0.2])
        T = kin.end_pose(d.robot, q)
        res = call(node, ik, _ik_request(d.robot, T, q, True))
        assert res.error_code.val == M.FAILURE
        assert 'no collision model' in res.error_code.message
        assert "mesh 'package://example-robot-data" in res.error_code.message
        res = call(node, ik, _ik_request(d.robot, T, q, False))
        assert res.error_code.val == M.SUCCESS
    finally:
        node.destroy_node()
        code, _, err = stop(proc)
    assert code == 0 and 'no collision model' in err, err


def test_moves_made_moot_by_a_later_one_are_merged():
    """coalesced (the collision_object thread's merge of one take): hand-made sequences."""
    from moveit_msgs.msg import CollisionObject
    from dh_kinematics.ros.scene import coalesced
    A, R, M = CollisionObject.ADD, CollisionObject.REMOVE, CollisionObject.MOVE

    def msg(op, oid, x=0.0, frame='world'):
        m = CollisionObject(id=oid, operation=op)
        m.header.frame_id = frame
        m.pose.position.x, m.pose.orientation.w = x, 1.0
        return m

    def run(*ms):
        kept, dropped = coalesced(list(ms))
        return [(m.operation, m.id, m.pose.position.x) for m in kept], dropped

    # three MOVEs of one box, interleaved with another's: the last of each is kept
    assert run(msg(M, 'a', 1), msg(M, 'b', 2), msg(M, 'a', 3), msg(M, 'b', 4),
               msg(M, 'a', 5)) == ([(M, 'b', 4), (M, 'a', 5)], 3)
    # an ADD between two MOVEs of the object keeps both (the first MOVE is of the old one)
    assert run(msg(M, 'a', 1), msg(A, 'a', 2), msg(M, 'a', 3)) == (
        [(M, 'a', 1), (A, 'a', 2), (M, 'a', 3)], 0)
    # a REMOVE of everything between them too
    assert run(msg(M, 'a', 1), msg(R, ''), msg(M, 'a', 3))[1] == 0
    # another frame: kept (each is resolved when applied)
    assert run(msg(M, 'a', 1, 'tool0'), msg(M, 'a', 3))[1] == 0
    # a MOVE whose pose is not one is kept, to be refused with its message
    bad = msg(M, 'a', 1)
    bad.pose.position.x = float('nan')
    kept, dropped = coalesced([bad, msg(M, 'a', 3)])
    assert dropped == 0 and kept[0] is bad
