"""``dh-kinematics``: the command line (works without ROS).

    dh-kinematics check ROBOT
    dh-kinematics fk ROBOT --q Q1 .. Qn [--deg] [--matrix] [--json] | --q-file FILE
    dh-kinematics ik ROBOT --position X Y Z --quaternion QX QY QZ QW [--seed ..] [--all] [--json]
    dh-kinematics urdf ROBOT [-o FILE]
    dh-kinematics from-urdf URDF [--base LINK] [--tip LINK] [--convention C] [-o FILE]
    dh-kinematics plot ROBOT --q .. -o arm.png
    dh-kinematics bag IN OUT --robot ROBOT [--joint-states TOPIC] [--storage mcap|sqlite3]
    dh-kinematics view ROBOT [--port 8080] [--follow [TOPIC]] [--collisions [--srdf FILE]]
    dh-kinematics collide ROBOT --q Q1 .. Qn [--srdf FILE] [--padding M] [--deg] [--json]
    dh-kinematics calibrate NOMINAL MEAS.csv --out CAL.yaml [--urdf F] [--report F] [--plot F]
    dh-kinematics calibrate NOMINAL --suggest N [--position-only] [--out CONFIGS.csv]
    dh-kinematics bench [--quick]

ROBOT is a YAML path or a shipped robot name. Exit status: 0 success, 1 a failed check, IK
without solution or links in contact, 2 bad input (one line on stderr naming what is wrong).
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np

from .robot import RobotModelError
from .robot_yaml import shipped_robots

DEG = math.pi / 180.0


class UsageError(Exception):
    """Bad command-line input: exit status 2 with one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def _description(args):
    """Return the Description of ``args.robot`` (YAML, .urdf or .xacro) and its chain flags."""
    from .description import load_description
    try:
        return load_description(args.robot, '', getattr(args, 'base_link', None),
                                getattr(args, 'tip_link', None),
                                getattr(args, 'xacro_arg', None) or (),
                                lambda m: print(f'warning: {m}', file=sys.stderr))
    except (RobotModelError, ValueError) as exc:
        raise UsageError(str(exc)) from None


def _robot(args):
    """Return the chain of ``args.robot``; UsageError naming the candidate tips if none."""
    try:
        return _description(args).chain()
    except RobotModelError as exc:
        raise UsageError(str(exc)) from None


def _joint_values(robot, values, deg, what='--q'):
    q = np.array(values, dtype=float)
    if q.shape != (robot.n,):
        raise UsageError(f'{what}: {robot.name} has {robot.n} joints '
                         f'({", ".join(robot.joint_names)}), got {q.size} values')
    if not np.isfinite(q).all():
        raise UsageError(f'{what}: values must be finite, got {values}')
    if deg:  # degrees only for revolute joints; prismatic values stay metres
        q = np.where(robot.is_prismatic, q, q * DEG)
    return q


def _read_rows(path, width, what):
    try:
        with open(path, newline='') as f:
            rows = [r for r in csv.reader(f, skipinitialspace=True) if r and
                    not r[0].lstrip().startswith('#')]
    except OSError as exc:
        raise UsageError(f'{what} {path}: {exc.strerror}') from None
    out = []
    for i, r in enumerate(rows, start=1):
        if len(r) == 1:
            r = r[0].split()
        try:
            v = [float(x) for x in r]
        except ValueError:
            raise UsageError(f'{what} {path}: line {i}: not numbers: {",".join(r)}') from None
        if len(v) != width:
            raise UsageError(f'{what} {path}: line {i}: expected {width} values, got {len(v)}')
        out.append(v)
    if not out:
        raise UsageError(f'{what} {path}: no rows')
    return out


# -- check --------------------------------------------------------------------------------
def _fmt(x):
    return f'{x:.6g}'


