"""The Rust nodes seen from a real ROS 2 client (rclpy on Fast DDS).

Each test does what a `ros2` command would (node/topic/service listing, echo,
service calls, param list/get/set/describe) through the same rclpy APIs.
"""

import time

import pytest
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conftest import NodeProcess, call, spin_until

FEASIBILITY = "/grasp_feasibility"
NODE = "/feasibility_node"


def outcome(trial_id, width, success, source="rclpy_test"):
    from darling_grasp_msgs.msg import GraspOutcome

    return GraspOutcome(
        source=source,
        trial_id=trial_id,
        orientation="z_up",
        approach="z",
        object_extents=[width, 0.07, 0.075],
        success=success,
    )


def diagnostics_value(node, key, timeout=5.0):
    from diagnostic_msgs.msg import DiagnosticArray

    got = []
    sub = node.create_subscription(DiagnosticArray, "/diagnostics", got.append, 10)
    try:
        assert spin_until(node, lambda: got, timeout), "no /diagnostics within 5 s"
        for kv in got[-1].status[0].values:
            if kv.key == key:
                return int(kv.value)
        raise AssertionError(f"/diagnostics has no {key}: {got[-1].status[0].values}")
    finally:
        node.destroy_subscription(sub)


def test_graph_lists_nodes_topics_and_services_with_types(learner, rclpy_node):
    def listed():
        return ("feasibility_node", "/") in rclpy_node.get_node_names_and_namespaces()

    assert spin_until(rclpy_node, listed), rclpy_node.get_node_names_and_namespaces()
    topics = dict(rclpy_node.get_topic_names_and_types())
    assert topics.get("/grasp_outcomes") == ["darling_grasp_msgs/msg/GraspOutcome"]
    assert topics.get("/diagnostics") == ["diagnostic_msgs/msg/DiagnosticArray"]
    assert topics.get("/rosout") == ["rcl_interfaces/msg/Log"]
    assert topics.get("/selection_maps/z_up/z") == ["sensor_msgs/msg/Image"]
    services = dict(rclpy_node.get_service_names_and_types())
    assert services.get(FEASIBILITY) == ["darling_grasp_msgs/srv/GraspFeasibility"]
    for srv, ty in [
        ("list_parameters", "ListParameters"),
        ("get_parameters", "GetParameters"),
        ("set_parameters", "SetParameters"),
        ("describe_parameters", "DescribeParameters"),
    ]:
        assert services.get(f"{NODE}/{srv}") == [f"rcl_interfaces/srv/{ty}"], srv
    by_node = dict(rclpy_node.get_subscriber_names_and_types_by_node("feasibility_node", "/"))
    assert "/grasp_outcomes" in by_node


def test_outcomes_published_by_rclpy_are_learned(learner, rclpy_node):
    from darling_grasp_msgs.msg import GraspOutcome
    from darling_grasp_msgs.srv import GraspFeasibility

    before = diagnostics_value(rclpy_node, "outcomes_accepted")
    pub = rclpy_node.create_publisher(GraspOutcome, "/grasp_outcomes", 10)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0), "learner never subscribed"
    n = 200
    for i in range(n):
        width = 0.005 + 0.06 * ((i * 37) % n) / n
        pub.publish(outcome(10_000 + i, width, width < 0.038))
        rclpy.spin_once(rclpy_node, timeout_sec=0.001)
    spin_until(rclpy_node, lambda: diagnostics_value(rclpy_node, "outcomes_accepted") >= before + n, 15)
    learned = diagnostics_value(rclpy_node, "outcomes_accepted") - before
    assert learned == n, f"{learned} of {n} outcomes learned"
    client = rclpy_node.create_client(GraspFeasibility, FEASIBILITY)
    thin = call(rclpy_node, client, GraspFeasibility.Request(object_extents=[0.01, 0.07, 0.075], orientation="z_up", approach="z"))
    wide = call(rclpy_node, client, GraspFeasibility.Request(object_extents=[0.065, 0.07, 0.075], orientation="z_up", approach="z"))
    assert thin.status == 0 and wide.status == 0
    assert thin.candidates[0].feasible, thin
    assert not wide.candidates[0].feasible, wide
    assert thin.candidates[0].support > 0 and thin.candidates[0].p_lower > 0.6


