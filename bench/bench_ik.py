"""Benchmark IK against roboticstoolbox-python, ikpy and a pinocchio CLIK on the same targets.

Targets are the FK poses of random in-limit joint vectors; every solver gets the same targets
and the same independent random seeds. Success is judged here, the same way for everyone, by
our FK: position error < 1e-6 m, rotation error < 1e-6 rad and joints within limits (revolute
joints of every answer are first shifted by 2 pi into the limits where possible, so a solver
that ignores limits is not penalised for a full turn). RTB's ``tol`` bounds the squared error
E = e^T e / 2, so RTB runs with tol = 1e-13 (its default 1e-6 would let ~1 mm through while
reporting success). Times are per call, all attempts included; the slow Python solvers run on
the first ``--slow`` targets only.
"""

import argparse
import os
import sys
import time
import timeit
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from bench_fk import ikpy_chain, pinocchio_model, rtb_robot  # noqa: E402, I100
from dh_kinematics import kinematics as kin  # noqa: E402, I201
from dh_kinematics.ik import solve_ik, solve_ik_batch, solve_ik_numeric, structure  # noqa: E402, E501
from dh_kinematics.ik.route import free_joint_structure  # noqa: E402
from dh_kinematics.kernels.ik import shift_into_limits  # noqa: E402
from dh_kinematics.robot_yaml import load_robot  # noqa: E402
from dh_kinematics.transforms import rotation_vector_from_matrix  # noqa: E402

ROBOTS = ('ur5e', 'puma560', 'kuka_kr5', 'stanford_arm', 'panda', 'iiwa14')
CAP = 0.005


def ok(robot, q, T):
    """Return the common success test: 1e-6 m, 1e-6 rad, within limits (after 2 pi shifts)."""
    if q is None:
        return False
    q = np.array(q, dtype=float)
    if q.ndim == 2:                     # every solution of a closed form: any one counts
        return any(ok(robot, row, T) for row in q)
    if q.shape != (robot.n,) or not np.isfinite(q).all():
        return False
    q = shift_into_limits(q[None], q.copy(), robot.lower, robot.upper, robot.kernel_pack)[0][0]
    Ts = kin.end_pose(robot, q)
    ang = np.linalg.norm(rotation_vector_from_matrix(Ts[:3, :3].T @ T[:3, :3]))
    return (np.linalg.norm(Ts[:3, 3] - T[:3, 3]) < 1e-6 and ang < 1e-6
            and bool(robot.within_limits(q)))


def pinocchio_clik(robot):
    """Pinocchio's documented CLIK loop (examples/inverse-kinematics.py), eps 1e-7."""
    import pinocchio as pin
    model, fid = pinocchio_model(robot)
    data = model.createData()

    def solve(T, q0, eps=1e-7, it_max=1000, dt=1e-1, damp=1e-12):
        oMdes = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
        q = q0.copy()
        for _ in range(it_max):
            pin.framesForwardKinematics(model, data, q)
            iMd = data.oMf[fid].actInv(oMdes)
            err = pin.log(iMd).vector
            if np.linalg.norm(err) < eps:
                return q
            J = -pin.Jlog6(iMd.inverse()) @ pin.computeFrameJacobian(model, data, q, fid)
            v = -J.T @ np.linalg.solve(J @ J.T + damp * np.eye(6), err)
            q = pin.integrate(model, q, v * dt)
        return q
    return solve


def ikpy_solver(robot):
    """Ikpy's inverse_kinematics_frame with orientation_mode 'all' (scipy least squares)."""
    chain, active = ikpy_chain(robot)
    full = np.zeros(len(chain.links))

    def solve(T, q0):
        full[active] = q0
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            out = chain.inverse_kinematics_frame(T, initial_position=full,
                                                 orientation_mode='all')
        return out[active]
    return solve


def eaik_robot(robot):
    """Return EAIK's DhRobot of a standard-DH, all-revolute 6R table, or None."""
    try:
        from eaik.IK_DH import DhRobot
    except ImportError:
        return None
    if robot.modified or robot.is_prismatic.any() or robot.n != 6 or \
            any(j.theta != 0 for j in robot.joints):
        return None
    js = robot.joints
    bot = DhRobot(np.array([j.alpha for j in js]), np.array([j.a for j in js]),
                  np.array([j.d for j in js]))
    bot.T_tool_inv = np.linalg.inv(robot.T_n_tool) if robot.T_n_tool is not None else np.eye(4)
    return bot


_IKGEO_FAMILY = {'ur': 'three_parallel_two_intersecting',
                 'three_parallel': 'three_parallel_two_intersecting',
                 'spherical_wrist': 'spherical_two_parallel',
                 'wrist_2_3_parallel': 'spherical_two_parallel',
                 'wrist_1_2_intersecting': 'spherical_two_intersecting',
                 'wrist_general': 'spherical'}


