"""Fixtures for the real-client suite: the Rust nodes, started as subprocesses,
talked to by a real rclpy (the library the `ros2` command line runs on).

Run through scripts/ros_test.sh, which provides the venv, the interface
package and a private network namespace. Every missing piece is an error,
never a skip.
"""

import os
import pathlib
import signal
import subprocess
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
BIN_DIR = pathlib.Path(os.environ.get("DARLING_BIN_DIR", REPO / "target" / "debug"))


def require_private_netns():
    # /proc/net/dev is per network namespace (/sys/class/net is not remounted).
    with open("/proc/net/dev") as f:
        interfaces = sorted(line.split(":")[0].strip() for line in f.readlines()[2:])
    if interfaces != ["lo"]:
        raise RuntimeError(
            f"network interfaces {interfaces}: run this suite through scripts/ros_test.sh, "
            "which starts it in a private network namespace (loopback only)"
        )


def binary(name):
    path = BIN_DIR / name
    if not path.is_file():
        raise RuntimeError(f"{path} is missing: build it with `cargo build --bins` (or set DARLING_BIN_DIR)")
    return str(path)


class NodeProcess:
    """A node binary running in the background, with its log captured."""

    def __init__(self, name, args, env, log_dir):
        self.log_path = pathlib.Path(log_dir) / f"{name}.log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen([binary(name), *args], env=env, stdout=self.log, stderr=subprocess.STDOUT)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode

    def text(self):
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text()


@pytest.fixture(scope="session")
def ros_env():
    require_private_netns()
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = env.get("DARLING_TEST_DOMAIN", "77")
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    os.environ.update(env)
    import rclpy  # noqa: F401  (fails loudly when the venv is wrong)
    import darling_grasp_msgs.srv  # noqa: F401

    return env


@pytest.fixture(scope="session")
def learner(ros_env, tmp_path_factory):
    """The feasibility node, with a fast rebuild so small tests see trees, and
    a state directory of its own: a state left by an earlier run would hold
    the tests' (source, trial_id) pairs and take their outcomes as duplicates."""
    state = tmp_path_factory.mktemp("state")
    node = NodeProcess(
        "feasibility_node",
        ["--ros-args", "-p", "rebuild_every:=10", "-p", "map_image_pixels:=32", "-p", f"state_dir:={state}"],
        ros_env,
        tmp_path_factory.mktemp("logs"),
    )
    time.sleep(0.5)
    if node.proc.poll() is not None:
        raise RuntimeError(f"feasibility_node exited at start:\n{node.text()}")
    yield node
    rc = node.stop()
    assert rc == 0, f"feasibility_node exited with {rc} on SIGINT:\n{node.text()}"


@pytest.fixture(scope="session")
def rclpy_node(ros_env):
    import rclpy

    rclpy.init()
    node = rclpy.create_node("darling_test_client")
    yield node
    node.destroy_node()
    rclpy.shutdown()


def spin_until(node, predicate, timeout=10.0):
    import rclpy

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return predicate()


def call(node, client, request, timeout=10.0):
    import rclpy

    assert client.wait_for_service(timeout_sec=timeout), f"service {client.srv_name} not available"
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    assert future.done(), f"no answer from {client.srv_name} within {timeout} s"
    return future.result()