def dh_table(robot):
    """Return the DH table as the book prints it (Table 3.1 ...), joint variables starred."""
    unit = 'a_{i-1}' if robot.modified else 'a_i'
    al = 'alpha_{i-1}' if robot.modified else 'alpha_i'
    head = ['Link', f'{unit} (m)', f'{al} (deg)', 'd_i (m)', 'theta_i (deg)', 'type',
            'limits', 'frame']
    rows = []
    for i, j in enumerate(robot.joints, start=1):
        theta = _fmt(j.theta / DEG)
        d = _fmt(j.d)
        if j.is_prismatic:
            d = f'd_{i}*' + (f' + {d}' if j.d else '')
            lim = f'[{_fmt(j.lower)}, {_fmt(j.upper)}] m'
        else:
            theta = f'theta_{i}*' + (f' + {theta}' if j.theta else '')
            lim = f'[{_fmt(j.lower / DEG)}, {_fmt(j.upper / DEG)}] deg'
        rows.append([str(i), _fmt(j.a), _fmt(j.alpha / DEG), d, theta, j.type, lim, j.frame])
    w = [max(len(r[k]) for r in rows + [head]) for k in range(len(head))]
    line = '  '.join(h.ljust(w[k]) for k, h in enumerate(head))
    out = [line, '-' * len(line)]
    out += ['  '.join(c.ljust(w[k]) for k, c in enumerate(r)) for r in rows]
    return '\n'.join(out) + '\n* joint variable'


def cmd_check(args):
    try:
        d = _description(args)
    except UsageError as exc:
        print(f'invalid: {exc}', file=sys.stderr)
        return 1
    if d.tree is not None:
        t = d.tree
        print(f'{d.source}: URDF tree from {t.root}: {len(t.variables)} joint values, '
              f'{len(t.mimic)} mimic joints, {len(t.moving)} movable and {len(t.static)} fixed '
              f'joints' + (f'; not published (floating / planar): {", ".join(t.skipped)}'
                           if t.skipped else ''))
    robot = d.robot
    if robot is None:
        print(d.chain_error)
        return 0
    conv = 'modified DH (Craig)' if robot.modified else 'standard DH (Spong eq. 3.10)'
    print(f'{robot.name}: {robot.n} joints, {conv}, from {robot.source}')
    print(f'frames: {" -> ".join(robot.frame_names)}')
    print(dh_table(robot))
    from .ik import structure
    from .ik.route import explain, free_joint_structure, plan_of
    kind, free = structure(robot), free_joint_structure(robot)
    ideal = None if kind is None else plan_of(robot).ideal
    if ideal is not None:
        print(f'analytic IK: {kind}, near (closed form of the ideal arm, its axes '
              f'{math.degrees(ideal.angle):.3g} deg and {ideal.offset * 1e3:.3g} mm from the '
              "robot's; every solution polished by Newton's method on the robot's own chain)")
    elif kind:
        print(f'analytic IK: {kind} (closed form, all solutions)')
    elif free:
        print(f'analytic IK: {free[1]} with {robot.joints[free[0]].name} held (free joint: all '
              'solutions for a given value; searched when none is given)')
    elif robot.n == 6 and not robot.is_prismatic.any():
        print('analytic IK: no closed-form family (numerical solver); every solution, up to '
              '16: ik --general-6r --all (general 6R, Raghavan-Roth)')
    else:
        print('analytic IK: none (numerical solver)')
    for name, why in explain(robot):
        if why:
            print(f'  not {name}: {why}')
    return 0


# -- fk -----------------------------------------------------------------------------------
def _frames_json(robot, T):
    return {'robot': robot.name, 'frames': [{'name': n, 'matrix': Ti.tolist()}
                                            for n, Ti in zip(robot.frame_names, T)]}


def _print_frames(robot, T, matrix):
    from .transforms import position_quaternion_from_transform
    p, q = position_quaternion_from_transform(T, check=False)
    w = max(len(n) for n in robot.frame_names)
    for name, pi, qi, Ti in zip(robot.frame_names, p, q, T):
        print(f'{name.ljust(w)}  xyz = ({pi[0]:+.6f}, {pi[1]:+.6f}, {pi[2]:+.6f}) m  '
              f'q_xyzw = ({qi[0]:+.6f}, {qi[1]:+.6f}, {qi[2]:+.6f}, {qi[3]:+.6f})')
        if matrix:
            for row in Ti:
                print('    [' + ', '.join(f'{v:+.9f}' for v in row) + ']')


