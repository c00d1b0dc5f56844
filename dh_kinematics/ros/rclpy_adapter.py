"""Every use of rclpy's private API, in one place, checked by :func:`check_contract`.

The joint-state stream is served by a compiled thread on rcl's C API instead of an executor
(:mod:`.stream`): rclpy's executors spend ~0.25 ms of Python per callback. That needs what
rclpy does not make public: the rcl pointers of its entities (``handle.pointer``), held
alive by their handles while the thread runs, and a subscription's QoS events taken by hand.
Benchmarks' /tf probes wait on a subscription through rclpy's rcl wait set
(:class:`SubscriptionWaiter`). They are used only through this module. Verified with rclpy
7.1.6 (ROS 2 Jazzy, PyPI wheels and ``/opt/ros/jazzy``); :func:`check_contract` (run by the
node at start and by a test) fails loudly, naming the missing attribute, if an rclpy update
changes any of it.
"""

import contextlib

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

#: rclpy versions this adapter was verified with.
VERIFIED_RCLPY = ('7.1.6',)

#: The rcl event of an rclpy EventHandler (a private, name-mangled attribute).
_EVENT_ATTRIBUTE = '_EventHandler__event'
#: The rclpy handles whose rcl pointers the stream thread takes.
_POINTER_HANDLES = ('Context', 'Subscription', 'Publisher', 'GuardCondition', 'Clock')
#: The methods of rclpy's rcl wait set that :class:`SubscriptionWaiter` calls.
_WAIT_SET_METHODS = ('clear_entities', 'add_subscription', 'add_guard_condition', 'wait',
                     'is_ready')


class RclpyContractError(RuntimeError):
    """The installed rclpy lacks a private attribute this package relies on."""


def check_contract(subscription=None):
    """Raise :class:`RclpyContractError` naming the first missing private rclpy attribute.

    Without a subscription only the module-level parts are checked; with one, also its event
    handlers' rcl events.
    """
    for name in _POINTER_HANDLES:
        if not hasattr(getattr(_rclpy, name, None), 'pointer'):
            raise RclpyContractError(f'rclpy_implementation.{name}.pointer is missing')
    if not hasattr(_rclpy, 'InvalidHandle'):
        raise RclpyContractError('rclpy_implementation.InvalidHandle is missing')
    for name in _WAIT_SET_METHODS:
        if not hasattr(getattr(_rclpy, 'WaitSet', None), name):
            raise RclpyContractError(f'rclpy_implementation.WaitSet.{name} is missing')
    if subscription is None:
        return
    if not hasattr(subscription, 'event_handlers'):
        raise RclpyContractError('Subscription.event_handlers is missing')
    for handler in subscription.event_handlers:
        event = getattr(handler, _EVENT_ATTRIBUTE, None)
        if not hasattr(handler, 'callback') or not hasattr(event, 'take_event'):
            raise RclpyContractError(f'{type(handler).__name__}.{_EVENT_ATTRIBUTE}'
                                     '.take_event is missing')


class StreamEntities:
    """The rcl pointers of the stream thread's entities, their rclpy handles held meanwhile.

    rclpy destroys an entity only once no ``with handle:`` holds it: the handles are entered
    here and left by :meth:`release`, after the thread has stopped.
    """

    def __init__(self, node, subscription, publishers, guard, clock):
        self._stack = contextlib.ExitStack()
        handles = [node.context.handle, subscription.handle, guard.handle, clock.handle] + \
            [p.handle for p in publishers]
        for h in handles:
            self._stack.enter_context(h)
        ctx, sub, gc, clk, *pubs = [h.pointer for h in handles]
        #: (context, subscription, guard condition, clock, (4 publishers)) as ints
        self.pointers = (ctx, sub, gc, clk, tuple(pubs))

    def release(self):
        """Let rclpy destroy the entities again (the thread has ended)."""
        self._stack.close()


def stream_entities(node, subscription, publishers, guard, clock):
    """Return the :class:`StreamEntities` of the stream thread (the contract checked first)."""
    check_contract(subscription)
    return StreamEntities(node, subscription, publishers, guard, clock)


def poll_events(subscription):
    """Run the callbacks of the subscription's QoS events that happened (message lost, ...).

    The stream thread waits on the subscription alone; its events are taken here, from a
    timer: rmw answers a take with the status and its change since the last take.
    """
    for handler in subscription.event_handlers:
        event = getattr(handler, _EVENT_ATTRIBUTE)
        try:
            with event:
                data = event.take_event()
        except _rclpy.InvalidHandle:      # destroyed with its subscription (shutting down)
            continue
        if data is not None and getattr(data, 'total_count_change', 0) > 0:
            handler.callback(data)


class SubscriptionWaiter:
    """Wait on one subscription and one guard condition; take its messages as bytes.

    The rcl wait set rclpy's executors build, built once and reused, with no executor's
    per-callback Python: what the benchmarks' /tf probes need to keep up with 8 kHz.
    """

    def __init__(self, node, subscription, guard):
        check_contract()
        if not hasattr(subscription.handle, 'take_message'):
            raise RclpyContractError('Subscription.handle.take_message is missing')
        self._sub, self._guard = subscription, guard
        self._ws = _rclpy.WaitSet(1, 1, 0, 0, 0, 0, node.context.handle)
        self._msg_type = subscription.msg_type

    @contextlib.contextmanager
    def held(self):
        """Keep the handles alive (rclpy's handle protocol) while waiting and taking."""
        with self._sub.handle, self._guard.handle:
            yield self

    def wait(self, timeout_ns):
        """Block until a message or the guard, or ``timeout_ns``; True: a message."""
        ws = self._ws
        ws.clear_entities()
        ws.add_subscription(self._sub.handle)
        ws.add_guard_condition(self._guard.handle)
        ws.wait(timeout_ns)
        return ws.is_ready('subscription', 0)

    def take(self, raw=True):
        """Return (serialized bytes, info dict) of the next queued message, or None.

        ``raw`` False: the message deserialized instead of its bytes.
        """
        return self._sub.handle.take_message(self._msg_type, raw)
