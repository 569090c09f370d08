"""The jammed-finger demo: the feasibility node and the simulated gripper.

    ros2 launch darling_grasp demo.launch.py [namespace:=/cell_1] [variant:=paper]
        [output_dir:=DIR] [params_file:=FILE] [use_sim_time:=false]

The learner starts from a fresh state directory (output_dir/state) every run,
the gripper writes its error curve (error_curve.csv, error_curve.png) into
output_dir, by default a new directory under $ROS_HOME/darling_grasp_demo
(~/.ros/darling_grasp_demo). The launch ends when the gripper has done its
max_trials (4000 in config/demo.yaml).
"""

import os
import time

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def _fresh_output_dir(given):
    if given:
        out = os.path.abspath(os.path.expanduser(given))
    else:
        ros_home = os.environ.get("ROS_HOME", os.path.join(os.path.expanduser("~"), ".ros"))
        out = os.path.join(ros_home, "darling_grasp_demo", time.strftime("%Y%m%d-%H%M%S"))
    state = os.path.join(out, "state")
    if os.path.isdir(state) and os.listdir(state):
        raise RuntimeError(f"{state} is not empty: the demo starts from fresh state; give another output_dir")
    os.makedirs(state, exist_ok=True)
    return out, state


def _nodes(context):
    out, state = _fresh_output_dir(LaunchConfiguration("output_dir").perform(context))
    namespace = LaunchConfiguration("namespace")
    params_file = LaunchConfiguration("params_file")
    use_sim_time = ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool)
    learner = Node(
        package="darling_grasp",
        executable="feasibility_node",
        name="feasibility_node",
        namespace=namespace,
        parameters=[
            params_file,
            {"state_dir": state, "variant": LaunchConfiguration("variant"), "use_sim_time": use_sim_time},
        ],
        output="screen",
    )
    gripper = Node(
        package="darling_grasp",
        executable="gripper_sim_node",
        name="gripper_sim",
        namespace=namespace,
        parameters=[params_file, {"plot_dir": out, "use_sim_time": use_sim_time}],
        output="screen",
    )
    return [
        LogInfo(msg=f"darling_grasp demo: fresh state in {state}, error curve in {out}"),
        learner,
        gripper,
        # The demo ends when the gripper has done max_trials.
        RegisterEventHandler(OnProcessExit(target_action=gripper, on_exit=[EmitEvent(event=Shutdown())])),
    ]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="",
                              description="Namespace of both nodes, e.g. /cell_1 (names are relative)"),
        DeclareLaunchArgument("variant", default_value="improved", choices=["improved", "paper"],
                              description="Learning rules: improved, or the paper's 1993 algorithm"),
        DeclareLaunchArgument("output_dir", default_value="",
                              description="Where the fresh state and the error curve go "
                                          "(default: a new directory under $ROS_HOME/darling_grasp_demo)"),
        DeclareLaunchArgument("params_file",
                              default_value=PathJoinSubstitution([FindPackageShare("darling_grasp"),
                                                                  "config", "demo.yaml"]),
                              description="Parameter file for both nodes"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="Stamp messages with /clock (rosgraph_msgs/msg/Clock)"),
        OpaqueFunction(function=_nodes),
    ])
