//! ROS wiring of the feasibility node.
//!
//! Everything runs on one tokio current-thread runtime inside a `LocalSet`:
//! the ros2-client spinner, the outcome subscriptions, the feasibility
//! service, the parameter services and a 1 Hz diagnostics timer share the
//! state through `Rc<RefCell<_>>` without locks, and no borrow is held across
//! an `await`. Tree rebuilds and map-image renders are the heavy work; they
//! run on tokio's blocking pool (builds at most [`MAX_PARALLEL_BUILDS`] at a
//! time) while the previous tree keeps answering (the paper's §4 interleaved
//! schedule), so a query never waits for either; their threads run at
//! background priority ([`crate::ros::background`]). The loop takes a
//! waiting call before anything else, then outcomes, and learns committed
//! entries a few at a time (`LEARN_PER_TURN`) in between, so a call waits
//! for at most a few observations' forgetting, and the outcome reader is
//! emptied as fast as outcomes arrive: what waits, waits in the node's own
//! bounded, counted queue (`max_unlearned`,
//! [`super::state::MAX_UNLEARNED`]). When that is full the loop takes no
//! more; the keep-all reader then holds what arrives unacknowledged and the
//! publishers wait ([`crate::ros::qos::outcomes`]). Images and /diagnostics
//! go out only while a reader is matched ([`crate::ros::readers`] says why).
//! A liveness watch ([`runtime::participant_stopped`]) checks once a second
//! that the DDS threads still run and turn; the node stops with an error if
//! not, and rides through a stop of the whole process of any length.

use std::{cell::RefCell, collections::VecDeque, rc::Rc, sync::Arc, time::Instant};

use anyhow::anyhow;
use futures::StreamExt;
use ros2_client::{ParameterValue, Publisher, RmwRequestId};
use tokio::sync::{Semaphore, mpsc};

use super::{
    endpoints::{Endpoints, FeasibilityServer},
    image,
    ingest::SequenceWatch,
    params::{self, is_learning},
    persistence::{self, Durability},
    state::{FeasibilityState, RebuildJob, Rejection},
    writer::{Batch, Done, Pending},
};
use crate::core::fleet::Transition;
use crate::persist::Entry;
use crate::ros::{
    args::NodeSetup,
    msgs::{GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome},
    param_server::{ApplyFn, ParamServer},
    param_store::ParamStore,
    readers::ReaderWatch,
    runtime,
    service_util::{RefusalLog, ReplyGate, should_log},
    std_msgs::{DiagnosticArray, DiagnosticStatus, Header, Image, KeyValue, Time},
};

/// Tree builds allowed at once; the machine's other work keeps the rest.
pub const MAX_PARALLEL_BUILDS: usize = 2;

/// Default node name.
pub const NODE_NAME: &str = "feasibility_node";

/// Declared parameters with start-up overrides applied and checked.
pub fn startup_params(setup: &NodeSetup) -> anyhow::Result<ParamStore> {
    let store = ParamStore::with_overrides(params::specs(), &setup.parameters).map_err(|e| anyhow!("{e}"))?;
    params::learner_params(&store, &[]).map_err(|e| anyhow!("start-up parameters: {e}"))?;
    params::fleet_params(&store, &[]).map_err(|e| anyhow!("start-up parameters: {e}"))?;
    Ok(store)
}

struct Shared {
    state: RefCell<FeasibilityState>,
    store: Rc<RefCell<ParamStore>>,
    images: Vec<Publisher<Image>>,
    image_size_m: f64,
    image_pixels: u32,
    image_state: RefCell<Vec<ImageState>>,
    jobs: mpsc::UnboundedSender<RebuildJob>,
    durable: RefCell<Durability>,
    /// Committed entries not learned yet, in commit order ([`Shared::learn_some`]).
    committed: RefCell<VecDeque<(u64, Entry)>>,
    /// Holes in the publishers' numbering: outcomes that never arrived.
    sequences: RefCell<SequenceWatch>,
    /// Outcomes that never arrived, in all ([`SequenceWatch`]).
    missed: std::cell::Cell<u64>,
    /// Refused feasibility requests, by kind, for rate-limited logging.
    refusals: RefusalLog,
    /// The `max_unlearned` parameter: while this many outcomes wait to be
    /// learned the loop takes no more ([`Shared::takes_outcomes`]).
    max_unlearned: u64,
    /// Whether the loop stopped taking outcomes, and how many times it did.
    pushing_back: std::cell::Cell<bool>,
    push_backs: std::cell::Cell<u64>,
}

