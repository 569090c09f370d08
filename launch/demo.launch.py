"""The jammed-finger demo: the feasibility node and the simulated gripper.

    ros2 launch darling_grasp demo.launch.py [namespace:=/cell_1] [variant:=paper]
        [output_dir:=DIR] [params_file:=FILE] [use_sim_time:=false]
        [grippers:=4] [jam_gripper:=3]

The learner starts from a fresh state directory (output_dir/state) every run,
the gripper writes its error curve (error_curve.csv, error_curve.png) into
output_dir, by default a new directory under $ROS_HOME/darling_grasp_demo
(~/.ros/darling_grasp_demo). The launch ends when the gripper has done its
max_trials (4000 in config/demo.yaml).

A fleet: grippers:=N (N > 1) starts N simulated grippers on the one learner,
gripper i as <namespace>/gripper_<i>/gripper_sim with source gripper_<i> and
seed 1 + i, publishing to <namespace>/grasp_outcomes and asking
<namespace>/grasp_feasibility. Only gripper jam_gripper (default: the last;
"none": no gripper) jams, after the params file's jam_after_trials; the others
never do. Each writes its error curve into output_dir/gripper_<i>; the launch
ends when every gripper has done its max_trials. The learner names the jammed
gripper on /diagnostics (status "<node>: fleet").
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
    count = _gripper_count(LaunchConfiguration("grippers").perform(context))
    if count == 1:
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
    jammed = _jammed_gripper(LaunchConfiguration("jam_gripper").perform(context), count)
    base = namespace.perform(context).strip("/")
    base = f"/{base}" if base else ""
    grippers = []
    for i in range(count):
        plot_dir = os.path.join(out, f"gripper_{i}")
        os.makedirs(plot_dir, exist_ok=True)
        own = {
            "source": f"gripper_{i}",
            "seed": 1 + i,
            "plot_dir": plot_dir,
            "use_sim_time": use_sim_time,
            # Each gripper has a namespace of its own (so the params file's
            # gripper_sim keys match it): the learner's names are absolute.
            "outcome_topic": f"{base}/grasp_outcomes",
            "feasibility_service": f"{base}/grasp_feasibility",
            # N grippers discover the learner at once: on a loaded machine
            # the default 30 s was too short for one of four.
            "startup_timeout_s": 120.0,
        }
        if i != jammed:
            own["jam_after_trials"] = 0
        grippers.append(Node(
            package="darling_grasp",
            executable="gripper_sim_node",
            name="gripper_sim",
            namespace=f"{base}/gripper_{i}",
            parameters=[params_file, own],
            output="screen",
        ))
    left = {"grippers": count}

    def _one_done(event, context):
        left["grippers"] -= 1
        return [EmitEvent(event=Shutdown())] if left["grippers"] == 0 else []

    which = "none" if jammed is None else f"gripper_{jammed}"
    return [
        LogInfo(msg=f"darling_grasp demo: a fleet of {count} grippers ({which} jams), fresh state in "
                    f"{state}, error curves in {out}/gripper_*"),
        learner,
        *grippers,
        # The demo ends when every gripper has done max_trials.
        *[RegisterEventHandler(OnProcessExit(target_action=g, on_exit=_one_done)) for g in grippers],
    ]


def _gripper_count(given):
    try:
        count = int(given)
    except ValueError:
        raise RuntimeError(f"grippers:={given!r}: expected a whole number from 1 to 64") from None
    if not 1 <= count <= 64:
        raise RuntimeError(f"grippers:={given!r}: expected a whole number from 1 to 64")
    return count


def _jammed_gripper(given, count):
    if given == "":
        return count - 1
    if given == "none":
        return None
    try:
        index = int(given)
    except ValueError:
        index = -1
    if not 0 <= index < count:
        raise RuntimeError(f"jam_gripper:={given!r}: expected none or an index from 0 to {count - 1}")
    return index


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
        DeclareLaunchArgument("grippers", default_value="1",
                              description="Simulated grippers on the one learner (1 to 64); more than 1: "
                                          "a fleet, gripper i with source gripper_<i> and seed 1 + i"),
        DeclareLaunchArgument("jam_gripper", default_value="",
                              description="With grippers > 1: the index of the one gripper that jams "
                                          "(default: the last), or none"),
        OpaqueFunction(function=_nodes),
    ])
