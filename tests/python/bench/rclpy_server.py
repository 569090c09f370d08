"""An rclpy server of darling_grasp_msgs/srv/GraspFeasibility, the reference
the benchmark compares the Rust node against. It answers with nine fixed
candidates, the size of the Rust node's answer, and does no learning at all,
so the comparison favours it. It also subscribes to outcomes on
/bench/grasp_outcomes with the node's QoS (reliable, volatile, keep-last
10 000), the reference for acknowledgements, and does nothing with them."""

import rclpy
import rclpy.executors
from darling_grasp_msgs.msg import GraspCandidate, GraspOutcome
from rclpy.qos import QoSProfile, ReliabilityPolicy
from darling_grasp_msgs.srv import GraspFeasibility

CANDIDATES = [
    GraspCandidate(orientation=o, approach=a, feasible=False, p_lower=0.1, p_upper=0.3, support=12)
    for o in ("x_up", "y_up", "z_up") for a in ("x", "y", "z")
]


def answer(request, response):
    response.status = 0
    response.candidates = CANDIDATES
    return response


def main():
    rclpy.init()
    node = rclpy.create_node("rclpy_feasibility_server")
    node.create_service(GraspFeasibility, "/bench/grasp_feasibility", answer)
    qos = QoSProfile(depth=10_000, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(GraspOutcome, "/bench/grasp_outcomes", lambda _: None, qos)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


if __name__ == "__main__":
    main()
