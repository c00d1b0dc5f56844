"""QoS overriding parameters, rclpy's standard ones, for the subscription the stream thread owns.

rclpy declares ``qos_overrides.<topic>.subscription.<policy>`` (read-only) when a subscription
is created with ``QoSOverridingOptions``; the joint_states subscription lives on the stream's
own minimal node, which takes no user parameters, so the main node declares the same
parameters (same names, types and defaults) and the profile is built from them here. A user's
params file or ``-p qos_overrides./joint_states.subscription.depth:=100`` works as with any
rclpy node (robot_state_publisher's ``QosOverridingOptions`` likewise).
"""

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: The policies that can be overridden: rclpy's default set plus durability.
_ENUMS = {'history': HistoryPolicy, 'reliability': ReliabilityPolicy,
          'durability': DurabilityPolicy}
POLICIES = ('history', 'depth', 'reliability', 'durability')


def overridden_qos(node, topic: str, qos: QoSProfile, entity: str = 'subscription'):
    """Return ``qos`` with the node's ``qos_overrides.<topic>.<entity>.*`` applied.

    ``topic`` is the fully resolved name. ValueError names the parameter and value.
    """
    qos = QoSProfile(history=qos.history, depth=qos.depth, reliability=qos.reliability,
                     durability=qos.durability, deadline=qos.deadline, lifespan=qos.lifespan,
                     liveliness=qos.liveliness,
                     liveliness_lease_duration=qos.liveliness_lease_duration)
    for policy in POLICIES:
        name = f'qos_overrides.{topic}.{entity}.{policy}'
        current = getattr(qos, policy)
        default = current if policy == 'depth' else current.name.lower()
        descriptor = ParameterDescriptor(
            description=f'{policy} for {entity} `{topic}` with id `None`', read_only=True)
        try:
            value = node.declare_parameter(name, default, descriptor).value
        except Exception as exc:  # noqa: B902 -- rclpy's type errors: one line naming it
            raise ValueError(f'{name}: {exc}') from None
        if policy == 'depth':
            if not isinstance(value, int) or value < 1:
                raise ValueError(f'{name}: {value!r} is not a positive integer')
            qos.depth = value
            continue
        try:
            setattr(qos, policy, _ENUMS[policy][str(value).upper()])
        except KeyError:
            choices = ', '.join(m.name.lower() for m in _ENUMS[policy]
                                if m.name not in ('UNKNOWN',))
            raise ValueError(f'{name}: {value!r} is not one of {choices}') from None
    return qos
