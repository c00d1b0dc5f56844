"""IK in a worker process, so that a long IK call never holds the node's GIL.

The numerical solver runs Python between its compiled attempts; in the node's own process that
competes with the joint-state -> /tf thread for the GIL, and under parallel IK load /tf lost
messages and its latency grew to tens of milliseconds (docs/reliability.md). The worker is a
spawned process (no fork of a process with DDS threads) that imports only the core.
"""

from concurrent.futures import CancelledError, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import multiprocessing
import os
import signal
import threading
import time

import numpy as np

from ..ik import IKResult, IKStatus, solve_ik
from ..ik._kernels import end_error

#: Extra wait past a request's deadline before a still-queued request is cancelled, seconds.
QUEUE_GRACE = 0.02
#: Extra wait past a request's deadline for a worker's answer, seconds: a worker that is later
#: than this (stalled by the machine) gets its request answered TIMED_OUT by the node.
LATE_GRACE = 0.05


#: Worker processes: concurrent IK requests run in parallel up to this many. One core is left
#: to the joint-state stream: on the 2-core machine two busy workers cost /tf 26 % of a 1 kHz
#: stream (one worker: about 1 %), docs/reliability.md.
IK_WORKERS = max(1, min(2, (os.cpu_count() or 1) - 1))


class ShuttingDown(RuntimeError):
    """The worker was stopped while a request waited for it."""


def _init_worker():
    """Worker start: ignore Ctrl-C (the node stops the pool) and load the kernels."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # below the node's priority: a CPU-bound IK search must not take the core that the
    # joint-state -> /tf thread needs (the stream is latency-critical, IK is request/response)
    try:
        os.nice(5)
    except OSError:
        pass
    try:
        import ctypes
        ctypes.CDLL('libc.so.6').prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG: die with the node
    except OSError:
        pass
    from ..ik.solve import warm_up
    from ..robot_yaml import load_robot
    warm_up(load_robot('ur5e'))


def _solve(robot, T, kwargs, deadline):
    # the budget counts from the request's arrival at the node (CLOCK_MONOTONIC is shared by
    # all processes), so time spent queued for a worker is not given again
    remaining = deadline - time.monotonic()
    if remaining <= 0.0:
        return _timed_out(robot, T, kwargs.get('seed'), 'timed out waiting for an IK worker')
    return solve_ik(robot, T, **dict(kwargs, timeout=remaining))


def warm_up_timed_out(robot):
    """Load the kernel of the TIMED_OUT answers that the node computes without a worker."""
    _timed_out(robot, np.eye(4), None, '')


def _timed_out(robot, T, seed, message):
    q = (robot.lower + robot.upper) / 2 if seed is None else np.asarray(seed, dtype=float)
    ep, eo = end_error(np.ascontiguousarray(q, dtype=float), robot.kernel_pack,
                       np.ascontiguousarray(T, dtype=float))
    return IKResult(IKStatus.TIMED_OUT, q, ep, eo, message, solver='none')


class IKWorker:
    """A pool of :data:`IK_WORKERS` processes serving :func:`dh_kinematics.ik.solve_ik`."""

    def __init__(self):
        self._ctx = multiprocessing.get_context('spawn')
        self._closed = False
        self._free = threading.Semaphore(IK_WORKERS)
        self._pool = self._new_pool()

    def _new_pool(self):
        pool = ProcessPoolExecutor(max_workers=IK_WORKERS, mp_context=self._ctx,
                                   initializer=_init_worker)
        # start the processes and load their kernels now (about 2 s), so that the service
        # is only advertised once a request can be served within its timeout
        for f in [pool.submit(int) for _ in range(IK_WORKERS)]:
            f.result(timeout=120)
        return pool

    def solve(self, robot, T, timeout=0.05, **kwargs):
        """Solve in a worker; same arguments and result as ``solve_ik``.

        ``timeout`` is the whole budget from now, including any wait for a free worker: a
        request still queued at its deadline is cancelled and answered TIMED_OUT.
        """
        deadline = time.monotonic() + timeout
        # the wait for a free worker is here, not in the pool's own queue (whose items cannot
        # be cancelled once handed to a process), so a request's deadline holds while queued
        if not self._free.acquire(timeout=timeout + QUEUE_GRACE):
            return _timed_out(robot, T, kwargs.get('seed'), f'timed out after {timeout:.6g} s '
                              'waiting for an IK worker (all busy with other requests)')
        try:
            future = self._pool.submit(_solve, robot, T, kwargs, deadline)
        except BrokenProcessPool:
            self._free.release()
            return self._restart()
        except RuntimeError:             # 'cannot schedule new futures after shutdown'
            self._free.release()
            if self._closed:
                raise ShuttingDown('the node is shutting down') from None
            raise
        # the worker is free again when it finishes, not when the node stops waiting for it
        future.add_done_callback(lambda _: self._free.release())
        try:
            return future.result(timeout=max(0.0, deadline - time.monotonic()) + LATE_GRACE)
        except TimeoutError:
            return _timed_out(robot, T, kwargs.get('seed'), f'the IK worker did not answer '
                              f'within the {timeout:.6g} s timeout (machine overloaded)')
        except BrokenProcessPool:
            return self._restart()
        except CancelledError:           # shutdown() cancelled it while queued
            raise ShuttingDown('the node is shutting down') from None

    def _restart(self):
        if self._closed:
            raise ShuttingDown('the node is shutting down') from None
        self._pool = self._new_pool()
        raise RuntimeError('the IK worker process died; it was restarted') from None

    def shutdown(self):
        """Stop the worker process now, even in the middle of a long IK call."""
        self._closed = True
        # ProcessPoolExecutor has no public kill; terminating its process first makes the
        # joining shutdown below return at once instead of after the running call's timeout
        for p in list(getattr(self._pool, '_processes', {}).values()):
            p.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)