def cmd_fk(args):
    from .kinematics import forward_kinematics
    robot = _robot(args)
    if (args.q is None) == (args.q_file is None):
        raise UsageError('fk: give exactly one of --q or --q-file')
    if args.q is not None:
        Q = _joint_values(robot, args.q, args.deg)[None]
    else:
        Q = np.array([_joint_values(robot, r, args.deg, f'--q-file line {i}')
                      for i, r in enumerate(_read_rows(args.q_file, robot.n, '--q-file'), 1)])
    T = forward_kinematics(robot, Q)
    for k, Tk in enumerate(T):
        if args.json:
            print(json.dumps(_frames_json(robot, Tk)))
        else:
            if len(T) > 1:
                print(f'# configuration {k + 1}')
            _print_frames(robot, Tk, args.matrix)
    return 0


# -- ik -----------------------------------------------------------------------------------
def _solve_one(robot, pos, quat, seed, args):
    from .ik import solve_ik
    from .transforms import check_unit_quaternion, transform_from_position_quaternion
    try:
        check_unit_quaternion(quat, '--quaternion')
        T = transform_from_position_quaternion(pos, quat)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.general_6r:
        from .ik import solve_ik_general_6r
        if args.position_only:
            raise UsageError('ik: --general-6r solves full poses (not --position-only)')
        try:
            res = solve_ik_general_6r(robot, T, seed=seed)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    else:
        res = solve_ik(robot, T, seed=seed, timeout=args.timeout,
                       position_only=args.position_only)
    sols = res.solutions if args.all else ([res.q] if res.success else [])
    return {'success': res.success,
            'solutions': [[float(v) for v in s] for s in sols],
            'error': None if res.success else res.message,
            'position_error': float(res.position_error),
            'orientation_error': float(res.orientation_error)}


def cmd_ik(args):
    robot = _robot(args)
    seed = None if args.seed is None else _joint_values(robot, args.seed, args.deg, '--seed')
    if args.pose_file is not None:
        if args.position is not None or args.quaternion is not None:
            raise UsageError('ik: give either --pose-file or --position/--quaternion')
        poses = _read_rows(args.pose_file, 7, '--pose-file')
    else:
        if args.position is None or args.quaternion is None:
            raise UsageError('ik: --position X Y Z and --quaternion QX QY QZ QW are required')
        poses = [list(args.position) + list(args.quaternion)]
    failed = False
    for k, row in enumerate(poses):
        if not np.isfinite(row).all():
            raise UsageError(f'pose {k + 1}: values must be finite')
        out = _solve_one(robot, row[:3], row[3:], seed, args)
        failed |= not out['success']
        if args.json:
            print(json.dumps({k: out[k] for k in ('success', 'solutions', 'error')}))
            continue
        if len(poses) > 1:
            print(f'# pose {k + 1}')
        if out['success']:
            for s in out['solutions']:
                vals = [v / DEG if not p and args.deg else v
                        for v, p in zip(s, robot.is_prismatic)]
                print(' '.join(f'{v:+.9f}' for v in vals))
            print(f'# residual {out["position_error"]:.3g} m, {out["orientation_error"]:.3g} '
                  'rad', file=sys.stderr)
        else:
            print(f'no solution: {out["error"]}', file=sys.stderr)
    return 1 if failed else 0


# -- path ---------------------------------------------------------------------------------
def _poses(rows, what):
    from .transforms import check_unit_quaternion, transform_from_position_quaternion
    out = []
    for k, row in enumerate(rows, start=1):
        if not np.isfinite(row).all():
            raise UsageError(f'{what} {k}: values must be finite, got {row}')
        try:
            out.append(transform_from_position_quaternion(
                row[:3], check_unit_quaternion(row[3:], f'{what} {k}: quaternion')))
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    return np.array(out)


