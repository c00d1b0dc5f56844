"""Helpers for the node tests: start the real executable, spin until a condition holds."""

import signal
import subprocess
import time


def node_command():
    """Return the installed dh_kinematics_node executable, else ``python -m`` of the module."""
    from dh_kinematics.ros.executables import command
    return command('dh_kinematics_node')


def _die_with_parent():
    """Child-side: get SIGTERM when the test process dies, so no node outlives a crash."""
    import ctypes
    PR_SET_PDEATHSIG = 1
    ctypes.CDLL('libc.so.6', use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def start_node(*ros_args, stderr=subprocess.PIPE):
    """Start the node with ``--ros-args`` arguments; return the Popen."""
    return subprocess.Popen(node_command() + ['--ros-args', *ros_args], stdout=subprocess.PIPE,
                            stderr=stderr, text=True, preexec_fn=_die_with_parent)


def stop(proc, timeout=10):
    """SIGINT the process, wait, return (returncode, stdout, stderr)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        try:
            out, err = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            # a child of the node (an IK worker) outlived it and holds the pipes open:
            # waiting for their end would hang the suite
            proc.wait()
            for f in (proc.stdout, proc.stderr):
                if f is not None:
                    f.close()
            out, err = '', 'the node did not stop, and a child of it holds its output'
    return proc.returncode, out, err


def stop_nodes(procs, warned=()):
    """Stop every node of ``procs`` ({name: Popen}); each must exit 0.

    Those named in ``warned`` were sent requests with ``avoid_collisions`` (as MoveIt sends
    every request): each (a YAML robot) must have said once, in its log, that it has no
    collision geometry.
    """
    for name, p in procs.items():
        code, _, err = stop(p)
        assert code == 0, err
        if name in warned:
            assert err.count('has no collision geometry') == 1, err


def spin_until(node, predicate, timeout=10.0):
    """Spin ``node`` until ``predicate()`` is true; return whether it became true."""
    import rclpy
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.02)
    return predicate()


def call(node, client, request, timeout=10.0, resend_after=5.0):
    """Call a service and spin until the response arrives; return it (or raise).

    For quick requests only: one unanswered after ``resend_after`` seconds is sent again.
    wait_for_service sees the server's request side; on a loaded machine the response side
    may match later, and the middleware then drops the first response (seen beside two CPU
    hogs: a 0.5 s IK request with no response in 30 s).
    """
    assert client.wait_for_service(timeout_sec=timeout), f'{client.srv_name} not available'
    deadline = time.monotonic() + timeout
    while True:
        future = client.call_async(request)
        wait = min(resend_after, deadline - time.monotonic())
        if spin_until(node, future.done, max(wait, 0.0)):
            return future.result()
        client.remove_pending_request(future)
        assert time.monotonic() < deadline, f'{client.srv_name}: no response'


def numeric_panda(tmp_path):
    """Return the path of a Panda whose IK has no closed form (for long numerical searches).

    The shipped Panda has one with joint 7 held (axes 1, 2, 3 meet, axes 5 and 6 meet); moving
    axis 6 1 cm off axis 5 (a_5 = 0.01 m) leaves the numerical solver, whose manipulability
    search uses its whole budget.
    """
    import pathlib
    root = pathlib.Path(__file__).resolve().parent.parent
    text = (root / 'config' / 'panda.yaml').read_text()
    skewed = text.replace('{name: panda_joint6, type: revolute, a: 0,',
                          '{name: panda_joint6, type: revolute, a: 0.01,')
    assert skewed != text
    path = tmp_path / 'panda_numeric.yaml'
    path.write_text(skewed)
    return str(path)