/// Committed entries learned per turn of the node's loop. A commit can land
/// hundreds of entries at once (as many as arrived during the previous
/// fsync); learned in one go they would hold every call that arrives
/// meanwhile for milliseconds, so they are learned a few at a time, with
/// the loop answering calls in between (about 20 µs of forgetting each).
const LEARN_PER_TURN: usize = 16;

/// Whether a map's image needs publishing, and whether one is being rendered.
#[derive(Debug, Clone, Copy, Default)]
struct ImageState {
    dirty: bool,
    rendering: bool,
}

impl Shared {
    /// Renders, off this thread, and publishes the image of every map whose
    /// tree changed since its last image and whose topic has a reader; at
    /// most one render per map at a time. Called once a second, so a map
    /// that rebuilds several times a second costs one image a second, not
    /// one per rebuild.
    fn publish_images(self: &Rc<Self>, has_reader: &[bool]) {
        let state = self.state.borrow();
        for (i, m) in state.maps().maps().iter().enumerate() {
            let due = {
                let mut images = self.image_state.borrow_mut();
                match images.get_mut(i) {
                    Some(s) if s.dirty && !s.rendering && has_reader.get(i) == Some(&true) => {
                        s.dirty = false;
                        s.rendering = true;
                        true
                    }
                    _ => false,
                }
            };
            if !due {
                continue;
            }
            let (orientation, approach) = (m.orientation().to_owned(), m.approach().to_owned());
            let tree = m.learner().tree().cloned();
            let (size_m, pixels) = (self.image_size_m, self.image_pixels);
            let shared = Rc::clone(self);
            tokio::task::spawn_local(async move {
                let rendered = tokio::task::spawn_blocking(move || {
                    crate::ros::background::enter();
                    image::render_tree(
                        &orientation,
                        &approach,
                        tree.as_ref(),
                        size_m,
                        pixels,
                        Time::now(),
                    )
                })
                .await;
                if let Some(s) = shared.image_state.borrow_mut().get_mut(i) {
                    s.rendering = false;
                }
                match (rendered, shared.images.get(i)) {
                    (Ok(img), Some(publisher)) => {
                        if let Err(e) = publisher.publish(img) {
                            log::warn!("cannot publish selection-map image: {e:?}");
                        }
                    }
                    (Err(e), _) => log::error!("rendering a selection-map image failed: {e}"),
                    _ => {}
                }
            });
        }
    }

    /// The map's tree changed: its image is due.
    fn image_changed(&self, map: usize) {
        if let Some(s) = self.image_state.borrow_mut().get_mut(map) {
            s.dirty = true;
        }
    }

    fn dispatch(&self, jobs: impl IntoIterator<Item = RebuildJob>) {
        for job in jobs {
            // The receiver lives as long as the node; a send error means shutdown.
            let _ = self.jobs.send(job);
        }
    }

    /// Validates a parameter change as a whole and applies it.
    fn apply_params(&self, changes: &[(String, ParameterValue)]) -> Result<(), String> {
        let mut checked = Vec::with_capacity(changes.len());
        {
            let store = self.store.borrow();
            for (name, value) in changes {
                checked.push((name.clone(), store.check(name, value, false)?));
            }
        }
        let learning_changed = checked.iter().any(|(n, _)| is_learning(n));
        let fleet_changed = checked.iter().any(|(n, _)| n == "departure_z");
        let new_params = params::learner_params(&self.store.borrow(), &checked)?;
        let new_fleet = params::fleet_params(&self.store.borrow(), &checked)?;
        {
            let mut store = self.store.borrow_mut();
            for (name, value) in &checked {
                store.store(name, value.clone());
            }
        }
        if learning_changed {
            log::info!(
                "parameters changed ({}); relabelling every map in the background once journaled",
                checked
                    .iter()
                    .map(|(n, v)| format!("{n}={}", crate::ros::param_store::display_value(v)))
                    .collect::<Vec<_>>()
                    .join(", "),
            );
            self.submit(Entry::Params(new_params));
        }
        if fleet_changed {
            log::info!(
                "departure_z changed to {}; the fleet's departure test uses it once journaled",
                new_fleet.z_raise()
            );
            self.submit(Entry::Fleet(new_fleet));
        }
        Ok(())
    }