def cmd_path(args):
    from .ik import solve_ik
    from .motion import solve_ik_path
    robot = _robot(args)
    if (args.start is None) == (args.from_pose is None):
        raise UsageError('path: give the start as --start Q... or as --from X Y Z QX QY QZ QW')
    if (args.to is None) == (args.waypoints is None):
        raise UsageError('path: give the waypoints as --to POSE (repeat) or --waypoints CSV')
    if args.start is not None:
        q_start = _joint_values(robot, args.start, args.deg, '--start')
    else:
        seed = None if args.seed is None else _joint_values(robot, args.seed, args.deg, '--seed')
        res = solve_ik(robot, _poses([args.from_pose], '--from')[0], seed=seed)
        if not res.success:
            raise UsageError(f'--from: no start configuration: {res.message}')
        q_start = res.q
    rows = args.to if args.to is not None else _read_rows(args.waypoints, 7, '--waypoints')
    waypoints = _poses(rows, '--to' if args.to is not None else '--waypoints line')
    try:
        res = solve_ik_path(robot, waypoints, q_start, max_step=args.max_step,
                            max_rotation_step=args.max_rotation_step,
                            jump_threshold=args.jump_threshold,
                            revolute_jump_threshold=args.revolute_jump_threshold,
                            prismatic_jump_threshold=args.prismatic_jump_threshold)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    Q = np.where(robot.is_prismatic, res.q, res.q / DEG) if args.deg else res.q
    if args.json:
        print(json.dumps({'complete': res.complete, 'fraction': res.fraction,
                          'waypoints_reached': res.waypoints_reached,
                          'break_step': res.break_step, 'reason': res.reason,
                          'solver': res.solver, 'joint_names': list(robot.joint_names),
                          'q': Q.tolist()}))
    else:
        print(','.join(robot.joint_names))
        for q in Q:
            print(','.join(f'{v:.12g}' for v in q))
    print(f'# {len(res.q) - 1} of {len(res.T)} steps, fraction {res.fraction:.6g} '
          f'({res.solver}){": " + res.reason if res.reason else ""}', file=sys.stderr)
    return 0 if res.complete else 1


# -- urdf, plot, bench ---------------------------------------------------------------------
def cmd_urdf(args):
    from .urdf import robot_to_urdf
    text = robot_to_urdf(_robot(args))
    if args.output:
        with open(args.output, 'w') as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


def cmd_from_urdf(args):
    from .robot_yaml import robot_to_yaml_string
    from .urdf_import import robot_from_urdf
    from .description import read_description_text
    try:
        text = read_description_text(args.urdf, args.xacro_arg or ())
        robot = robot_from_urdf(text, base=args.base, tip=args.tip, convention=args.convention,
                                source=args.urdf, name=args.name)
    except RobotModelError as exc:
        raise UsageError(str(exc)) from None
    out = robot_to_yaml_string(robot)
    if args.output:
        with open(args.output, 'w') as f:
            f.write(out)
        print(f'wrote {args.output}: {robot.n} joints, {robot.world_frame} -> '
              f'{robot.tool_frame}', file=sys.stderr)
    else:
        sys.stdout.write(out)
    return 0


def cmd_plot(args):
    robot = _robot(args)
    q = _joint_values(robot, args.q, args.deg) if args.q is not None else \
        robot.q_home
    from .plot import plot_robot
    plot_robot(robot, q, args.output, title=args.title)
    print(f'wrote {args.output}')
    return 0


def cmd_bench(args):
    here = os.path.dirname(os.path.realpath(__file__))
    bench = os.path.join(os.path.dirname(here), 'bench')
    if not os.path.isdir(bench):
        raise UsageError(f'bench: the benchmark scripts are not installed (looked in {bench}); '
                         'run from a source checkout')
    scripts = ['bench_transforms.py', 'bench_fk.py', 'bench_ik.py', 'bench_node.py']
    extra = {'bench_transforms.py': ['--batch', '10000'] if args.quick else [],
             'bench_fk.py': ['--batch', '1000'] if args.quick else [],
             'bench_node.py': ['--seconds', '5' if args.quick else '60']}
    code = 0
    for s in scripts:
        path = os.path.join(bench, s)
        if os.path.exists(path):
            print(f'## {s}', flush=True)
            code |= subprocess.call([sys.executable, path] + extra.get(s, []))
    return code


def _progress(done, total):
    if sys.stderr.isatty():
        width = 30
        filled = width * done // max(total, 1)
        print(f'\r[{"#" * filled}{"." * (width - filled)}] {done:,} / {total:,} messages',
              end='', file=sys.stderr, flush=True)
        if done >= total:
            print(file=sys.stderr)


