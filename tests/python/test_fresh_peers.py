"""Fresh and short-lived peers: what a user meets first.

Every `ros2 service call` from a terminal is a fresh client, and a robot
script that reports one grasp and exits is a one-shot publisher. Each peer
here is a new rclpy process (Fast DDS), as those would be, and each figure is
checked for behaviour: answered, paired on the wire, learned, acknowledged,
each within seconds. How fast (first-call latency against an rclpy server
of the same service, the node's part on the wire, slow acknowledgements) is
measured by scripts/first_call_bench.sh on the optimised build.
"""

import json
import pathlib
import signal
import statistics
import subprocess
import sys
import textwrap
import time

import pytest

from conftest import spin_until
from rtps_capture import Capture
from test_ros_graph import diagnostics_value

HERE = pathlib.Path(__file__).resolve().parent
FRESH_CALLS = 30
ONE_SHOTS = 20
FAST = 0.100  # seconds: what an rclpy server achieves (reported, not asserted)
PROMPT = 2.0  # seconds: the node's part of an answer or acknowledgement, even on a loaded machine
RUSTDDS = "0112"  # vendor id at the start of the node's GUID prefix
OUTCOME_WRITER = "00001303"  # entity id Fast DDS gives the outcome writer of ACKED (after the node's own)

FRESH_CLIENT = textwrap.dedent(
    """
    import sys, time, rclpy
    from darling_grasp_msgs.srv import GraspFeasibility
    rclpy.init()
    node = rclpy.create_node("fresh_client")
    client = node.create_client(GraspFeasibility, sys.argv[1])
    assert client.wait_for_service(timeout_sec=10), "service not found"
    start = time.monotonic()
    future = client.call_async(GraspFeasibility.Request(object_extents=[0.01, 0.02, 0.03]))
    rclpy.spin_until_future_complete(node, future, timeout_sec=10)
    assert future.done(), "no answer within 10 s"
    assert future.result().status == 0, future.result()
    print(time.monotonic() - start)
    """
)


@pytest.fixture(scope="module")
def rclpy_server(ros_env):
    """The reference: an rclpy server of the same service (tests/python/bench)."""
    server = subprocess.Popen(
        [sys.executable, str(HERE / "bench" / "rclpy_server.py")],
        env=ros_env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
    )
    time.sleep(0.5)
    assert server.poll() is None, "the rclpy reference server exited at start"
    yield "/bench/grasp_feasibility"
    server.send_signal(signal.SIGINT)
    try:
        server.wait(timeout=10)
    except subprocess.TimeoutExpired:  # the reference, not the product: just end it
        server.kill()
        server.wait()


