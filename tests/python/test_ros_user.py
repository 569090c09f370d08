"""The nodes as parts of a ROS system: what the simulated gripper re-sends,
that it stops on signals in every state, simulated time from a
rosgraph_msgs/msg/Clock publisher, /clock and /parameter_events as rclcpp
nodes have them, and no false error under either distribution.

Each test runs its nodes in a namespace of its own, so the session's learner
and other tests cannot interfere.
"""

import signal
import subprocess
import sys
import time
from pathlib import Path

from conftest import NodeProcess, spin_until

HERE = Path(__file__).resolve().parent


def counters(node, fqn, timeout=10.0):
    """The learner `fqn`'s diagnostics values, as a dict of ints."""
    from diagnostic_msgs.msg import DiagnosticArray

    got = {}

    def take(msg):
        for s in msg.status:
            if s.hardware_id == fqn and s.name.endswith(": learner"):
                got.clear()
                got.update({kv.key: int(kv.value) for kv in s.values if kv.value.isdigit()})

    sub = node.create_subscription(DiagnosticArray, "/diagnostics", take, 10)
    try:
        assert spin_until(node, lambda: got, timeout), f"no /diagnostics from {fqn}"
        return dict(got)
    finally:
        node.destroy_subscription(sub)


def start(name, ns, env, tmp_path, *params):
    args = ["--ros-args", "-r", f"__ns:={ns}"]
    for p in params:
        args += ["-p", p]
    node = NodeProcess(name, args, env, tmp_path / ns.strip("/"))
    return node


def test_cli_activity_elsewhere_causes_no_resend(rclpy_node, ros_env, tmp_path):
    from darling_grasp_msgs.msg import GraspOutcome

    (tmp_path / "resend").mkdir()
    seen = []
    sub = rclpy_node.create_subscription(GraspOutcome, "/resend/grasp_outcomes", seen.append, 100)
    learner = start("feasibility_node", "/resend", ros_env, tmp_path, "persist:=false")
    gripper = start("gripper_sim_node", "/resend", ros_env, tmp_path,
                    "rate_hz:=100.0", "eval_every:=50", "eval_objects:=10", "source:=resend_test")
    try:
        assert spin_until(rclpy_node, lambda: len(seen) >= 50, 30), gripper.text()
        rclpy_node.destroy_subscription(sub)
        # The commands a user types while the cell runs, each a process of its own.
        for mode in ["node_list", "topic_list", "echo_rosout", "param_list", "service_list",
                     "echo_diagnostics", "node_list", "param_list"]:
            extra = ["/resend/gripper_sim"] if mode == "param_list" else []
            subprocess.run([sys.executable, str(HERE / "cli_like.py"), mode, *extra],
                           env=ros_env, check=True, timeout=60)
        time.sleep(1.0)
        c = counters(rclpy_node, "/resend/feasibility_node")
        assert c["outcomes_accepted"] > 100, c
        assert c["outcomes_rejected"] == 0, (c, gripper.text())
        assert "re-publishing" not in gripper.text(), gripper.text()
    finally:
        assert gripper.stop() == 0, gripper.text()
        assert learner.stop() == 0, learner.text()


def stops_within(node, sig, seconds):
    node.proc.send_signal(sig)
    try:
        node.proc.wait(timeout=seconds)
    except subprocess.TimeoutExpired:
        node.proc.kill()
        node.proc.wait()
        raise AssertionError(f"no exit {seconds} s after {sig.name}:\n{node.text()}")
    return node.proc.returncode


def test_gripper_stops_on_sigint_and_sigterm_in_every_state(ros_env, tmp_path):
    (tmp_path / "sig_wait").mkdir()
    for sig in (signal.SIGINT, signal.SIGTERM):
        # Waiting for a learner that never comes.
        g = start("gripper_sim_node", "/sig_wait", ros_env, tmp_path, "startup_timeout_s:=600.0")
        time.sleep(1.5)
        assert stops_within(g, sig, 3) == 0, g.text()
        g.stop()
    (tmp_path / "sig_run").mkdir()
    for sig in (signal.SIGINT, signal.SIGTERM):
        learner = start("feasibility_node", "/sig_run", ros_env, tmp_path, "persist:=false")
        g = start("gripper_sim_node", "/sig_run", ros_env, tmp_path,
                  "rate_hz:=200.0", "eval_every:=20", "eval_objects:=300")
        deadline = time.monotonic() + 30
        while "publishing trials" not in g.text() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert "publishing trials" in g.text(), g.text()
        time.sleep(1.0)
        # Publishing and measuring with the learner gone: calls time out, writes block.
        assert learner.stop() == 0, learner.text()
        time.sleep(2.0)
        assert g.proc.poll() is None, g.text()
        assert stops_within(g, sig, 3) == 0, g.text()
        g.stop()