def test_outcomes_and_error_can_be_echoed(learner, rclpy_node, ros_env, tmp_path):
    from darling_grasp_msgs.msg import GraspOutcome
    from std_msgs.msg import Float64

    outcomes, errors = [], []
    s1 = rclpy_node.create_subscription(GraspOutcome, "/grasp_outcomes", outcomes.append, 100)
    s2 = rclpy_node.create_subscription(Float64, "/grasp_feasibility_error", errors.append, 10)
    gripper = NodeProcess(
        "gripper_sim_node",
        ["--ros-args", "-p", "rate_hz:=200.0", "-p", "eval_every:=20", "-p", "eval_objects:=20",
         "-p", "max_trials:=200", "-p", "source:=echo_test"],
        ros_env,
        tmp_path,
    )
    try:
        assert spin_until(rclpy_node, lambda: len(outcomes) >= 20 and len(errors) >= 2, 30), (
            f"echoed {len(outcomes)} outcomes, {len(errors)} errors\n{gripper.text()}"
        )
        from std_srvs.srv import SetBool

        jam = rclpy_node.create_client(SetBool, "/gripper_sim/jam")
        reply = call(rclpy_node, jam, SetBool.Request(data=True))
        assert reply.success and "jammed at trial" in reply.message, reply
    finally:
        rc = gripper.stop()
        rclpy_node.destroy_subscription(s1)
        rclpy_node.destroy_subscription(s2)
    assert rc == 0, gripper.text()
    # SIGINT leaves the graph at once, not after a discovery lease runs out.
    gone = spin_until(rclpy_node, lambda: ("gripper_sim", "/") not in rclpy_node.get_node_names_and_namespaces(), 3)
    assert gone, rclpy_node.get_node_names_and_namespaces()
    assert all(len(o.object_extents) == 3 and o.source == "echo_test" for o in outcomes)
    assert all(0.0 <= e.data <= 1.0 for e in errors)
    assert "jaw opening 38.0 mm" in gripper.text()


def test_service_ranks_and_refuses_bad_requests(learner, rclpy_node):
    from darling_grasp_msgs.srv import GraspFeasibility

    R = GraspFeasibility.Response
    client = rclpy_node.create_client(GraspFeasibility, FEASIBILITY)
    ok = call(rclpy_node, client, GraspFeasibility.Request(object_extents=[0.01, 0.02, 0.03]))
    assert ok.status == R.STATUS_OK and len(ok.candidates) == 9
    assert {(c.orientation, c.approach) for c in ok.candidates} == {
        (o, a) for o in ("x_up", "y_up", "z_up") for a in ("x", "y", "z")
    }
    ranks = [(c.feasible, c.p_lower if c.p_lower == c.p_lower else -1.0) for c in ok.candidates]
    assert ranks == sorted(ranks, reverse=True) or all(not f for f, _ in ranks[1:]), ranks
    cases = [
        (GraspFeasibility.Request(object_extents=[0.01, 0.02]), R.STATUS_BAD_EXTENTS),
        (GraspFeasibility.Request(object_extents=[0.01, float("nan"), 0.03]), R.STATUS_BAD_EXTENTS),
        (GraspFeasibility.Request(object_extents=[0.03, 0.02, 0.01]), R.STATUS_BAD_EXTENTS),
        (GraspFeasibility.Request(object_extents=[0.01, 0.02, 0.03], orientation="upside_down"), R.STATUS_UNKNOWN_ORIENTATION),
        (GraspFeasibility.Request(object_extents=[0.01, 0.02, 0.03], approach="w"), R.STATUS_UNKNOWN_APPROACH),
    ]
    for request, status in cases:
        response = call(rclpy_node, client, request)
        assert response.status == status, (request, response)
        assert response.message and not response.candidates


def test_bad_outcomes_are_counted_not_fatal(learner, rclpy_node):
    from darling_grasp_msgs.msg import GraspOutcome

    before = diagnostics_value(rclpy_node, "outcomes_rejected")
    pub = rclpy_node.create_publisher(GraspOutcome, "/grasp_outcomes", 10)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0)
    bad = [
        outcome(1, float("nan"), True, source="bad"),
        GraspOutcome(source="bad", trial_id=2, orientation="z_up", approach="z", object_extents=[0.01], success=True),
        GraspOutcome(source="bad", trial_id=3, orientation="sideways", approach="z", object_extents=[0.01, 0.02, 0.03]),
        outcome(4, 0.01, True, source="bad"),
        outcome(4, 0.01, True, source="bad"),  # duplicate trial id
    ]
    for m in bad:
        pub.publish(m)
    assert spin_until(rclpy_node, lambda: diagnostics_value(rclpy_node, "outcomes_rejected") >= before + 4, 10)
    assert learner.proc.poll() is None, "the node died on bad input"


