"""Everything the node derives from one robot configuration, swapped whole on a change."""

from dataclasses import dataclass, replace

from .writers import make_writer
from ..ik.solve import warm_up_closed_form
from ..joint_state import JointStateMerger, parse_remap
from ..kinematics import warm_up
from ..outputs import output_layout, OutputLayout
from ..outputs import warm_up as warm_up_outputs
from ..robot import Robot
from ..robot_yaml import load_robot
from ..urdf import robot_to_urdf
from ..urdf_import import read_urdf


@dataclass(frozen=True)
class RobotState:
    """The robot, its joint-state merger, its output layout and writer, its URDF."""

    robot: Robot
    merger: JointStateMerger
    layout: OutputLayout
    writer: object            # a writers.BytesWriter, or a MessageWriter
    urdf: str


def build_state(config, log_warning=print):
    """Load and check the robot of a :class:`~.params.Config`; RobotModelError / ValueError.

    A ``.urdf`` robot_config is converted (:mod:`dh_kinematics.urdf_import`, the chain from
    base_link to tip_link): /tf then carries the URDF's links, robot_description the file.

    Every kernel the node itself runs is run once here, so that no request or joint state is
    the first (the kernels are compiled at install time; a first call costs microseconds).
    """
    robot, frames, description = _load(config, log_warning)
    if config.tool_frame and frames is not None:
        raise ValueError(f'tool_frame {config.tool_frame!r}: a URDF robot ends at its tip link '
                         '(set tip_link instead)')
    if config.tool_frame:
        if robot.T_n_tool is None:
            raise ValueError(f'tool_frame {config.tool_frame!r}: robot {robot.name} has no '
                             'tool transform to name (add robot.tool to its YAML file)')
        robot = replace(robot, tool_frame=config.tool_frame)
    merger = JointStateMerger(robot, parse_remap(config.joint_name_remap))
    layout = output_layout(robot, config.frame_prefix, frames)
    warm_up(robot)
    warm_up_outputs(layout)
    warm_up_closed_form(robot)          # closed-form IK runs in the node (microseconds)
    writer = make_writer(layout, log_warning)
    return RobotState(robot, merger, layout, writer, description or robot_to_urdf(robot))


def _load(config, log_warning):
    """Return (robot, URDFFrames or None, URDF text or None) of robot_config."""
    path = config.robot_config
    if not path.endswith('.urdf'):
        return load_robot(path), None, None
    robot, frames, text = read_urdf(path, config.base_link or None, config.tip_link or None)
    if frames.off_chain:
        log_warning(f'{path}: movable joints off the chain {robot.world_frame} -> '
                    f'{robot.tool_frame} are not published: {", ".join(frames.off_chain)}')
    return robot, frames, text