def test_sim_time_follows_a_clock_publisher(rclpy_node, ros_env, tmp_path):
    from darling_grasp_msgs.msg import GraspOutcome
    from rosgraph_msgs.msg import Clock

    (tmp_path / "sim").mkdir()
    clock = rclpy_node.create_publisher(Clock, "/clock", 10)
    learner = start("feasibility_node", "/sim", ros_env, tmp_path, "persist:=false", "use_sim_time:=true")
    gripper = start("gripper_sim_node", "/sim", ros_env, tmp_path,
                    "use_sim_time:=true", "rate_hz:=100.0", "eval_every:=1000")
    stamps = []
    sub = rclpy_node.create_subscription(GraspOutcome, "/sim/grasp_outcomes",
                                         lambda m: stamps.append(m.stamp.sec + m.stamp.nanosec * 1e-9), 100)
    try:
        t = 1000.0
        deadline = time.monotonic() + 30
        # Trials before the gripper's first /clock message are stamped 0, as in rclcpp.
        while len([s for s in stamps if s > 0]) < 50 and time.monotonic() < deadline:
            t += 0.05
            clock.publish(Clock(clock=_time(t)))
            spin_until(rclpy_node, lambda: False, 0.05)
        # Every stamp after the first clock message is simulated time, far from the wall clock.
        later = [s for s in stamps if s > 0]
        assert len(later) >= 50, (len(stamps), gripper.text())
        # t is a float sum; a stamp carries it to the nanosecond.
        outside = [s for s in later if not 1000.0 <= s <= t + 1e-6]
        assert not outside, (outside[:5], t)
        info = rclpy_node.get_subscriptions_info_by_topic("/clock")
        ours = [i for i in info if i.node_namespace == "/sim"]
        assert {i.node_name for i in ours} == {"feasibility_node", "gripper_sim"}, info
        assert all(i.topic_type == "rosgraph_msgs/msg/Clock" for i in ours), info
    finally:
        rclpy_node.destroy_subscription(sub)
        rclpy_node.destroy_publisher(clock)
        assert gripper.stop() == 0, gripper.text()
        assert learner.stop() == 0, learner.text()


def _time(t):
    from builtin_interfaces.msg import Time

    return Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)) % 1_000_000_000)


def test_clock_and_parameter_events_as_rclcpp_has_them(learner, rclpy_node):
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    assert spin_until(rclpy_node, lambda: ("feasibility_node", "/") in rclpy_node.get_node_names_and_namespaces())
    time.sleep(1.0)
    clock = [i for i in rclpy_node.get_subscriptions_info_by_topic("/clock")
             if i.node_name in ("feasibility_node", "")]
    assert clock == [], f"a /clock reader without use_sim_time: {clock}"
    events = [i for i in rclpy_node.get_publishers_info_by_topic("/parameter_events")
              if i.node_name == "feasibility_node" and i.node_namespace == "/"]
    assert len(events) == 1, events
    assert events[0].qos_profile.durability == DurabilityPolicy.VOLATILE, events
    assert events[0].qos_profile.reliability == ReliabilityPolicy.RELIABLE, events


def test_no_error_under_either_distribution(ros_env, tmp_path):
    for distro in ("jazzy", "kilted"):
        env = dict(ros_env, ROS_DISTRO=distro)
        (tmp_path / distro).mkdir()
        node = start("feasibility_node", f"/{distro}", env, tmp_path, "persist:=false")
        deadline = time.monotonic() + 20
        while "ready" not in node.text() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert node.stop() == 0, node.text()
        assert "ready" in node.text() and "[ERROR]" not in node.text(), node.text()
