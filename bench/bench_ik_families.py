"""Closed-form IK per family: one solve_ik call and the batch per target, median of rounds.

For two builds side by side, run it through ``bench_builds.py`` several times (the builds
then alternate, so the machine's drift falls on both)::

    git worktree add /tmp/base main && (cd /tmp/base && python setup.py build_ext --inplace)
    for i in 1 2 3; do python bench/bench_builds.py --base /tmp/base bench_ik_families.py; done

Arms: the shipped robots with a closed form (one per family they cover) and the arms of
``test/test_ik_geometric.py`` the families' tests use, 500 random in-limit targets each, seeds
0.1 rad from the configuration; single calls with the default tolerances
(``solve_ik(robot, T, seed)``), the batch with ``solve_ik_batch`` over all 500 in one call
(its threads; per target). Prints one row per arm: family, single median and batch per
target in microseconds.
"""

import importlib.util
import os
import sys
import time

import numpy as np

ARMS = ('ur5e', 'ur10e', 'puma560', 'kuka_kr5', 'stanford_arm', 'scara', 'spong_planar_elbow',
        'spong_cylindrical')
TEST_ARMS = ('ur3_slanted', 'ur3_modified', 'kr5_modified', 'abb_irb140', 'shoulder_arm',
             'base_wrist_4_5', 'base_wrist_5_6', 'kr5_slanted_wrist')


def arms():
    """Return [(label, robot)]."""
    import dh_kinematics
    from dh_kinematics.robot_yaml import load_robot
    root = os.path.dirname(os.path.dirname(os.path.abspath(dh_kinematics.__file__)))
    out = [(name, load_robot(name)) for name in ARMS]
    spec = importlib.util.spec_from_file_location(
        'bench_arms', os.path.join(root, 'test', 'test_ik_geometric.py'))
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, os.path.join(root, 'test'))
    spec.loader.exec_module(mod)
    return out + [(name, getattr(mod, name)()) for name in TEST_ARMS]


def measure(robot, rng, n=500, rounds=9):
    """Return (single median, batch per target) in microseconds."""
    from dh_kinematics.ik import solve_ik, solve_ik_batch
    from dh_kinematics.kinematics import end_pose
    lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
    Q = rng.uniform(lo, hi, (n, robot.n))
    T = end_pose(robot, Q)
    S = np.clip(Q + rng.normal(0.0, 0.1, Q.shape), robot.lower, robot.upper)
    for k in range(20):
        solve_ik(robot, T[k], seed=S[k])
    solve_ik_batch(robot, T, seeds=S)
    single, batch = [], []
    for _ in range(rounds):
        t = []
        for k in range(n):
            t0 = time.perf_counter()
            solve_ik(robot, T[k], seed=S[k])
            t.append(time.perf_counter() - t0)
        single.append(np.median(t))
        t0 = time.perf_counter()
        solve_ik_batch(robot, T, seeds=S)
        batch.append((time.perf_counter() - t0) / n)
    return 1e6 * float(np.median(single)), 1e6 * float(np.median(batch))


def main():
    from dh_kinematics.ik import structure
    rng = np.random.default_rng(38)
    print(f'{"arm":22s} {"family":28s} {"single us":>10s} {"batch us":>9s}')
    for label, robot in arms():
        s, b = measure(robot, rng)
        print(f'{label:22s} {str(structure(robot)):28s} {s:10.2f} {b:9.3f}')


if __name__ == '__main__':
    main()
