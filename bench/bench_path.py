"""Cartesian paths: solve_ik_path against a loop of KDL's LMA solver seeded by the previous step.

A 1 m straight line of the tool at 1 mm steps (1,001 steps, fixed orientation), from a start
configuration:

- UR5e (closed form): solve_ik_path, the whole call (interpolation, every step's solution
  set, the continuous path, its checks);
- Panda (7-DOF): solve_ik_path against KDL's ``ChainIkSolverPos_LMA`` (what MoveIt's default
  KDL plugin uses is ChainIkSolverPos_NR_JL; LMA is KDL's robust one), each step seeded by the
  previous answer as MoveIt's computeCartesianPath seeds it, on a KDL chain built from the same
  DH table; success: every step solved to 1e-6 m / 1e-6 rad.

KDL is Debian's ``python3-pykdl`` (``apt-get install python3-pykdl``; its module is found in
/usr/lib/python3/dist-packages). Timings, in one process: ours the best and the median of
``--repeat`` calls, KDL's the best of a tenth as many.

Then, where rclpy imports (``./dev bench path`` or a sourced workspace), the round trip of
``~/moveit/compute_cartesian_path`` for the UR5e line, as MoveGroupInterface sends it (one
waypoint, max_step 0.001): client send to response received, the node and a reference
running side by side, calls alternating between them: the reference is a server that does no
work and sends back that same response (computed once), so that the day's transport and
client costs (a Python client's deserialization of 1,002 points is ~10 ms of it) are
measured beside the node, call by call. Per round: median and worst of each, and the median
of the node's extra time over the reference call next to it. Then the same from a compiled
client on rcl (``path_client.c``, built here with the C compiler against the ROS prefixes in
use), which takes the response into C structs as rclcpp's clients (MoveGroupInterface's) do.

Usage: python bench/bench_path.py [--repeat 50] [--no-service] [--rounds 3]
"""

import argparse
import sys
import time

import numpy as np

from dh_kinematics import kinematics as kin
from dh_kinematics.motion import solve_ik_path
from dh_kinematics.robot_yaml import load_robot

DEBIAN = '/usr/lib/python3/dist-packages'
#: Each robot's 1 m line: start and end position (m), the tool pointing down, and the seed of
#: the start configuration (the IK solution nearest it).
LINES = {'ur5e': ([0.5, -0.5, 0.3], [0.5, 0.5, 0.3], [-0.8, -1.6, 1.6, -1.6, -1.57, 0.0]),
         'panda': ([0.5, -0.5, 0.35], [0.5, 0.5, 0.35], [-0.8, 0.4, 0.0, -1.6, 0.0, 2.0, 0.0])}


def line(robot, name):
    """Return (q_start, the end pose of the robot's 1 m line)."""
    from dh_kinematics.ik import solve_ik
    a, b, seed = LINES[name]
    T0 = np.diag([1.0, -1.0, -1.0, 1.0])
    T0[:3, 3] = a
    T1 = T0.copy()
    T1[:3, 3] = b
    res = solve_ik(robot, T0, seed=seed)
    assert res.success, res.message
    return res.q, T1


def kdl_chain(robot, PyKDL):
    """Return the KDL chain of a DH robot (its tool a fixed last segment).

    A KDL segment is its joint's rotation about z, then a fixed frame: the standard table's
    A_i = Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i) is one segment; in the
    modified table, the x part of link i (a_{i-1}, alpha_{i-1}) comes before joint i, so
    joint i's segment carries Rot_z(theta_i) Trans_z(d_i) and the next link's x part, and a
    fixed first segment the first.
    """
    chain, J, F = PyKDL.Chain(), PyKDL.Joint, PyKDL.Frame
    joints = robot.joints
    if not robot.modified:
        for j in joints:
            chain.addSegment(PyKDL.Segment(J(J.RotZ), F.DH(j.a, j.alpha, j.d, j.theta)))
    else:
        chain.addSegment(PyKDL.Segment(J(J.Fixed), F.DH_Craig1989(joints[0].a, joints[0].alpha,
                                                                  0.0, 0.0)))
        for i, j in enumerate(joints):
            tip = F.DH_Craig1989(0.0, 0.0, j.d, j.theta)
            if i + 1 < len(joints):
                tip = tip * F.DH_Craig1989(joints[i + 1].a, joints[i + 1].alpha, 0.0, 0.0)
            chain.addSegment(PyKDL.Segment(J(J.RotZ), tip))
    if robot.T_n_tool is not None:
        chain.addSegment(PyKDL.Segment(J(J.Fixed), kdl_frame(robot.T_n_tool, PyKDL)))
    return chain


