"""The joint-state -> /tf thread: one subscription served by a minimal wait loop.

rclpy's executors spend ~0.25 ms of Python per callback (measured here with a no-op callback
at 1 kHz: 26 % of a core for the SingleThreadedExecutor, 8 % for this loop including the
message's deserialization). The stream has exactly one subscription and an optional rate
tick, so it waits on a wait set of its own (the same rcl wait set the executors build, reused
instead of rebuilt) and calls the handlers directly. Services stay on the node's
MultiThreadedExecutor.
"""

import contextlib
import ctypes
import os
import re
import threading
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

_IDLE_WAIT_NS = 1_000_000_000   # without a tick: wake once a second to notice shutdown

#: Name of the stream thread in the OS (``top -H``, ``/proc/<pid>/task/*/comm``).
THREAD_NAME = 'dh_stream'
#: The middleware threads that deliver received messages to subscriptions: Fast DDS (2.13+)
#: names its transport reception threads dds.shm.<port> and dds.udp.<port>, Cyclone DDS
#: recv, recvUC and recvMC.
RECEIVE_THREAD = re.compile(r'dds\.(shm|udp)\.\d+|recv(UC|MC)?')


def thread_names(pid='self'):
    """``{tid: name}`` of the threads of a process, from /proc."""
    names = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            with open(f'/proc/{pid}/task/{tid}/comm') as f:
                names[int(tid)] = f.read().strip()
        except OSError:        # the thread ended meanwhile
            pass
    return names


def _name_this_thread(name):
    try:
        ctypes.CDLL(None).prctl(15, name.encode()[:15])    # PR_SET_NAME
    except (OSError, AttributeError):
        pass


class StreamLoop:
    """Serve ``subscription`` of ``node`` in a thread: ``on_message(msg)`` per message.

    With ``period`` > 0 (seconds), ``on_tick()`` also runs every period (the publish-rate
    cap); :meth:`set_period` changes it at run time. ``priority`` > 0 runs the thread, and the
    middleware threads that receive for it (:data:`RECEIVE_THREAD`), under SCHED_FIFO at that
    priority where the process may (else a warning, normal scheduling).
    The subscription's QoS event handlers (``event_callbacks``: message lost, incompatible
    QoS) are served by the loop too, since no executor sees this node.

    ``on_dropped(n)`` reports ``n`` messages that never reached ``on_message``, whether the
    transport or the subscription's history (a burst or a stall longer than its depth) dropped
    them: the gaps in the publication sequence numbers while one publisher is matched. (With
    several, their numbers interleave and rclpy gives no publisher id: not counted.)
    :attr:`max_backlog` is the most messages taken in one wake-up. Exceptions of the handlers
    are theirs to catch; the loop ends on :meth:`shutdown` or when the context shuts down.
    """

    def __init__(self, node, subscription, on_message, on_tick, priority=0, on_dropped=None):
        self._node, self._sub = node, subscription
        self._on_message, self._on_tick = on_message, on_tick
        self._on_dropped = on_dropped or (lambda n: None)
        self._gaps = SequenceGaps(subscription.get_publisher_count)
        self._wake = node.create_guard_condition(lambda: None)
        self._events = list(subscription.event_handlers)
        self._ws = _rclpy.WaitSet(1, 1, 0, 0, 0, len(self._events), node.context.handle)
        self.max_backlog = 0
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
        # The middleware's reception threads feed the subscription's history: left at normal
        # scheduling they are what a loaded machine starves (stream_priority alone lost more
        # joint states in the soak than default scheduling, docs/reliability.md).
        log, param = self._node.get_logger(), os.sched_param(self._priority)
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, param)    # pid 0: the calling thread
        except (AttributeError, OSError) as exc:
            log.warning(f'stream_priority {self._priority}: cannot use SCHED_FIFO ({exc}); '
                        'the stream thread keeps normal scheduling')
            return
        receivers = []
        for tid, name in sorted(thread_names().items()):
            if RECEIVE_THREAD.fullmatch(name):
                try:
                    os.sched_setscheduler(tid, os.SCHED_FIFO, param)
                    receivers.append(name)
                except OSError as exc:
                    log.warning(f'stream_priority: thread {name} keeps its scheduling ({exc})')
        log.info(f'stream thread and middleware receive threads ({", ".join(receivers)}) at '
                 f'SCHED_FIFO priority {self._priority}')

    def _take_all(self, handle, msg_type):
        gaps, n = self._gaps, 0
        taken = handle.take_message(msg_type, False)
        while taken is not None:
            n += 1
            missing = gaps.missing(taken[1]['publication_sequence_number'])
            if missing:
                self._on_dropped(missing)
            self._on_message(taken[0])
            taken = handle.take_message(msg_type, False)
        self.max_backlog = max(self.max_backlog, n)

    def _run(self):
        _name_this_thread(THREAD_NAME)
        if self._priority > 0:
            self._set_priority()
        ws, sub, msg_type = self._ws, self._sub, self._sub.msg_type
        next_tick = None
        try:
            with sub.handle, self._wake.handle, contextlib.ExitStack() as held:
                for handler in self._events:
                    held.enter_context(handler)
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
                    for handler in self._events:
                        handler.add_to_wait_set(ws)
                    ws.wait(wait_ns)
                    if ws.is_ready('subscription', 0):
                        self._take_all(sub.handle, msg_type)
                    for handler in self._events:
                        if handler.is_ready(ws):
                            data = handler.take_data()
                            if data is not None:
                                handler.callback(data)
        except Exception:  # noqa: B902 -- expected only while the context shuts down
            if self._node.context.ok() and self._running:
                raise


class SequenceGaps:
    """Messages missing between consecutive publication sequence numbers of one publisher.

    The sequence numbers of several publishers interleave, so gaps count only while
    ``publisher_count()`` is 1; it is asked on an irregular number only, at most once a
    second while it is above 1.
    """

    RECHECK = 1.0   # seconds

    def __init__(self, publisher_count):
        self._publisher_count = publisher_count
        self._last = 0
        self._several_until = 0.0

    def single_publisher(self):
        """Whether exactly one publisher is matched now (cached while there are several)."""
        now = time.monotonic()
        if now < self._several_until:
            return False
        if self._publisher_count() == 1:
            return True
        self._several_until = now + self.RECHECK
        return False

    def missing(self, seq):
        """Account for sequence number ``seq`` (None: unknown); return how many were skipped."""
        last = self._last
        if seq is None or seq == last + 1:
            self._last = seq or 0
            return 0
        self._last = seq
        # a restarted publisher begins again at 1; the first message seen may be any number
        if last == 0 or seq <= last or not self.single_publisher():
            return 0
        return seq - last - 1
