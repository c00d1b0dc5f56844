"""Numerical IK off the node's GIL, in worker processes that no client can monopolise.

The numerical solver runs Python between its compiled attempts; in the node's own process
that competes with the joint-state -> /tf thread for the GIL (docs/reliability.md). So it
runs in spawned worker processes (no fork of a process with DDS threads) that import only
the core. Availability, whatever the clients ask:

* two lanes: requests with a timeout up to :data:`SHORT_LANE_MAX` go to the short lane's
  process, longer ones to the long lane's, which runs at a lower priority (nice 15 against
  5): a client's 10 s search cannot take the CPU from the 50 ms requests of others;
* in each lane every request runs on a thread of its own (up to :data:`LANE_THREADS` at once;
  the compiled attempts release the GIL), so requests share the CPU instead of queueing
  behind each other: no request waits for another one to end;
* the node never blocks on a worker: :meth:`IKPool.submit` returns at once and the answer
  comes back through a callback, so the executor's threads stay free for other requests,
  services and parameters;
* every request ends by its deadline: a worker later than ``timeout + LATE_GRACE`` (a stalled
  machine) is answered TIMED_OUT by the node, and the request's own timeout counts from its
  arrival, queueing included. The node's ``max_ik_timeout`` bounds how long any request can
  occupy a thread.
"""

import atexit
import itertools
import multiprocessing
from multiprocessing.connection import wait as mp_wait
import os
import signal
import sys
import threading
import time

import numpy as np

from ..ik import IKResult, IKStatus, pose_error
from ..kinematics import end_pose

#: Requests with a timeout up to this many seconds use the short lane.
SHORT_LANE_MAX = 0.25
#: Requests run at once in one lane (each on a thread of the lane's process).
LANE_THREADS = 4
#: Extra wait past a request's deadline for a worker's answer, seconds: a worker later than
#: this (stalled by the machine) gets its request answered TIMED_OUT by the node.
LATE_GRACE = 0.05
#: nice value of each lane's process: below the node (the stream is latency-critical, IK is
#: request/response), the long lane below the short one.
LANE_NICE = {'short': 5, 'long': 15}


class ShuttingDown(RuntimeError):
    """The pool was stopped while a request was in it."""


class WorkerDied(RuntimeError):
    """The worker process of a lane ended while a request was in it (it is restarted)."""


def timed_out(robot, T, seed, message):
    """Return a TIMED_OUT IKResult for the seed (the middle of the limits when None)."""
    q = robot.q_middle if seed is None else np.asarray(seed, dtype=float)
    _, ep, eo = pose_error(end_pose(robot, q), T)
    return IKResult(IKStatus.TIMED_OUT, q, float(ep), float(eo), message, solver='none')


def warm_up_timed_out(robot):
    """Load the kernel of the TIMED_OUT answers that the node computes itself (None: no chain)."""
    if robot is not None:
        timed_out(robot, np.eye(4), None, '')


def _solve(robot, T, kwargs, deadline):
    from ..ik import solve_ik
    # the budget counts from the request's arrival at the node (CLOCK_MONOTONIC is shared by
    # all processes), so time spent queued in the lane is not given again
    remaining = deadline - time.monotonic()
    if remaining <= 0.0:
        return timed_out(robot, T, kwargs.get('seed'), 'timed out before a worker thread '
                         f'took the request (the timeout of {kwargs.get("timeout", 0):.6g} s '
                         f'counts from its arrival; {LANE_THREADS} threads a lane)')
    return solve_ik(robot, T, **dict(kwargs, timeout=remaining))


def _worker_main(conn, name, nice, threads):
    """Serve a lane in its process: each request on a thread, answers sent back as (id, result)."""
    from concurrent.futures import ThreadPoolExecutor
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # the node stops the pool
    try:
        import ctypes
        ctypes.CDLL(None).prctl(15, name.encode()[:15])   # PR_SET_NAME: dh_ik_short in top
    except (OSError, AttributeError):
        pass
    try:
        os.nice(nice)
    except OSError:
        pass
    try:
        import ctypes
        ctypes.CDLL('libc.so.6').prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG: die with the node
    except OSError:
        pass
    sys.setswitchinterval(1e-4)     # requests' Python parts take turns quickly
    from ..ik.solve import warm_up
    from ..robot_yaml import load_robot
    warm_up(load_robot('ur5e'))     # every solver path once (Python's first pass; no compiling)
    send_lock = threading.Lock()

    def run(rid, robot, T, kwargs, deadline):
        try:
            out = _solve(robot, T, kwargs, deadline)
        except Exception as exc:  # noqa: B902 -- reported to the node, the lane keeps going
            out = RuntimeError(f'IK failed in the worker: {exc!r}')
        with send_lock:
            conn.send((rid, out))

    conn.send(('ready', os.getpid()))
    pool = ThreadPoolExecutor(max_workers=threads)
    while True:
        try:
            item = conn.recv()
        except (EOFError, OSError):
            break
        if item is None:
            break
        pool.submit(run, *item)


