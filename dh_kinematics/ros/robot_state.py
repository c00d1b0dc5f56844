"""Everything the node derives from one robot configuration, swapped whole on a change."""

from dataclasses import dataclass, replace

from .writers import make_writer
from ..ik.solve import warm_up_closed_form
from ..joint_state import JointStateMerger
from ..kinematics import warm_up
from ..outputs import output_layout, OutputLayout
from ..outputs import warm_up as warm_up_outputs
from ..robot import Robot
from ..robot_yaml import load_robot
from ..urdf import robot_to_urdf


@dataclass(frozen=True)
class RobotState:
    """The robot, its joint-state merger, its output layout and writer, its URDF."""

    robot: Robot
    merger: JointStateMerger
    layout: OutputLayout
    writer: object            # a writers.BytesWriter, or a MessageWriter
    urdf: str


def parse_remap(entries):
    """Parse ``['incoming:model', ...]`` into a dict; ValueError names a bad entry."""
    out = {}
    for e in entries or []:
        src, sep, dst = e.partition(':')
        if not sep or not src or not dst:
            raise ValueError(f"joint_name_remap entry {e!r} is not 'incoming_name:model_name'")
        out[src] = dst
    return out


def build_state(config, log_warning=print):
    """Load and check the robot of a :class:`~.params.Config`; RobotModelError / ValueError.

    Every kernel the node itself runs is loaded here: one first used while serving would
    stall /tf while it loads (or, with a cold numba cache, compiles for seconds).
    """
    robot = load_robot(config.robot_config)
    if config.tool_frame:
        if robot.T_n_tool is None:
            raise ValueError(f'tool_frame {config.tool_frame!r}: robot {robot.name} has no '
                             'tool transform to name (add robot.tool to its YAML file)')
        robot = replace(robot, tool_frame=config.tool_frame)
    merger = JointStateMerger(robot, parse_remap(config.joint_name_remap))
    layout = output_layout(robot, config.frame_prefix)
    warm_up(robot)
    warm_up_outputs(layout)
    warm_up_closed_form(robot)          # closed-form IK runs in the node (microseconds)
    writer = make_writer(layout, log_warning)
    return RobotState(robot, merger, layout, writer, robot_to_urdf(robot))