    /// Queues an entry for commit; it is learned once durable.
    fn submit(&self, entry: Entry) {
        self.durable.borrow_mut().pending.push(entry);
        self.flush();
    }

    /// Sends the waiting entries to the writer when it is idle and the
    /// commit interval has passed, or, without persistence, learns them at once.
    fn flush(&self) {
        self.flush_with(Pending::take_batch);
    }

    /// [`flush`](Self::flush), taking the batch with `take`.
    fn flush_with(&self, take: fn(&mut Pending, Instant) -> Option<Batch>) {
        let in_memory = {
            let mut d = self.durable.borrow_mut();
            match &d.writer {
                Some(_) => {
                    if let Some(batch) = take(&mut d.pending, Instant::now())
                        && let Some(w) = &d.writer
                    {
                        w.commit(batch);
                    }
                    None
                }
                None => Some(d.pending.take_all()),
            }
        };
        if let Some(batch) = in_memory {
            self.apply(batch);
        }
    }

    /// Queues committed entries for learning, and learns the first few.
    fn apply(&self, batch: Batch) {
        self.committed.borrow_mut().extend(batch);
        self.learn_some();
    }

    /// Whether committed entries wait to be learned.
    fn learning_due(&self) -> bool {
        !self.committed.borrow().is_empty()
    }

    /// Outcomes admitted and not learned yet: waiting for their commit, in
    /// it, or committed and waiting to be learned.
    fn unlearned(&self) -> u64 {
        let d = self.durable.borrow();
        d.pending.last_seq().saturating_sub(d.applied)
    }

    /// Whether the loop takes outcomes off the reader now: not while
    /// `max_unlearned` wait to be learned. The reader then holds what
    /// arrives, acknowledging only what was taken, so the publishers' send
    /// windows fill and they wait: push-back instead of a drop. Logs when it
    /// starts and ends.
    fn takes_outcomes(&self) -> bool {
        let takes = self.unlearned() < self.max_unlearned;
        if takes == self.pushing_back.get() {
            self.pushing_back.set(!takes);
            if takes {
                log::info!("taking outcomes again ({} wait to be learned)", self.unlearned());
            } else {
                let n = self.push_backs.get() + 1;
                self.push_backs.set(n);
                if should_log(n) {
                    log::warn!(
                        "{} outcomes wait to be learned (max_unlearned): taking no more until \
                         they drain; publishers are held back, nothing is dropped [push-back #{n}]",
                        self.unlearned()
                    );
                }
            }
        }
        takes
    }

    /// Learns up to [`LEARN_PER_TURN`] committed entries in commit order,
    /// then snapshots when due.
    fn learn_some(&self) {
        for _ in 0..LEARN_PER_TURN {
            let Some((seq, entry)) = self.committed.borrow_mut().pop_front() else {
                break;
            };
            let jobs = self.state.borrow_mut().apply_committed(&entry);
            self.dispatch(jobs);
            self.durable.borrow_mut().applied = seq;
            log_fleet_events(&mut self.state.borrow_mut());
        }
        self.durable
            .borrow_mut()
            .snapshot_due(&self.state.borrow(), false);
    }

    /// Handles a report of the writer thread; a failed commit stops the node.
    fn on_done(&self, done: Done) -> anyhow::Result<()> {
        match done {
            Done::Committed(batch) => {
                self.durable.borrow_mut().pending.landed();
                self.apply(batch);
                self.flush();
                Ok(())
            }
            Done::Failed(e) => Err(anyhow!(
                "cannot commit outcomes, stopping: {e}. Entries 1..={} are durable and intact; the \
                 outcomes of the failed commit were never counted and are learned when re-sent",
                self.durable.borrow().applied
            )),
            Done::SnapshotFailed(e) => {
                log::error!("cannot write a snapshot (the journal still holds everything): {e}");
                Ok(())
            }
        }
    }

    /// When the waiting entries go to the writer, if they wait for the commit interval.
    fn commit_deferred_until(&self) -> Option<Instant> {
        self.durable.borrow().pending.deferred_until()
    }