def check_chain(robot, chain, PyKDL):
    """Assert that the KDL chain's FK is the robot's at a random configuration."""
    q = np.random.default_rng(0).uniform(robot.lower, robot.upper)
    jq, F = PyKDL.JntArray(robot.n), PyKDL.Frame()
    for i in range(robot.n):
        jq[i] = q[i]
    PyKDL.ChainFkSolverPos_recursive(chain).JntToCart(jq, F)
    T = kin.end_pose(robot, q)
    M = np.array([[F.M[i, j] for j in range(3)] for i in range(3)])
    assert np.abs(M - T[:3, :3]).max() < 1e-12 and \
        np.abs(np.array([F.p[i] for i in range(3)]) - T[:3, 3]).max() < 1e-12


def kdl_frame(T, PyKDL):
    """Return a KDL Frame of a 4 x 4 transform."""
    R = PyKDL.Rotation(*T[:3, :3].ravel())
    return PyKDL.Frame(R, PyKDL.Vector(*T[:3, 3]))


def kdl_loop(robot, q0, targets, PyKDL):
    """Solve each target with LMA seeded by the previous answer; return (Q, all solved)."""
    chain = kdl_chain(robot, PyKDL)
    check_chain(robot, chain, PyKDL)
    solver = PyKDL.ChainIkSolverPos_LMA(chain, 1e-9, 500, 1e-15)
    n = robot.n
    q, out = PyKDL.JntArray(n), PyKDL.JntArray(n)
    for i in range(n):
        q[i] = q0[i]
    Q = np.zeros((len(targets), n))
    frames = [kdl_frame(T, PyKDL) for T in targets]       # not timed apart: tiny
    ok = True
    for k, F in enumerate(frames):
        if solver.CartToJnt(q, F, out) < 0:
            ok = False
            break
        for i in range(n):
            Q[k, i] = q[i] = out[i]
    return Q, ok


def best(fn, repeat):
    """Return (best seconds, last result)."""
    return timed(fn, repeat)[1:]


def timed(fn, repeat):
    """Return (median seconds, best seconds, last result) of ``repeat`` calls."""
    times, res = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        res = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), min(times), res


