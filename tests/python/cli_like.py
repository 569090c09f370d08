"""What one `ros2` command does to the graph, as a process of its own: a new
participant appears, makes its readers and writers, looks around, leaves.

    python cli_like.py node_list | topic_list | echo_rosout | param_list NODE | service_list
"""

import sys
import time

import rclpy


def main(mode, *args):
    rclpy.init()
    node = rclpy.create_node(f"_ros2cli_{mode}")
    deadline = time.monotonic() + 1.0
    got = []
    if mode == "echo_rosout":
        from rcl_interfaces.msg import Log

        node.create_subscription(Log, "/rosout", got.append, 10)
    elif mode == "echo_diagnostics":
        from diagnostic_msgs.msg import DiagnosticArray

        node.create_subscription(DiagnosticArray, "/diagnostics", got.append, 10)
    elif mode == "param_list":
        from rcl_interfaces.srv import ListParameters

        client = node.create_client(ListParameters, f"{args[0]}/list_parameters")
        if client.wait_for_service(timeout_sec=5.0):
            future = client.call_async(ListParameters.Request())
            rclpy.spin_until_future_complete(node, future, timeout_sec=5.0)
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    if mode == "node_list":
        node.get_node_names_and_namespaces()
    elif mode == "topic_list":
        node.get_topic_names_and_types()
    elif mode == "service_list":
        node.get_service_names_and_types()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(*sys.argv[1:])