    /// Commits what is waiting and writes a last snapshot (clean shutdown).
    async fn drain(&self, done: &mut mpsc::UnboundedReceiver<Done>) -> anyhow::Result<()> {
        {
            let d = self.durable.borrow();
            if d.writer.is_some() {
                log::info!(
                    "committing {} waiting entries before stopping (entries up to {} admitted)",
                    d.pending.backlog(),
                    d.pending.last_seq()
                );
            }
        }
        self.flush_with(Pending::take_batch_now);
        while !self.durable.borrow().pending.is_idle() {
            match tokio::time::timeout(std::time::Duration::from_secs(10), done.recv()).await {
                Ok(Some(d)) => {
                    self.on_done(d)?;
                    self.flush_with(Pending::take_batch_now);
                }
                _ => return Err(anyhow!("the state writer stopped before the last commit")),
            }
        }
        while self.learning_due() {
            self.learn_some();
        }
        let mut d = self.durable.borrow_mut();
        d.snapshot_due(&self.state.borrow(), true);
        if let Some(w) = &mut d.writer {
            w.close();
        }
        Ok(())
    }
}

/// Runs the node until SIGINT/SIGTERM. Call inside a `LocalSet`.
pub async fn run(setup: NodeSetup, store: ParamStore) -> anyhow::Result<()> {
    let learner_params = params::learner_params(&store, &[]).map_err(|e| anyhow!(e))?;
    let fleet_params = params::fleet_params(&store, &[]).map_err(|e| anyhow!(e))?;
    let opened = persistence::open(
        &store,
        &setup.fully_qualified_name(),
        learner_params,
        fleet_params,
    )?;
    let mut done = opened.done;
    let context = runtime::create_context(&setup)?;
    let mut node = runtime::create_node(&context, &setup)?;
    runtime::attach_rosout(&node);

    let mut state = opened.state;
    // What the replay raised or cleared was logged when it happened; what is
    // in force now is said once.
    state.take_fleet_events();
    for d in state.fleet().departures(state.maps()) {
        log::warn!("departed from the fleet (restored): {d}");
    }
    let Endpoints {
        subscriptions,
        server,
        diagnostics,
        images,
    } = Endpoints::create(&mut node, &setup, &store, state.maps())?;

    let param_server = ParamServer::new(&mut node)?;
    runtime::spawn_spinner(&mut node)?;

    let (jobs_tx, jobs_rx) = mpsc::unbounded_channel();
    let max_unlearned = store
        .i64("max_unlearned")
        .and_then(|v| u64::try_from(v).ok())
        .unwrap_or(super::state::MAX_UNLEARNED)
        .max(1);
    let shared = Rc::new(Shared {
        state: RefCell::new(state),
        image_size_m: store.f64("map_image_size_m").unwrap_or(0.08),
        image_pixels: u32::try_from(store.i64("map_image_pixels").unwrap_or(160)).unwrap_or(160),
        store: Rc::new(RefCell::new(store)),
        image_state: RefCell::new(vec![
            ImageState {
                dirty: true,
                rendering: false
            };
            images.len()
        ]),
        images,
        jobs: jobs_tx,
        durable: RefCell::new(opened.durability),
        committed: RefCell::new(VecDeque::new()),
        sequences: RefCell::new(SequenceWatch::default()),
        missed: std::cell::Cell::new(0),
        refusals: RefusalLog::default(),
        max_unlearned,
        pushing_back: std::cell::Cell::new(false),
        push_backs: std::cell::Cell::new(0),
    });
    shared.flush();
    let mut status = Status {
        readers: ReaderWatch::new(&node),
        image_readers: vec![false; shared.images.len()],
        diagnostics,
        diagnostics_reader: false,
        fqn: setup.fully_qualified_name(),
        state_dir: opened.dir,
    };

    let gate = ReplyGate::new(&context);
    let apply: ApplyFn = {
        let shared = Rc::clone(&shared);
        Rc::new(move |changes| shared.apply_params(changes))
    };
    let tasks = [
        tokio::task::spawn_local(param_server.run(Rc::clone(&shared.store), apply, gate.clone())),
        tokio::task::spawn_local(rebuilder(Rc::clone(&shared), jobs_rx)),
    ];

    log::info!(
        "{} ready on domain {}: service {}, {} maps",
        setup.fully_qualified_name(),
        setup.domain_id,
        setup
            .resolve(shared.store.borrow().string("feasibility_service").unwrap_or(""))
            .unwrap_or_default(),
        shared.images.len()
    );

    let mut outcomes =
        futures::stream::select_all(subscriptions.iter().map(|s| s.async_stream().boxed_local()));
    let mut requests = server.receive_request_stream();
    let mut tick = tokio::time::interval(std::time::Duration::from_secs(1));
    let shutdown = runtime::shutdown_signal();
    tokio::pin!(shutdown);
    // Holds a handle of the participant: dropped before the context below.
    let mut dds_stopped = Box::pin(runtime::participant_stopped(&context));
    let mut failure = None;
    // Outcomes taken since committed entries were last learned.
    let mut taken = 0;
    loop {
        let commit_at = shared.commit_deferred_until();
        tokio::select! {
            // Answers first: a call waits for no outcome that arrived with it.
            biased;
            () = &mut shutdown => break,
            e = &mut dds_stopped => {
                log::error!("{e:#}");
                failure = Some(e);
                break;
            }
            Some(r) = requests.next() => match r {
                Ok((id, req)) => answer(&shared, &server, &gate, id, &req).await,
                Err(e) => {
                    shared.state.borrow_mut().counters.queries_bad += 1;
                    if let Some(n) = shared.refusals.note("malformed") {
                        log::warn!("malformed feasibility request (#{n} of its kind): {e:?}");
                    }
                }
            },
            Some(d) = done.recv() => shared.on_done(d)?,
            () = tokio::time::sleep_until(commit_at.unwrap_or_else(Instant::now).into()),
                if commit_at.is_some() => shared.flush(),
            _ = tick.tick() => status.tick(&node, &shared),
            // Outcomes before learning, so the publishers wait as little as
            // possible; learning keeps up at twice their pace. None while
            // `max_unlearned` wait: the reader holds them (push-back).
            Some(r) = outcomes.next(), if shared.takes_outcomes() => {
                match r {
                    Ok((outcome, info)) => on_outcome(&shared, &outcome, &info),
                    Err(e) => on_malformed_outcome(&shared, &e),
                }
                taken += 1;
                if taken >= LEARN_PER_TURN / 2 {
                    taken = 0;
                    shared.learn_some();
                }
            }
            () = std::future::ready(()), if shared.learning_due() => {
                taken = 0;
                shared.learn_some();
            }
        }
    }
    drop(dds_stopped);
    log::info!("shutting down");
    shared.drain(&mut done).await?;
    if let Some(e) = failure {
        return Err(e);
    }
    // Endpoints first, then the node, then the participant, so that DDS can
    // announce each removal while its event loop still runs.
    for t in tasks {
        t.abort();
        let _ = t.await;
    }
    drop(outcomes);
    drop(requests);
    drop(subscriptions);
    drop(status);
    drop(server);
    drop(shared);
    // Dropping the node stops its spinner.
    tokio::time::sleep(std::time::Duration::from_millis(100)).await;
    drop(node);
    drop(context);
    Ok(())
}

