"""Every use of rclpy's private API, in one place, checked by :func:`check_contract`.

The joint-state stream is served by a wait loop of its own instead of an executor
(:mod:`.stream`): rclpy's executors spend ~0.25 ms of Python per callback. That needs four
things rclpy does not make public: the rcl wait set, taking a message with its info from a
subscription, and serving a subscription's QoS event handlers by hand. They are used only
through this module. Verified with rclpy 7.1.6 (ROS 2 Jazzy, PyPI wheels and
``/opt/ros/jazzy``); :func:`check_contract` (run by the node at start and by a test) fails
loudly, naming the missing attribute, if an rclpy update changes any of it.
"""

import contextlib

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

#: rclpy versions this adapter was verified with.
VERIFIED_RCLPY = ('7.1.6',)

#: (object description, attribute path) pairs that the adapter needs.
_WAIT_SET_METHODS = ('clear_entities', 'add_subscription', 'add_guard_condition', 'wait',
                     'is_ready')
_EVENT_HANDLER_METHODS = ('add_to_wait_set', 'is_ready', 'take_data', 'callback',
                          '__enter__', '__exit__')


class RclpyContractError(RuntimeError):
    """The installed rclpy lacks a private attribute this package relies on."""


def check_contract(subscription=None):
    """Raise :class:`RclpyContractError` naming the first missing private rclpy attribute.

    Without a subscription only the module-level parts are checked; with one, also its
    handle's ``take_message`` and its event handlers.
    """
    if not hasattr(_rclpy, 'WaitSet'):
        raise RclpyContractError('rclpy.impl.implementation_singleton.rclpy_implementation'
                                 '.WaitSet is missing')
    for name in _WAIT_SET_METHODS:
        if not hasattr(_rclpy.WaitSet, name):
            raise RclpyContractError(f'rclpy_implementation.WaitSet.{name} is missing')
    if subscription is None:
        return
    if not hasattr(subscription, 'handle') or \
            not hasattr(subscription.handle, 'take_message'):
        raise RclpyContractError('Subscription.handle.take_message is missing')
    if not hasattr(subscription, 'event_handlers'):
        raise RclpyContractError('Subscription.event_handlers is missing')
    for handler in subscription.event_handlers:
        for name in _EVENT_HANDLER_METHODS:
            if not hasattr(handler, name):
                raise RclpyContractError(f'{type(handler).__name__}.{name} is missing')


class SubscriptionWaiter:
    """Wait on one subscription, one guard condition and the subscription's QoS events.

    The same rcl wait set the executors build, built once and reused.
    """

    def __init__(self, node, subscription, guard, raw=False):
        check_contract(subscription)
        self._raw = bool(raw)
        self._sub, self._guard = subscription, guard
        self._events = list(subscription.event_handlers)
        self._ws = _rclpy.WaitSet(1, 1, 0, 0, 0, len(self._events), node.context.handle)
        self._msg_type = subscription.msg_type

    @contextlib.contextmanager
    def held(self):
        """Keep the handles alive (rclpy's handle protocol) while waiting and taking."""
        with self._sub.handle, self._guard.handle, contextlib.ExitStack() as stack:
            for handler in self._events:
                stack.enter_context(handler)
            yield self

    def wait(self, timeout_ns):
        """Block until a message, the guard or an event, or ``timeout_ns``; True: a message."""
        ws = self._ws
        ws.clear_entities()
        ws.add_subscription(self._sub.handle)
        ws.add_guard_condition(self._guard.handle)
        for handler in self._events:
            handler.add_to_wait_set(ws)
        ws.wait(timeout_ns)
        return ws.is_ready('subscription', 0)

    def take(self):
        """Return (message, info dict) of the next queued message, or None.

        The message is its serialized bytes when the waiter was made with ``raw=True``.
        """
        return self._sub.handle.take_message(self._msg_type, self._raw)

    def serve_events(self):
        """Run the callbacks of the QoS events that are ready (message lost, ...)."""
        for handler in self._events:
            if handler.is_ready(self._ws):
                data = handler.take_data()
                if data is not None:
                    handler.callback(data)
