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

from dh_kinematics.joint_state import JointStateMerger
from dh_kinematics.robot import RobotModelError
from dh_kinematics.robot_yaml import load_robot, robot_from_dict, shipped_robots
from dh_kinematics.testing import HOSTILE, mutate_robot_dict, mutate_urdf, random_joint_state

HERE = os.path.dirname(os.path.abspath(__file__))


def fuzz_yaml(n, rng):
    """Return (cases, accepted, rejected, unexpected exceptions)."""
    bases = [yaml.safe_load(open(load_robot(r).source)) for r in shipped_robots()]
    ok = rej = bad = 0
    for i in range(n):
        if i % 10 == 9:   # a random structure
            data = {'robot': {'name': 'x', 'convention': 'standard',
                              'units': {'length': 'm', 'angle': 'rad'}},
                    'joints': [{k: HOSTILE[int(rng.integers(len(HOSTILE)))]
                                for k in rng.choice(['name', 'type', 'a', 'alpha', 'd', 'theta',
                                                     'frame', 'limits', 'zz'], 5)}
                               for _ in range(int(rng.integers(0, 4)))]}
        else:
            data = copy.deepcopy(bases[int(rng.integers(len(bases)))])
            for _ in range(int(rng.integers(1, 4))):
                try:
                    mutate_robot_dict(rng, data)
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


def fuzz_urdf(n, rng):
    """Mutated URDFs (Baxter, the UR5, a hand-made gripper): (cases, accepted, rejected, bad)."""
    from importlib.metadata import distribution
    from dh_kinematics.description import description_from_urdf
    from dh_kinematics.outputs import output_layout, output_values
    root = distribution('example-robot-data').locate_file(
        'cmeel.prefix/share/example-robot-data/robots')
    bases = [(root / p).read_text() for p in (
        'baxter_description/urdf/baxter.urdf', 'ur_description/urdf/ur5_robot.urdf',
        'panda_description/urdf/panda.urdf')]
    ok = rej = bad = 0
    for _ in range(n):
        text = bases[int(rng.integers(len(bases)))]
        for _ in range(int(rng.integers(1, 4))):
            try:
                text = mutate_urdf(rng, text)
            except Exception:  # noqa: B902 -- the mutation needs well-formed XML
                break
        try:
            d = description_from_urdf(text, source='fuzz.urdf')
            layout = output_layout(d.robot, '', d.frames, d.tree)
            tf, poses = output_values(layout, np.zeros(layout.n_values))
            assert np.isfinite(tf).all() and np.isfinite(poses).all()
            ok += 1
        except (RobotModelError, ValueError):
            rej += 1
        except Exception:  # noqa: B902 -- counted: any other exception is a bug
            bad += 1
    return n, ok, rej, bad


def fuzz_merger(n, rng):
    robot = load_robot('iiwa14')
    m = JointStateMerger(robot)
    acc = bad = 0
    for i in range(n):
        names, vals = random_joint_state(rng, robot)
        try:
            acc += m.update(names, vals, float(i)).accepted
            assert not np.isinf(m.q).any()
        except Exception:  # noqa: B902
            bad += 1
    return n, acc, n - acc, bad


def fuzz_node(n):
    """Run the live-node fuzz tests of test_reliability with n hostile JointStates.

    They send n hostile JointStates and n // 10 hostile SolveIK / ComputeFK requests to a
    node process, check every published pose and answer, and that the node still computes
    FK correctly afterwards. Returns (pytest's exit status, its summary line, seconds).
    """
    import subprocess
    t0 = time.monotonic()
    env = dict(os.environ, DH_KINEMATICS_FUZZ_CASES=str(n))
    proc = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                           '-m', 'ros', '-k', 'fuzz',
                           os.path.join(os.path.dirname(HERE), 'test', 'test_reliability.py')],
                          env=env, capture_output=True, text=True)
    lines = proc.stdout.strip().splitlines()
    return proc.returncode, lines[-1] if lines else proc.stderr[-500:], time.monotonic() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--cases', type=int, default=10_000)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(2026)
    print('| input | cases | accepted | rejected with a message | other exceptions |')
    print('|---|---|---|---|---|')
    for label, f in (('robot YAML', fuzz_yaml), ('URDF (robot_description)', fuzz_urdf),
                     ('JointState (core merger)', fuzz_merger)):
        n, ok, rej, bad = f(args.cases, rng)
        print(f'| {label} | {n} | {ok} | {rej} | {bad} |', flush=True)
    code, summary, dt = fuzz_node(args.cases)
    print(f'\nlive node ({args.cases} hostile JointStates, {args.cases // 10} hostile '
          f'SolveIK/ComputeFK requests; every pose and answer checked by the tests): {summary} '
          f'in {dt:.1f} s')
    return code


if __name__ == '__main__':
    sys.exit(main())