class _Lane:
    """One worker process, its pipe, the requests in it, and the thread that reads answers.

    The reader thread lives as long as the lane and restarts the worker when it dies: the
    worker's PR_SET_PDEATHSIG fires when the *thread* that started it ends, so a worker
    started by a short-lived thread would be killed with it.
    """

    #: Seconds a worker may take to import the core and run its solvers once.
    START_TIMEOUT = 120.0

    def __init__(self, ctx, name, nice, threads):
        self.name, self._ctx, self._nice, self._threads = name, ctx, nice, threads
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self._pending = {}          # id -> (deadline, on_done, robot, T, seed, message)
        self._closed = False
        self._failure = None        # why the lane cannot serve (its worker would not restart)
        self._conn = None           # None while the worker (re)starts: requests are held
        self._reader = None
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_w, False)
        self.proc, self._new_conn = self._spawn()

    def _spawn(self):
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_main, name=f'dh_ik_{self.name}',
                                 args=(child, f'dh_ik_{self.name}', self._nice, self._threads),
                                 daemon=True)
        proc.start()
        child.close()
        return proc, parent

    def _await_ready(self, proc, conn):
        """Wait for the worker's first message; held requests still expire meanwhile."""
        give_up = time.monotonic() + self.START_TIMEOUT
        try:
            while not conn.poll(LATE_GRACE):
                self._expire()
                if self._closed:
                    raise ShuttingDown('the node is shutting down')
                if time.monotonic() > give_up:
                    raise RuntimeError(f'IK {self.name} lane: the worker did not start in '
                                       f'{self.START_TIMEOUT:g} s')
            conn.recv()
        except (EOFError, OSError):
            proc.join(1)
            raise RuntimeError(f'IK {self.name} lane: the worker process ended while starting '
                               f'(exit status {proc.exitcode})') from None
        except BaseException:
            proc.terminate()
            conn.close()
            raise

    def wait_ready(self):
        """Wait until the spawned worker has imported the core and run its solvers, then use it.

        So the service is only advertised once a request can be served within its timeout.
        """
        self._await_ready(self.proc, self._new_conn)
        if not self._use(self.proc, self._new_conn):
            raise ShuttingDown('the node is shutting down')
        self._reader = threading.Thread(target=self._read, name=f'dh_ik_{self.name}_reader',
                                        daemon=True)
        self._reader.start()

    def _use(self, proc, conn):
        """Send requests to this worker from now on, the held ones first; False: closing."""
        with self._lock:
            if self._closed:
                return False
            self.proc, self._conn = proc, conn
            held = [e[5] for e in self._pending.values()]
        for message in held:
            self._send(conn, message)
        return True

    def _send(self, conn, message):
        try:
            with self._send_lock:
                conn.send(message)
        except (OSError, ValueError):         # the worker died meanwhile: _read reports it
            pass

    @property
    def busy(self):
        """Requests in the lane now."""
        return len(self._pending)

    def submit(self, rid, problem, deadline, on_done):
        message = (rid, problem.robot, problem.T_0_target, problem.kwargs(), deadline)
        with self._lock:
            if self._closed:
                raise ShuttingDown('the node is shutting down')
            if self._failure is not None:
                raise self._failure
            self._pending[rid] = (deadline, on_done, problem.robot, problem.T_0_target,
                                  problem.seed, message)
            conn = self._conn
            try:            # open while not closed: shutdown closes it under this lock
                os.write(self._wake_w, b'.')   # the reader recomputes its next deadline
            except BlockingIOError:            # full: the reader is awake anyway
                pass
        if conn is not None:
            self._send(conn, message)

    def _finish(self, rid, outcome):
        with self._lock:
            entry = self._pending.pop(rid, None)
        if entry is not None:
            entry[1](outcome)

    def _expire(self):
        now = time.monotonic()
        with self._lock:
            late = [(rid, e) for rid, e in self._pending.items() if now > e[0] + LATE_GRACE]
            for rid, _ in late:
                del self._pending[rid]
        for rid, (deadline, on_done, robot, T, seed, _) in late:
            on_done(timed_out(robot, T, seed, 'the IK worker did not answer within the '
                              'timeout (machine overloaded)'))

    def _next_wake(self):
        """Seconds until the first request in the lane is late; None: no request in it."""
        with self._lock:
            deadlines = [e[0] for e in self._pending.values()]
        if not deadlines:
            return None
        return max(0.0, min(deadlines) + LATE_GRACE - time.monotonic()) + 1e-3

    def _serve(self, conn):
        """Deliver the worker's answers and expire late requests until its pipe closes.

        The thread sleeps until an answer, the first deadline, or a new request (submit
        writes a byte to the wake pipe): an idle lane takes no CPU.
        """
        while True:
            try:
                ready = mp_wait([conn, self._wake_r], self._next_wake())
                if self._wake_r in ready:
                    os.read(self._wake_r, 4096)
                if conn in ready:
                    rid, outcome = conn.recv()
                    self._finish(rid, outcome)
                self._expire()
            except (EOFError, OSError):
                return

    def _read(self):
        while True:
            proc, conn = self.proc, self._conn
            self._serve(conn)
            # the reader owns its end of the pipe: closed here, never under a recv of this
            # thread; the worker ended: fail what was in it, then restart it unless closing
            with self._lock:
                conn.close()
                self._conn = None
                pending, self._pending = self._pending, {}
                closed = self._closed
            err = ShuttingDown('the node is shutting down') if closed else \
                WorkerDied(f'the IK {self.name} lane worker (pid {proc.pid}) died; restarted')
            for _, on_done, *_ in pending.values():
                on_done(err)
            if closed:
                return
            try:
                new_proc, new_conn = self._spawn()
                self._await_ready(new_proc, new_conn)
            except ShuttingDown as exc:
                self._fail_held(exc)
                return
            except RuntimeError as exc:
                failure = WorkerDied(f'the IK {self.name} lane worker could not be restarted: '
                                     f'{exc}')
                with self._lock:
                    self._failure = failure
                self._fail_held(failure)
                return
            if not self._use(new_proc, new_conn):
                new_proc.terminate()
                new_conn.close()
                self._fail_held(ShuttingDown('the node is shutting down'))
                return

    def _fail_held(self, exc):
        with self._lock:
            held, self._pending = self._pending, {}
        for _, on_done, *_ in held.values():
            on_done(exc)

    def shutdown(self):
        with self._lock:
            if self._closed:        # idempotent: the wake pipe's fds may be reused by now
                return
            self._closed = True
            proc, reader = self.proc, self._reader
        # terminate: a request in the middle of a long search would otherwise end only at its
        # deadline. The worker's end closing wakes the reader with EOF, and the reader closes
        # the pipe: closing it here could pull the handle from under the reader's recv.
        proc.terminate()
        proc.join(5)
        if reader is not None:
            reader.join(5)
        else:                       # stopped before wait_ready handed the pipe to a reader
            self._new_conn.close()
        if reader is None or not reader.is_alive():
            with self._lock:
                os.close(self._wake_r)
                os.close(self._wake_w)


