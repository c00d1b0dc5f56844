"""The IK worker pool's lifecycle without a node: shutdown mid-request, a worker that dies.

The pool lives in ``dh_kinematics.ros`` (the node's side of the process boundary) but imports
no rclpy; these tests drive it directly, with fault injection where a race needs a window.
"""

import os
import signal
import threading
import time

import numpy as np
import pytest

from dh_kinematics import kinematics as kin
from dh_kinematics.ik import IKStatus, Prefer
from dh_kinematics.robot_yaml import load_robot
from ros_helpers import numeric_panda

pytestmark = pytest.mark.ros


class _Problem:
    """The part of services.IKProblem the pool reads."""

    def __init__(self, robot, T, timeout, prefer=Prefer.CLOSEST_TO_SEED):
        self.robot, self.T_0_target, self.seed, self.timeout = robot, T, None, timeout
        self.prefer = prefer

    def kwargs(self):
        return dict(seed=None, timeout=self.timeout, prefer=self.prefer)


@pytest.fixture
def thread_errors(monkeypatch):
    """Collect exceptions that end any thread (the pool's readers report nothing otherwise)."""
    errors = []
    monkeypatch.setattr(threading, 'excepthook', lambda args: errors.append(args.exc_value))
    return errors


def _answers(count, timeout=10.0):
    """Return (callback, wait): the callback collects answers; wait() until ``count`` came."""
    got, done = [], threading.Event()

    def on_done(outcome):
        got.append(outcome)
        if len(got) >= count:
            done.set()

    def wait():
        assert done.wait(timeout), got
        return got
    return on_done, wait


def test_shutdown_while_the_reader_is_between_poll_and_recv(thread_errors, tmp_path):
    """The reader is never left reading a pipe that shutdown closed (seen once in CI).

    The worker's exit wakes the reader's poll; a reader slow inside its recv (a busy machine)
    used to find the handle closed under it by shutdown: TypeError in the thread. The delay
    here holds the reader in that window, and the in-flight request is answered ShuttingDown.
    """
    from dh_kinematics.ros.ik_pool import IKPool, ShuttingDown
    panda = load_robot(numeric_panda(tmp_path))
    T = kin.end_pose(panda, panda.q_middle)
    pool = IKPool(threads=1)
    on_done, wait = _answers(1)
    pool.submit(_Problem(panda, T, 5.0, Prefer.MANIPULABILITY), on_done)   # a 5 s search
    conns = [lane._conn for lane in pool.lanes.values()]
    for conn in conns:

        def slow_recv(size, recv=conn._recv):
            time.sleep(0.3)     # past _check_closed, before the read of the handle
            return recv(size)
        conn._recv = slow_recv
    time.sleep(0.2)
    pool.shutdown()
    (outcome,) = wait()
    assert isinstance(outcome, ShuttingDown), outcome
    for lane, conn in zip(pool.lanes.values(), conns):
        assert not lane._reader.is_alive()
        assert conn.closed                  # by the reader, after its recv saw the EOF
        assert not lane.proc.is_alive()
    assert thread_errors == []


def test_a_worker_that_dies_fails_its_requests_and_its_lane_restarts(thread_errors, tmp_path):
    """Killing a lane's worker answers its requests WorkerDied; later ones are solved.

    A request that arrives while the worker restarts is held and sent to the new worker. The
    restarted worker keeps running after the request (it was once killed with the short-lived
    thread that started it: PR_SET_PDEATHSIG follows the thread).
    """
    from dh_kinematics.ros.ik_pool import IKPool, WorkerDied
    panda = load_robot(numeric_panda(tmp_path))
    pool = IKPool(threads=1)
    try:
        lane = pool.lanes[pool.lane_of(5.0)]
        old_pid = lane.proc.pid
        on_done, wait = _answers(1)
        pool.submit(_Problem(panda, kin.end_pose(panda, panda.q_middle), 5.0,
                             Prefer.MANIPULABILITY), on_done)
        time.sleep(0.2)
        os.kill(old_pid, signal.SIGKILL)
        (outcome,) = wait()
        assert isinstance(outcome, WorkerDied), outcome
        assert str(old_pid) in str(outcome)
        # the restarted worker solves reachable UR5e poses, checked by FK: one sent at once
        # (held while the worker restarts), one after the first answer
        ur5e = load_robot('ur5e')
        for q in ([0.3, -1.2, 1.1, -0.4, 0.9, 0.2], [-0.7, -2.0, 0.8, 1.3, -0.5, 2.0]):
            T = kin.end_pose(ur5e, np.array(q))
            on_done, wait = _answers(1)
            pool.submit(_Problem(ur5e, T, 5.0), on_done)
            (res,) = wait()
            assert res.status == IKStatus.SUCCESS, res
            np.testing.assert_allclose(kin.end_pose(ur5e, res.q), T, atol=1e-9)
            assert lane.proc.pid != old_pid and lane.proc.is_alive()
            time.sleep(0.3)
    finally:
        pool.shutdown()
    assert thread_errors == []


