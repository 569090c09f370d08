//! The feasibility node's DDS endpoints, made once at start from its
//! parameters: the outcome subscriptions, the feasibility service, the
//! /diagnostics publisher and one latched image topic per selection map.
//! QoS choices are in [`crate::ros::qos`].

use std::rc::Rc;

use anyhow::anyhow;
use ros2_client::{Node, Publisher, Server, ServiceMapping, Subscription};

use crate::core::SelectionMaps;
use crate::ros::{
    args::NodeSetup,
    msgs::{GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome},
    param_store::ParamStore,
    qos, runtime,
    std_msgs::{DiagnosticArray, Image},
};

/// The feasibility service's server.
pub(super) type FeasibilityServer = Server<GraspFeasibilityRequest, GraspFeasibilityResponse>;

/// Every endpoint the node's loop reads from or writes to.
pub(super) struct Endpoints {
    /// One per name in `outcome_topics`.
    pub subscriptions: Vec<Subscription<GraspOutcome>>,
    pub server: Rc<FeasibilityServer>,
    pub diagnostics: Publisher<DiagnosticArray>,
    /// One per map, in the order of [`SelectionMaps::maps`].
    pub images: Vec<Publisher<Image>>,
}

impl Endpoints {
    /// Creates them on `node`, with names resolved as `--ros-args` say.
    pub fn create(
        node: &mut Node,
        setup: &NodeSetup,
        store: &ParamStore,
        maps: &SelectionMaps,
    ) -> anyhow::Result<Self> {
        Ok(Self {
            subscriptions: subscriptions(node, setup, store)?,
            server: Rc::new(server(node, setup, store)?),
            diagnostics: diagnostics(node, setup)?,
            images: images(node, setup, store, maps)?,
        })
    }
}

fn subscriptions(
    node: &mut Node,
    setup: &NodeSetup,
    store: &ParamStore,
) -> anyhow::Result<Vec<Subscription<GraspOutcome>>> {
    let topics = store.strings("outcome_topics").unwrap_or_default();
    if topics.is_empty() {
        return Err(anyhow!("outcome_topics is empty: give at least one topic"));
    }
    let mut subscriptions = Vec::new();
    for t in topics {
        let name = runtime::ros_name(setup, t)?;
        let topic = node
            .create_topic(&name, GraspOutcome::type_name(), &qos::outcomes())
            .map_err(|e| anyhow!("cannot create topic {t}: {e:?}"))?;
        let sub = node
            .create_subscription::<GraspOutcome>(&topic, Some(qos::outcomes()))
            .map_err(|e| anyhow!("cannot subscribe to {t}: {e:?}"))?;
        log::info!("learning from {}", setup.resolve(t).unwrap_or_default());
        subscriptions.push(sub);
    }
    Ok(subscriptions)
}

fn server(node: &mut Node, setup: &NodeSetup, store: &ParamStore) -> anyhow::Result<FeasibilityServer> {
    let name = runtime::ros_name(setup, store.string("feasibility_service").unwrap_or(""))?;
    node.create_server::<GraspFeasibilityRequest, GraspFeasibilityResponse>(
        ServiceMapping::Enhanced,
        &name,
        &GraspFeasibilityResponse::service_type_name(),
        qos::services(),
        qos::services(),
    )
    .map_err(|e| anyhow!("cannot create the feasibility service: {e:?}"))
}

fn diagnostics(node: &mut Node, setup: &NodeSetup) -> anyhow::Result<Publisher<DiagnosticArray>> {
    let name = runtime::ros_name(setup, "/diagnostics")?;
    let topic = node
        .create_topic(&name, DiagnosticArray::type_name(), &qos::status())
        .map_err(|e| anyhow!("cannot create /diagnostics: {e:?}"))?;
    node.create_publisher(&topic, Some(qos::status()))
        .map_err(|e| anyhow!("cannot publish /diagnostics: {e:?}"))
}

fn images(
    node: &mut Node,
    setup: &NodeSetup,
    store: &ParamStore,
    maps: &SelectionMaps,
) -> anyhow::Result<Vec<Publisher<Image>>> {
    let prefix = store.string("map_topic_prefix").unwrap_or("selection_maps");
    let mut images = Vec::new();
    for m in maps.maps() {
        let name = runtime::ros_name(setup, &format!("{prefix}/{}/{}", m.orientation(), m.approach()))?;
        let topic = node
            .create_topic(&name, Image::type_name(), &qos::latched())
            .map_err(|e| anyhow!("cannot create image topic: {e:?}"))?;
        images.push(
            node.create_publisher(&topic, Some(qos::latched()))
                .map_err(|e| anyhow!("cannot publish images: {e:?}"))?,
        );
    }
    Ok(images)
}
