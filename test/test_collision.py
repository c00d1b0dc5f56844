"""The collision model (issue 39): hand-built scenes, the Panda's and UR5's URDF meshes.

Oracles: distances computed by hand for spheres and boxes; for real meshes, coal called
directly on meshes that trimesh loads, placed by yourdfpy's FK (no code of ours in between);
IK's filtered-out branches are checked to collide by the same oracle.
"""

from importlib.metadata import distribution
import itertools
import json
import math
import os

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.collision import (AttachedObject, collision_scene, CollisionModelError,
                                     make_shape, MAX_WORLD_OBJECTS, WorldObject)
from dh_kinematics.collision.pairs import disabled_from_srdf
from dh_kinematics.description import description_from_urdf, load_description
from dh_kinematics.ik import IKStatus, solve_ik

coal = pytest.importorskip('coal')

ERD = str(distribution('example-robot-data').locate_file(
    'cmeel.prefix/share/example-robot-data/robots'))
PANDA = os.path.join(ERD, 'panda_description', 'urdf', 'panda.urdf')
UR5 = os.path.join(ERD, 'ur_description', 'urdf', 'ur5_robot.urdf')


@pytest.fixture(autouse=True)
def _own_cache(tmp_path, monkeypatch):
    """Computed pairs are cached under XDG_CACHE_HOME: each test starts without a cache."""
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path / 'cache'))


def _at(x=0.0, y=0.0, z=0.0):
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


#: A base with a sphere and an arm link with a sphere at 0.5 m along x, rotated about z.
TWO_SPHERES = """<robot name="two">
  <link name="base"><collision><geometry><sphere radius="0.1"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.5 0 0"/>
    <geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="tip"><collision><origin xyz="0.5 0 0"/>
    <geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1"
    velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="arm"/><child link="tip"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1"
    velocity="1"/></joint>
</robot>"""


def _two(padding=0.0):
    d = description_from_urdf(TWO_SPHERES)
    return d, collision_scene(d, '<robot name="two"/>', padding=padding)


def _sphere(name, r, x, y=0.0, z=0.0):
    return WorldObject(name, _at(x, y, z), (make_shape('sphere', [r]),))


def test_spheres_and_boxes_at_hand_computed_distances():
    """The arm's sphere (r 0.05) at (0.5 cos q1, 0.5 sin q1, 0.2); the tip's frame at
    (0.5, 0, 0.2) for q1 = 0, its box (0.1 m) 0.5 m along its x axis turned by q2 about y:
    world spheres placed at known gaps."""
    d, s = _two()
    s.add(_sphere('ball', 0.1, 0.5, 0.0, 0.2 + 0.05 + 0.1 + 0.03))     # 3 cm above the arm
    v = s.values_for([0.0, 0.0])
    assert s.contacts(v) == []
    dist = {(a, b): x for x, a, b in s.distances(v)}
    assert dist[("link 'arm'", "object 'ball'")] == pytest.approx(0.03, abs=1e-9)
    # the base sphere (r 0.1 at the origin) and the arm's: 0.5 - 0.15 apart in the xy plane,
    # 0.2 in z
    gap = math.hypot(0.5, 0.2) - 0.15
    assert dist[("link 'base'", "link 'arm'")] == pytest.approx(gap, abs=1e-9)
    # q1 = pi/2 carries the arm's sphere to (0, 0.5, 0.2), away from the ball (0.5, 0, 0.38)
    dist = {(a, b): x for x, a, b in s.distances(s.values_for([math.pi / 2, 0.0]))}
    assert dist[("link 'arm'", "object 'ball'")] == pytest.approx(
        math.sqrt(0.5 ** 2 + 0.5 ** 2 + 0.18 ** 2) - 0.15, abs=1e-9)
    # the tip's box (centre (1.0, 0, 0.2) at q2 = 0, half side 0.05) and a sphere 0.02 past it
    s.add(_sphere('near_box', 0.1, 1.0 + 0.05 + 0.1 + 0.02, 0.0, 0.2))
    dist = {(a, b): x for x, a, b in s.distances(v)}
    assert dist[("link 'tip'", "object 'near_box'")] == pytest.approx(0.02, abs=1e-9)
    # q2 = -pi/2 about y turns the tip's box up to (0.5, 0, 0.7): clear of near_box
    s.add(_sphere('overhead', 0.1, 0.5, 0.0, 0.7 + 0.05 + 0.09))         # overlaps by 1 cm
    assert ("link 'tip'", "object 'overhead'") in s.contacts(s.values_for([0.0, -math.pi / 2]))
    assert s.in_collision(s.values_for([0.0, 0.0])) is None


