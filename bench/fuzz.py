"""Fuzz campaign (long form of test_reliability / test_robot_yaml): 10,000+ cases per input.

* robot YAML: mutated good files (every shipped robot) and random structures -> a model or a
  RobotModelError, nothing else;
* JointState through the core's merger -> accepted or a reason, never garbage stored;
* SolveIK / ComputeFK requests and JointState messages against a live node -> a defined error
  code or a correct answer; the node must still answer correctly at the end.

    python bench/fuzz.py --cases 10000
"""

import argparse
import copy
import os
import sys
import time

import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), 'test'))

import test_reliability as tr  # noqa: E402, I100
from test_robot_yaml import _mutations  # noqa: E402
from dh_kinematics.joint_state import JointStateMerger  # noqa: E402, I100, I201
from dh_kinematics.robot import RobotModelError  # noqa: E402
from dh_kinematics.robot_yaml import load_robot, robot_from_dict, shipped_robots  # noqa: E402


def fuzz_yaml(n, rng):
    """Return (cases, accepted, rejected, unexpected exceptions)."""
    bases = [yaml.safe_load(open(load_robot(r).source)) for r in shipped_robots()]
    ok = rej = bad = 0
    for i in range(n):
        if i % 10 == 9:   # a random structure
            data = {'robot': {'name': 'x', 'convention': 'standard',
                              'units': {'length': 'm', 'angle': 'rad'}},
                    'joints': [{k: tr.HOSTILE[int(rng.integers(len(tr.HOSTILE)))]
                                for k in rng.choice(['name', 'type', 'a', 'alpha', 'd', 'theta',
                                                     'frame', 'limits', 'zz'], 5)}
                               for _ in range(int(rng.integers(0, 4)))]}
        else:
            data = copy.deepcopy(bases[int(rng.integers(len(bases)))])
            for _ in range(int(rng.integers(1, 4))):
                try:
                    _mutations(rng, data)
                except (KeyError, IndexError, TypeError):
                    break
        try:
            r = robot_from_dict(data, 'fuzz.yaml')
            assert np.isfinite(r.params).all()
            ok += 1
        except RobotModelError:
            rej += 1
        except Exception:  # noqa: B902 -- counted: any other exception is a bug
            bad += 1
    return n, ok, rej, bad


def fuzz_merger(n, rng):
    robot = load_robot('iiwa14')
    m = JointStateMerger(robot)
    acc = bad = 0
    for i in range(n):
        names, vals = tr.random_joint_state(rng, robot)
        try:
            acc += m.update(names, vals, float(i)).accepted
            assert not np.isinf(m.q).any()
        except Exception:  # noqa: B902
            bad += 1
    return n, acc, n - acc, bad


def fuzz_node(n, rng):
    """Drive a live node with n hostile JointStates and n // 10 hostile service requests."""
    import rclpy
    from ros_helpers import start_node, stop
    os.environ.setdefault('ROS_DOMAIN_ID', str(60 + os.getpid() % 40))
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    p = start_node('-r', '__ns:=/fuzz', '-p', 'robot_config:=ur5e')
    rclpy.init()
    c = tr.FuzzClient('/fuzz')
    t0 = time.monotonic()
    robot = load_robot('ur5e')
    for i in range(n):
        names, vals = tr.random_joint_state(rng, robot)
        js = c.JointState(name=names, position=vals)
        js.header.stamp.sec = 1000 + i
        c.pub.publish(js)
        if i % 20 == 0:
            tr.rclpy_spin(c.node)
    time.sleep(0.5)
    tr.rclpy_spin(c.node, 200)
    wrong = sum(not all(tr._pose_ok(q) for q in m.poses) for m in c.poses)
    codes = tr.request_fuzz(c, n // 10, seed=int(rng.integers(1 << 30)))  # asserts inside
    c.node.destroy_node()
    rclpy.try_shutdown()
    code, _, err = stop(p)
    return n, len(c.poses), wrong, sorted(codes), code, time.monotonic() - t0, 'Traceback' in err


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--cases', type=int, default=10_000)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(2026)
    print('| input | cases | accepted | rejected with a message | other exceptions |')
    print('|---|---|---|---|---|')
    for label, f in (('robot YAML', fuzz_yaml), ('JointState (core merger)', fuzz_merger)):
        n, ok, rej, bad = f(args.cases, rng)
        print(f'| {label} | {n} | {ok} | {rej} | {bad} |', flush=True)
    n, published, wrong, codes, code, dt, tb = fuzz_node(args.cases, rng)
    print(f'\nlive node: {n} hostile JointStates and {n // 10} hostile SolveIK/ComputeFK '
          f'requests in {dt:.1f} s; {published} PoseArrays published, {wrong} with a '
          f'non-finite or non-unit pose; every request answered with a defined code (seen: '
          f'{codes}) and correct FK afterwards; exit status after SIGINT {code}; traceback in '
          f'its log: {tb}')
    return 0 if (wrong == 0 and code == 0 and not tb) else 1


if __name__ == '__main__':
    sys.exit(main())