def _param_clients(node):
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters

    return (
        node.create_client(ListParameters, f"{NODE}/list_parameters"),
        node.create_client(GetParameters, f"{NODE}/get_parameters"),
        node.create_client(SetParameters, f"{NODE}/set_parameters"),
        node.create_client(DescribeParameters, f"{NODE}/describe_parameters"),
    )


def _value(v):
    from rcl_interfaces.msg import ParameterType as T

    return {T.PARAMETER_DOUBLE: v.double_value, T.PARAMETER_INTEGER: v.integer_value,
            T.PARAMETER_STRING: v.string_value, T.PARAMETER_STRING_ARRAY: list(v.string_array_value)}.get(v.type)


def test_parameters_list_get_set_and_refuse(learner, rclpy_node):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters

    lister, getter, setter, describer = _param_clients(rclpy_node)
    names = call(rclpy_node, lister, ListParameters.Request()).result.names
    for n in ["alpha", "p_min", "p_max", "tau", "beta", "theta", "rebuild_every", "bin_size", "outcome_topics"]:
        assert n in names, names
    got = call(rclpy_node, getter, GetParameters.Request(names=["alpha", "rebuild_every", "outcome_topics"]))
    assert [_value(v) for v in got.values] == [0.5, 10, ["grasp_outcomes"]]

    d = call(rclpy_node, describer, DescribeParameters.Request(names=["alpha", "outcome_topics"])).descriptors
    assert d[0].description and d[0].type == ParameterType.PARAMETER_DOUBLE
    assert (d[0].floating_point_range[0].from_value, d[0].floating_point_range[0].to_value) == (0.0, 1.0)
    assert d[1].read_only

    def set_(name, value):
        return call(rclpy_node, setter, SetParameters.Request(parameters=[Parameter(name=name, value=value)])).results[0]

    ok = set_("alpha", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.3))
    assert ok.successful, ok.reason
    assert _value(call(rclpy_node, getter, GetParameters.Request(names=["alpha"])).values[0]) == 0.3
    refusals = [
        ("p_max", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.9), "p_max"),
        ("alpha", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=1.5), "declared range [0.0, 1.0]"),
        ("tau", ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=1), "is a double; an integer (1) is refused"),
        ("rebuild_every", ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="often"), "integer"),
        ("outcome_topics", ParameterValue(type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=["/x"]), "read-only"),
        ("no_such_parameter", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=1.0), "not declared"),
    ]
    for name, value, why in refusals:
        r = set_(name, value)
        assert not r.successful and why in r.reason, (name, r.reason)
    assert _value(call(rclpy_node, getter, GetParameters.Request(names=["p_max"])).values[0]) == 0.4
    restore = set_("alpha", ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.5))
    assert restore.successful


def test_diagnostics_rosout_and_latched_map_images(learner, rclpy_node):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rcl_interfaces.msg import Log
    from sensor_msgs.msg import Image

    diags, images, logs = [], [], []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subs = [
        rclpy_node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10),
        rclpy_node.create_subscription(Image, "/selection_maps/z_up/z", images.append, latched),
        rclpy_node.create_subscription(Log, "/rosout", logs.append, latched),
    ]
    try:
        assert spin_until(rclpy_node, lambda: diags and images, 10), (len(diags), len(images))
    finally:
        for s in subs:
            rclpy_node.destroy_subscription(s)
    names = [s.name for s in diags[-1].status]
    # The learner, nine maps, and the fleet (OK: one source cannot depart).
    assert len(names) == 11 and any("map z_up/z" in n for n in names), names
    assert names[-1] == "feasibility_node: fleet" and diags[-1].status[-1].level == DiagnosticStatus.OK, diags[-1].status[-1]
    keys = {kv.key for kv in diags[-1].status[1].values}
    assert {"store_size", "last_rebuild_age_s", "rebuilds"} <= keys
    img = images[-1]
    assert (img.width, img.height, img.encoding, len(img.data)) == (32, 32, "rgb8", 32 * 32 * 3)
    # /rosout is volatile in ros2-client; a message logged after we joined proves the link.
    if not any(l.name == "feasibility_node" for l in logs):
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters

        s = rclpy_node.create_subscription(Log, "/rosout", logs.append, 10)
        setter = _param_clients(rclpy_node)[2]
        call(rclpy_node, setter, SetParameters.Request(parameters=[Parameter(
            name="tau", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.8))]))
        assert spin_until(rclpy_node, lambda: any(l.name == "feasibility_node" for l in logs), 5)
        rclpy_node.destroy_subscription(s)