def axes_and_points(robot):
    """Return (the axes at q = 0, [base origin, a point on each axis, end origin], M).

    The subproblem solvers' form (ik-geo, EAIK's HPRobot): h_i and the offsets between
    consecutive points, M the end frame at q = 0.
    """
    from dh_kinematics.ik.families import axes_at_zero
    ax = axes_at_zero(robot)
    M = kin.end_pose(robot, np.zeros(robot.n))
    return ax, [np.zeros(3)] + list(ax.r) + [M[:3, 3]], M


def ikgeo_robot(robot):
    """Return (ik-geo's robot, its zero-configuration rotation) for a 6R family it has, or None.

    ik-geo takes the axes h_i and the offsets p_{i-1,i} at q = 0 (its frames keep the base's
    orientation, so targets are given as R M^T, transposed: its row order), with the points of
    a spherical wrist's axes (or of UR's axes 5 and 6) at their meeting point.
    """
    try:
        from ik_geo import Robot as IkGeo
    except ImportError:
        return None
    from dh_kinematics.ik.families import _meeting
    fam = _IKGEO_FAMILY.get(structure(robot) or '')
    if fam is None or robot.is_prismatic.any():
        return None
    ax, pts, M = axes_and_points(robot)
    if fam.startswith('spherical'):
        pts[4] = pts[5] = pts[6] = _meeting(ax, 3, 4)
    else:
        pts[5] = pts[6] = _meeting(ax, 4, 5)
    P = [list(map(float, pts[i + 1] - pts[i])) for i in range(7)]
    return getattr(IkGeo, fam)([list(map(float, h)) for h in ax.h], P), M[:3, :3]


def solvers_for(robot):
    """Return {label: (solve(T, seed) -> q, slow[, prepare(targets)])} for ours and peers."""
    out = {}
    kind = structure(robot)
    if kind is not None:
        out[f'dh_kinematics solve_ik (analytic:{kind})'] = (
            lambda T, s: solve_ik(robot, T, seed=s, timeout=CAP).q, False)
    elif robot.n == 7 and free_joint_structure(robot) is not None:
        k, fam = free_joint_structure(robot)
        out[f'dh_kinematics solve_ik (analytic:{fam}, joint {k + 1} searched)'] = (
            lambda T, s: solve_ik(robot, T, seed=s, timeout=CAP).q, False)
    bot = eaik_robot(robot)
    if bot is not None:
        # its targets are frame 6 (tool removed before the timing)
        out['EAIK 1.2 IK (its call alone, all solutions, no FK check)'] = (
            lambda T, s: bot.IK(T).Q, False, lambda targets: targets @ bot.T_tool_inv)
    geo = ikgeo_robot(robot)
    if geo is not None:
        g, R_M = geo
        out['ik-geo get_ik (its call alone, all solutions, no FK check)'] = (
            lambda T, s: np.array([q for q, ls in g.get_ik(*T) if not ls]).reshape(-1, 6),
            False, lambda targets: [((T[:3, :3] @ R_M.T).T.tolist(), T[:3, 3].tolist())
                                    for T in targets])
    out['dh_kinematics numeric (5 ms cap)'] = (
        lambda T, s: solve_ik_numeric(robot, T, seed=s, timeout=CAP).q, False)
    try:
        r = rtb_robot(robot)
        ets = r.ets()
        kw = dict(tol=1e-13, joint_limits=True, ilimit=30, slimit=100)
        out['RTB ik_LM (C), tol 1e-13'] = (lambda T, s: ets.ik_LM(T, q0=s, **kw)[0], False)
        out['RTB ik_NR (C), tol 1e-13'] = (lambda T, s: ets.ik_NR(T, q0=s, **kw)[0], False)
        out['RTB ik_GN (C), tol 1e-13'] = (lambda T, s: ets.ik_GN(T, q0=s, **kw)[0], False)
        from spatialmath import SE3
        out['RTB ikine_LM (Python), tol 1e-13'] = (lambda T, s: r.ikine_LM(
            SE3(T, check=False), q0=s, **kw).q, True)
    except ImportError:
        print('# roboticstoolbox not installed', file=sys.stderr)
    for label, make in (('ikpy', ikpy_solver), ('pinocchio CLIK (Python loop)', pinocchio_clik)):
        try:
            out[label] = (make(robot), True)
        except Exception as exc:  # noqa: B902 -- a peer that is missing or cannot load the URDF
            print(f'# {label} skipped ({exc!r})', file=sys.stderr)
    return out


