"""ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_DOMAIN_ID, honoured as rclpy does.

Each range check runs the process in a fresh network namespace of its own
with a LAN-like interface (tests/python/probe_discovery.py) and counts the
UDP packets it sends there. An rclpy node in the same setting is the
reference, and the SUBNET runs are the controls that show the probe sees
traffic when there is some.
"""

import json
import pathlib
import subprocess
import sys
import textwrap
import time

import pytest

from conftest import NodeProcess, binary

HERE = pathlib.Path(__file__).resolve().parent
DOMAIN = 91
SPDP_PORT = 7400 + 250 * DOMAIN  # the RTPS discovery multicast port of the domain

def node_command():
    # No durable state: these nodes only have to exist.
    return [binary("feasibility_node"), "--ros-args", "-p", "persist:=false"]


IDLE_RCLPY = "import rclpy\nrclpy.init()\nnode = rclpy.create_node('reference')\nrclpy.spin(node)\n"


def probe(command, ros_env, discovery_range, seconds=3.0):
    env = dict(ros_env, ROS_DOMAIN_ID=str(DOMAIN))
    if discovery_range is None:
        env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    else:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery_range
    out = subprocess.run(
        ["unshare", "-n", sys.executable, str(HERE / "probe_discovery.py"), str(seconds), "--", *command],
        env=env, check=True, timeout=60, capture_output=True, text=True,
    )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["alive"], f"{command[0]} exited early:\n{result['stderr']}"
    return result


@pytest.mark.parametrize("who", ["feasibility_node", "rclpy"])
def test_localhost_range_keeps_dds_on_loopback(ros_env, who):
    command = node_command() if who == "feasibility_node" else [sys.executable, "-c", IDLE_RCLPY]
    local = probe(command, ros_env, "LOCALHOST")
    subnet = probe(command, ros_env, "SUBNET")
    print(f"{who}: LOCALHOST sent {local['packets']}, SUBNET sent {subnet['packets']}")
    assert local["packets"]["lo"] > 0, f"{who} sent nothing at all: {local}"
    assert local["packets"]["lan0"] == 0, f"{who} with LOCALHOST sent on the LAN interface: {local}"
    # The control: the probe does see LAN traffic, on the domain's discovery port.
    assert SPDP_PORT in subnet["ports"]["lan0"], f"{who} with SUBNET sent no discovery on the LAN: {subnet}"


def test_unset_range_means_subnet_and_localhost_only_means_localhost(ros_env):
    node = node_command()
    default = probe(node, dict(ros_env, ROS_LOCALHOST_ONLY="0"), None)
    legacy = probe(node, dict(ros_env, ROS_LOCALHOST_ONLY="1"), None)
    assert SPDP_PORT in default["ports"]["lan0"], default
    assert legacy["packets"]["lan0"] == 0, legacy


def test_bad_range_is_refused_with_a_reason(ros_env):
    env = dict(ros_env, ROS_AUTOMATIC_DISCOVERY_RANGE="EVERYWHERE")
    out = subprocess.run([binary("feasibility_node")], env=env, timeout=30, capture_output=True, text=True)
    assert out.returncode != 0
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE='EVERYWHERE'" in out.stderr, out.stderr


LIST_NODES = textwrap.dedent(
    """
    import sys, time, rclpy
    rclpy.init()
    node = rclpy.create_node("domain_lister")
    deadline = time.monotonic() + float(sys.argv[1])
    seen = False
    while time.monotonic() < deadline and not seen:
        rclpy.spin_once(node, timeout_sec=0.1)
        seen = ("domain_probe", "/") in node.get_node_names_and_namespaces()
    print(seen)
    """
)


def test_domain_id_separates_graphs(ros_env, tmp_path):
    env = dict(ros_env, ROS_DOMAIN_ID=str(DOMAIN))
    node = NodeProcess("feasibility_node", ["--ros-args", "-r", "__node:=domain_probe", "-p", "persist:=false"], env, tmp_path)
    try:
        time.sleep(0.5)

        def seen_from(domain, seconds):
            out = subprocess.run([sys.executable, "-c", LIST_NODES, str(seconds)],
                                 env=dict(ros_env, ROS_DOMAIN_ID=str(domain)), check=True, timeout=60,
                                 capture_output=True, text=True)
            return out.stdout.strip().splitlines()[-1] == "True"

        assert seen_from(DOMAIN, 10), f"not listed on its own domain {DOMAIN}:\n{node.text()}"
        assert not seen_from(DOMAIN + 1, 3), f"listed on domain {DOMAIN + 1} too"
    finally:
        assert node.stop() == 0, node.text()