/// Answers one feasibility call: inline to a known client, otherwise once
/// its reply reader is matched ([`ReplyGate`]), without holding the loop.
async fn answer(
    shared: &Rc<Shared>,
    server: &Rc<FeasibilityServer>,
    gate: &ReplyGate,
    id: RmwRequestId,
    req: &GraspFeasibilityRequest,
) {
    let received = Instant::now();
    let response = shared.state.borrow_mut().query(req);
    if response.status != GraspFeasibilityResponse::STATUS_OK
        && let Some(n) = shared.refusals.note(refusal_kind(response.status))
    {
        log::warn!(
            "feasibility request refused (#{n} {}): {}",
            refusal_kind(response.status),
            response.message
        );
    }
    if gate.is_ready(id) {
        // Known client: answer inline, without a task hop.
        if let Err(e) = server.async_send_response(id, response).await {
            log::warn!("cannot send a feasibility response: {e:?}");
        }
        return;
    }
    let server = Rc::clone(server);
    let gate = gate.clone();
    tokio::task::spawn_local(async move {
        let waited = gate.wait(id).await;
        if let Err(e) = server.async_send_response(id, response).await {
            log::warn!("cannot send a feasibility response: {e:?}");
        }
        log::debug!(
            "feasibility request {} answered in {:?} (waited {waited:?} for the reply reader)",
            id.sequence_number,
            received.elapsed()
        );
    });
}