def run(n=1000, slow=100, robots=ROBOTS, only=None):
    """Return a markdown table: robot, solver, targets, solve rate, median / p95 time.

    ``only``: solvers whose label contains one of these strings (default all).
    """
    lines = ['| robot | solver | targets | solved | median | p95 |',
             '|---|---|---|---|---|---|']
    for name in robots:
        robot = load_robot(name)
        rng = np.random.default_rng(7)
        lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        Q, seeds = rng.uniform(lo, hi, (n, robot.n)), rng.uniform(lo, hi, (n, robot.n))
        targets = kin.end_pose(robot, Q)
        for label, (solve, is_slow, *prep) in solvers_for(robot).items():
            if only and not any(o in label for o in only):
                continue
            m = min(n, slow) if is_slow else n
            given = prep[0](targets) if prep else targets
            try:
                solve(given[0], seeds[0])  # warm up
            except Exception as exc:  # noqa: B902
                print(f'# {label} failed on {name}: {exc!r}', file=sys.stderr)
                continue
            times, good = [], 0
            for T, Tg, s in zip(targets[:m], given[:m], seeds[:m]):
                t0 = time.perf_counter()
                try:
                    q = solve(Tg, s)
                except Exception:  # noqa: B902 -- a peer's failure counts as unsolved
                    q = None
                times.append(time.perf_counter() - t0)
                good += ok(robot, q, T)
            t = np.array(times) * 1e3
            lines.append(f'| {name} | {label} | {m} | {100 * good / m:.1f} % | '
                         f'{np.median(t):.4f} ms | {np.percentile(t, 95):.4f} ms |')
            print(lines[-1], file=sys.stderr, flush=True)
    return '\n'.join(lines)


#: The batch table's arms beyond the shipped ones: the KR5 in Craig's convention (through our
#: URDF export and import: the DH-table kernel on the table rebuilt from its axes), on a base
#: tilted by alpha_0 = 90 deg (the table rebuilt on a frame on axis 1), example-robot-data's
#: Kinova Jaco 2 URDF (6 DOF, spherical wrist; its twists 5e-12 rad off 90 deg: the rebuilt
#: table rounded to the family's), and the KR5 and the UR5e with alpha_4 = -60, alpha_5 = 60
#: deg (spherical_wrist's general wrist, ur's general form).
BATCH_EXTRA = ('kuka_kr5:craig', 'kuka_kr5:tilted', 'jaco2:urdf', 'kuka_kr5:slanted',
               'ur5e:slanted')

HP = np.pi / 2
#: One hand-made 6R table (a, alpha, d, theta offset) per other geometric family, as in
#: test_ik_geometric.py (no vendor's arm is in these families): a
#: KR5 and a UR5e with axis 1 at 60 deg to axis 2, a spherical shoulder before a spherical
#: wrist, the first three axes meeting with axes 4 || 5 or axes 5 and 6 meeting, and
#: Pieper's general case (twists of 40, 70, -110 deg, no axes parallel or meeting before the
#: wrist).
GEOMETRIC_TABLES = {
    'wrist_2_3_parallel': [(0.18, np.pi / 3, 0.4, 0), (0.6, 0, 0, 0), (0.12, HP, 0, 0),
                           (0, -HP, -0.62, 0), (0, HP, 0, 0), (0, 0, -0.115, 0)],
    'three_parallel': [(0, np.pi / 3, 0.1625, 0), (-0.425, 0, 0, 0), (-0.3922, 0, 0, 0),
                       (0, HP, 0.1333, 0), (0, -HP, 0.0997, 0), (0, 0, 0.0996, 0)],
    'wrist_1_2_intersecting': [(0, -HP, 0.4, 0), (0, HP, 0.15, 0), (0.5, HP, 0, 0),
                               (0, -HP, 0.4, 0), (0, HP, 0, 0), (0, 0, 0.1, 0)],
    'base_wrist_4_5_parallel': [(0, -HP, 0.4, 0), (0, HP, 0, 0), (0, -HP, 0.3, 0),
                                (0.5, 0, 0, 0), (0.4, HP, 0, 0), (0, 0, 0.1, 0)],
    'base_wrist_5_6_intersecting': [(0, -HP, 0.4, 0), (0, HP, 0, 0), (0, -HP, 0.3, 0),
                                    (0.3, HP, 0.2, 0), (0, -HP, 0.1, 0), (0, 0, 0.1, 0)],
    'wrist_general': [(0.2, 0.7, 0.1, 0), (0.35, 1.22, 0.15, 0), (0.1, -1.92, 0.3, 0),
                      (0, HP, 0.4, 0), (0, -HP, 0, 0), (0, 0, 0.1, 0)],
}


