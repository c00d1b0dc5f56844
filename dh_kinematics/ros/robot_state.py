"""Everything the node derives from one robot configuration, swapped whole on a change."""

from dataclasses import dataclass, replace
from typing import Optional

from .writers import make_writer
from ..description import Description, load_description
from ..ik.solve import warm_up_closed_form
from ..joint_state import JointStateMerger, parse_remap
from ..kinematics import warm_up
from ..outputs import output_layout, OutputLayout
from ..outputs import warm_up as warm_up_outputs
from ..robot import Robot
from ..tree import build_tree
from ..urdf import robot_to_urdf


@dataclass(frozen=True)
class RobotState:
    """The robot, its joint-state merger, its output layout and writer, its URDF.

    ``robot`` is the chain of poses, FK and IK; None for a URDF tree without one
    (``chain_error`` says why and lists the candidate tips).
    """

    robot: Optional[Robot]
    merger: JointStateMerger
    layout: OutputLayout
    writer: object            # a writers.BytesWriter, or a MessageWriter
    urdf: str
    chain_error: str = ''
    source: str = ''
    description: Optional[Description] = None

    @property
    def name(self) -> str:
        """Return the chain's name, else the URDF's source."""
        return self.robot.name if self.robot is not None else self.source


def load(config, description_text='', log_warning=print) -> Description:
    """Return the :class:`~dh_kinematics.description.Description` a Config names.

    ``robot_description`` (the parameter, or ``description_text`` from the topic) wins over
    ``robot_config``; a ``.xacro`` robot_config is expanded with ``xacro_args``.
    """
    return load_description(config.robot_config, config.robot_description or description_text,
                            config.base_link or None, config.tip_link or None,
                            config.xacro_args, log_warning)


def build_state(config, log_warning=print, description_text=''):
    """Load and check the robot of a :class:`~.params.Config`; RobotModelError / ValueError.

    A URDF (``robot_description``, a ``.urdf`` or ``.xacro`` robot_config) is converted
    (:mod:`dh_kinematics.description`: the chain from base_link to tip_link, and the whole
    tree): /tf then carries every URDF link, robot_description the URDF.

    Every kernel the node itself runs is run once here, so that no request or joint state is
    the first (the kernels are compiled at install time; a first call costs microseconds).
    """
    d = load(config, description_text, log_warning)
    robot = d.robot
    if config.tool_frame and d.tree is not None:
        raise ValueError(f'tool_frame {config.tool_frame!r}: a URDF robot ends at its tip link '
                         '(set tip_link instead)')
    if config.tool_frame:
        if robot.T_n_tool is None:
            raise ValueError(f'tool_frame {config.tool_frame!r}: robot {robot.name} has no '
                             'tool transform to name (add robot.tool to its YAML file)')
        robot = replace(robot, tool_frame=config.tool_frame)
    merger = JointStateMerger(robot, parse_remap(config.joint_name_remap), tree=d.tree)
    layout = output_layout(robot, config.frame_prefix, d.frames, d.tree,
                           dh_frames=config.publish_dh_frames)
    warm_up_outputs(layout)
    if robot is not None:
        warm_up(robot)
        warm_up_closed_form(robot)          # closed-form IK runs in the node (microseconds)
    writer = make_writer(layout, log_warning)
    return RobotState(robot, merger, layout, writer, d.urdf or robot_to_urdf(robot),
                      d.chain_error, d.source, d)


def waiting_state(config, reason):
    """Return the state of a node that has no robot yet (``reason``: what it waits for).

    No joints, no /tf rows; poses and IK answer ``reason``.
    """
    tree = build_tree(['(no robot)'], [])
    merger = JointStateMerger(None, tree=tree)
    layout = output_layout(None, config.frame_prefix, None, tree)
    return RobotState(None, merger, layout, make_writer(layout, print), '', reason,
                      '(no robot)')
