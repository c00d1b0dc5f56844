"""JointStateMerger policy: merging, rejection reasons, stamps, limits (no ROS)."""

import math

import numpy as np

from dh_kinematics.joint_state import JointStateMerger
from dh_kinematics.robot_yaml import load_robot


def _merger(**kw):
    return JointStateMerger(load_robot('ur5e'), **kw)


def test_partial_messages_merge_and_the_latest_wins():
    m = _merger()
    names = m.robot.joint_names
    assert m.update(names[:3], [0.1, 0.2, 0.3], 1.0).accepted
    assert not m.complete and m.missing == list(names[3:])
    res = m.update(['gripper', *names[3:]], [9.0, 0.4, 0.5, 0.6], 1.0)
    assert res.accepted and res.unknown == ['gripper'] and res.updated == [3, 4, 5]
    np.testing.assert_array_equal(m.q, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    # the same layout again (the cached mapping), then a reordered one
    assert m.update(names[:3], [1.1, 1.2, 1.3], 2.0).accepted
    assert m.update(names[2::-1], [2.3, 2.2, 2.1], 3.0).accepted
    np.testing.assert_array_equal(m.q, [2.1, 2.2, 2.3, 0.4, 0.5, 0.6])


def test_rejections_name_the_field_and_value():
    m = _merger()
    n = list(m.robot.joint_names)
    cases = [
        (([], [], 1.0), 'empty JointState'),
        ((n[:2], [0.0], 1.0), 'name has 2 entries but position has 1'),
        (([n[0], n[0]], [0.0, 0.0], 1.0), f'joint name {n[0]!r} appears twice'),
        (([n[0], n[1]], [0.0, math.nan], 1.0), f'position of joint {n[1]!r} is nan'),
        ((['a', 'b'], [0.0, 0.0], 1.0), 'no joint of this robot'),
    ]
    for args, reason in cases:
        res = m.update(*args)
        assert not res.accepted and reason in res.reason, (args, res.reason)
    assert np.isnan(m.q).all()          # nothing stored by a rejected message
    # a NaN after the layout is cached is still caught, and names the joint
    assert m.update(n[:2], [0.0, 0.0], 1.0).accepted
    res = m.update(n[:2], [math.inf, 0.0], 2.0)
    assert not res.accepted and f'position of joint {n[0]!r} is inf' in res.reason
    assert m.q[0] == 0.0


def test_stamps_backwards_are_rejected_unless_a_clock_reset():
    m = _merger(reset_after=1.0)
    n = m.robot.joint_names
    assert m.update(n, [0.0] * 6, 10.0).accepted
    res = m.update(n, [0.1] * 6, 9.5)
    assert not res.accepted and 'older than the last accepted' in res.reason
    res = m.update(n, [0.2] * 6, 2.0)               # 8 s back: a restart
    assert res.accepted and res.clock_reset and (m.q == 0.2).all()


def test_positions_outside_the_limits_are_kept_and_reported():
    m = _merger()
    n = m.robot.joint_names
    q = [0.0, 0.0, 4.0, 0.0, 0.0, -7.0]            # elbow limit +-pi, wrist 3 +-2 pi
    res = m.update(n, q, 1.0)
    assert res.accepted and m.q.tolist() == q
    assert res.out_of_limits == ['elbow_joint=4', 'wrist_3_joint=-7']


def test_remapped_names():
    m = _merger(remap={'arm_elbow': 'elbow_joint'})
    res = m.update(['arm_elbow', 'elbow_joint'], [0.5, 0.7], 1.0)
    assert res.accepted and res.updated == [2] and res.unknown == ['elbow_joint']
    assert m.q[2] == 0.5


def test_chain_velocities_are_taken_in_chain_order_or_not_at_all():
    """The chain's velocities, reordered as the chain's joints, when the message names them
    all with one finite velocity each; none otherwise (the positions are merged all the same):
    too few, NaN, inf, not numbers, not all of the chain named. Huge finite ones (their sum
    past the largest double) are taken as they are.
    """
    from array import array
    m = _merger()
    names = list(m.robot.joint_names)
    order = [3, 0, 5, 1, 4, 2]
    shuffled = [names[k] for k in order] + ['gripper']
    v = [0.1 * (k + 1) for k in range(7)]
    res = m.update(shuffled, [0.0] * 7, 1.0, array('d', v))
    assert res.accepted and res.names_chain
    want = np.empty(6)
    want[order] = v[:6]
    np.testing.assert_array_equal(res.chain_velocity, want)
    # (a non-finite velocity of the gripper, not on the chain, leaves the chain's as they are)
    assert m.update(shuffled, [0.0] * 7, 1.5, v[:6] + [math.inf]).chain_velocity is not None
    for t, bad in enumerate([v[:6], v[:5] + [math.nan, 0.0], [math.inf] + v[1:],
                             ['a'] * 7, [None] * 7, [1j] * 7], start=2):
        res = m.update(shuffled, [0.0] * 7, float(t), bad)
        assert res.accepted and res.chain_velocity is None, bad
    np.testing.assert_array_equal(m.update(shuffled, [0.0] * 7, 19.0, [1e308] * 7).chain_velocity,
                                  np.full(6, 1e308))
    res = m.update(names[:3], [0.0] * 3, 20.0, [1.0] * 3)
    assert res.accepted and res.names_chain and res.chain_velocity is None