def first_call(service, env):
    out = subprocess.run([sys.executable, "-c", FRESH_CLIENT, service], env=env, check=True, timeout=60,
                         capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def summary(times):
    return (f"median {statistics.median(times) * 1000:.1f} ms, max {max(times) * 1000:.1f} ms, "
            f"{sum(t < FAST for t in times)}/{len(times)} under {FAST * 1000:.0f} ms")


def test_fresh_clients_first_calls_are_answered(learner, rclpy_server, ros_env):
    """30 fresh clients against the node, 30 against rclpy, alternating; and
    the node's own part of each first call, taken on the wire."""
    ours, reference = [], []
    wire = Capture().start()
    try:
        for _ in range(FRESH_CALLS):
            ours.append(first_call("/grasp_feasibility", ros_env))
            reference.append(first_call(rclpy_server, ros_env))
    finally:
        wire.stop()
    node_part = wire.server_parts(RUSTDDS)
    print(f"first call, feasibility_node: {summary(ours)}")
    print(f"first call, rclpy server:     {summary(reference)}")
    print(f"feasibility_node's part (request to response on the wire): {summary(node_part)}")
    # Every first call was answered (the client allows 10 s), and every
    # request and response was seen and paired on the wire.
    assert len(ours) == FRESH_CALLS
    assert len(node_part) == FRESH_CALLS, f"{len(node_part)} of {FRESH_CALLS} responses paired on the wire"
    assert max(node_part) < PROMPT, f"the node answered a first call after {max(node_part):.3f} s: {sorted(node_part)}"


ONE_SHOT = textwrap.dedent(
    """
    import faulthandler, sys, time
    faulthandler.dump_traceback_later(20, exit=False)  # where it hangs, should it ever
    import rclpy
    from darling_grasp_msgs.msg import GraspOutcome
    rclpy.init()
    node = rclpy.create_node("one_shot_robot")
    pub = node.create_publisher(GraspOutcome, "/grasp_outcomes", 10)
    deadline = time.monotonic() + 5
    subscribers = int(sys.argv[3])
    while pub.get_subscription_count() < subscribers and time.monotonic() < deadline:
        time.sleep(0.01)
    assert pub.get_subscription_count() >= subscribers, "the subscribers did not match"
    pub.publish(GraspOutcome(source=sys.argv[1], trial_id=int(sys.argv[2]), orientation="z_up",
                             approach="z", object_extents=[0.01, 0.02, 0.03], success=True))
    node.destroy_node()
    rclpy.shutdown()
    """
)


def test_one_shot_publishers_are_all_learned(learner, rclpy_node, ros_env):
    """A robot script that publishes one outcome and exits at once: 20 of 20."""
    before = diagnostics_value(rclpy_node, "outcomes_accepted")
    for i in range(ONE_SHOTS):
        try:
            subprocess.run([sys.executable, "-c", ONE_SHOT, "one_shot", str(i), "1"], env=ros_env, check=True,
                           timeout=30, stderr=subprocess.PIPE, text=True)
        except subprocess.TimeoutExpired as e:
            stacks = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else e.stderr
            raise AssertionError(f"one-shot publisher {i} did not exit within 30 s; its stacks:\n{stacks}") from e
        except subprocess.CalledProcessError as e:
            raise AssertionError(f"one-shot publisher {i} failed ({e.returncode}):\n{e.stderr}") from e
    expected = before + ONE_SHOTS
    spin_until(rclpy_node, lambda: diagnostics_value(rclpy_node, "outcomes_accepted") >= expected, 5)
    learned = diagnostics_value(rclpy_node, "outcomes_accepted") - before
    print(f"one-shot publishers: {learned} of {ONE_SHOTS} outcomes learned")
    assert learned == ONE_SHOTS, f"only {learned} of {ONE_SHOTS} one-shot outcomes learned"


ACKED = textwrap.dedent(
    """
    import sys, time, rclpy
    from rclpy.duration import Duration
    from darling_grasp_msgs.msg import GraspOutcome
    rclpy.init()
    node = rclpy.create_node("acked_robot")
    pub = node.create_publisher(GraspOutcome, sys.argv[3], 10)
    deadline = time.monotonic() + 5
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert pub.get_subscription_count() >= 1, "no subscriber matched"
    for i in range(int(sys.argv[2])):
        start = time.time_ns()
        pub.publish(GraspOutcome(source=sys.argv[1], trial_id=i, orientation="z_up",
                                 approach="z", object_extents=[0.01, 0.02, 0.03], success=True))
        assert pub.wait_for_all_acked(Duration(seconds=5)), "not acknowledged within 5 s"
        print(start, time.time_ns())
    node.destroy_node()
    rclpy.shutdown()
    """
)


def acked_times(name, count, env, topic="/grasp_outcomes"):
    """(start, end) of each of `count` publishes to `topic` from a fresh
    publisher, in wall-clock ns (the clock of the kernel's packet
    timestamps), each until its `wait_for_all_acked` returned."""
    out = subprocess.run([sys.executable, "-c", ACKED, name, str(count), topic], env=env, check=True, timeout=60,
                         capture_output=True, text=True)
    return [tuple(map(int, line.split())) for line in out.stdout.splitlines() if line.strip()]


def acked_publisher(name, count, env, topic="/grasp_outcomes"):
    """Seconds each of `count` publishes to `topic` waited in `wait_for_all_acked`, from a fresh publisher."""
    return [(end - start) / 1e9 for start, end in acked_times(name, count, env, topic)]


def test_reliable_publishers_are_acknowledged(learner, ros_env):
    """`wait_for_all_acked` after each publish, first message included; and
    the node's part of each acknowledgement (DATA to ACKNACK), taken on the
    wire."""
    times = []
    wire = Capture().start()
    try:
        for run in range(5):
            times += [(i + 1, start, end) for i, (start, end) in enumerate(acked_times(f"acked_{run}", 4, ros_env))]
    finally:
        wire.stop()
    waits = [(end - start) / 1e9 for _, start, end in times]
    node_part = wire.acknowledgements("010f", RUSTDDS)
    print(f"wait_for_all_acked: {summary(waits)}")
    print(f"feasibility_node's part (DATA to ACKNACK on the wire): {summary(node_part)}")
    # Every sample was acknowledged (the publisher allows 5 s) and the node's
    # ACKNACKs were seen on the wire. The node's part counts every user sample
    # of the publishers' processes (their /rosout too).
    assert len(times) == 5 * 4
    assert len(node_part) >= len(times), f"{len(node_part)} of {len(times)} acknowledgements seen on the wire"
    assert max(node_part) < PROMPT, f"the node acknowledged a sample after {max(node_part):.3f} s"


FRESH_GRAPHS = 8
GRAPH_WAIT = 20.0  # seconds a round waits for the full graph (complete rounds take 1-3 s)


def test_fresh_rclpy_participants_discover_every_endpoint_of_new_nodes(ros_env, tmp_path):
    """A fresh rclpy participant and both nodes started right after it, eight
    times: every round, rclpy must discover all 51 endpoints of the two nodes,
    each attributed to its node. Before RustDDS stamped its discovery samples
    (patch 0040), rclpy missed part of one node's endpoints, or the node
    itself, for good in 8 of 20 standalone runs of test_type_hashes.py: Fast
    DDS filed a repaired discovery sample behind the other node's pending ones
    and never handed it to its discovery (docs/ROS.md)."""
    rounds = []
    for index in range(FRESH_GRAPHS):
        out = subprocess.run([sys.executable, str(HERE / "fresh_graph.py"), str(GRAPH_WAIT), str(tmp_path / f"round{index}")],
                             env=ros_env, cwd=HERE, check=True, timeout=GRAPH_WAIT + 60, capture_output=True, text=True)
        rounds.append(json.loads(out.stdout.strip().splitlines()[-1]))
    print("rounds (s):", [r["seconds"] for r in rounds])
    incomplete = [r for r in rounds if not r["complete"]]
    assert not incomplete, f"{len(incomplete)} of {FRESH_GRAPHS} fresh graphs incomplete: {incomplete}"
    assert all(r["exit_codes"] == [0, 0] for r in rounds), rounds