def cmd_bag(args):
    """Convert a rosbag2 of joint states: every original message plus the node's outputs."""
    from .bag import BagError, convert_bag
    from .joint_state import parse_remap
    d = _description(args)
    try:
        summary = convert_bag(args.input, args.output, d.robot, args.joint_states,
                              args.node_name, args.frame_prefix, parse_remap(args.remap),
                              args.ignore_timestamp, args.storage, d.frames, _progress, d.tree)
    except (BagError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    print('\n'.join(summary.lines()))
    return 0


def cmd_view(args):
    """Serve the arm in a browser until Ctrl-C: FK sliders, an IK target, or --follow."""
    d = _description(args)
    if not 0 < args.port < 65536:
        raise UsageError(f'--port must be 1-65535, got {args.port}')
    from .view import serve, stop
    urdf_path = args.robot if args.robot.endswith('.urdf') else None
    scene = _scene(args, d, urdf_path) if args.collisions else None
    try:
        server, view = serve(d.robot, args.host, args.port, urdf_path=urdf_path,
                             description=d if d.tree is not None else None, collision=scene)
    except RuntimeError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f'--host {args.host} --port {args.port}: cannot listen '
                         f'({exc.strerror})') from None
    # (a port in use: viser takes the next free one, printed here)
    print(f'view: http://{args.host}:{server.get_port()}', flush=True)
    try:
        if args.follow:
            try:
                from .ros.follow import follow
            except ImportError as exc:
                raise UsageError(f'--follow needs ROS 2 (rclpy): {exc}') from None
            follow(view, args.follow)
        else:
            import threading
            threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        stop(server)
    return 0


