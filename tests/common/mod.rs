//! What the ROS integration tests share: the test side's own ros2-client
//! node, and whether the private namespaces they need are available.

pub mod netns;

use std::net::{IpAddr, Ipv4Addr};

use ros2_client::{Context, Node, NodeName, NodeOptions, dds::rustdds::DomainParticipantBuilder};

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
