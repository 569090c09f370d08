//! The six `rcl_interfaces` parameter services (what `ros2 param` and rclpy's
//! parameter client call), served from a [`ParamStore`].
//!
//! Served here rather than by ros2-client so that `describe` returns real
//! descriptions and ranges, and so that a set goes through the node's own
//! validation, which can refuse it with a reason.

use std::{cell::RefCell, rc::Rc};

use futures::StreamExt;
use ros2_client::{
    Message, Name, Node, ParameterValue, Server, ServiceMapping, ServiceTypeName,
    parameters::raw,
    rcl_interfaces::{
        DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
        GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
        ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse, SetParametersRequest,
        SetParametersResponse,
    },
};

use super::{param_store::ParamStore, qos, service_util::ReplyGate, std_msgs::Time};

/// Applies a set of parameter changes as a whole or refuses them with a reason.
/// On success it must have stored the values in the store.
pub type ApplyFn = Rc<dyn Fn(&[(String, ParameterValue)]) -> Result<(), String>>;

/// The parameter services of one node.
pub struct ParamServer {
    get: Server<GetParametersRequest, GetParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
    /// The node's own `/parameter_events` writer (one per node, rclcpp's QoS).
    events: std::sync::Arc<ros2_client::Publisher<raw::ParameterEvent>>,
    node_fqn: String,
}

fn server<Req, Resp>(node: &mut Node, fqn: &str, service: &str, ty: &str) -> anyhow::Result<Server<Req, Resp>>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let name = Name::new(fqn, service)
        .map_err(|e| anyhow::anyhow!("bad parameter service name {fqn}/{service}: {e:?}"))?;
    node.create_server(
        ServiceMapping::Enhanced,
        &name,
        &ServiceTypeName::new("rcl_interfaces", ty),
        qos::services(),
        qos::services(),
    )
    .map_err(|e| anyhow::anyhow!("cannot create service {fqn}/{service}: {e:?}"))
}

impl ParamServer {
    /// Creates the services under the node's fully qualified name.
    pub fn new(node: &mut Node) -> anyhow::Result<Self> {
        let fqn = node.fully_qualified_name();
        let events = node.parameter_events_publisher();
        Ok(Self {
            get: server(node, &fqn, "get_parameters", "GetParameters")?,
            get_types: server(node, &fqn, "get_parameter_types", "GetParameterTypes")?,
            set: server(node, &fqn, "set_parameters", "SetParameters")?,
            set_atomically: server(node, &fqn, "set_parameters_atomically", "SetParametersAtomically")?,
            list: server(node, &fqn, "list_parameters", "ListParameters")?,
            describe: server(node, &fqn, "describe_parameters", "DescribeParameters")?,
            events,
            node_fqn: fqn,
        })
    }

    /// Serves requests until the future is dropped.
    pub async fn run(self, store: Rc<RefCell<ParamStore>>, apply: ApplyFn, gate: ReplyGate) {
        let mut get = self.get.receive_request_stream();
        let mut get_types = self.get_types.receive_request_stream();
        let mut set = self.set.receive_request_stream();
        let mut set_atomically = self.set_atomically.receive_request_stream();
        let mut list = self.list.receive_request_stream();
        let mut describe = self.describe.receive_request_stream();
        loop {
            tokio::select! {
                Some(r) = get.next() => if let Some((id, req)) = ok(r) {
                    let values = {
                        let s = store.borrow();
                        req.names.iter().map(|n| s.get(n).cloned().unwrap_or(ParameterValue::NotSet).into()).collect()
                    };
                    gate.wait(id).await;
                    log_err(self.get.async_send_response(id, GetParametersResponse { values }).await);
                },
                Some(r) = get_types.next() => if let Some((id, req)) = ok(r) {
                    let values = {
                        let s = store.borrow();
                        req.names.iter().map(|n| s.get(n).map_or(0, ParameterValue::to_parameter_type_raw)).collect()
                    };
                    gate.wait(id).await;
                    log_err(self.get_types.async_send_response(id, GetParameterTypesResponse { values }).await);
                },
                Some(r) = set.next() => if let Some((id, req)) = ok(r) {
                    let mut results = Vec::new();
                    for p in req.parameter {
                        let p: ros2_client::Parameter = p.into();
                        let change = [(p.name.clone(), p.value.clone())];
                        let result = apply(&change);
                        if result.is_ok() {
                            self.publish_event(&change, &store);
                        }
                        results.push(to_raw(result));
                    }
                    gate.wait(id).await;
                    log_err(self.set.async_send_response(id, SetParametersResponse { results }).await);
                },
                Some(r) = set_atomically.next() => if let Some((id, req)) = ok(r) {
                    let changes: Vec<(String, ParameterValue)> = req
                        .parameter
                        .into_iter()
                        .map(|p| {
                            let p: ros2_client::Parameter = p.into();
                            (p.name, p.value)
                        })
                        .collect();
                    let result = apply(&changes);
                    if result.is_ok() {
                        self.publish_event(&changes, &store);
                    }
                    gate.wait(id).await;
                    log_err(
                        self.set_atomically
                            .async_send_response(id, SetParametersAtomicallyResponse { result: to_raw(result) })
                            .await,
                    );
                },
                Some(r) = list.next() => if let Some((id, req)) = ok(r) {
                    let (names, prefixes) = store.borrow().list(&req.prefixes, req.depth);
                    gate.wait(id).await;
                    let result = ListParametersResult { names, prefixes };
                    log_err(self.list.async_send_response(id, ListParametersResponse { result }).await);
                },
                Some(r) = describe.next() => if let Some((id, req)) = ok(r) {
                    let values = {
                        let s = store.borrow();
                        req.names.iter().map(|n| s.describe(n)).collect()
                    };
                    gate.wait(id).await;
                    log_err(self.describe.async_send_response(id, DescribeParametersResponse { values }).await);
                },
                else => break,
            }
        }
    }

    fn publish_event(&self, changes: &[(String, ParameterValue)], store: &Rc<RefCell<ParamStore>>) {
        let s = store.borrow();
        let changed_parameters = changes
            .iter()
            .filter_map(|(name, _)| {
                s.get(name).map(|v| raw::Parameter {
                    name: name.clone(),
                    value: v.clone().into(),
                })
            })
            .collect();
        let now = Time::now();
        let event = raw::ParameterEvent {
            stamp: ros2_client::builtin_interfaces::Time::new(now.sec, now.nanosec),
            node: self.node_fqn.clone(),
            new_parameters: vec![],
            changed_parameters,
            deleted_parameters: vec![],
        };
        if let Err(e) = self.events.publish(event) {
            log::warn!("cannot publish /parameter_events: {e:?}");
        }
    }
}

fn to_raw(r: Result<(), String>) -> raw::SetParametersResult {
    match r {
        Ok(()) => raw::SetParametersResult {
            successful: true,
            reason: String::new(),
        },
        Err(reason) => raw::SetParametersResult {
            successful: false,
            reason,
        },
    }
}

fn ok<T, E: std::fmt::Debug>(r: Result<T, E>) -> Option<T> {
    thread_local! {
        static REFUSED: super::service_util::RefusalLog = super::service_util::RefusalLog::default();
    }
    r.map_err(|e| {
        if let Some(n) = REFUSED.with(|l| l.note("malformed")) {
            log::warn!("bad parameter service request (#{n}): {e:?}");
        }
    })
    .ok()
}

fn log_err<E: std::fmt::Debug>(r: Result<(), E>) {
    if let Err(e) = r {
        log::warn!("cannot send a parameter service response: {e:?}");
    }
}
