"""The node's parameter contract: one table, declared once, read into a frozen :class:`Config`.

Every parameter is a row of :data:`PARAMETERS` (name, default, range, read-only, description);
:func:`declare` declares them all with ParameterDescriptors and returns the Config, and
:func:`updated` gives the Config after a set-parameters call, checked, without touching the
node. What a change does is decided in one place, the node's ``apply(old, new)``.
"""

from dataclasses import dataclass, fields, replace
from typing import Optional, Tuple

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from ..ik.result import DEFAULT_ORIENTATION_TOLERANCE, DEFAULT_POSITION_TOLERANCE, \
    DEFAULT_TIMEOUT
from ..robot_yaml import DEFAULT_ROBOT

#: Largest IK timeout a request may ask for by default, seconds.
DEFAULT_MAX_IK_TIMEOUT = 10.0


@dataclass(frozen=True)
class Param:
    """One row of the parameter table."""

    name: str
    default: object
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    read_only: bool = False
    string_array: bool = False

    def descriptor(self):
        """Return the rcl ParameterDescriptor of this row."""
        d = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.string_array:
            d.type = ParameterType.PARAMETER_STRING_ARRAY
        if isinstance(self.lo, int) and isinstance(self.hi, int):
            d.integer_range = [IntegerRange(from_value=self.lo, to_value=self.hi, step=1)]
        elif self.lo is not None:
            d.floating_point_range = [FloatingPointRange(from_value=float(self.lo),
                                                         to_value=float(self.hi), step=0.0)]
        return d


PARAMETERS: Tuple[Param, ...] = (
    Param('robot_config', DEFAULT_ROBOT,
          'Robot YAML file path, the name of a shipped robot (config/<name>.yaml), or a .urdf '
          'or .xacro path. A change at run time is validated first; a bad robot is rejected '
          'and the old kept.'),
    Param('robot_description', '',
          "The robot's URDF XML, as robot_state_publisher takes it; when set it wins over "
          'robot_config. A change at run time is validated first, as robot_config.'),
    Param('robot_description_from_topic', False,
          'Take the URDF from the robot_description topic (std_msgs/String, transient local) '
          'that another node publishes, instead of the parameters; this node then does not '
          'publish robot_description.', read_only=True),
    Param('xacro_args', (),
          "Arguments of a .xacro robot_config, as 'name:=value' entries.", string_array=True),
    Param('base_link', '',
          'URDF robots: first link of the chain for poses and IK (empty: the root link).'),
    Param('tip_link', '',
          'URDF robots: last link of the chain for poses and IK (empty: the only leaf; with '
          'several, the tree is published and poses and IK answer an error).'),
    Param('frame_prefix', '',
          'Prefix for every published frame name (e.g. "left/"), as robot_state_publisher.'),
    Param('publish_tf', True,
          'Publish /tf and /tf_static (robot_description is always published).'),
    Param('publish_poses', True,
          'Publish ~/poses and ~/end_effector_pose (and ~/end_effector_twist to a subscriber); '
          "false with a URDF robot: exactly robot_state_publisher's outputs."),
    Param('publish_dh_frames', False,
          "A URDF robot's DH frames (<link>_dh) on /tf besides the URDF tree; a YAML robot's "
          '/tf is its DH frames whatever this says.'),
    Param('publish_frequency', 0.0,
          'Largest output rate in Hz; 0 publishes on every joint state message.', 0.0, 10000.0),
    Param('ignore_timestamp', False,
          'Stamp outputs with the node clock instead of the JointState stamp, and accept '
          'stamps that go backwards.'),
    Param('joint_name_remap', (),
          "Incoming joint names mapped to the model's, as 'incoming:model' entries.",
          string_array=True),
    Param('tool_frame', '', "Name of the tool frame, overriding the robot file's tool_frame."),
    Param('default_ik_timeout', DEFAULT_TIMEOUT,
          'IK time budget in seconds when a request gives none.', 1e-6, 3600.0),
    Param('max_ik_timeout', DEFAULT_MAX_IK_TIMEOUT,
          'Largest IK timeout a request may ask for, seconds; requests above it are refused '
          '(INVALID_REQUEST), so that no client can hold IK workers for long.', 1e-6, 3600.0),
    Param('default_position_tolerance', DEFAULT_POSITION_TOLERANCE,
          'IK position tolerance in metres when a request gives none.', 1e-12, 1.0),
    Param('default_orientation_tolerance', DEFAULT_ORIENTATION_TOLERANCE,
          'IK orientation tolerance in radians when a request gives none.', 1e-12, 3.2),
    Param('move_group', '',
          "Planning group name that MoveIt's GetPositionIK requests must give (group_name); "
          "empty: the robot's name."),
    Param('robot_description_semantic', '',
          "The robot's SRDF, as move_group takes it: its disable_collisions pairs are not "
          'checked for self-collision. Empty: the pairs are computed at load as MoveIt Setup '
          'Assistant computes them (adjacent, default, always, never), cached.'),
    Param('collision_padding', 0.0,
          "Shapes closer than this (m) count as colliding, as MoveIt's link padding.",
          0.0, 1.0),
    Param('stream_priority', 0,
          'SCHED_FIFO priority (1-99) of the joint_states -> /tf thread and the '
          "middleware's receive threads, like the thread_priority of ros2_control (needs "
          'CAP_SYS_NICE or an rtprio limit); 0: normal scheduling.', 0, 99, read_only=True),
)


