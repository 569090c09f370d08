//! ROS wiring of the simulated gripper node.
//!
//! One tokio current-thread runtime in a `LocalSet`, as the feasibility node.
//! Trials pause while the error is measured, so each error point belongs to
//! an exact trial count, as in the paper's fig. 12.

use std::{cell::RefCell, path::PathBuf, rc::Rc, time::Duration};

use anyhow::anyhow;
use futures::StreamExt;
use ros2_client::{Client, Publisher, ServiceMapping};

use super::{
    params,
    sim::{GripperSim, parse_combinations},
    urdf::load_gripper,
};
use crate::gripper::FingerState;
use crate::ros::{
    args::NodeSetup,
    msgs::{GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome},
    param_server::{ApplyFn, ParamServer},
    param_store::ParamStore,
    qos,
    resend::{MissedTrials, PublishError, ResendHistory, publish_patiently},
    runtime,
    service_util::ReplyGate,
    std_msgs::{Float64, SetBoolRequest, SetBoolResponse},
};

/// Default node name.
pub const NODE_NAME: &str = "gripper_sim";

/// How long one feasibility call may take before it is retried.
const CALL_TIMEOUT: Duration = Duration::from_secs(1);

/// Declared parameters with start-up overrides applied and checked.
pub fn startup_params(setup: &NodeSetup) -> anyhow::Result<ParamStore> {
    let store = ParamStore::with_overrides(params::specs(), &setup.parameters).map_err(|e| anyhow!("{e}"))?;
    parse_combinations(store.strings("combinations").unwrap_or_default()).map_err(|e| anyhow!("{e}"))?;
    Ok(store)
}

/// Raised once SIGINT or SIGTERM arrives.
struct Stop(tokio::sync::watch::Receiver<bool>);

impl Stop {
    /// Starts watching the signals on the current `LocalSet`.
    fn watch() -> Self {
        let (raise, raised) = tokio::sync::watch::channel(false);
        tokio::task::spawn_local(async move {
            runtime::shutdown_signal().await;
            log::info!("stopping");
            let _ = raise.send(true);
        });
        Self(raised)
    }

    fn is_set(&self) -> bool {
        *self.0.borrow()
    }

    /// Resolves once the signal came (at once if it already did).
    async fn wait(&self) {
        let mut raised = self.0.clone();
        let _ = raised.wait_for(|v| *v).await;
    }
}

/// Publishes a trial, waiting as long as the learner pushes back: its
/// reader acknowledges only what it took, so a full send window means a
/// learner that is behind (or paused, or dead with its lease still running),
/// and a trial the gripper made must not be dropped for that. The simulation
/// waits with it, as a robot whose planner needs the learner would. Only a
/// stop or a writer that failed for good ends the wait early, and that is logged.
async fn publish_trial(outcomes: &Publisher<GraspOutcome>, outcome: GraspOutcome, stop: &Stop) {
    let trial = outcome.trial_id;
    let mut waiting = false;
    loop {
        let published = tokio::select! {
            () = stop.wait() => {
                log::warn!("stopping with trial id {trial} not published: the learner was not taking trials");
                return;
            }
            r = publish_patiently(outcomes, outcome.clone()) => r,
        };
        match published {
            Ok(()) => {
                if waiting {
                    log::info!("trial id {trial} published: the learner takes trials again");
                }
                return;
            }
            Err(PublishError::StillBlocked) if !waiting => {
                log::warn!(
                    "trial id {trial} waits for the learner to take earlier trials; the simulation waits with it"
                );
                waiting = true;
            }
            Err(PublishError::StillBlocked) => {}
            Err(PublishError::Failed(e)) => {
                log::error!("cannot publish trial id {trial}: {e}");
                return;
            }
        }
    }
}

/// One point of the live learning curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorPoint {
    /// Trials published when measured.
    pub trial: u64,
    /// Fraction of (query object, combination) pairs predicted wrongly.
    pub error: f64,
    /// Whether the finger was jammed.
    pub jammed: bool,
}