class IKPool:
    """The two IK lanes; :meth:`submit` never blocks."""

    def __init__(self, threads=LANE_THREADS):
        ctx = multiprocessing.get_context('spawn')
        self._ids = itertools.count()
        self.lanes = {}
        try:
            # both processes start at once, then both are waited for
            for name, nice in LANE_NICE.items():
                self.lanes[name] = _Lane(ctx, name, nice, threads)
            for lane in self.lanes.values():
                lane.wait_ready()
        except BaseException:       # a Ctrl-C or a worker that would not start
            self.shutdown()
            raise
        # A process that exits without shutdown (Ctrl-C while the node is still starting)
        # must close the lanes before multiprocessing's exit handler (registered earlier,
        # so run later) terminates the workers: a lane still open would restart its worker
        # meanwhile, and that handler then waits forever for the new one.
        atexit.register(self.shutdown)

    @staticmethod
    def lane_of(timeout):
        """Return the lane a request with this timeout goes to."""
        return 'short' if timeout <= SHORT_LANE_MAX else 'long'

    def submit(self, problem, on_done):
        """Solve an :class:`~.services.IKProblem` in its lane; ``on_done(result or error)``.

        ``on_done`` runs on a reader thread with an IKResult, or with a ShuttingDown /
        WorkerDied / RuntimeError instance. The timeout counts from now.
        """
        deadline = time.monotonic() + problem.timeout
        self.lanes[self.lane_of(problem.timeout)].submit(next(self._ids), problem, deadline,
                                                         on_done)

    def shutdown(self):
        """Stop the workers now, even in the middle of long IK calls; idempotent."""
        for lane in self.lanes.values():
            lane.shutdown()
        atexit.unregister(self.shutdown)    # last: a Ctrl-C in the loop leaves it to exit
