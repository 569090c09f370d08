"""Every endpoint of both nodes announces its type's REP 2011 hash (what
`ros2 topic info -v` shows as "Topic type hash"), and it is the hash rclpy
announces for its own endpoint of the same type and the one in the installed
package's type description (share/<package>/<msg|srv>/<Type>.json).
"""

import importlib
import json
import pathlib
import re
import sys
from collections import Counter

from conftest import spin_until
from test_ros_user import start

NS = "/hashes"
NODES = {"feasibility_node", "gripper_sim"}


def our_endpoints(node):
    """(topic, kind, type, hash string) of every endpoint of the two nodes in NS."""
    found = []
    for topic, _types in node.get_topic_names_and_types(no_demangle=True):
        for kind, infos in (("publisher", node.get_publishers_info_by_topic(topic, no_mangle=True)),
                            ("subscription", node.get_subscriptions_info_by_topic(topic, no_mangle=True))):
            for info in infos:
                if info.node_name in NODES and info.node_namespace == NS:
                    found.append((topic, kind, ros_type(info.topic_type), str(info.topic_type_hash)))
    return found


PARAMETER_SERVICES = ["describe_parameters", "get_parameter_types", "get_parameters",
                      "list_parameters", "set_parameters", "set_parameters_atomically"]


def expected_endpoints():
    """(topic, kind) -> how many endpoints the two nodes have there."""
    expected = Counter()

    def server(name):
        expected["rq" + name + "Request", "subscription"] += 1
        expected["rr" + name + "Reply", "publisher"] += 1

    for node in ("feasibility_node", "gripper_sim"):
        for service in PARAMETER_SERVICES:
            server(f"{NS}/{node}/{service}")
        for topic in ("rt/clock", "rt/rosout", "rt/parameter_events", "ros_discovery_info"):
            expected[topic, "subscription" if topic == "rt/clock" else "publisher"] += 1
    server(NS + "/grasp_feasibility")
    server(NS + "/gripper_sim/jam")
    expected["rq" + NS + "/grasp_feasibilityRequest", "publisher"] += 1  # the gripper's client
    expected["rr" + NS + "/grasp_feasibilityReply", "subscription"] += 1
    expected["rt" + NS + "/grasp_outcomes", "publisher"] += 1
    expected["rt" + NS + "/grasp_outcomes", "subscription"] += 1
    expected["rt" + NS + "/grasp_feasibility_error", "publisher"] += 1
    expected["rt/diagnostics", "publisher"] += 1
    for orientation in ("x_up", "y_up", "z_up"):
        for approach in "xyz":
            expected[f"rt{NS}/selection_maps/{orientation}/{approach}", "publisher"] += 1
    return expected


def ros_type(dds_type):
    """`pkg/msg/T` from the DDS name `pkg::msg::dds_::T_` (unmangled topics give those)."""
    m = re.fullmatch(r"(\w+)::(msg|srv)::dds_::(\w+)_", dds_type)
    assert m, f"not a ROS type: {dds_type}"
    return "/".join(m.groups())


def message_class(type_name):
    """The rclpy class of `pkg/msg/T` or of `pkg/srv/S_Request` / `_Response`."""
    pkg, kind, name = type_name.split("/")
    module = importlib.import_module(f"{pkg}.{kind}")
    if kind == "srv":
        service, part = name.rsplit("_", 1)
        return getattr(getattr(module, service), part)
    return getattr(module, name)


def rclpy_hash(node, type_name, index):
    """The hash rclpy's own publisher of `type_name` announces."""
    topic = f"/type_hash_probe_{index}"
    pub = node.create_publisher(message_class(type_name), topic, 1)
    try:
        infos = [i for i in node.get_publishers_info_by_topic(topic) if i.node_name == node.get_name()]
        assert len(infos) == 1, f"rclpy's own probe publisher of {type_name}: {infos}"
        return str(infos[0].topic_type_hash)
    finally:
        node.destroy_publisher(pub)


def installed_hash(type_name):
    """The hash in the installed type description of `type_name`."""
    pkg, kind, name = type_name.split("/")
    base = name.rsplit("_", 1)[0] if kind == "srv" else name
    # The wheels and the built interface package install into the venv's prefix.
    path = pathlib.Path(sys.prefix) / "share" / pkg / kind / f"{base}.json"
    hashes = {h["type_name"]: h["hash_string"] for h in json.loads(path.read_text())["type_hashes"]}
    return hashes[type_name]


def test_every_endpoint_announces_rclpys_type_hash(rclpy_node, ros_env, tmp_path):
    (tmp_path / "hashes").mkdir()
    # use_sim_time gives both nodes their /clock readers too.
    learner = start("feasibility_node", NS, ros_env, tmp_path, "persist:=false", "use_sim_time:=true")
    gripper = start("gripper_sim_node", NS, ros_env, tmp_path, "use_sim_time:=true",
                    "rate_hz:=20.0", "eval_every:=1000000", "startup_timeout_s:=600.0")
    try:
        expected = expected_endpoints()
        endpoints = []

        def complete():
            endpoints[:] = our_endpoints(rclpy_node)
            return not expected - Counter((e[0], e[1]) for e in endpoints)

        if not spin_until(rclpy_node, complete, 30):
            missing = expected - Counter((e[0], e[1]) for e in endpoints)
            seen = {t: [(i.node_namespace, i.node_name) for i in rclpy_node.get_publishers_info_by_topic(t, no_mangle=True)
                        + rclpy_node.get_subscriptions_info_by_topic(t, no_mangle=True)] for t, _ in missing}
            raise AssertionError(f"endpoints not discovered: {dict(missing)}, the nodes there: {seen}, "
                                 f"nodes: {rclpy_node.get_node_names_and_namespaces()}:\n{learner.text()}\n{gripper.text()}")
        types = sorted({e[2] for e in endpoints})
        reference = {}
        for index, type_name in enumerate(types):
            from_rclpy = rclpy_hash(rclpy_node, type_name, index)
            assert from_rclpy.startswith("RIHS01_"), f"rclpy announces no hash for {type_name}"
            assert from_rclpy == installed_hash(type_name), type_name
            reference[type_name] = from_rclpy
        wrong = [e for e in endpoints if e[3] != reference[e[2]]]
        assert not wrong, f"endpoints whose hash is not rclpy's ({len(wrong)} of {len(endpoints)}): {wrong}"
        # Service types carry their request and reply hashes, not the service's.
        assert "darling_grasp_msgs/srv/GraspFeasibility_Request" in reference
    finally:
        gripper.stop()
        learner.stop()