def test_a_stalled_worker_is_answered_timed_out_at_the_deadline(thread_errors, tmp_path):
    """A worker stopped by the OS (SIGSTOP) does not answer: the node's side answers TIMED_OUT
    once the deadline and LATE_GRACE have passed, the reader waking for that deadline alone
    (an idle reader sleeps until an answer, a deadline or a new request); resumed, the worker
    serves the next request."""
    from dh_kinematics.ros.ik_pool import IKPool, LATE_GRACE
    panda = load_robot(numeric_panda(tmp_path))
    T = kin.end_pose(panda, panda.q_middle)
    pool = IKPool(threads=1)
    try:
        time.sleep(0.3)                                # the readers idle
        lane = pool.lanes[pool.lane_of(0.2)]
        os.kill(lane.proc.pid, signal.SIGSTOP)
        try:
            on_done, wait = _answers(1)
            t0 = time.monotonic()
            pool.submit(_Problem(panda, T, 0.2), on_done)
            (res,) = wait()
            waited = time.monotonic() - t0
        finally:
            os.kill(lane.proc.pid, signal.SIGCONT)
        assert res.status == IKStatus.TIMED_OUT and 'did not answer' in res.message, res
        assert waited >= 0.2 + LATE_GRACE - 0.01
        on_done, wait = _answers(1)
        pool.submit(_Problem(panda, T, 0.2), on_done)
        (res,) = wait()
        assert res.status in (IKStatus.SUCCESS, IKStatus.TIMED_OUT), res
        assert 'did not answer' not in res.message, res.message
    finally:
        pool.shutdown()
    assert thread_errors == []


_EXIT_WITHOUT_SHUTDOWN = """
import atexit, sys
from dh_kinematics.ros import ik_pool

def report():   # registered before the pool's own hook, so it runs after it
    print('spawned', *sorted(spawned), flush=True)
    for name, lane in pool.lanes.items():
        print(name, lane._closed, lane.proc.exitcode is not None, flush=True)

atexit.register(report)
spawned = []
spawn = ik_pool._Lane._spawn
ik_pool._Lane._spawn = lambda self: spawned.append(self.name) or spawn(self)
pool = ik_pool.IKPool()
"""


def test_a_process_that_exits_without_shutdown_stops_its_workers_once():
    """A node interrupted while starting exits without shutdown: the pool then stops itself.

    Otherwise multiprocessing's exit handler terminates the workers, an open lane restarts
    its worker meanwhile, and the handler then waits forever for the new one (a node
    SIGINT'ed while starting hung until SIGKILL in CI), or the new one dies with a traceback.
    """
    import subprocess
    import sys
    for _ in range(3):
        done = subprocess.run([sys.executable, '-c', _EXIT_WITHOUT_SHUTDOWN], text=True,
                              capture_output=True, timeout=60)
        assert done.returncode == 0, done.stderr
        assert 'Traceback' not in done.stderr, done.stderr
        lines = done.stdout.splitlines()
        # the pool's hook ran before multiprocessing's: both lanes closed, workers ended,
        # none restarted
        assert lines == ['spawned long short', 'short True True', 'long True True'], lines
