"""joint_states in -> the newest merged state -> /tf and poses out, on a thread of its own.

rclpy's executors spend ~0.25 ms of Python per callback (measured here with a no-op callback
at 1 kHz: 26 % of a core for the SingleThreadedExecutor, 8 % for this loop including the
message's deserialization). The stream has exactly one subscription and an optional rate
tick, so :class:`StreamLoop` waits on a wait set of its own (:mod:`.rclpy_adapter`) and calls
the handlers directly; services stay on the node's MultiThreadedExecutor.

Freshness over backlog: each wake-up takes every queued joint state first, merges all of
them in order (partial states from several publishers still combine), and publishes the
newest and those younger than :data:`FRESHNESS` when their turn comes; older ones are
skipped and counted.
At a rate the node sustains nothing is skipped; past it, /tf shows where the robot is now,
not where it was seconds ago.
"""

import ctypes
import os
import re
import threading
import time

import numpy as np

from .conversions import seconds_from_time
from .rclpy_adapter import SubscriptionWaiter
from ..outputs import output_values

_IDLE_WAIT_NS = 1_000_000_000   # without a tick: wake once a second to notice shutdown
#: A joint state older than this (seconds) when its turn comes, with a newer one taken, is
#: merged but not published (age: :func:`_age_ns`). 20 ms: the stream keeps up at its
#: sustained rate with bursts
#: well inside it (largest backlog at 1 kHz: tens of messages, a few ms), and the age of /tf
#: under overload stays near it.
FRESHNESS = 0.020
#: How often (ns) the stream asks whether ~/end_effector_twist has subscribers: without any,
#: the twist is neither computed nor sent (its send costs as much as a pose message's).
TWIST_RECHECK_NS = 200_000_000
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
    """Serve ``subscription`` of ``node`` in a thread: ``on_batch(batch)`` per wake-up.

    ``batch`` is the list of (message, info) taken in one wake-up, oldest first (at most
    ``max_batch``). With ``period`` > 0 (seconds), ``on_tick()`` also runs every period (the
    publish-rate cap); :meth:`set_period` changes it at run time. ``priority`` > 0 runs the
    thread, and the middleware threads that receive for it (:data:`RECEIVE_THREAD`), under
    SCHED_FIFO at that priority where the process may (else a warning, normal scheduling).
    The subscription's QoS event handlers (message lost, incompatible QoS) are served by the
    loop too, since no executor sees this node.

    ``on_dropped(n)`` reports ``n`` messages that never reached the loop, whether the
    transport or the subscription's history (a burst or a stall longer than its depth) dropped
    them: the gaps in the publication sequence numbers while one publisher is matched. (With
    several, their numbers interleave and rclpy gives no publisher id: not counted.)
    :attr:`max_backlog` is the most messages taken in one wake-up. Exceptions of the handlers
    are theirs to catch; the loop ends on :meth:`shutdown` or when the context shuts down.
    """

    def __init__(self, node, subscription, on_batch, on_tick, priority=0, on_dropped=None,
                 max_batch=1000):
        self._node, self._sub = node, subscription
        self._on_batch, self._on_tick = on_batch, on_tick
        self._on_dropped = on_dropped or (lambda n: None)
        self._gaps = SequenceGaps(subscription.get_publisher_count)
        self._wake = node.create_guard_condition(lambda: None)
        self._waiter = SubscriptionWaiter(node, subscription, self._wake)
        self._max_batch = max_batch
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

    def _take_batch(self):
        gaps, batch, take = self._gaps, [], self._waiter.take
        while len(batch) < self._max_batch:
            taken = take()
            if taken is None:
                break
            missing = gaps.missing(taken[1]['publication_sequence_number'])
            if missing:
                self._on_dropped(missing)
            batch.append(taken)
        self.max_backlog = max(self.max_backlog, len(batch))
        if batch:
            self._on_batch(batch)

    def _run(self):
        _name_this_thread(THREAD_NAME)
        if self._priority > 0:
            self._set_priority()
        waiter = self._waiter
        next_tick = None
        try:
            with waiter.held():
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
                    if waiter.wait(wait_ns):
                        self._take_batch()
                    waiter.serve_events()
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


def _age_ns(info, newest_sent):
    """How old a taken message is now, in ns, on clocks that need not agree with each other.

    The larger of the time since the middleware received it (this machine's clock: a backlog
    in the history) and how long before the newest message of the batch it was sent (the
    publisher's clock: a backlog in the transport). Unknown stamps count as fresh.
    """
    received, sent = info.get('received_timestamp') or 0, info.get('source_timestamp') or 0
    age = time.time_ns() - received if received else 0
    return max(age, newest_sent - sent if sent else 0)