def test_padding_makes_a_near_miss_a_collision():
    for padding, hit in ((0.0, False), (0.02, True)):
        _, s = _two(padding)
        s.add(_sphere('ball', 0.1, 0.5, 0.0, 0.2 + 0.15 + 0.01))
        assert (s.in_collision(s.values_for([0.0, 0.0])) is not None) == hit


def test_planning_scene_operations_and_bad_input_keep_the_old_scene():
    _, s = _two()
    v = s.values_for([0.0, 0.0])
    s.add(_sphere('ball', 0.1, 3.0))
    assert s.in_collision(v) is None
    s.move('ball', _at(0.5, 0.0, 0.2))                      # onto the arm's sphere
    assert s.in_collision(v) == "link 'arm' hits object 'ball'"
    s.append(_sphere('ball', 0.01, 3.0, 0.0, 0.2))          # a second shape, the pose kept
    assert len(s.objects['ball'].shapes) == 2
    assert np.allclose(s.objects['ball'].T_root_object, _at(0.5, 0.0, 0.2))
    s.remove('ball')
    assert s.objects == {} and s.in_collision(v) is None
    s.add(_sphere('a', 0.1, 3.0))
    s.add(_sphere('b', 0.1, 4.0))
    s.remove()
    assert s.objects == {}
    s.add(_sphere('keep', 0.1, 3.0))
    with pytest.raises(CollisionModelError, match=r'sphere radius = nan'):
        s.add(WorldObject('bad', np.eye(4), (make_shape('sphere', [float('nan')]),)))
    with pytest.raises(CollisionModelError, match=r'box z = -1.0'):
        make_shape('box', [1, 1, -1])
    with pytest.raises(CollisionModelError, match="MOVE of 'ghost'"):
        s.move('ghost', np.eye(4))
    with pytest.raises(CollisionModelError, match="REMOVE of 'ghost'"):
        s.remove('ghost')
    many = {f'o{k}': _sphere(f'o{k}', 0.01, 5.0 + k) for k in range(MAX_WORLD_OBJECTS + 1)}
    with pytest.raises(CollisionModelError, match='at most 1000 objects'):
        s._commit({**s.objects, **many})
    assert list(s.objects) == ['keep']


def test_a_scene_changed_step_by_step_checks_as_one_built_at_once():
    """A seeded run of ADD, MOVE, APPEND and REMOVE (each keeps the unchanged objects' placed
    shapes, a MOVE places the moved one's alone) and an attached object: after every step
    the distances of every pair equal those of a scene built afresh from the same objects."""
    rng = np.random.default_rng(11)
    _, s = _two()
    carried = AttachedObject('cup', 'tip', _at(0.5, 0.0, 0.1), (make_shape('sphere', [0.04]),))
    for step in range(60):
        ids = list(s.objects)
        op = rng.integers(4) if ids else 0
        x, y, z = rng.uniform(-1.2, 1.2, 3)
        if op == 0:
            s.add(_sphere(f'o{step}', rng.uniform(0.02, 0.2), x, y, z))
        elif op == 1:
            s.move(ids[rng.integers(len(ids))], _at(x, y, z))
        elif op == 2:
            s.append(WorldObject(ids[rng.integers(len(ids))], _at(x, y, z),
                                 (make_shape('box', rng.uniform(0.02, 0.3, 3)),)))
        else:
            s.remove(ids[rng.integers(len(ids))])
        scene = s.with_attached([carried]) if step % 3 == 0 else s
        _, fresh = _two()
        fresh.set_objects(s.objects)
        if scene is not s:
            fresh = fresh.with_attached([carried])
        v = s.values_for(rng.uniform(-3, 3, 2))
        got, want = scene.distances(v), fresh.distances(v)
        assert [(a, b) for _, a, b in got] == [(a, b) for _, a, b in want]
        assert [d for d, _, _ in got] == pytest.approx([d for d, _, _ in want], abs=1e-12)
        assert scene.contacts(v) == fresh.contacts(v)