def main(argv=None):
    """Print the path table (markdown)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeat', type=int, default=50, help='calls of ours (KDL: a tenth)')
    ap.add_argument('--no-service', action='store_true', help='skip the ROS round trip')
    ap.add_argument('--rounds', type=int, default=3, help='of the round trip, node and reference')
    ap.add_argument('--serve-reference', action='store_true', help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.serve_reference:
        return serve_reference()
    print('| robot (1 m line, 1 mm steps) | steps | dh_kinematics solve_ik_path: best, median '
          '| complete | '
          'KDL LMA loop | KDL solved | KDL / ours |')
    print('|---|---|---|---|---|---|---|')
    sys.path.append(DEBIAN)
    try:
        import PyKDL
    except ImportError:
        PyKDL = None
    for name in ('ur5e', 'panda'):
        robot = load_robot(name)
        q0, T1 = line(robot, name)
        med, t, res = timed(lambda: solve_ik_path(robot, T1, q0, max_step=0.001),
                            args.repeat)
        E = kin.end_pose(robot, res.q[1:])
        assert np.abs(E - res.T[:len(E)]).max() < 1e-6
        cells = [name, str(len(res.T)), f'{t * 1e3:.2f} ms, median {med * 1e3:.2f} ms '
                 f'({res.solver})', f'{res.fraction:.3f}']
        if PyKDL is None:
            cells += ['n/a (no python3-pykdl)', '', '']
        else:
            tk, (Qk, ok) = best(lambda: kdl_loop(robot, q0, res.T, PyKDL),
                                max(1, args.repeat // 10))
            if ok:
                err = np.abs(kin.end_pose(robot, Qk) - res.T).max()
                ok = err < 1e-6
            cells += [f'{tk * 1e3:.1f} ms', 'yes' if ok else 'no', f'{tk / t:.1f}x']
        print('| ' + ' | '.join(cells) + ' |')
    if not args.no_service:
        service_round_trip(args.rounds)


REFERENCE = '/bench_path_reference/compute_cartesian_path'


def path_request():
    """Return the GetCartesianPath request of the UR5e line, as MoveGroupInterface fills it."""
    from moveit_msgs.srv import GetCartesianPath
    from dh_kinematics.ros.conversions import pose_from_matrix
    robot = load_robot('ur5e')
    q0, T1 = line(robot, 'ur5e')
    req = GetCartesianPath.Request()
    req.group_name, req.link_name = robot.name, robot.frame_names[-1]
    req.header.frame_id = robot.base_frame
    req.start_state.joint_state.name = list(robot.joint_names)
    req.start_state.joint_state.position = [float(v) for v in q0]
    req.waypoints = [pose_from_matrix(T1)]
    req.max_step, req.avoid_collisions = 0.001, True
    return req


def serve_reference():
    """Serve REFERENCE: the node's response to path_request(), computed once, every time."""
    import rclpy
    from moveit_msgs.srv import GetCartesianPath
    from dh_kinematics.ros import cartesian_path, params
    from dh_kinematics.ros.robot_state import build_state
    config = params.defaults(robot_config='ur5e')
    state = build_state(config, lambda msg: None)
    res, _ = cartesian_path.compute_cartesian_path(state, config, np.full(6, np.nan),
                                                   path_request(), GetCartesianPath.Response())
    rclpy.init()
    node = rclpy.create_node('bench_path_reference')
    node.create_service(GetCartesianPath, REFERENCE, lambda request, response: res)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


def build_c_client():
    """Compile path_client.c against the ROS prefixes in use; return its path, or (None, why).

    Include directories and libraries come from every prefix of AMENT_PREFIX_PATH and this
    Python's (the PyPI wheels' ``include/`` and ``lib/``); the wheels' bundled libraries
    (``site-packages/ros_*.libs``, on LD_LIBRARY_PATH of the venv's Python) resolve at run time.
    """
    import os
    import shutil
    import subprocess
    import sysconfig
    import tempfile
    cc = shutil.which('cc') or shutil.which('gcc')
    if cc is None:
        return None, 'no C compiler'
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(':') if p]
    prefixes.append(sys.prefix)
    flags = []
    for p in dict.fromkeys(prefixes):
        inc = os.path.join(p, 'include')
        if os.path.isdir(inc):
            flags += [f'-I{os.path.join(inc, d)}' for d in sorted(os.listdir(inc))]
        lib = os.path.join(p, 'lib')
        if os.path.isdir(lib):
            flags += [f'-L{lib}', f'-Wl,-rpath,{lib}']
    for d in os.environ.get('LD_LIBRARY_PATH', '').split(':'):
        if d:
            flags.append(f'-Wl,-rpath-link,{d}')
    out = os.path.join(tempfile.mkdtemp(prefix='bench_path_'), 'path_client')
    source = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'path_client.c')
    libs = ['rcl', 'rcutils', 'rmw', 'rosidl_runtime_c', 'moveit_msgs__rosidl_generator_c',
            'moveit_msgs__rosidl_typesupport_c', 'sensor_msgs__rosidl_generator_c',
            'geometry_msgs__rosidl_generator_c']
    # the PyPI wheels' librcl needs their Python message libraries, which need libpython
    python = []
    if sysconfig.get_config_var('Py_ENABLE_SHARED'):
        libdir = sysconfig.get_config_var('LIBDIR')
        python = [f'-L{libdir}', f'-Wl,-rpath,{libdir}', '-Wl,--no-as-needed',
                  f'-lpython{sysconfig.get_config_var("LDVERSION")}']
    run = subprocess.run([cc, '-O2', '-o', out, source, *flags,
                          '-Wl,--allow-shlib-undefined', *[f'-l{x}' for x in libs], *python],
                         capture_output=True, text=True)
    if run.returncode != 0:
        return None, 'path_client.c did not build: ' + run.stderr.strip()[-400:]
    return out, ''


