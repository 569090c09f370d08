"""The feasibility node alone, for a real robot that reports its grasp outcomes.

    ros2 launch darling_grasp feasibility.launch.py [namespace:=/cell_1]
        [state_dir:=DIR] [variant:=improved] [params_file:=FILE] [use_sim_time:=false]

The learner keeps its state across restarts in state_dir (default
$XDG_DATA_HOME/darling_grasp/<node>), learns from the outcome topics of
config/feasibility.yaml (grasp_outcomes in the namespace) and serves
grasp_feasibility there.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    learner = Node(
        package="darling_grasp",
        executable="feasibility_node",
        name="feasibility_node",
        namespace=LaunchConfiguration("namespace"),
        parameters=[
            LaunchConfiguration("params_file"),
            {
                "state_dir": LaunchConfiguration("state_dir"),
                "variant": LaunchConfiguration("variant"),
                "use_sim_time": ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool),
            },
        ],
        output="screen",
    )
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="",
                              description="Namespace of the node, e.g. /cell_1 (names are relative)"),
        DeclareLaunchArgument("state_dir", default_value="",
                              description="Durable state directory; empty: $XDG_DATA_HOME/darling_grasp/<node>"),
        DeclareLaunchArgument("variant", default_value="improved", choices=["improved", "paper"],
                              description="Learning rules: improved, or the paper's 1993 algorithm"),
        DeclareLaunchArgument("params_file",
                              default_value=PathJoinSubstitution([FindPackageShare("darling_grasp"),
                                                                  "config", "feasibility.yaml"]),
                              description="Parameter file of the node"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="Stamp messages with /clock (rosgraph_msgs/msg/Clock)"),
        learner,
    ])