def test_an_attached_object_hits_the_world_and_touches_its_link():
    _, s = _two()
    v = s.values_for([0.0, 0.0])
    tool = AttachedObject('tool', 'tip', _at(0.5, 0.0, 0.0), (make_shape('box', [0.2] * 3),))
    carried = s.with_attached([tool])                        # overlaps the tip's own box
    assert carried.in_collision(v) is None and s.attached == {}
    # the tool (0.2 m) at (1.0, 0, 0.2): a sphere 2 cm into its top, 3 cm above the tip's box
    carried.add(_sphere('wall', 0.1, 1.0, 0.0, 0.2 + 0.1 + 0.08))
    hit = carried.contacts(v)
    assert hit == [("attached object 'tool'", "object 'wall'")]
    strict = s.with_attached([AttachedObject('tool', 'arm', _at(1.0), tool.shapes)])
    assert strict.in_collision(v) == "link 'tip' hits attached object 'tool'"


def test_srdf_pairs_and_computed_pairs():
    d = description_from_urdf(TWO_SPHERES)
    srdf = ('<robot name="two"><disable_collisions link1="base" link2="arm" reason="Adjacent"/>'
            '<disable_collisions link1="base" link2="nowhere" reason="Never"/></robot>')
    assert disabled_from_srdf(srdf, ['base', 'arm', 'tip']) == {
        frozenset(('base', 'arm')): 'Adjacent'}
    with pytest.raises(CollisionModelError, match='malformed XML'):
        disabled_from_srdf('<robot>', ['base'])
    with pytest.raises(CollisionModelError, match='document type declaration'):
        disabled_from_srdf('<!DOCTYPE r [<!ENTITY a "aaaa">]><robot>&a;</robot>', ['base'])
    with pytest.raises(CollisionModelError, match='needs link1 and link2'):
        disabled_from_srdf('<robot><disable_collisions link1="base"/></robot>', ['base'])
    # computed: base-arm and arm-tip adjacent; q2 near +-3 rad folds the tip's box back onto
    # the base's sphere (centre about (0.005, 0, 0.13) at q2 = 3), so base-tip is checked
    s = collision_scene(d, '', samples=300)
    assert s.disabled[frozenset(('base', 'arm'))] == 'Adjacent'
    assert s.disabled[frozenset(('arm', 'tip'))] == 'Adjacent'
    assert s.checked_pairs() == [('base', 'tip')]
    # with q2 within +-1 rad the box stays beyond (0.77, 0, -0.22) of the base: never
    narrow = TWO_SPHERES.replace('<axis xyz="0 1 0"/><limit lower="-3" upper="3"',
                                 '<axis xyz="0 1 0"/><limit lower="-1" upper="1"')
    s = collision_scene(description_from_urdf(narrow), '', samples=300)
    assert s.disabled[frozenset(('base', 'tip'))] == 'Never' and s.checked_pairs() == []
    logs = []
    again = collision_scene(description_from_urdf(narrow), '', samples=300, log=logs.append)
    assert again.disabled == s.disabled
    assert 'cached' in logs[0] and '0 checked of 3; disabled: 2 Adjacent, 1 Never' in logs[0]


def test_a_mesh_that_does_not_exist_or_does_not_load_is_named(tmp_path):
    urdf = TWO_SPHERES.replace('<sphere radius="0.05"/>', '<mesh filename="{}"/>')
    with pytest.raises(CollisionModelError, match=r"link 'arm' collision 0: mesh .*missing"):
        collision_scene(description_from_urdf(urdf.format('file:///nowhere/missing.stl')), '')
    bad = tmp_path / 'bad.stl'
    bad.write_text('solid nothing\nthis is not an STL\n')
    with pytest.raises(CollisionModelError, match='does not load|no triangles'):
        collision_scene(description_from_urdf(urdf.format(f'file://{bad}')), '')


def test_a_yaml_robot_has_no_links_to_collide():
    with pytest.raises(ValueError, match='no links to collide'):
        collision_scene(load_description('ur5e'), '')


# -- real meshes, against coal on independently placed geometry ---------------------------