def c_client_round_trips(req, rounds, calls):
    """Print the round trips from path_client.c (the response taken into C structs)."""
    import subprocess
    exe, why = build_c_client()
    if exe is None:
        print(f'\ncompiled client: not measured ({why})')
        return
    p = req.waypoints[0]
    argv = [exe, '/dh_kinematics/moveit/compute_cartesian_path', REFERENCE, str(calls),
            req.header.frame_id, req.link_name, req.group_name, repr(req.max_step),
            *[f'{n}={v!r}' for n, v in zip(req.start_state.joint_state.name,
                                           req.start_state.joint_state.position)],
            '--', *[repr(float(x)) for x in (p.position.x, p.position.y, p.position.z,
                                             p.orientation.x, p.orientation.y,
                                             p.orientation.z, p.orientation.w)]]
    print('\n| round trip from a compiled client (rcl, C structs), calls alternating | points | '
          'node median | node worst | reference median | reference worst | node - reference, '
          'median |\n|---|---|---|---|---|---|---|')
    for k in range(rounds):
        run = subprocess.run(argv, capture_output=True, text=True, timeout=600)
        if run.returncode != 0:
            print(f'compiled client failed: {run.stderr.strip()}')
            return
        rows = [line.split()[1:] for line in run.stdout.splitlines() if line.startswith('pair')]
        ours, theirs = (np.array([float(r[i]) for r in rows]) for i in (0, 1))
        points, fraction, code = int(rows[-1][2]), float(rows[-1][3]), int(rows[-1][4])
        assert fraction == 1.0, (fraction, code, ' '.join(argv))
        print(f'| round {k + 1} | {points} | {np.median(ours):.1f} ms | {ours.max():.1f} ms | '
              f'{np.median(theirs):.1f} ms | {theirs.max():.1f} ms | '
              f'{np.median(ours - theirs):+.1f} ms |', flush=True)


def service_round_trip(rounds=3, calls=30):
    """Print the GetCartesianPath round trips of the UR5e line: the node, the reference."""
    try:
        import rclpy
    except ImportError as exc:
        print(f'\nservice round trip: not measured (no ROS: {exc})')
        return
    import subprocess
    from moveit_msgs.srv import GetCartesianPath
    sys.path.insert(0, __file__.rsplit('/', 1)[0])
    from common import call_service, NodeUnderTest, paired_round_trips, stop_all
    req = path_request()
    rclpy.init()
    node = rclpy.create_node('bench_path_client')
    print('\n| round trip (UR5e, 1 m line), calls alternating | points | node median | node '
          'worst | reference median | reference worst | node - reference, median |\n'
          '|---|---|---|---|---|---|---|')
    under_test = NodeUnderTest('ur5e')
    ref = subprocess.Popen([sys.executable, __file__, '--serve-reference'])
    try:
        clients = [node.create_client(GetCartesianPath, name) for name in
                   ('/dh_kinematics/moveit/compute_cartesian_path', REFERENCE)]
        for c in clients:
            assert c.wait_for_service(timeout_sec=60), c.srv_name
        for c in clients:                           # the first two calls warm the caches
            for _ in range(2):
                call_service(node, c, req)
        for k in range(rounds):
            ours, theirs, last = paired_round_trips(node, clients, req, calls)
            assert all(res.fraction == 1.0 for res in last), last[0].error_code.message
            points = len(last[0].solution.joint_trajectory.points)
            print(f'| round {k + 1} | {points} | {np.median(ours):.1f} ms | {ours.max():.1f} ms '
                  f'| {np.median(theirs):.1f} ms | {theirs.max():.1f} ms | '
                  f'{np.median(ours - theirs):+.1f} ms |', flush=True)
        c_client_round_trips(req, rounds, calls)
    finally:
        stop_all(node, under_test, ref)


if __name__ == '__main__':
    main()