/// Measures the learner's error on the fixed query objects.
async fn measure(
    sim: &RefCell<GripperSim>,
    client: &Client<GraspFeasibilityRequest, GraspFeasibilityResponse>,
    stop: &Stop,
) -> Option<f64> {
    let (queries, combos, source) = {
        let s = sim.borrow();
        (s.queries().to_vec(), s.combos().to_vec(), s.source().to_owned())
    };
    let single = (combos.len() == 1).then(|| combos[0]);
    let (mut wrong, mut total) = (0u64, 0u64);
    for object in &queries {
        let req = GraspFeasibilityRequest {
            object_extents: object.description().to_vec(),
            orientation: single.map_or(String::new(), |(o, _)| o.name().to_owned()),
            approach: single.map_or(String::new(), |(_, a)| a.name().to_owned()),
            mode: GraspFeasibilityRequest::MODE_EXPLOIT,
            // Its own answers: from its own trials once it departed from the fleet.
            source: source.clone(),
        };
        let mut answer = None;
        for _ in 0..3 {
            if stop.is_set() {
                return None;
            }
            match tokio::time::timeout(CALL_TIMEOUT, client.async_call_service(req.clone())).await {
                Ok(Ok(r)) => {
                    answer = Some(r);
                    break;
                }
                Ok(Err(e)) => log::warn!("feasibility call failed: {e:?}"),
                Err(_) => log::warn!("feasibility call timed out after {CALL_TIMEOUT:?}; retrying"),
            }
        }
        // An object whose query got no answer is left out of this point
        // rather than losing the whole point.
        let Some(mut response) = answer else {
            continue;
        };
        if response.status == GraspFeasibilityResponse::STATUS_UNKNOWN_SOURCE {
            // None of its outcomes is learned yet: the fleet's map answers for it.
            let fleet = GraspFeasibilityRequest {
                source: String::new(),
                ..req.clone()
            };
            match tokio::time::timeout(CALL_TIMEOUT, client.async_call_service(fleet)).await {
                Ok(Ok(r)) => response = r,
                _ => continue,
            }
        }
        if response.status != GraspFeasibilityResponse::STATUS_OK {
            log::warn!("feasibility service refused a query: {}", response.message);
            continue;
        }
        let s = sim.borrow();
        for &(o, a) in &combos {
            let predicted = response
                .candidates
                .iter()
                .find(|c| c.orientation == o.name() && c.approach == a.name())
                .is_some_and(|c| c.feasible);
            total += 1;
            if predicted != s.truth(object, o, a) {
                wrong += 1;
            }
        }
    }
    (total > 0).then(|| wrong as f64 / total as f64)
}