def _oracle(path, description, scene, mesh_base=None):
    """Return contacts(values, world): the link pairs (and link-object pairs) in collision by
    coal on trimesh's meshes and yourdfpy's boxes, placed by yourdfpy's FK."""
    trimesh = pytest.importorskip('trimesh')
    yourdfpy = pytest.importorskip('yourdfpy')
    from dh_kinematics.meshes import resolve_mesh_path
    base = mesh_base or path
    model = yourdfpy.URDF.load(path, load_meshes=False, build_scene_graph=True,
                               load_collision_meshes=False,
                               filename_handler=lambda f: resolve_mesh_path(f, base))
    shapes = []
    for name, link in model.link_map.items():
        for c in link.collisions:
            T = np.eye(4) if c.origin is None else c.origin
            if c.geometry.box is not None:
                shapes.append((name, coal.Box(*c.geometry.box.size), T))
                continue
            m = trimesh.load(resolve_mesh_path(c.geometry.mesh.filename, base), force='mesh')
            bvh = coal.BVHModelOBBRSS()
            bvh.beginModel(len(m.faces), len(m.vertices))
            bvh.addVertices(np.asarray(m.vertices, float))
            bvh.addTriangles(np.asarray(m.faces, np.int64))
            bvh.endModel()
            shapes.append((name, bvh, T))
    names = description.tree.values

    def contacts(values, world=()):
        model.update_cfg({n: float(v) for n, v in zip(names, values)
                          if n in model.actuated_joint_names})
        placed = []
        for link, g, T in shapes:
            M = model.get_transform(link, model.base_link) @ T
            placed.append((link, coal.CollisionObject(g, coal.Transform3s(M[:3, :3], M[:3, 3]))))
        checked = {frozenset(p) for p in scene.checked_pairs()}
        out = set()
        for (a, oa), (b, ob) in itertools.combinations(placed, 2):
            if frozenset((a, b)) in checked and frozenset((a, b)) not in out:
                if coal.collide(oa, ob, coal.CollisionRequest(), coal.CollisionResult()):
                    out.add(frozenset((a, b)))
        for name, g, M in world:
            o = coal.CollisionObject(g, coal.Transform3s(M[:3, :3], M[:3, 3]))
            for link, obj in placed:
                if coal.collide(obj, o, coal.CollisionRequest(), coal.CollisionResult()):
                    out.add(frozenset((link, name)))
        return out
    return contacts


def _names(pair_names):
    return {frozenset(n.split("'")[1] for n in pair) for pair in pair_names}


@pytest.mark.parametrize('path,tip,srdf', [(PANDA, 'panda_hand', 'panda_description/srdf/'
                                            'panda.srdf'), (UR5, 'tool0', None)])
def test_real_meshes_collide_as_coal_on_yourdfpy_poses_says(path, tip, srdf):
    """300 random in-limit configurations (about a third in self-collision) and a table: the
    pairs in contact equal the oracle's."""
    d = load_description(path, tip_link=tip)
    text = open(os.path.join(ERD, srdf)).read() if srdf else ''
    s = collision_scene(d, text, urdf_path=path, samples=500)
    table = make_shape('box', [1.0, 1.0, 0.1])
    s.add(WorldObject('table', _at(0.6, 0.0, 0.3), (table,)))
    oracle = _oracle(path, d, s)
    world = [('table', coal.Box(1.0, 1.0, 0.1), _at(0.6, 0.0, 0.3))]
    rng = np.random.default_rng(39)
    tree = d.tree
    lo = np.maximum(tree.lower[:len(tree.variables)], -math.pi)
    hi = np.minimum(tree.upper[:len(tree.variables)], math.pi)
    hits = 0
    for _ in range(300):
        v = tree.with_mimic(rng.uniform(lo, hi))
        ours = _names(s.contacts(v))
        assert ours == oracle(v, world), v
        hits += bool(ours)
    assert 30 < hits < 290


