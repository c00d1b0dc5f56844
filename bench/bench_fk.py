"""Benchmark FK of all frames, the Jacobian and batch FK against peer libraries.

Robots: UR5e, Panda, iiwa14 from config/. Every peer is built from the same DH table (RTB's
DHRobot / its compiled ETS) or from our URDF export (pinocchio, kinpy, ikpy), and gets the same
configurations in the same process. Ratios are peer time / our time (> 1: we are faster).
"""

import argparse
import os
import sys
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import best_time, ratio_table  # noqa: E402
from dh_kinematics import kinematics as kin  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402
from dh_kinematics.urdf import robot_to_urdf  # noqa: E402

ROBOTS = ('ur5e', 'panda', 'iiwa14')


def rtb_robot(robot):
    import roboticstoolbox as rtb
    links = []
    for j in robot.joints:
        cls = {(False, False): rtb.RevoluteDH, (False, True): rtb.PrismaticDH,
               (True, False): rtb.RevoluteMDH, (True, True): rtb.PrismaticMDH}[
            (robot.modified, j.is_prismatic)]
        kw = dict(a=j.a, alpha=j.alpha, qlim=[j.lower, j.upper])
        if j.is_prismatic:
            kw.update(theta=j.theta, offset=j.d)
        else:
            kw.update(d=j.d, offset=j.theta)
        links.append(cls(**kw))
    tool = robot.T_n_tool if robot.T_n_tool is not None else np.eye(4)
    from spatialmath import SE3
    return rtb.DHRobot(links, name=robot.name, tool=SE3(tool, check=False))


def pinocchio_model(robot):
    """Return (pinocchio model from our URDF export, frame id of the end frame)."""
    import pinocchio as pin
    model = pin.buildModelFromXML(robot_to_urdf(robot))
    return model, model.getFrameId(robot.frame_names[-1])


def ikpy_chain(robot):
    """Return (ikpy chain from our URDF export, mask of its active links)."""
    import ikpy.chain
    import tempfile
    with tempfile.NamedTemporaryFile('w', suffix='.urdf', delete=False) as f:
        f.write(robot_to_urdf(robot))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            chain = ikpy.chain.Chain.from_urdf_file(f.name, base_elements=[robot.base_frame])
    finally:
        os.unlink(f.name)
    active = np.array([lk.joint_type != 'fixed' for lk in chain.links])
    chain.active_links_mask = active
    return chain, active


def peers_for(robot, q, Q):
    """Return {peer: {op: callable or None}} for the peers that are installed."""
    out = {}
    try:
        r = rtb_robot(robot)
        ets = r.ets()
        out['RTB DHRobot'] = {'fk all frames': lambda: r.fkine_all(q), 'jacobian':
                              lambda: r.jacob0(q), 'batch fk (end frame)': lambda: r.fkine(Q)}
        out['RTB ETS (C)'] = {'fk all frames': None, 'fk end frame': lambda: ets.fkine(q),
                              'jacobian': lambda: ets.jacob0(q),
                              'batch fk (end frame)': lambda: ets.fkine(Q)}
    except ImportError as exc:
        print(f'# roboticstoolbox not installed ({exc})', file=sys.stderr)
    urdf = robot_to_urdf(robot)
    try:
        import pinocchio as pin
        model, end = pinocchio_model(robot)
        data = model.createData()

        def pin_fk():
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)

        def pin_jac():
            pin.computeFrameJacobian(model, data, q, end, pin.LOCAL_WORLD_ALIGNED)

        def pin_batch():
            for qk in Q:
                pin.framesForwardKinematics(model, data, qk)
        out['pinocchio'] = {'fk all frames': pin_fk, 'fk end frame': pin_fk,
                            'jacobian': pin_jac, 'batch fk (end frame)': pin_batch}
    except ImportError as exc:
        print(f'# pinocchio not installed ({exc})', file=sys.stderr)
    try:
        import kinpy as kp
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            kchain = kp.build_serial_chain_from_urdf(urdf, robot.frame_names[-1])
        out['kinpy'] = {'fk all frames': lambda: kchain.forward_kinematics(q, end_only=False),
                        'fk end frame': lambda: kchain.forward_kinematics(q),
                        'jacobian': lambda: kchain.jacobian(q), 'batch fk (end frame)': None}
    except Exception as exc:  # noqa: B902 -- a peer that cannot load this URDF is skipped
        print(f'# kinpy skipped ({exc!r})', file=sys.stderr)
    try:
        ichain, active = ikpy_chain(robot)
        full = np.zeros(len(ichain.links))

        def ikpy_fk():
            full[active] = q
            return ichain.forward_kinematics(full, full_kinematics=True)
        out['ikpy'] = {'fk all frames': ikpy_fk, 'jacobian': None, 'batch fk (end frame)': None}
    except Exception as exc:  # noqa: B902
        print(f'# ikpy skipped ({exc!r})', file=sys.stderr)
    return out


def run(n_batch=10_000, repeat=5):
    """Return one markdown table per robot."""
    tables = []
    for name in ROBOTS:
        robot = load_robot(name)
        rng = np.random.default_rng(0)
        lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        q = rng.uniform(lo, hi)
        Q = rng.uniform(lo, hi, size=(n_batch, robot.n))
        ours = {'fk all frames': lambda: kin.forward_kinematics(robot, q),
                'fk end frame': lambda: kin.end_pose(robot, q),
                'jacobian': lambda: kin.jacobian(robot, q),
                'batch fk (end frame)': lambda: kin.forward_kinematics(robot, Q)}
        peers = peers_for(robot, q, Q)
        rows = {}
        for op, fn in ours.items():
            rows[op] = {'dh_kinematics': best_time(fn, repeat=repeat)}
            for p, ops in peers.items():
                f = ops.get(op)
                slow = op.startswith('batch') and p in ('RTB DHRobot', 'pinocchio')
                try:
                    rows[op][p] = None if f is None else best_time(
                        f, number=1 if slow else None, repeat=2 if slow else repeat)
                except Exception as exc:  # noqa: B902 -- API mismatch of a peer version
                    print(f'# {p} {op} failed: {exc!r}', file=sys.stderr)
                    rows[op][p] = None
        label = f'{name} (batch: {n_batch:,} configurations, all frames for us)'
        tables.append(ratio_table(label, rows, list(peers)))
    return tables


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--batch', type=int, default=10_000)
    ap.add_argument('--repeat', type=int, default=5)
    args = ap.parse_args(argv)
    for t in run(args.batch, args.repeat):
        print(t)
        print()


if __name__ == '__main__':
    main()