@dataclass(frozen=True)
class Config:
    """The node's parameter values (see :data:`PARAMETERS`), immutable."""

    robot_config: str
    robot_description: str
    robot_description_from_topic: bool
    xacro_args: Tuple[str, ...]
    base_link: str
    tip_link: str
    frame_prefix: str
    publish_tf: bool
    publish_poses: bool
    publish_dh_frames: bool
    publish_frequency: float
    ignore_timestamp: bool
    joint_name_remap: Tuple[str, ...]
    tool_frame: str
    default_ik_timeout: float
    max_ik_timeout: float
    default_position_tolerance: float
    default_orientation_tolerance: float
    move_group: str
    robot_description_semantic: str
    collision_padding: float
    stream_priority: int

    def check(self):
        """Raise ValueError for values that contradict each other."""
        if self.default_ik_timeout > self.max_ik_timeout:
            raise ValueError(f'default_ik_timeout {self.default_ik_timeout:g} s exceeds '
                             f'max_ik_timeout {self.max_ik_timeout:g} s')
        return self


#: Parameters whose change builds a new robot state (and republishes the fixed frames).
ROBOT_FIELDS = ('robot_config', 'robot_description', 'xacro_args', 'base_link', 'tip_link',
                'frame_prefix', 'tool_frame', 'joint_name_remap', 'publish_dh_frames')
#: Parameters whose change builds a new collision scene (the world objects kept).
COLLISION_FIELDS = ROBOT_FIELDS + ('robot_description_semantic', 'collision_padding')
#: Parameters whose change republishes /tf_static and robot_description.
FIXED_FRAME_FIELDS = ROBOT_FIELDS + ('publish_tf', 'publish_poses')

assert [p.name for p in PARAMETERS] == [f.name for f in fields(Config)]


def _value(name, value):
    if name in ('joint_name_remap', 'xacro_args'):
        return tuple(value or ())
    return value


def defaults(**overrides):
    """Return the Config of the table's defaults, with some values replaced."""
    values = {p.name: p.default for p in PARAMETERS}
    values.update(overrides)
    return Config(**values).check()


def declare(node):
    """Declare every parameter of the table on ``node``; return the Config they give."""
    values = {}
    for p in PARAMETERS:
        default = Parameter.Type.STRING_ARRAY if p.string_array else p.default
        node.declare_parameter(p.name, default, p.descriptor())
        try:
            values[p.name] = _value(p.name, node.get_parameter(p.name).value)
        except ParameterUninitializedException:     # a string array declared without value
            values[p.name] = p.default
    return Config(**values).check()


def updated(config, parameters):
    """Return the Config with rclpy ``parameters`` applied; ValueError if inconsistent."""
    return replace(config, **{p.name: _value(p.name, p.value) for p in parameters}).check()


def changed(old, new, names):
    """Whether any of the fields ``names`` differs between two Configs (old None: all)."""
    return old is None or any(getattr(old, n) != getattr(new, n) for n in names)
