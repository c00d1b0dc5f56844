"""Launch the dh_kinematics node (and optionally the demo joint-state source).

ros2 launch dh_kinematics dh_kinematics_launch.py robot_config:=panda demo:=true
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Declare the arguments and the node(s)."""
    robot = LaunchConfiguration('robot_config')
    prefix = LaunchConfiguration('frame_prefix')
    ns = LaunchConfiguration('namespace')
    return LaunchDescription([
        DeclareLaunchArgument('robot_config', default_value='ur5e',
                              description='Robot YAML path or shipped robot name'),
        DeclareLaunchArgument('frame_prefix', default_value='',
                              description='Prefix of every published frame'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='Namespace of the node and its topics'),
        DeclareLaunchArgument('demo', default_value='false',
                              description='Also start the demo joint-state publisher'),
        Node(package='dh_kinematics', executable='dh_kinematics_node', name='dh_kinematics',
             namespace=ns, output='screen',
             parameters=[{'robot_config': robot, 'frame_prefix': prefix}]),
        Node(package='dh_kinematics', executable='demo_joint_states', namespace=ns,
             parameters=[{'robot_config': robot}], condition=IfCondition(
                 LaunchConfiguration('demo'))),
    ])