def batch_robot(name):
    """Return a shipped robot, or one of BATCH_EXTRA (None where its package is missing)."""
    from dh_kinematics.robot import Joint, Robot
    from dh_kinematics.urdf import robot_to_urdf
    from dh_kinematics.urdf_import import robot_from_urdf
    if ':' not in name:
        return load_robot(name)
    base, form = name.split(':')
    if base == 'table':
        return Robot(form, 'standard', tuple(
            Joint(f'joint{i + 1}', 'revolute', a, alpha, d, theta, -np.pi, np.pi, f'link{i + 1}')
            for i, (a, alpha, d, theta) in enumerate(GEOMETRIC_TABLES[form])))
    if form == 'urdf':
        try:
            from importlib.metadata import distribution, PackageNotFoundError
            root = distribution('example-robot-data').locate_file(
                'cmeel.prefix/share/example-robot-data/robots')
        except PackageNotFoundError:
            return None
        with open(root / 'kinova_description/robots/kinova.urdf') as f:
            return robot_from_urdf(f.read(), tip='j2s6s200_end_effector')
    if form == 'slanted':
        js = list(load_robot(base).joints)
        js[3] = Joint(**{**js[3].__dict__, 'alpha': -np.pi / 3})
        js[4] = Joint(**{**js[4].__dict__, 'alpha': np.pi / 3})
        return Robot(base + '_slanted', 'standard', tuple(js))
    craig = robot_from_urdf(robot_to_urdf(load_robot(base)), convention='modified')
    if form == 'craig':
        return craig
    js = list(craig.joints)
    js[0] = Joint(**{**js[0].__dict__, 'alpha': np.pi / 2})
    return Robot(base + '_tilted', 'modified', tuple(js), T_n_tool=craig.T_n_tool,
                 tool_frame=craig.tool_frame)


def eaik_any(robot):
    """Return (EAIK's robot, targets -> its targets) for a 6R arm, or None without EAIK.

    By DH where it can, else by its axes h_i and offsets p_i at q = 0 (HPRobot, whose end
    frame keeps the base's orientation at q = 0: targets are given as R M_R^T).
    """
    bot = eaik_robot(robot)
    if bot is not None:
        return bot, lambda T: T @ bot.T_tool_inv
    try:
        from eaik.IK_HP import HPRobot
    except ImportError:
        return None
    if robot.n != 6 or robot.is_prismatic.any():
        return None
    ax, pts, M = axes_and_points(robot)
    P = np.diff(pts, axis=0)

    def to_hp(T):
        T = T.copy()
        T[:, :3, :3] = T[:, :3, :3] @ M[:3, :3].T
        return T
    return HPRobot(ax.h, P), to_hp


GEOMETRIC_EXTRA = tuple('table:' + k for k in GEOMETRIC_TABLES)


def run_batch(n=10_000, repeat=11, robots=ROBOTS + BATCH_EXTRA + GEOMETRIC_EXTRA):
    """Return a markdown table: solve_ik_batch's closed form vs EAIK's IK in a Python loop."""
    lines = ['| robot (closed form) | targets | solve_ik_batch solved | per target | EAIK loop, '
             'per target (x ours) |', '|---|---|---|---|---|']
    for name in robots:
        robot = batch_robot(name)
        peer = None if robot is None else eaik_any(robot)
        if peer is None or structure(robot) is None:
            continue
        bot, to_peer = peer
        rng = np.random.default_rng(3)
        lo, hi = np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi)
        targets = kin.end_pose(robot, rng.uniform(lo, hi, (n, robot.n)))
        frame6 = to_peer(targets)
        assert bot.IK(frame6[0]).num_solutions() > 0, name       # EAIK solves its targets
        # interleaved, so that the machine's speed drifting between runs moves both alike
        ours = peer = np.inf
        for _ in range(repeat):
            ours = min(ours, timeit.timeit(lambda: solve_ik_batch(robot, targets), number=1) / n)
            peer = min(peer, timeit.timeit(lambda: [bot.IK(T) for T in frame6], number=1) / n)
        solved = solve_ik_batch(robot, targets).success.mean()
        lines.append(f'| {name} ({structure(robot)}) | {n} | {100 * solved:.1f} % | '
                     f'{ours * 1e6:.2f} us | {peer * 1e6:.2f} us ({peer / ours:.1f}x) |')
    return '\n'.join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('-n', type=int, default=1000, help='targets per robot')
    ap.add_argument('--slow', type=int, default=100,
                    help='targets per robot for the Python solvers (ikpy, CLIK, ikine_LM)')
    ap.add_argument('--robots', nargs='+', default=ROBOTS, help='robots (default all)')
    ap.add_argument('--only', nargs='+', help='solvers whose label contains one of these')
    args = ap.parse_args(argv)
    print(run(args.n, args.slow, args.robots, args.only))
    print()
    print(run_batch(robots=list(dict.fromkeys(list(args.robots) + list(BATCH_EXTRA) +
                                              list(GEOMETRIC_EXTRA)))))


if __name__ == '__main__':
    main()