/// Runs the node until SIGINT/SIGTERM or `max_trials`. Call inside a `LocalSet`.
pub async fn run(setup: NodeSetup, store: ParamStore) -> anyhow::Result<Vec<ErrorPoint>> {
    // Watched from the start, so SIGINT/SIGTERM stop the node in every state:
    // waiting for the learner, measuring, re-sending, publishing.
    let stop = Stop::watch();
    let urdf = match store.string("urdf_path").unwrap_or_default() {
        "" => {
            let exe = std::env::current_exe().map_err(|e| anyhow!("cannot locate the executable: {e}"))?;
            let ament = std::env::var("AMENT_PREFIX_PATH").ok();
            params::find_shipped_urdf(&exe, ament.as_deref()).map_err(|e| anyhow!("{e}"))?
        }
        path => PathBuf::from(path),
    };
    let gripper = load_gripper(&urdf)?;
    log::info!(
        "gripper from {}: jaw opening {:.1} mm",
        urdf.display(),
        gripper.jaw_opening_m() * 1000.0
    );
    let combos =
        parse_combinations(store.strings("combinations").unwrap_or_default()).map_err(|e| anyhow!("{e}"))?;
    let sim = Rc::new(RefCell::new(
        GripperSim::new(
            gripper,
            combos,
            store.f64("p_flip").unwrap_or(0.0),
            u64::try_from(store.i64("seed").unwrap_or(1)).unwrap_or(1),
            store.string("source").unwrap_or("gripper_sim").to_owned(),
            usize::try_from(store.i64("eval_objects").unwrap_or(300)).unwrap_or(300),
        )
        .map_err(|e| anyhow!("{e}"))?,
    ));

    let base = store.i64("trial_id_base").unwrap_or(-1);
    let base = u64::try_from(base).unwrap_or_else(|_| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as u64)
    });
    sim.borrow_mut().number_trials_after(base);
    let mut history =
        ResendHistory::new(usize::try_from(store.i64("resend_history").unwrap_or(10_000)).unwrap_or(10_000));

    let context = runtime::create_context(&setup)?;
    let mut node = runtime::create_node(&context, &setup)?;
    runtime::attach_rosout(&node);
    // Holds a handle of the participant: dropped with the other locals, before
    // the context is dropped explicitly below.
    let mut dds_stopped = Box::pin(runtime::participant_stopped(&context));

    let outcome_name = runtime::ros_name(&setup, store.string("outcome_topic").unwrap_or_default())?;
    let outcome_topic = node
        .create_topic(&outcome_name, GraspOutcome::type_name(), &qos::outcomes())
        .map_err(|e| anyhow!("cannot create the outcome topic: {e:?}"))?;
    let outcomes = node
        .create_publisher::<GraspOutcome>(&outcome_topic, Some(qos::outcome_publisher()))
        .map_err(|e| anyhow!("cannot publish outcomes: {e:?}"))?;
    let error_name = runtime::ros_name(&setup, store.string("error_topic").unwrap_or_default())?;
    let error_topic = node
        .create_topic(&error_name, Float64::type_name(), &qos::status())
        .map_err(|e| anyhow!("cannot create the error topic: {e:?}"))?;
    let errors = node
        .create_publisher::<Float64>(&error_topic, Some(qos::status()))
        .map_err(|e| anyhow!("cannot publish errors: {e:?}"))?;
    let service_name = runtime::ros_name(&setup, store.string("feasibility_service").unwrap_or_default())?;
    let client = node
        .create_client::<GraspFeasibilityRequest, GraspFeasibilityResponse>(
            ServiceMapping::Enhanced,
            &service_name,
            &GraspFeasibilityResponse::service_type_name(),
            qos::services(),
            qos::services(),
        )
        .map_err(|e| anyhow!("cannot create the feasibility client: {e:?}"))?;
    let jam_name = runtime::ros_name(&setup, "~/jam")?;
    let jam_server = node
        .create_server::<SetBoolRequest, SetBoolResponse>(
            ServiceMapping::Enhanced,
            &jam_name,
            &SetBoolResponse::service_type_name(),
            qos::services(),
            qos::services(),
        )
        .map_err(|e| anyhow!("cannot create the jam service: {e:?}"))?;

    let param_server = ParamServer::new(&mut node)?;
    runtime::spawn_spinner(&mut node)?;

    let store = Rc::new(RefCell::new(store));
    let gate = ReplyGate::new(&context);
    let apply: ApplyFn = {
        let store = Rc::clone(&store);
        let sim = Rc::clone(&sim);
        Rc::new(move |changes| {
            let mut checked = Vec::new();
            for (name, value) in changes {
                checked.push((name.clone(), store.borrow().check(name, value, false)?));
            }
            for (name, value) in checked {
                if name == "p_flip"
                    && let ros2_client::ParameterValue::Double(p) = value
                {
                    sim.borrow_mut().set_p_flip(p).map_err(|e| e.to_string())?;
                }
                log::info!(
                    "parameter {name} set to {}",
                    crate::ros::param_store::display_value(&value)
                );
                store.borrow_mut().store(&name, value);
            }
            Ok(())
        })
    };
    let params_task = tokio::task::spawn_local(param_server.run(Rc::clone(&store), apply, gate.clone()));

    let timeout = Duration::from_secs_f64(store.borrow().f64("startup_timeout_s").unwrap_or(30.0));
    log::info!("waiting for the feasibility node (up to {timeout:?})");
    let ready = async {
        outcomes.wait_for_subscription(&node).await;
        client.wait_for_service(&node).await;
    };
    tokio::select! {
        () = stop.wait() => {
            log::info!("stopped while waiting for the feasibility node");
            return Ok(Vec::new());
        }
        e = &mut dds_stopped => return Err(e),
        r = tokio::time::timeout(timeout, ready) => if r.is_err() {
            return Err(anyhow!(
                "no learner subscribed to {} and served {} within {timeout:?}",
                outcome_name,
                service_name
            ));
        }
    }
    // Discovery is symmetric only after both sides have seen each other; give
    // the learner's reader a moment to match our writer before the first trial.
    tokio::time::sleep(Duration::from_millis(300)).await;

    let max_trials = u64::try_from(store.borrow().i64("max_trials").unwrap_or(0)).unwrap_or(0);
    let mut curve: Vec<ErrorPoint> = Vec::new();
    let mut jam_requests = jam_server.receive_request_stream();
    let mut rate = store.borrow().f64("rate_hz").unwrap_or(50.0);
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut watch = tokio::time::interval(Duration::from_millis(20));
    let mut readers = MissedTrials::default();
    readers.update(&outcomes.matched_subscriptions(&node), std::time::Instant::now());
    log::info!("publishing trials at {rate} Hz on {outcome_name}");
    loop {
        tokio::select! {
            () = stop.wait() => break,
            e = &mut dds_stopped => return Err(e),
            _ = watch.tick() => {
                let matched = outcomes.matched_subscriptions(&node);
                if let Some(since) = readers.update(&matched, std::time::Instant::now()) {
                    let owed = history.since(since);
                    log::info!(
                        "a reader of {outcome_name} was lost: re-publishing the {} trials it may have missed",
                        owed.len()
                    );
                    for o in owed {
                        if stop.is_set() {
                            break;
                        }
                        publish_trial(&outcomes, o, &stop).await;
                    }
                }
            }
            Some(r) = jam_requests.next() => match r {
                Ok((id, req)) => {
                    let message = {
                        let mut s = sim.borrow_mut();
                        s.set_jammed(req.data);
                        format!("finger {} at trial {}", if req.data { "jammed" } else { "repaired" }, s.trials())
                    };
                    log::info!("jam service: {message}");
                    gate.wait(id).await;
                    if let Err(e) = jam_server.async_send_response(id, SetBoolResponse { success: true, message }).await {
                        log::warn!("cannot answer the jam service: {e:?}");
                    }
                }
                Err(e) => log::warn!("malformed jam request: {e:?}"),
            },
            _ = tick.tick() => {
                let (jam_after, eval_every, new_rate) = {
                    let st = store.borrow();
                    (
                        u64::try_from(st.i64("jam_after_trials").unwrap_or(0)).unwrap_or(0),
                        u64::try_from(st.i64("eval_every").unwrap_or(100)).unwrap_or(100).max(1),
                        st.f64("rate_hz").unwrap_or(rate),
                    )
                };
                let (outcome, jammed_now) = sim.borrow_mut().next_outcome(jam_after);
                let trial = sim.borrow().trials();
                if jammed_now {
                    log::warn!("finger jammed after {} trials", trial - 1);
                }
                history.record(&outcome);
                publish_trial(&outcomes, outcome, &stop).await;
                if trial.is_multiple_of(eval_every) || trial == max_trials {
                    match measure(&sim, &client, &stop).await {
                        Some(error) => {
                            let jammed = sim.borrow().fingers() == FingerState::Jammed;
                            log::info!("trial {trial}: error {error:.4}{}", if jammed { " (jammed)" } else { "" });
                            curve.push(ErrorPoint { trial, error, jammed });
                            if let Err(e) = errors.publish(Float64 { data: error }) {
                                log::warn!("cannot publish the error: {e:?}");
                            }
                        }
                        None => log::warn!("trial {trial}: could not measure the error"),
                    }
                }
                if max_trials > 0 && trial >= max_trials {
                    break;
                }
                if (new_rate - rate).abs() > f64::EPSILON {
                    rate = new_rate;
                    tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate));
                    log::info!("rate changed to {rate} Hz");
                }
            }
        }
    }
    let plot_dir = store.borrow().string("plot_dir").unwrap_or("").to_owned();
    let jam_at = store.borrow().i64("jam_after_trials").unwrap_or(0);
    if !plot_dir.is_empty() {
        write_curve(&PathBuf::from(&plot_dir), &curve, jam_at)?;
    }
    let trials = sim.borrow().trials();
    let final_error = curve
        .last()
        .map_or("n/a".to_owned(), |p| format!("{:.4}", p.error));
    log::info!("done: {trials} trials, final error {final_error}");
    println!(
        "summary: trials={trials} final_error={final_error} jam_after_trials={jam_at} plot_dir={}",
        if plot_dir.is_empty() { "-" } else { &plot_dir }
    );
    params_task.abort();
    let _ = params_task.await;
    drop(jam_requests);
    drop(jam_server);
    drop(client);
    drop(outcomes);
    drop(errors);
    tokio::time::sleep(Duration::from_millis(100)).await;
    drop(dds_stopped);
    drop(node);
    drop(context);
    Ok(curve)
}

/// Writes `error_curve.csv` and `error_curve.png` into `dir`.
fn write_curve(dir: &std::path::Path, curve: &[ErrorPoint], jam_at: i64) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow!("cannot create {}: {e}", dir.display()))?;
    let csv = dir.join("error_curve.csv");
    let mut text = String::from("trial,error,jammed\n");
    for p in curve {
        text.push_str(&format!("{},{},{}\n", p.trial, p.error, u8::from(p.jammed)));
    }
    std::fs::write(&csv, text).map_err(|e| anyhow!("cannot write {}: {e}", csv.display()))?;
    if curve.is_empty() {
        return Ok(());
    }
    let points: Vec<(f64, f64)> = curve.iter().map(|p| (p.trial as f64, p.error)).collect();
    let png = dir.join("error_curve.png");
    crate::plot::draw_learning_curve(
        &png,
        &crate::plot::LearningCurvePlot {
            title: "Feasibility error measured through the ROS 2 service",
            error: &points,
            store_size: &[],
            fault_at: (jam_at > 0).then_some(jam_at as f64),
            fault_label: "finger jams",
        },
    )
    .map_err(|e| anyhow!("cannot draw {}: {e}", png.display()))?;
    log::info!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}
