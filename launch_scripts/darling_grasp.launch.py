"""ROS 2 launch file for the darling_grasp demo, for users with ROS 2 installed.

    ros2 launch launch_scripts/darling_grasp.launch.py [bin_dir:=...] [params_file:=...]

Starts the feasibility node and the simulated gripper with the same
parameter file as launch_scripts/demo.sh. The binaries are built with
`cargo build --release` and found in target/release unless bin_dir says otherwise.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, EmitEvent, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


def generate_launch_description():
    bin_dir = LaunchConfiguration("bin_dir")
    params_file = LaunchConfiguration("params_file")
    learner = ExecuteProcess(
        cmd=[PathJoinSubstitution([bin_dir, "feasibility_node"]), "--ros-args", "--params-file", params_file],
        name="feasibility_node",
        output="screen",
    )
    gripper = ExecuteProcess(
        cmd=[PathJoinSubstitution([bin_dir, "gripper_sim_node"]), "--ros-args", "--params-file", params_file,
             "-p", ["plot_dir:=", LaunchConfiguration("plot_dir")]],
        name="gripper_sim",
        output="screen",
    )
    return LaunchDescription([
        DeclareLaunchArgument("bin_dir", default_value=os.path.join(REPO, "target", "release"),
                              description="Directory holding feasibility_node and gripper_sim_node"),
        DeclareLaunchArgument("params_file", default_value=os.path.join(HERE, "demo_params.yaml"),
                              description="ROS 2 parameter file for both nodes"),
        DeclareLaunchArgument("plot_dir", default_value=os.path.join(REPO, "out", "ros_demo"),
                              description="Where the gripper writes the error curve"),
        learner,
        gripper,
        # The demo ends when the gripper has done max_trials.
        RegisterEventHandler(OnProcessExit(target_action=gripper, on_exit=[EmitEvent(event=Shutdown())])),
    ])
