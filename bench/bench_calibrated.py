"""IK on calibrated arms: the polished closed form beside the nominal arm's, and what it finds.

For each arm (UR5e, PUMA 560, KUKA KR5, ABB IRB 140, and a hand-made shoulder-point arm) and
each of ``--arms`` calibrations (every URDF joint origin moved by N(0, 0.4 mm) per axis and
turned by N(0, 0.04 deg) about each axis, times ``--scale``; ``dh_kinematics.testing``):

* the solver the plan chose and how far the arm is from its family (deg, mm);
* the median time of ``solve_ik`` on the calibrated arm and on the nominal one, interleaved
  call by call in this process (the ratio is the figure: machines differ 3x day to day), and
  the mean (a few targets near a fold of the ideal arm search around their candidates);
* every solution's pose error by the model's FK (max over all), and the solutions a dense
  multi-start search (300 random starts of the numerical solver per target) finds within the
  limits that ours lack, away from the wrist singularity (|sin q_5| > 0.2) and near it.

``python bench/bench_calibrated.py [--targets 200] [--arms 3] [--scale 1]``
"""

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'test'))

from test_ik_geometric import abb_irb140, shoulder_arm  # noqa: E402, I100

from dh_kinematics.ik import solve_ik  # noqa: E402, I100
from dh_kinematics.ik.route import plan_of  # noqa: E402
from dh_kinematics.kinematics import end_pose  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402
from dh_kinematics.testing import calibrated_urdf  # noqa: E402
from dh_kinematics.urdf import robot_to_urdf  # noqa: E402
from dh_kinematics.urdf_import import robot_from_urdf  # noqa: E402
from helpers import multistart_solutions, same_joints  # noqa: E402


def _arms():
    return [('ur5e', load_robot('ur5e')), ('puma560', load_robot('puma560')),
            ('kuka_kr5', load_robot('kuka_kr5')), ('abb_irb140', abb_irb140()),
            ('shoulder_arm', shoulder_arm())]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--targets', type=int, default=200)
    ap.add_argument('--arms', type=int, default=3, help='calibrations per arm')
    ap.add_argument('--scale', type=float, default=1.0, help='times the errors above')
    ap.add_argument('--check', type=int, default=30, help='targets compared with multi-start')
    args = ap.parse_args()
    pc = time.perf_counter
    print('| arm | solver | from family | nominal | calibrated (median / mean) | x nominal | '
          'worst pose error | multi-start: found / missed (away; near q5 = 0) |')
    print('|---|---|---|---|---|---|---|---|')
    for name, nominal in _arms():
        for seed in range(args.arms):
            rng = np.random.default_rng(seed)
            text = calibrated_urdf(rng, robot_to_urdf(nominal), 4e-4 * args.scale,
                                   math.radians(0.04) * args.scale)
            robot = robot_from_urdf(text)
            plan = plan_of(robot)
            lo, hi = np.maximum(robot.lower, -math.pi), np.minimum(robot.upper, math.pi)
            Q = rng.uniform(lo, hi, (args.targets, robot.n))
            Tn, Tc = end_pose(nominal, Q), end_pose(robot, Q)
            for T in Tc[:10]:
                solve_ik(robot, T)
                solve_ik(nominal, T)
            tn, tc, worst = [], [], 0.0
            for a, b in zip(Tn, Tc):
                t0 = pc()
                solve_ik(nominal, a)
                t1 = pc()
                res = solve_ik(robot, b)
                tc.append(pc() - t1)
                tn.append(t1 - t0)
                for q in res.solutions:
                    E = end_pose(robot, q)
                    worst = max(worst, float(np.abs(E - b).max()))
            found = {True: 0, False: 0}
            missed = {True: 0, False: 0}
            for q, T in zip(Q[:args.check], Tc[:args.check]):
                away = abs(math.sin(q[4])) > 0.2
                res = solve_ik(robot, T)
                ours = [s for s, ok in zip(res.solutions, res.within_limits) if ok]
                for s in multistart_solutions(robot, T, rng):
                    found[away] += 1
                    missed[away] += not any(same_joints(s, o) for o in ours)
            dev = ('-' if plan is None or plan.ideal is None else
                   f'{math.degrees(plan.ideal.angle):.3f} deg, {plan.ideal.offset * 1e3:.2f} mm')
            mn, mc = np.median(tn) * 1e6, np.median(tc) * 1e6
            print(f'| {name} #{seed} | {plan.solver if plan else "numeric"} | {dev} | '
                  f'{mn:.1f} us | {mc:.1f} / {np.mean(tc) * 1e6:.1f} us | {mc / mn:.2f} | '
                  f'{worst:.1e} | {found[True]} / {missed[True]}; {found[False]} / '
                  f'{missed[False]} |')


if __name__ == '__main__':
    main()
