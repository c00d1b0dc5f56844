"""Timing helpers shared by the benchmark scripts: best-of-repeats, ratio tables."""

import timeit


def best_time(fn, number=None, repeat=5, budget=0.2):
    """Return the best time of one call of ``fn`` in seconds (best of ``repeat`` runs).

    ``number`` calls make one run; if not given it is chosen so that a run takes about
    ``budget`` seconds.
    """
    fn()  # warm up (numba compilation, caches)
    if number is None:
        t = timeit.timeit(fn, number=1)
        number = max(1, int(budget / max(t, 1e-9)))
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def fmt_time(t):
    """Format seconds as ns / us / ms."""
    if t < 1e-6:
        return f'{t * 1e9:.0f} ns'
    if t < 1e-3:
        return f'{t * 1e6:.2f} us'
    return f'{t * 1e3:.2f} ms'


def ratio_table(title, rows, peers, ours='dh_kinematics'):
    """Return a markdown table: one row per operation, time of ours and peer/ours ratios.

    ``rows`` maps operation -> {library: seconds or None (not offered)}.
    """
    head = f'| {title} | {ours} | ' + ' | '.join(f'{p} (x ours)' for p in peers) + ' |'
    lines = [head, '|' + '---|' * (len(peers) + 2)]
    for op, times in rows.items():
        t0 = times[ours]
        cells = []
        for p in peers:
            t = times.get(p)
            cells.append('n/a' if t is None else f'{fmt_time(t)} ({t / t0:.1f}x)')
        lines.append(f'| {op} | {fmt_time(t0)} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


class NodeUnderTest:
    """The dh_kinematics node started for a benchmark, its log drained all along.

    A stderr pipe read only at the end would fill and block the node's logging.
    """

    def __init__(self, robot, stream_priority=0, extra=()):
        import subprocess
        import threading
        from dh_kinematics.ros.executables import command
        self.proc = subprocess.Popen(
            command('dh_kinematics_node') + ['--ros-args', '-p', f'robot_config:={robot}', '-p',
                                             f'stream_priority:={stream_priority}', *extra],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.pid = self.proc.pid
        self.log = []
        self._reader = threading.Thread(target=lambda: self.log.extend(self.proc.stderr),
                                        daemon=True)
        self._reader.start()

    def stop(self, timeout=20):
        """SIGINT the node, wait for it; return its exit status."""
        import signal
        self.proc.send_signal(signal.SIGINT)
        self.proc.wait(timeout=timeout)
        self._reader.join(5)
        return self.proc.returncode

    def counts(self):
        """Return the node's own accounting line at shutdown (taken, published, dropped...)."""
        lines = [line for line in self.log if 'outputs published' in line]
        return lines[-1].split(']: ')[-1].strip() if lines else 'no counts'


def freeze_gc():
    """Make every object so far permanent for the garbage collector (no ms pauses later).

    The node does the same after start-up; the measuring process must not add pauses of its
    own to the latencies it records.
    """
    import gc
    gc.collect()
    gc.freeze()


class TfLatencyProbe:
    """Receive /tf in a thread of its own and record receive time - stamp (ns) per message.

    The subscription is raw: the first transform's header.stamp is read straight from the CDR
    bytes (4-byte encapsulation, uint32 sequence length, then int32 sec, uint32 nanosec), so the
    probe keeps up with kHz streams without deserializing messages.
    """

    def __init__(self, name='tf_latency_probe'):
        import struct
        import threading
        import time

        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from tf2_msgs.msg import TFMessage
        self.lock = threading.Lock()
        self.latencies = []
        self.node = rclpy.create_node(name)

        def on_tf(raw):
            t = time.time_ns()
            sec, nsec = struct.unpack_from('<iI', raw, 8)
            with self.lock:
                self.latencies.append(t - (sec * 1_000_000_000 + nsec))
        self.node.create_subscription(TFMessage, '/tf', on_tf, QoSProfile(
            depth=5000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        threading.Thread(target=self.executor.spin, daemon=True).start()

    def take(self):
        """Return the latencies recorded since the last call (ns) and clear them."""
        with self.lock:
            out, self.latencies = self.latencies, []
        return out

    def close(self):
        """Stop the thread and destroy the node."""
        self.executor.shutdown()
        self.node.destroy_node()


def cpu_seconds(pid):
    """User + system CPU time of a process, from /proc."""
    import os
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def spin_until_done(node, done, timeout):
    """Spin ``node`` until ``done()`` or ``timeout`` seconds; return ``done()``."""
    import time

    import rclpy
    end = time.monotonic() + timeout
    while not done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=min(0.01, max(0.0, end - time.monotonic())))
    return done()


def call_service(node, client, request, timeout=10.0):
    """Call a service from a benchmark; return the response (AssertionError on no answer)."""
    assert client.wait_for_service(timeout_sec=timeout), f'{client.srv_name} not available'
    future = client.call_async(request)
    assert spin_until_done(node, future.done, timeout), f'{client.srv_name}: no response'
    return future.result()