class Streamer:
    """The stream's policy: joint states -> merged q -> output values -> writer -> publish.

    ``publishers`` are the (``/tf``, ``~/poses``, ``~/end_effector_pose``,
    ``~/end_effector_twist``) publishers (the last gets the end frame's twist J(q) q_dot when
    the newest joint state naming the chain's joints carries velocities for all of them); the
    node sets :attr:`state` (a :class:`~.robot_state.RobotState`) and :attr:`config` (a
    :class:`~.params.Config`) and reads :attr:`counts`. :meth:`on_batch` and :meth:`on_tick`
    are the :class:`StreamLoop`'s handlers. Exceptions are logged, never raised: the node
    keeps serving.
    """

    def __init__(self, state, config, publishers, logger, clock, context_ok):
        self.state, self.config = state, config
        self._pub_tf, self._pub_poses, self._pub_ee, self._pub_twist = publishers
        #: (state, the chain's joint velocities) of the newest joint state naming the chain
        self._qd = (None, None)
        self._warned_velocity = False
        #: whether ~/end_effector_twist has subscribers, and when that was last asked (ns)
        self._twist_wanted, self._twist_asked = False, -TWIST_RECHECK_NS
        self._log, self._clock, self._context_ok = logger, clock, context_ok
        #: guards the mergers' q against the services' copies
        self.lock = threading.Lock()
        self.rate_capped = False
        self._pending = None           # stamp of merged data not yet published (rate cap)
        self._warned_zero_stamp = False
        self._warned_unknown = set()
        #: joint_states messages taken; outputs published; accepted joint states merged but
        #: not published because a fresher one was queued; joint_states messages dropped
        #: before the node took them (publication sequence gaps of a single publisher), and
        #: those the middleware itself reports lost. Logged at shutdown.
        self.counts = {'joint_states': 0, 'outputs': 0, 'skipped': 0, 'dropped': 0,
                       'lost': 0}

    def latest_values(self, state):
        """Return a copy of every merged value of ``state`` (a URDF tree's too; NaN: none yet)."""
        with self.lock:
            return state.merger.q.copy()

    def latest_q(self, state):
        """Return a copy of the merged joint vector of ``state`` (NaN where not received yet)."""
        with self.lock:
            return state.merger.q[:state.merger.n_chain].copy()

    # -- the loop's handlers ---------------------------------------------------------------
    def on_batch(self, batch):
        """Merge every (message, info) of one wake-up; publish the fresh ones and the newest."""
        window = int(FRESHNESS * 1e9)
        newest_sent = max(info.get('source_timestamp') or 0 for _, info in batch)
        last, pending, counts = len(batch) - 1, None, self.counts
        for k, (msg, info) in enumerate(batch):
            counts['joint_states'] += 1
            try:
                stamp = self._merge(msg)
                if stamp is None:
                    continue
                if self.rate_capped:
                    self._pending = stamp
                elif k == last or _age_ns(info, newest_sent) <= window:
                    self._publish(self.state, stamp)
                    pending = None
                else:
                    pending = stamp
                    counts['skipped'] += 1
            except Exception as exc:  # noqa: B902 -- the node must keep serving
                self._error('joint state not processed', exc)
        if pending is not None:      # the newest accepted state, when the last was rejected
            counts['skipped'] -= 1
            try:
                self._publish(self.state, pending)
            except Exception as exc:  # noqa: B902
                self._error('publishing failed', exc)

    def on_tick(self):
        """Publish the merged state if anything new arrived (publish_frequency > 0)."""
        try:
            # on_batch sets _pending on this same (stream) thread: no lock needed
            stamp, self._pending = self._pending, None
            if stamp is not None:
                self._publish(self.state, stamp)
        except Exception as exc:  # noqa: B902 -- the node must keep serving
            self._error('publishing failed', exc)

    def on_lost(self, info):
        """Count and warn: the middleware lost joint_states messages (its QoS event)."""
        # best-effort input the transport dropped (a starved receive thread, a full queue);
        # the same messages show up as a sequence gap (on_dropped) when taken
        self.counts['lost'] = info.total_count
        self._log.warning(f'joint_states: the middleware lost {info.total_count_change} '
                          f'({info.total_count} in total); the machine may be overloaded',
                          throttle_duration_sec=5.0)

    def on_dropped(self, n):
        """Messages the loop saw missing from the publisher's sequence numbers."""
        c = self.counts
        c['dropped'] += n
        self._log.warning(
            f'joint_states: {n} messages dropped before the node took them ({c["dropped"]} in '
            'total), no output for them; the machine may be overloaded, or the publisher '
            'bursts beyond the history depth', throttle_duration_sec=5.0)

    def summary(self, max_backlog, depth):
        """Return the accounting line logged at shutdown."""
        c = self.counts
        return (f'{c["joint_states"]} joint_states messages taken, {c["outputs"]} outputs '
                f'published, {c["skipped"]} skipped for fresher ones, {c["dropped"]} dropped '
                f'before taken ({c["lost"]} reported lost by the middleware); largest backlog '
                f'{max_backlog} (history depth {depth})')

    # -- policy ----------------------------------------------------------------------------
    def _error(self, what, exc):
        # after Ctrl-C the publishers are invalid before the stream thread stops: not an error
        if self._context_ok():
            self._log.error(f'{what}: {exc!r}', throttle_duration_sec=5.0)

    def _merge(self, msg):
        """Merge one JointState; return its output stamp (sec, nanosec), or None if rejected."""
        log, config = self._log, self.config
        stamp = msg.header.stamp
        if config.ignore_timestamp:
            stamp = self._clock.now().to_msg()
        elif stamp.sec == 0 and stamp.nanosec == 0:
            stamp = self._clock.now().to_msg()
            if not self._warned_zero_stamp:
                self._warned_zero_stamp = True
                log.warning('JointState with a zero stamp: stamping with the node clock '
                            '(set ignore_timestamp to silence this)')
        state = self.state
        # velocities are read only for a twist that someone reads (3-4 us a message)
        velocity = msg.velocity if self._twist_subscribed() else ()
        with self.lock:
            res = state.merger.update(msg.name, msg.position, seconds_from_time(stamp),
                                      velocity)
        for n in res.unknown:
            if n not in self._warned_unknown:
                self._warned_unknown.add(n)
                log.warning(f'ignoring joint {n!r}: robot {state.name} has no such joint')
        if not res.accepted:
            log.warning(f'JointState rejected: {res.reason}', throttle_duration_sec=2.0)
            return None
        if res.clock_reset:
            log.warning('JointState stamp jumped back: treating it as a clock reset')
        if res.out_of_limits:
            log.warning(f'joint position(s) outside the limits (published as received): '
                        f'{", ".join(res.out_of_limits)}', throttle_duration_sec=5.0)
        if res.names_chain:
            qd = res.chain_velocity
            self._qd = (state, qd)
            if len(velocity) and qd is None and not self._warned_velocity:
                self._warned_velocity = True
                log.warning(f'JointState velocity: {len(velocity)} values for {len(msg.name)} '
                            "names, or not finite / not all the chain's joints: no "
                            'end_effector_twist for it')
        return (stamp.sec, stamp.nanosec)

    def _twist_subscribed(self):
        """Return whether ~/end_effector_twist has subscribers (asked every 0.2 s)."""
        now = time.monotonic_ns()
        if now - self._twist_asked >= TWIST_RECHECK_NS:
            self._twist_asked = now
            self._twist_wanted = self._pub_twist.get_subscription_count() > 0
        return self._twist_wanted

    def _publish(self, state, stamp):
        merger, layout, writer = state.merger, state.layout, state.writer
        q = merger.q
        known = np.isfinite(q)
        self.counts['outputs'] += 1
        publish_tf = self.config.publish_tf
        has_poses = bool(layout.poses)
        owner, qd = self._qd
        qd = qd if qd is not None and owner is state and has_poses and \
            self._twist_subscribed() else None
        if known.all():
            values = output_values(layout, q, qd)
            tf, poses, ee = writer.write(values[0], values[1], stamp)
            if publish_tf:
                self._pub_tf.publish(tf)
            if has_poses:
                self._pub_poses.publish(poses)
                self._pub_ee.publish(ee)
            if qd is not None:
                self._pub_twist.publish(writer.twist(values[2], stamp))
            return
        # a /tf transform depends on its own value only: publish those of the known joints (a
        # JointState naming some joints publishes those, as robot_state_publisher)
        rows = np.flatnonzero(known[layout.tf_joint])
        chain_known = has_poses and merger.chain_complete
        if (publish_tf and len(rows)) or chain_known:
            qd = qd if chain_known else None
            values = output_values(layout, np.where(known, q, 0.0), qd)
            tf_values, pose_values = values[:2]
            if publish_tf and len(rows):
                self._pub_tf.publish(writer.write(tf_values, None, stamp, tuple(rows))[0])
            if chain_known:
                poses, ee = writer.write_poses(pose_values, stamp)
                self._pub_poses.publish(poses)
                self._pub_ee.publish(ee)
                if qd is not None:
                    self._pub_twist.publish(writer.twist(values[2], stamp))
        if has_poses and not chain_known:
            self._log.warning(f'waiting for joint(s) {", ".join(merger.chain_missing)} before '
                              'publishing poses', throttle_duration_sec=5.0)