def test_ik_avoids_the_table_and_the_dropped_branches_collide():
    """UR5 (closed form, up to 8 branches) on a table, its top 5 mm below the base: the
    answer is collision-free by the oracle, and every in-limit branch it skipped collides by
    it."""
    d = load_description(UR5, tip_link='tool0')
    r = d.robot
    s = collision_scene(d, '', urdf_path=UR5, samples=500)
    s.add(WorldObject('table', _at(0.0, 0.0, -0.055), (make_shape('box', [3.0, 3.0, 0.1]),)))
    oracle = _oracle(UR5, d, s)
    world = [('table', coal.Box(3.0, 3.0, 0.1), _at(0.0, 0.0, -0.055))]
    rng = np.random.default_rng(3)
    filtered = collided = clear = 0
    for _ in range(150):
        q = rng.uniform(np.maximum(r.lower, -math.pi), np.minimum(r.upper, math.pi))
        T = kin.end_pose(r, q)
        plain = solve_ik(r, T, seed=q)
        res = solve_ik(r, T, seed=q, collision=s, all_free=True)
        first = solve_ik(r, T, seed=q, collision=s)          # checked until one is free
        assert res.solver.endswith('+collision') and first.status is res.status
        if res.success:
            np.testing.assert_array_equal(first.solution_array, res.solution_array[:1])
        in_limits = [p for p, ok in zip(plain.solutions, plain.within_limits) if ok]
        kept = res.solutions if res.success else []
        for p in kept:
            assert not oracle(s.values_for(p), world)
        dropped = [p for p in in_limits if not any(np.allclose(p, k) for k in kept)]
        for p in dropped:
            assert oracle(s.values_for(p), world)
        filtered += len(dropped)
        clear += bool(kept) and bool(dropped)
        if res.status is IKStatus.COLLISION:
            collided += 1
            assert 'hits' in res.message and 'every solution collides' in res.message
    assert filtered > 50 and collided > 3 and clear > 20