/// A refused answer's kind, for its log counter.
fn refusal_kind(status: u8) -> &'static str {
    match status {
        GraspFeasibilityResponse::STATUS_BAD_EXTENTS => "bad_extents",
        GraspFeasibilityResponse::STATUS_UNKNOWN_ORIENTATION => "unknown_orientation",
        GraspFeasibilityResponse::STATUS_UNKNOWN_APPROACH => "unknown_approach",
        GraspFeasibilityResponse::STATUS_UNAVAILABLE => "unavailable",
        GraspFeasibilityResponse::STATUS_UNKNOWN_MODE => "unknown_mode",
        GraspFeasibilityResponse::STATUS_BAD_SOURCE => "bad_source",
        GraspFeasibilityResponse::STATUS_UNKNOWN_SOURCE => "unknown_source",
        _ => "other",
    }
}

/// The once-a-second work: which images and /diagnostics have readers
/// now, the images of changed maps, and the diagnostics report.
struct Status {
    readers: ReaderWatch,
    image_readers: Vec<bool>,
    diagnostics: Publisher<DiagnosticArray>,
    diagnostics_reader: bool,
    fqn: String,
    state_dir: Option<std::path::PathBuf>,
}

impl Status {
    fn tick(&mut self, node: &ros2_client::Node, shared: &Rc<Shared>) {
        let changes = self.readers.changes();
        for (p, has) in shared.images.iter().zip(self.image_readers.iter_mut()) {
            changes.update(node, p, has);
        }
        changes.update(node, &self.diagnostics, &mut self.diagnostics_reader);
        shared.publish_images(&self.image_readers);
        if !self.diagnostics_reader {
            return;
        }
        let mut report = diagnostics_report(&shared.state.borrow(), &self.fqn);
        durability_report(&shared.durable.borrow(), self.state_dir.as_deref(), &mut report);
        if let Some(s) = report.status.first_mut() {
            let missed = shared.missed.get();
            s.values.push(kv("outcomes_missed", missed));
            s.values.push(kv("outcome_push_backs", shared.push_backs.get()));
            if missed > 0 {
                s.level = DiagnosticStatus::WARN;
            }
        }
        if let Err(e) = self.diagnostics.publish(report) {
            log::warn!("cannot publish /diagnostics: {e:?}");
        }
    }
}

/// Counts a message on an outcome topic that did not deserialize, and logs
/// the first ten and every thousandth.
fn on_malformed_outcome(shared: &Shared, e: &impl std::fmt::Debug) {
    let n = {
        let mut st = shared.state.borrow_mut();
        let n = st.counters.rejected.entry("malformed").or_default();
        *n += 1;
        *n
    };
    if should_log(n) {
        log::warn!("rejected a malformed grasp outcome (#{n}): {e:?}");
    }
}

/// Checks an outcome and queues it for its commit, unless
/// `max_unlearned` outcomes wait already; notes holes in its publisher's
/// numbering first.
fn on_outcome(shared: &Rc<Shared>, outcome: &GraspOutcome, info: &ros2_client::MessageInfo) {
    let missed = shared
        .sequences
        .borrow_mut()
        .note(info.publisher_gid(), info.sequence_number());
    if missed > 0 {
        let total = shared.missed.get() + missed;
        shared.missed.set(total);
        log::warn!(
            "{missed} outcomes from publisher {:?} never arrived before its sample {} (source \
             '{}'; {total} in all): learned only if re-sent",
            info.publisher_gid(),
            info.sequence_number(),
            super::state::echo_name(&outcome.source),
        );
    }
    // Not reached while the loop stops taking at the limit; a guard.
    let result = if shared.unlearned() >= shared.max_unlearned {
        let reason = Rejection::Overloaded;
        shared.state.borrow_mut().refuse(&reason);
        Err(reason)
    } else {
        shared.state.borrow_mut().admit(outcome)
    };
    match result {
        Ok(record) => shared.submit(Entry::Outcome(record)),
        Err(reason) => {
            let n = shared
                .state
                .borrow()
                .counters
                .rejected
                .get(reason.kind())
                .copied()
                .unwrap_or(0);
            if should_log(n) {
                log::warn!(
                    "rejected grasp outcome (source '{}', trial {}): {reason} [{} #{n}]",
                    super::state::echo_name(&outcome.source),
                    outcome.trial_id,
                    reason.kind()
                );
            }
        }
    }
}