def _scene(args, d, urdf_path):
    """Return the CollisionScene of a description for --srdf / --padding; UsageError."""
    from .collision.command import scene_for
    try:
        return scene_for(d, args.robot, args.srdf, args.padding, urdf_path)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def cmd_collide(args):
    from .collision.command import collide
    d = _description(args)
    scene = _scene(args, d, args.robot if args.robot.endswith('.urdf') else None)
    try:
        return collide(d, scene, args.q, args.deg, args.json)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def cmd_calibrate(args):
    from .calibration.command import run, write_suggestion
    try:
        if args.suggest is not None:
            return write_suggestion(_robot(args), args.suggest, args.out,
                                    not args.position_only)
        if args.measurements is None or args.out is None:
            raise ValueError('calibrate: give MEASUREMENTS.csv and --out (or --suggest N)')
        return run(_robot(args), args.measurements, args.out, args.urdf, args.report,
                   args.sigma_position, args.sigma_angle, args.plot)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def build_parser():
    p = _Parser(prog='dh-kinematics', description='Denavit-Hartenberg kinematics tools. '
                'Robots: a YAML path or one of ' + ', '.join(shipped_robots()))
    sub = p.add_subparsers(dest='command', required=True, parser_class=_Parser)
    c = sub.add_parser('check', help='validate a robot file and print its DH table')
    c.add_argument('robot', help='robot YAML (name or path), a .urdf or a .xacro')
    c.set_defaults(func=cmd_check)

    def angles(sp):
        sp.add_argument('--deg', action='store_true',
                        help='revolute joint values in degrees (default radians)')

    def xacro_args(sp):
        sp.add_argument('--xacro-arg', action='append', metavar='NAME:=VALUE',
                        help='an argument of a .xacro robot (repeat for several)')

    def collision_pairs(sp):
        sp.add_argument('--srdf', help='SRDF whose disable_collisions pairs are not checked '
                        '(default: computed as MoveIt Setup Assistant does, cached)')
        sp.add_argument('--padding', type=float, default=0.0,
                        help='closer than this counts as contact, m (default 0)')

    def urdf_chain(sp):
        sp.add_argument('--base-link', help='first link of a URDF robot (default: the root)')
        sp.add_argument('--tip-link', help='last link of a URDF robot (default: the only leaf)')
        xacro_args(sp)

    urdf_chain(c)
    f = sub.add_parser('fk', help='forward kinematics of every frame')
    f.add_argument('robot')
    urdf_chain(f)
    f.add_argument('--q', nargs='+', type=float, help='joint values')
    f.add_argument('--q-file', help='CSV, one configuration per line (batch)')
    f.add_argument('--matrix', action='store_true', help='also print the 4 x 4 matrices')
    f.add_argument('--json', action='store_true', help='one JSON object per configuration')
    angles(f)
    f.set_defaults(func=cmd_fk)
    k = sub.add_parser('ik', help='inverse kinematics of the end frame')
    k.add_argument('robot')
    urdf_chain(k)
    k.add_argument('--position', nargs=3, type=float, metavar=('X', 'Y', 'Z'))
    k.add_argument('--quaternion', nargs=4, type=float, metavar=('QX', 'QY', 'QZ', 'QW'))
    k.add_argument('--pose-file', help='CSV: x y z qx qy qz qw per line (batch)')
    k.add_argument('--seed', nargs='+', type=float, help='start / reference joint values')
    k.add_argument('--all', action='store_true', help='print every solution found')
    k.add_argument('--json', action='store_true')
    k.add_argument('--timeout', type=float, default=0.2, help='seconds per pose (default 0.2)')
    k.add_argument('--position-only', action='store_true', help='ignore the orientation')
    k.add_argument('--general-6r', action='store_true',
                   help='every solution (up to 16) of a 6R arm without a closed form, by '
                   "Raghavan and Roth's method (with --all)")
    angles(k)
    k.set_defaults(func=cmd_ik)
    pa = sub.add_parser('path', help='joint path of straight tool lines through waypoints '
                        '(no branch jumps); CSV (or --json) on stdout')
    pa.add_argument('robot')
    urdf_chain(pa)
    pose = ('X', 'Y', 'Z', 'QX', 'QY', 'QZ', 'QW')
    pa.add_argument('--start', nargs='+', type=float, help='start joint values')
    pa.add_argument('--from', dest='from_pose', nargs=7, type=float, metavar=pose,
                    help='start pose (its IK solution nearest --seed is the start)')
    pa.add_argument('--seed', nargs='+', type=float, help='seed of the --from solution')
    pa.add_argument('--to', nargs=7, type=float, action='append', metavar=pose,
                    help='a waypoint (repeat for several, in order)')
    pa.add_argument('--waypoints', help='CSV: x y z qx qy qz qw per line, in order')
    pa.add_argument('--max-step', type=float, default=0.01,
                    help='longest step along the line, m (default 0.01)')
    pa.add_argument('--max-rotation-step', type=float, default=0.0,
                    help='largest rotation step, rad (default 0: none)')
    pa.add_argument('--jump-threshold', type=float, default=0.0,
                    help="MoveIt's relative jump factor (default 0: off)")
    pa.add_argument('--revolute-jump-threshold', type=float, default=0.0,
                    help='largest revolute joint step, rad (default 0: a quarter turn)')
    pa.add_argument('--prismatic-jump-threshold', type=float, default=0.0,
                    help='largest prismatic joint step, m (default 0: none)')
    pa.add_argument('--json', action='store_true', help='one JSON object')
    angles(pa)
    pa.set_defaults(func=cmd_path)
    u = sub.add_parser('urdf', help='write the URDF generated from the DH table')
    u.add_argument('robot')
    urdf_chain(u)
    u.add_argument('-o', '--output', help='file (default: stdout)')
    u.set_defaults(func=cmd_urdf)
    fu = sub.add_parser('from-urdf', help="the DH table (robot YAML) of a URDF's chain, by "
                        "Spong's frame assignment (sec. 3.2.2)")
    fu.add_argument('urdf', help='URDF or .xacro file')
    xacro_args(fu)
    fu.add_argument('--base', help='first link of the chain (default: the root)')
    fu.add_argument('--tip', help='last link (default: the only leaf)')
    fu.add_argument('--convention', choices=('standard', 'modified'), default='standard')
    fu.add_argument('--name', help="robot name (default: the URDF's)")
    fu.add_argument('-o', '--output', help='YAML file (default: stdout)')
    fu.set_defaults(func=cmd_from_urdf)
    pl = sub.add_parser('plot', help='draw the arm and its frames (matplotlib)')
    pl.add_argument('robot')
    urdf_chain(pl)
    pl.add_argument('--q', nargs='+', type=float, help='joint values (default: zero, clipped)')
    pl.add_argument('-o', '--output', required=True, help='image file, e.g. arm.png')
    pl.add_argument('--title', default=None)
    angles(pl)
    pl.set_defaults(func=cmd_plot)
    bg = sub.add_parser('bag', help='a rosbag2 of joint states -> the same bag plus /tf, '
                        '/tf_static, poses, end_effector_pose and end_effector_twist, as the '
                        'node would publish')
    bg.add_argument('input', help='rosbag2 directory (sqlite3 or mcap)')
    bg.add_argument('output', help='new rosbag2 directory (must not exist)')
    bg.add_argument('--robot', required=True,
                    help='robot YAML (name or path), a .urdf or a .xacro')
    urdf_chain(bg)
    bg.add_argument('--joint-states', default='/joint_states', help='JointState topic')
    bg.add_argument('--node-name', default='dh_kinematics',
                    help='the node whose ~/poses, ~/end_effector_pose are written')
    bg.add_argument('--frame-prefix', default='', help="as the node's frame_prefix")
    bg.add_argument('--remap', nargs='*', default=[], metavar='INCOMING:MODEL',
                    help="joint name remaps, as the node's joint_name_remap")
    bg.add_argument('--ignore-timestamp', action='store_true',
                    help='stamp outputs with the recording time, not the JointState stamp')
    bg.add_argument('--storage', choices=('sqlite3', 'mcap'),
                    help="output storage (default: the input's)")
    bg.set_defaults(func=cmd_bag)
    v = sub.add_parser('view', help='the arm in a browser: joint sliders (FK), a draggable '
                       'IK target, or a running robot (--follow)')
    v.add_argument('robot', help='robot YAML (name or path), a .urdf or a .xacro')
    urdf_chain(v)
    v.add_argument('--port', type=int, default=8080, help='HTTP port (default 8080)')
    v.add_argument('--host', default='127.0.0.1', help='address to serve on (default: local)')
    v.add_argument('--follow', nargs='?', const='/joint_states', metavar='TOPIC',
                   help='draw the joint states of a running robot (needs ROS 2)')
    v.add_argument('--collisions', action='store_true',
                   help='draw the links in contact in red (URDF collision geometry)')
    collision_pairs(v)
    v.set_defaults(func=cmd_view)
    co = sub.add_parser('collide', help='the link pairs in contact at joint values, and the '
                        'minimum distance (URDF collision geometry, coal)')
    co.add_argument('robot', help='a .urdf or a .xacro')
    urdf_chain(co)
    co.add_argument('--q', nargs='+', type=float, help="the chain's joint values, or every "
                    "joint's (the tree's order)")
    collision_pairs(co)
    co.add_argument('--json', action='store_true', help='one JSON object')
    angles(co)
    co.set_defaults(func=cmd_collide)
    ca = sub.add_parser('calibrate', help="the arm's real geometry from measured marker "
                        'positions or poses: a calibrated robot YAML (and URDF)')
    ca.add_argument('robot', help='the nominal robot: YAML (name or path), .urdf or .xacro')
    urdf_chain(ca)
    ca.add_argument('measurements', nargs='?',
                    help='CSV: a column per joint, x, y, z[, qx, qy, qz, qw]')
    ca.add_argument('--out', help='the calibrated robot YAML (with --suggest: the CSV)')
    ca.add_argument('--suggest', type=int, metavar='N',
                    help='write N configurations to measure at (D-optimal), not a fit')
    ca.add_argument('--position-only', action='store_true',
                    help='with --suggest: for a device that measures positions only')
    ca.add_argument('--urdf', help='also the calibrated URDF')
    ca.add_argument('--report', help='the fit report (JSON)')
    ca.add_argument('--plot', help='the residuals before and after, per measurement (.png)')
    ca.add_argument('--sigma-position', type=float, default=5e-5, help='m (default 5e-5)')
    ca.add_argument('--sigma-angle', type=float, default=5e-4, help='rad (default 5e-4)')
    ca.set_defaults(func=cmd_calibrate)
    b = sub.add_parser('bench', help='run the benchmarks in bench/')
    b.add_argument('--quick', action='store_true', help='small batches, short runs')
    b.set_defaults(func=cmd_bench)
    return p


def main(argv=None):
    """Entry point of the ``dh-kinematics`` console script."""
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, 'timeout', 1.0) <= 0:
            raise UsageError(f'--timeout must be positive, got {args.timeout}')
        return args.func(args)
    except UsageError as exc:
        print(f'dh-kinematics: error: {exc}', file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == '__main__':
    sys.exit(main())
