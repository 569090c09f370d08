//! What the ROS integration tests share: the test side's own ros2-client
//! node, and whether the private namespaces they need are available.

pub mod netns;

use std::net::{IpAddr, Ipv4Addr};

use darling_grasp::ros::qos;
use darling_grasp::ros::std_msgs::DiagnosticArray;
use ros2_client::{
    Context, Name, Node, NodeName, NodeOptions, Subscription, dds::rustdds::DomainParticipantBuilder,
};

/// A ros2-client node named `/name` on `domain`, loopback only, with its
/// spinner running on the current `LocalSet` (the node is in the graph only
/// while it spins). Keep the context alive as long as the node.
pub fn spinning_node(domain: u16, name: &str) -> (Node, Context) {
    let participant = DomainParticipantBuilder::new(domain)
        .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
        .build()
        .expect("participant");
    let context = Context::from_domain_participant(participant).expect("context");
    let mut node = context
        .new_node(
            NodeName::new("/", name).expect("name"),
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .expect("node");
    let spinner = node.spinner().expect("spinner");
    tokio::task::spawn_local(async move {
        let _ = spinner.spin().await;
    });
    (node, context)
}

/// A subscription of `node` to `/diagnostics` (absolute: one aggregator for
/// every cell) with the nodes' status QoS.
pub fn diagnostics_subscription(node: &mut Node) -> Subscription<DiagnosticArray> {
    let topic = node
        .create_topic(
            &Name::parse("/diagnostics").expect("topic"),
            DiagnosticArray::type_name(),
            &qos::status(),
        )
        .expect("topic");
    node.create_subscription::<DiagnosticArray>(&topic, Some(qos::status()))
        .expect("subscription")
}