/// Logs each departure the last learned outcome raised (WARN) or cleared
/// (INFO), once: the events are taken from the state.
fn log_fleet_events(state: &mut FeasibilityState) {
    for e in state.take_fleet_events() {
        match e.transition {
            Transition::Raised => log::warn!("departed from the fleet: {}", e.text),
            _ => log::info!("{}", e.text),
        }
    }
}

/// Runs rebuild jobs on the blocking pool and installs their trees.
async fn rebuilder(shared: Rc<Shared>, mut jobs: mpsc::UnboundedReceiver<RebuildJob>) {
    let permits = Arc::new(Semaphore::new(MAX_PARALLEL_BUILDS));
    while let Some(job) = jobs.recv().await {
        let Ok(permit) = Arc::clone(&permits).acquire_owned().await else {
            break;
        };
        let shared = Rc::clone(&shared);
        tokio::task::spawn_local(async move {
            let built = tokio::task::spawn_blocking(move || {
                crate::ros::background::enter();
                let start = Instant::now();
                let (map, tree) = job.build();
                (map, tree, start.elapsed().as_secs_f64())
            })
            .await;
            drop(permit);
            match built {
                Ok((map, tree, seconds)) => {
                    let next = shared.state.borrow_mut().install(map, tree, seconds);
                    shared.image_changed(map);
                    shared.dispatch(next);
                }
                Err(e) => log::error!("a tree build failed: {e}"),
            }
        });
    }
}

/// Adds the commit figures to the node's status: the last journaled entry
/// learned, the entries still waiting for their commit, and the state file.
fn durability_report(d: &Durability, dir: Option<&std::path::Path>, report: &mut DiagnosticArray) {
    if let Some(status) = report.status.first_mut() {
        status.values.push(kv("journal_seq", d.applied));
        status
            .values
            .push(kv("unlearned", d.pending.last_seq().saturating_sub(d.applied)));
        status.values.push(kv("commit_backlog", d.pending.backlog()));
        status.values.push(kv(
            "state_dir",
            dir.map_or("(persist is false)".to_owned(), |p| p.display().to_string()),
        ));
    }
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: value.to_string(),
    }
}

/// The /diagnostics message: one status for the node, one per map, and
/// the fleet's (WARN while a source departs from the fleet).
pub fn diagnostics_report(state: &FeasibilityState, fqn: &str) -> DiagnosticArray {
    let c = &state.counters;
    let mut values = vec![
        kv("outcomes_accepted", c.accepted),
        kv("outcomes_rejected", c.rejected_total()),
        kv("queries_served", c.queries_ok),
        kv("queries_refused", c.queries_bad),
    ];
    values.extend(c.rejected.iter().map(|(k, v)| kv(&format!("rejected_{k}"), v)));
    let maps = state.map_report();
    let mut status = vec![DiagnosticStatus {
        level: if c.rejected_total() > 0 {
            DiagnosticStatus::WARN
        } else {
            DiagnosticStatus::OK
        },
        name: format!("{}: learner", fqn.trim_start_matches('/')),
        message: format!(
            "{} outcomes learned, {} rejected, {} queries served",
            c.accepted,
            c.rejected_total(),
            c.queries_ok
        ),
        hardware_id: fqn.to_owned(),
        values,
    }];
    for m in maps {
        status.push(DiagnosticStatus {
            level: DiagnosticStatus::OK,
            name: format!(
                "{}: map {}/{}",
                fqn.trim_start_matches('/'),
                m.orientation,
                m.approach
            ),
            message: format!("{} exemplars stored", m.stored),
            hardware_id: fqn.to_owned(),
            values: vec![
                kv("store_size", m.stored),
                kv("observations", m.observations),
                kv("rebuilds", m.rebuilds),
                kv(
                    "last_rebuild_age_s",
                    m.since_rebuild_s
                        .map_or("never".to_owned(), |s| format!("{s:.3}")),
                ),
                kv("last_build_duration_s", format!("{:.6}", m.last_build_s)),
                kv("rebuilding", m.building),
            ],
        });
    }
    status.push(state.fleet().status(state.maps(), fqn));
    DiagnosticArray {
        header: Header {
            stamp: Time::now(),
            frame_id: String::new(),
        },
        status,
    }
}
