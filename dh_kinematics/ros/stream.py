"""The joint-state -> /tf thread: one subscription served by a minimal wait loop.

rclpy's executors spend ~0.25 ms of Python per callback (measured here with a no-op callback
at 1 kHz: 26 % of a core for the SingleThreadedExecutor, 8 % for this loop including the
message's deserialization). The stream has exactly one subscription and an optional rate
tick, so it waits on a wait set of its own (the same rcl wait set the executors build, reused
instead of rebuilt) and calls the handlers directly. Services stay on the node's
MultiThreadedExecutor.
"""

import os
import threading
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

_IDLE_WAIT_NS = 1_000_000_000   # without a tick: wake once a second to notice shutdown


class StreamLoop:
    """Serve ``subscription`` of ``node`` in a thread: ``on_message(msg)`` per message.

    With ``period`` > 0 (seconds), ``on_tick()`` also runs every period (the publish-rate
    cap); :meth:`set_period` changes it at run time. ``priority`` > 0 runs the thread under
    SCHED_FIFO at that priority where the process may (else a warning, normal scheduling).
    Exceptions of the handlers are theirs to catch; the loop ends on :meth:`shutdown` or when
    the context shuts down.
    """

    def __init__(self, node, subscription, on_message, on_tick, priority=0):
        self._node, self._sub = node, subscription
        self._on_message, self._on_tick = on_message, on_tick
        self._wake = node.create_guard_condition(lambda: None)
        self._ws = _rclpy.WaitSet(1, 1, 0, 0, 0, 0, node.context.handle)
        self._period = 0.0
        self._priority = int(priority)
        self._running = False
        self._thread = threading.Thread(target=self._run, daemon=True,
                                        name=node.get_name() + '_loop')

    def start(self):
        """Start the thread."""
        self._running = True
        self._thread.start()

    @property
    def period(self):
        """Seconds between ``on_tick`` calls; 0: no tick."""
        return self._period

    def set_period(self, period):
        """Run ``on_tick`` every ``period`` seconds from now on (0: never)."""
        self._period = float(period)
        self._wake.trigger()

    def shutdown(self, timeout=10.0):
        """Stop the thread; return True when it has ended."""
        self._running = False
        if not self._thread.is_alive():
            return True
        self._wake.trigger()
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def _set_priority(self):
        log = self._node.get_logger()
        try:
            # pid 0 is the calling thread on Linux
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self._priority))
        except (AttributeError, OSError) as exc:
            log.warning(f'stream_priority {self._priority}: cannot use SCHED_FIFO ({exc}); '
                        'the stream thread keeps normal scheduling')
            return
        log.info(f'stream thread at SCHED_FIFO priority {self._priority}')

    def _run(self):
        if self._priority > 0:
            self._set_priority()
        ws, sub, msg_type = self._ws, self._sub, self._sub.msg_type
        next_tick = None
        try:
            with sub.handle, self._wake.handle:
                while self._running and self._node.context.ok():
                    period = self._period
                    wait_ns = _IDLE_WAIT_NS
                    if period > 0.0:
                        now = time.monotonic()
                        if next_tick is None:
                            next_tick = now + period
                        if now >= next_tick:
                            self._on_tick()
                            # keep the phase; after a stall start again from now
                            next_tick = max(next_tick + period, now)
                        wait_ns = max(0, int((next_tick - time.monotonic()) * 1e9))
                    else:
                        next_tick = None
                    ws.clear_entities()
                    ws.add_subscription(sub.handle)
                    ws.add_guard_condition(self._wake.handle)
                    ws.wait(wait_ns)
                    if ws.is_ready('subscription', 0):
                        taken = sub.handle.take_message(msg_type, False)
                        while taken is not None:
                            self._on_message(taken[0])
                            taken = sub.handle.take_message(msg_type, False)
        except Exception:  # noqa: B902 -- expected only while the context shuts down
            if self._node.context.ok() and self._running:
                raise
