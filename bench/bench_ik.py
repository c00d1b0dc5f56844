"""Benchmark IK against roboticstoolbox-python's compiled ik_LM on the same targets and seeds.

Success for every solver is judged here the same way: position error < 1e-6 m, rotation
error < 1e-6 rad and joints within limits. RTB's ``tol`` bounds the squared error, so it is run
with tol = 1e-13 (its default 1e-6 would let ~1 mm through while reporting success).
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_fk import rtb_robot  # noqa: E402, I100
from dh_kinematics import kinematics as kin  # noqa: E402, I201
from dh_kinematics.ik import solve_ik_numeric  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402
from dh_kinematics.transforms import rotation_vector_from_matrix  # noqa: E402

ROBOTS = ('ur5e', 'puma560', 'panda', 'iiwa14')


def ok(robot, q, T):
    """Return the common success test: 1e-6 m, 1e-6 rad, within limits."""
    if q is None or not np.isfinite(q).all():
        return False
    Ts = kin.end_pose(robot, q)
    ang = np.linalg.norm(rotation_vector_from_matrix(Ts[:3, :3].T @ T[:3, :3]))
    return (np.linalg.norm(Ts[:3, 3] - T[:3, 3]) < 1e-6 and ang < 1e-6
            and bool(robot.within_limits(q)))


def run(n=1000, cap=0.005):
    """Return a markdown table: robot, solver, solve rate, median / p95 time."""
    lines = ['| robot | solver | solved | median | p95 |', '|---|---|---|---|---|']
    for name in ROBOTS:
        robot = load_robot(name)
        rng = np.random.default_rng(7)
        lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        Q, seeds = rng.uniform(lo, hi, (n, robot.n)), rng.uniform(lo, hi, (n, robot.n))
        targets = kin.end_pose(robot, Q)
        solvers = {'dh_kinematics numeric (5 ms cap)': lambda T, s: solve_ik_numeric(
            robot, T, seed=s, timeout=cap).q}
        try:
            ets = rtb_robot(robot).ets()
            solvers['RTB ik_LM (C), tol 1e-13'] = lambda T, s: ets.ik_LM(
                T, q0=s, tol=1e-13, joint_limits=True, ilimit=30, slimit=100)[0]
        except ImportError:
            print('# roboticstoolbox not installed', file=sys.stderr)
        for label, solve in solvers.items():
            solve(targets[0], seeds[0])  # warm up
            times, good = [], 0
            for T, s in zip(targets, seeds):
                t0 = time.perf_counter()
                q = solve(T, s)
                times.append(time.perf_counter() - t0)
                good += ok(robot, q, T)
            t = np.array(times) * 1e3
            lines.append(f'| {name} | {label} | {100 * good / n:.1f} % | '
                         f'{np.median(t):.3f} ms | {np.percentile(t, 95):.3f} ms |')
            print(lines[-1], file=sys.stderr, flush=True)
    return '\n'.join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('-n', type=int, default=1000, help='targets per robot')
    args = ap.parse_args(argv)
    print(run(args.n))


if __name__ == '__main__':
    main()
