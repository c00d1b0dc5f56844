"""A robot from any of its descriptions: a YAML DH table, a URDF file or string, a xacro file.

One loader for the node, the command line, the browser view and the bag conversion, so that
all of them see the same robot: the DH chain (for poses, FK and IK) and, for a URDF, its whole
:class:`~dh_kinematics.tree.Tree` (what robot_state_publisher publishes).

The chain of a URDF runs from ``base_link`` (default: the root link) to ``tip_link``. Without
``tip_link`` it ends at the only leaf; where the tree has several leaves (a hand, two arms, a
mobile base), or that chain cannot be a DH table (a mimic joint on it), the description has no
chain: :attr:`Description.robot` is None and :attr:`Description.chain_error` says why, listing
the candidate tips. A ``tip_link`` that was given and does not make a chain is an error.
"""

from dataclasses import dataclass
from typing import Callable, Optional, Sequence

from .robot import Robot, RobotModelError
from .robot_yaml import load_robot
from .tree import build_tree, Tree
from .urdf_import import import_chain, parse_urdf, URDFError, URDFFrames
from .xacro_expand import expand_xacro


@dataclass(frozen=True)
class Description:
    """A loaded robot: its DH chain (or why it has none), its URDF tree and text."""

    robot: Optional[Robot]
    frames: Optional[URDFFrames]        # the chain's URDF links (a URDF robot with a chain)
    tree: Optional[Tree]                # every joint of a URDF (None for a YAML robot)
    urdf: Optional[str]                 # the URDF text (None for a YAML robot)
    source: str
    chain_error: str = ''               # why robot is None

    def chain(self) -> Robot:
        """Return the chain's robot; RobotModelError with :attr:`chain_error` if none."""
        if self.robot is None:
            raise RobotModelError(self.chain_error)
        return self.robot


def is_urdf_path(path: str) -> bool:
    """Whether a robot path names a URDF (``.urdf``) or a xacro file (``.xacro``)."""
    return path.endswith(('.urdf', '.xacro'))


def read_description_text(path: str, xacro_args: Sequence[str] = ()) -> str:
    """Return the URDF text of a ``.urdf`` file or an expanded ``.xacro`` file."""
    if path.endswith('.xacro'):
        return expand_xacro(path, xacro_args)
    try:
        with open(path) as f:
            return f.read()
    except OSError as exc:
        raise ValueError(f'{path}: cannot read the URDF ({exc.strerror})') from None
    except UnicodeDecodeError as exc:
        raise ValueError(f'{path}: not UTF-8 text ({exc.reason})') from None


def description_from_urdf(text: str, base_link: Optional[str] = None,
                          tip_link: Optional[str] = None, source: str = '<urdf>',
                          log_warning: Optional[Callable[[str], None]] = None) -> Description:
    """Return the :class:`Description` of URDF text (module docstring: which chain)."""
    if not isinstance(text, str) or not text.strip():
        raise URDFError(f'{source}: empty robot description')
    name, links, joints = parse_urdf(text, source)
    try:
        robot, frames = import_chain(name, links, joints, base_link or None, tip_link or None,
                                     source=source)
        error = ''
    except RobotModelError as exc:
        if tip_link:
            raise
        robot = frames = None
        error = (f'no chain for poses and IK: {exc}'
                 .replace('give --tip', 'set tip_link (--tip-link)')
                 .replace('give --base', 'set base_link (--base-link)'))
    chain_names = robot.joint_names if robot is not None else ()
    limits = (robot.lower, robot.upper) if robot is not None else None
    tree = build_tree(links, joints, chain_names, limits, source)
    if tree.skipped and log_warning is not None:
        log_warning(f'{source}: floating and planar joints are not published (as '
                    f'robot_state_publisher): {", ".join(tree.skipped)}')
    return Description(robot, frames, tree, text, source, error)


def load_description(robot_config: str = '', robot_description: str = '',
                     base_link: Optional[str] = None, tip_link: Optional[str] = None,
                     xacro_args: Sequence[str] = (),
                     log_warning: Optional[Callable[[str], None]] = None) -> Description:
    """Return the :class:`Description` of a robot.

    ``robot_description`` (URDF XML, as robot_state_publisher takes it) wins when not empty;
    otherwise ``robot_config``: a ``.urdf`` or ``.xacro`` path (expanded with ``xacro_args``,
    ``name:=value``), or a YAML file or shipped robot name. RobotModelError / ValueError name
    what is wrong.
    """
    if robot_description:
        return description_from_urdf(robot_description, base_link, tip_link,
                                     'robot_description', log_warning)
    if is_urdf_path(robot_config):
        text = read_description_text(robot_config, xacro_args)
        return description_from_urdf(text, base_link, tip_link, robot_config, log_warning)
    robot = load_robot(robot_config)
    return Description(robot, None, None, None, robot.source)