def test_the_collide_command_prints_the_pairs_and_the_distance(capsys):
    """A folded Panda (exit 1, the pairs the oracle finds), a clear one (exit 0, the nearest
    pair at the distance coal gives on the oracle's placement), and bad input (exit 2)."""
    from dh_kinematics.cli import main
    srdf = os.path.join(ERD, 'panda_description', 'srdf', 'panda.srdf')
    d = load_description(PANDA, tip_link='panda_hand')
    s = collision_scene(d, open(srdf).read(), urdf_path=PANDA)
    oracle = _oracle(PANDA, d, s)
    folded, clear = [0, 1.5, 0, -3, 0, 0, 0], [0, 0, 0, -2, 0, 2, 0]
    base = ['collide', PANDA, '--tip-link', 'panda_hand', '--srdf', srdf, '--json', '--q']
    assert main(base + [str(v) for v in folded]) == 1
    out = json.loads(capsys.readouterr().out)
    assert _names(out['contacts']) == oracle(s.values_for(folded)) != set()
    assert out['min_distance'] <= 0
    assert main(base + [str(v) for v in clear]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['contacts'] == [] and not oracle(s.values_for(clear))
    assert out['min_distance'] == pytest.approx(s.distances(s.values_for(clear))[0][0])
    assert 0 < out['min_distance'] < 0.5
    assert main(['collide', 'ur5e', '--q', '0', '0', '0', '0', '0', '0']) == 2
    assert 'no collision geometry' in capsys.readouterr().err
    assert main(base + ['0', '1']) == 2
    assert 'give the 7 chain joints or all 8 joints' in capsys.readouterr().err
    assert main(base + ['0', '0', '0', 'nan', '0', '0', '0']) == 2
    assert '--q: values must be finite' in capsys.readouterr().err


def test_the_view_draws_the_links_in_contact():
    """A folded Panda in the browser view: the links drawn in red are those in the pairs the
    oracle finds; unfolded, none."""
    pytest.importorskip('viser')
    from test_view import free_port
    from dh_kinematics.view import serve
    srdf = os.path.join(ERD, 'panda_description', 'srdf', 'panda.srdf')
    d = load_description(PANDA, tip_link='panda_hand')
    s = collision_scene(d, open(srdf).read(), urdf_path=PANDA)
    oracle = _oracle(PANDA, d, s)
    server, view = serve(d.robot, port=free_port(), description=d, collision=s)
    try:
        view.set_q(np.array([0, 1.5, 0, -3, 0, 0, 0], dtype=float))
        links = {n for pair in oracle(view.values) for n in pair}
        assert view.contacts.in_contact == links != set()
        assert set(view.contacts._handles) == links
        assert 'in contact: ' in view.contact_status.content
        view.set_q(np.array([0, 0, 0, -2, 0, 2, 0], dtype=float))
        assert view.contacts.in_contact == set() and view.contacts._handles == {}
        assert view.contact_status.content == 'no contact'
    finally:
        server.stop()


def _pose_error(robot, q, T):
    """The larger of the position error (m) and the rotation matrices' difference (Frobenius)."""
    P = kin.end_pose(robot, q)
    return max(float(np.linalg.norm(P[:3, 3] - T[:3, 3])),
               float(np.linalg.norm(P[:3, :3] - T[:3, :3])))


def _table_scene(path, tip, srdf=None, z=-0.055, mesh_base=None):
    d = load_description(path, tip_link=tip)
    text = open(os.path.join(ERD, srdf)).read() if srdf else ''
    s = collision_scene(d, text, urdf_path=mesh_base or path, samples=500)
    s.add(WorldObject('table', _at(0.0, 0.0, z), (make_shape('box', [3.0, 3.0, 0.1]),)))
    return d, s, [('table', coal.Box(3.0, 3.0, 0.1), _at(0.0, 0.0, z))]


def test_a_free_joint_arm_searches_its_free_joint_for_a_collision_free_answer():
    """The Panda (joint 7 free) beside a low box: configurations that hit the box, seeded
    with themselves (the plain answer hits it): the answer reaches the target and is
    collision-free by the oracle, found at another value of joint 7, or COLLISION."""
    d, s, world = _table_scene(PANDA, 'panda_hand', 'panda_description/srdf/panda.srdf')
    s.set_objects({})
    box = make_shape('box', [0.6, 0.6, 0.1])
    s.add(WorldObject('table', _at(0.55, 0.0, 0.07), (box,)))
    world = [('table', coal.Box(0.6, 0.6, 0.1), _at(0.55, 0.0, 0.07))]
    oracle = _oracle(PANDA, d, s)
    r = d.robot
    rng = np.random.default_rng(7)
    cases = answered = 0
    while cases < 15:
        q = rng.uniform(r.lower, r.upper)
        hits = oracle(s.values_for(q), world)
        hand = {'panda_link6', 'panda_link7', 'panda_hand', 'panda_leftfinger',
                'panda_rightfinger'}
        if not hits or oracle(s.values_for(q)) or any(hand & p for p in hits):
            continue                         # the arm (not the hand at the target) on the box
        cases += 1
        T = kin.end_pose(r, q)
        plain = solve_ik(r, T, seed=q)
        assert plain.success and oracle(s.values_for(plain.q), world)    # the seed's own
        res = solve_ik(r, T, seed=q, collision=s, timeout=0.5)
        if res.success:
            answered += 1
            assert _pose_error(r, res.q, T) < 1e-9
            assert not oracle(s.values_for(res.q), world)
        else:
            assert res.status is IKStatus.COLLISION and 'hits' in res.message
    assert answered >= 5


def test_the_numerical_solver_is_re_seeded_until_an_answer_is_collision_free(tmp_path):
    """The UR5 with joint 3's origin turned 5 deg (no closed form: numeric:lm) on a table:
    every answer reaches the target and is collision-free by the oracle."""
    text = open(UR5).read().replace(
        '<joint name="elbow_joint" type="revolute">\n    <parent link="upper_arm_link"/>\n'
        '    <child link="forearm_link"/>\n    <origin rpy="0.0 0.0 0.0"',
        '<joint name="elbow_joint" type="revolute">\n    <parent link="upper_arm_link"/>\n'
        '    <child link="forearm_link"/>\n    <origin rpy="0.0873 0.0 0.0"')
    assert text != open(UR5).read()
    path = str(tmp_path / 'ur5_tilted.urdf')          # its meshes found beside UR5's
    with open(path, 'w') as f:
        f.write(text)
    d, s, world = _table_scene(path, 'tool0', mesh_base=UR5)
    oracle = _oracle(path, d, s, mesh_base=UR5)
    r = d.robot
    rng = np.random.default_rng(11)
    cases = answered = reseeded = 0
    while cases < 10:
        q = rng.uniform(np.maximum(r.lower, -math.pi), np.minimum(r.upper, math.pi))
        if oracle(s.values_for(q), world):
            continue                                   # a collision-free solution exists
        cases += 1
        T = kin.end_pose(r, q)
        seed = rng.uniform(np.maximum(r.lower, -math.pi), np.minimum(r.upper, math.pi))
        plain = solve_ik(r, T, seed=seed)
        assert plain.solver.startswith('numeric')
        res = solve_ik(r, T, seed=seed, collision=s, timeout=1.0, rng=np.random.default_rng(0))
        if res.success:
            answered += 1
            assert _pose_error(r, res.q, T) < 1e-6
            assert not oracle(s.values_for(res.q), world)
            reseeded += plain.success and bool(oracle(s.values_for(plain.q), world))
    assert answered >= 9 and reseeded >= 2
