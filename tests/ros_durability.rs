//! Fault tests of the feasibility node's durable state, against the real
//! binary: kill -9 at random moments while outcomes stream in at 2,000/s
//! (restored state = replay of the journal, bit for bit; nothing
//! acknowledged lost; nothing sent lost once the publisher re-sends);
//! clients that keep calling through restarts; a full disk, a read-only
//! state directory, truncated and damaged files.
//!
//! Each test runs in private network and mount namespaces (it re-runs itself
//! under `unshare -n -m`, needs root), so DDS stays on loopback and the
//! small tmpfs mounts never reach the host. Without root each says it skips
//! and passes; under `scripts/test.sh` none is skipped. The streaming tests
//! build the optimised node themselves (`cargo build --release`).

use std::cell::Cell;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::rc::Rc;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use darling_grasp::core::LearnerParams;
use darling_grasp::gripper::selection_map_specs;
use darling_grasp::persist::{Entry, StateDb};
use darling_grasp::ros::feasibility::restore::{fresh, replay_journal, restore};
use darling_grasp::ros::feasibility::state::FeasibilityState;
use darling_grasp::ros::msgs::{GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome};
use darling_grasp::ros::qos;
use darling_grasp::ros::resend::{ResendHistory, publish_patiently, watch_new_readers};
use futures::StreamExt;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ros2_client::{Client, Context, Name, Node, Publisher, ServiceMapping};

mod common;

const LEARNER: &str = env!("CARGO_BIN_EXE_feasibility_node");

/// The optimised node for the streaming tests: the debug build learns only a
/// few hundred outcomes a second, far below the 2,000/s these tests stream.
/// `DARLING_RELEASE_NODE` names one; otherwise it is built here, once per
/// process, with the Cargo that runs the tests (a no-op when up to date).
fn release_learner() -> String {
    static BUILT: OnceLock<String> = OnceLock::new();
    BUILT
        .get_or_init(|| std::env::var("DARLING_RELEASE_NODE").unwrap_or_else(|_| build_release_learner()))
        .clone()
}

fn build_release_learner() -> String {
    let out = Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "build",
            "--release",
            "--offline",
            "--bin",
            "feasibility_node",
            "--message-format=json",
        ])
        .stderr(Stdio::inherit())
        .output()
        .expect("cannot run cargo to build the optimised feasibility_node");
    assert!(
        out.status.success(),
        "`cargo build --release --bin feasibility_node` failed ({})",
        out.status
    );
    // The artifact line of the binary names its path.
    let json = String::from_utf8_lossy(&out.stdout);
    let path = json
        .lines()
        .filter(|l| l.contains(r#""name":"feasibility_node""#))
        .find_map(|l| l.split(r#""executable":""#).nth(1)?.split('"').next())
        .unwrap_or_else(|| panic!("cargo reported no feasibility_node executable:\n{json}"))
        .to_owned();
    assert!(Path::new(&path).is_file(), "{path} is missing after the build");
    path
}
const DARLING: &str = env!("CARGO_BIN_EXE_darling");
const ISOLATED: &str = "DARLING_DURABILITY_ISOLATED";
/// Outcomes per second from the test publisher.
const RATE: u64 = 2000;

/// Re-runs `test` under `unshare -n -m` (loopback only, private mounts)
/// unless already there; returns whether to run the body here (false also
/// when it skips, without root).
fn isolated(test: &str) -> bool {
    if std::env::var_os(ISOLATED).is_some() {
        return true;
    }
    if !common::netns::can_unshare(test, &["-n", "-m"]) {
        return false;
    }
    let exe = std::env::current_exe().expect("test executable");
    let out = Command::new("unshare")
        .args([
            "-n",
            "-m",
            "sh",
            "-c",
            "ip link set lo up && ip link set lo multicast on && exec \"$0\" \"$@\"",
        ])
        .arg(&exe)
        // --include-ignored: an ignored test run with --ignored must run in
        // the child too, not pass there unrun.
        .args([
            "--exact",
            test,
            "--include-ignored",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env(ISOLATED, "1")
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run `unshare -n -m` ({e}): these tests need util-linux, iproute2 and root")
        });
    // What the test reported (its figures), shown with --nocapture.
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    // A child that matched no test would pass without testing anything.
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("running 1 test"),
        "{test} did not run inside its namespaces:\n{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        out.status.success(),
        "{test} failed inside its namespaces ({})\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    false
}

fn sh(cmd: &str) {
    let st = Command::new("sh").args(["-c", cmd]).status().expect("sh");
    assert!(st.success(), "`{cmd}` failed: {st}");
}

/// The feasibility node with its log in a file (readable while it runs).
struct Learner {
    child: Child,
    log: PathBuf,
}

impl Learner {
    fn start(domain: u16, state: &Path, log: PathBuf, extra: &[&str]) -> Learner {
        Self::start_bin(LEARNER, domain, state, log, extra)
    }

    fn start_fast(domain: u16, state: &Path, log: PathBuf) -> Learner {
        Self::start_bin(&release_learner(), domain, state, log, &[])
    }

    fn start_bin(bin: &str, domain: u16, state: &Path, log: PathBuf, extra: &[&str]) -> Learner {
        let dir = format!("state_dir:={}", state.display());
        let mut args = vec![
            "--ros-args",
            "-p",
            &dir,
            "-p",
            "rebuild_every:=50",
            "-p",
            "snapshot_every:=3000",
        ];
        args.extend_from_slice(extra);
        let child = Command::new(bin)
            .args(&args)
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .stdout(Stdio::null())
            .stderr(File::create(&log).expect("log file"))
            .spawn()
            .expect("start feasibility_node");
        Learner { child, log }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    fn kill9(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Waits up to `timeout` for the node to exit by itself.
    fn exit_code(&mut self, timeout: Duration) -> Option<i32> {
        let start = Instant::now();
        loop {
            if let Ok(Some(st)) = self.child.try_wait() {
                return Some(st.code().unwrap_or(-1));
            }
            if start.elapsed() >= timeout {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn interrupt(&mut self) -> Option<i32> {
        let _ = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status();
        self.exit_code(Duration::from_secs(20))
    }
}

impl Drop for Learner {
    fn drop(&mut self) {
        self.kill9();
    }
}

fn outcome(rng: &mut ChaCha8Rng, source: &str, id: u64) -> GraspOutcome {
    let specs = selection_map_specs();
    let spec = &specs[rng.random_range(0..specs.len())];
    let mut e = [
        rng.random_range(0.005..0.08),
        rng.random_range(0.005..0.08),
        rng.random_range(0.005..0.08),
    ];
    e.sort_by(f64::total_cmp);
    GraspOutcome {
        source: source.into(),
        trial_id: id,
        orientation: spec.orientation.clone(),
        approach: spec.approach.clone(),
        object_extents: e.to_vec(),
        success: e[0] < 0.038 && rng.random_bool(0.9),
        ..GraspOutcome::default()
    }
}

/// What the test side observes of the node, shared between its tasks.
#[derive(Default)]
struct Seen {
    /// Outcomes sent (distinct trial ids 1..=sent).
    sent: Cell<u64>,
    /// Highest `outcomes_accepted` the node reported on /diagnostics: acknowledged.
    acked: Cell<u64>,
    /// When the last /diagnostics arrived.
    diag_at: Cell<Option<Instant>>,
    /// When a feasibility call last got an answer.
    answer_at: Cell<Option<Instant>>,
    /// Calls answered / made.
    calls: Cell<(u64, u64)>,
    /// Latest `outcomes_rejected` the node reported on /diagnostics.
    rejected: Cell<u64>,
    /// Stop publishing new outcomes.
    pause: Cell<bool>,
    stop: Cell<bool>,
}

struct TestNode {
    node: Node,
    _context: Context,
}

impl TestNode {
    fn new(domain: u16) -> TestNode {
        let (node, context) = common::spinning_node(domain, "durability_test");
        TestNode {
            node,
            _context: context,
        }
    }

    fn publisher(&mut self) -> Publisher<GraspOutcome> {
        self.publisher_with(qos::outcome_publisher())
    }

    /// An outcome publisher with `profile`, once the learner's reader matched
    /// it; the node is kept alive with it.
    async fn matched_publisher(
        mut self,
        profile: ros2_client::QosProfile,
    ) -> (Publisher<GraspOutcome>, TestNode) {
        let publisher = self.publisher_with(profile);
        tokio::time::timeout(
            Duration::from_secs(30),
            publisher.wait_for_subscription(&self.node),
        )
        .await
        .expect("the node's outcome reader");
        (publisher, self)
    }

    fn publisher_with(&mut self, profile: ros2_client::QosProfile) -> Publisher<GraspOutcome> {
        let t = self
            .node
            .create_topic(
                &Name::parse("/grasp_outcomes").expect("topic"),
                GraspOutcome::type_name(),
                &qos::outcomes(),
            )
            .expect("topic");
        self.node.create_publisher(&t, Some(profile)).expect("publisher")
    }

    fn client(&mut self) -> Client<GraspFeasibilityRequest, GraspFeasibilityResponse> {
        self.node
            .create_client(
                ServiceMapping::Enhanced,
                &Name::parse("/grasp_feasibility").expect("service"),
                &GraspFeasibilityResponse::service_type_name(),
                qos::services(),
                qos::services(),
            )
            .expect("client")
    }

    /// Follows /diagnostics: the acknowledged count and when the node last spoke.
    fn follow_diagnostics(&mut self, seen: Rc<Seen>) {
        let sub = common::diagnostics_subscription(&mut self.node);
        tokio::task::spawn_local(async move {
            let mut stream = Box::pin(sub.async_stream());
            while let Some(r) = stream.next().await {
                let Ok((msg, _)) = r else { continue };
                let value = |key: &str| {
                    msg.status
                        .first()
                        .and_then(|s| s.values.iter().find(|kv| kv.key == key))
                        .and_then(|kv| kv.value.parse::<u64>().ok())
                };
                if let Some(r) = value("outcomes_rejected") {
                    seen.rejected.set(r);
                }
                if let Some(a) = value("outcomes_accepted") {
                    seen.acked.set(seen.acked.get().max(a));
                    seen.diag_at.set(Some(Instant::now()));
                }
            }
        });
    }
}

/// A test participant that follows /diagnostics and streams outcomes
/// ([`spawn_publisher`]); start it inside [`run_local`], keep it alive
/// while the test runs.
struct Streaming {
    seen: Rc<Seen>,
    _node: Rc<Node>,
    _context: Context,
}

impl Streaming {
    fn start(domain: u16, source: &'static str, seed: u64) -> Streaming {
        let seen = Rc::new(Seen::default());
        let mut t = TestNode::new(domain);
        let publisher = t.publisher();
        t.follow_diagnostics(Rc::clone(&seen));
        let node = Rc::new(t.node);
        spawn_publisher(publisher, Rc::clone(&node), Rc::clone(&seen), source, seed);
        Streaming {
            seen,
            _node: node,
            _context: t._context,
        }
    }
}

/// Publishes `RATE` outcomes a second from source `source` with trial ids
/// 1, 2, ..., keeping the last 50,000 (25 s), which it re-sends whenever a
/// new subscriber matches, as the simulated gripper does. The history must
/// cover the outcomes sent into a killed node that it never committed: the
/// dead reader stays matched until its participant's lease (10 s) ends, and
/// the restart comes after that or within it.
fn spawn_publisher(
    publisher: Publisher<GraspOutcome>,
    node: Rc<Node>,
    seen: Rc<Seen>,
    source: &'static str,
    seed: u64,
) {
    tokio::task::spawn_local(async move {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut history = ResendHistory::new(50_000);
        let new_reader = watch_new_readers(&node).expect("spinner");
        let mut tick = tokio::time::interval(Duration::from_millis(5));
        let per_tick = RATE / 200;
        while !seen.stop.get() {
            tick.tick().await;
            let count = publisher.get_subscription_count(&node);
            if new_reader.replace(false) {
                for o in history.all() {
                    let _ = publish_patiently(&publisher, o).await;
                }
            }
            if seen.pause.get() || count == 0 {
                continue;
            }
            for _ in 0..per_tick {
                let id = seen.sent.get() + 1;
                let o = outcome(&mut rng, source, id);
                history.record(&o);
                seen.sent.set(id);
                if let Err(e) = publish_patiently(&publisher, o).await {
                    eprintln!("publish {id}: {e}");
                }
            }
        }
    });
}

/// Calls the service every 50 ms with a 1 s timeout, forever, never recreating the client.
fn spawn_caller(client: Client<GraspFeasibilityRequest, GraspFeasibilityResponse>, seen: Rc<Seen>) {
    tokio::task::spawn_local(async move {
        let req = GraspFeasibilityRequest {
            object_extents: vec![0.02, 0.05, 0.07],
            ..Default::default()
        };
        while !seen.stop.get() {
            let (ok, all) = seen.calls.get();
            let answered = matches!(
                tokio::time::timeout(Duration::from_secs(1), client.async_call_service(req.clone())).await,
                Ok(Ok(r)) if r.status == GraspFeasibilityResponse::STATUS_OK
            );
            if answered {
                seen.answer_at.set(Some(Instant::now()));
            }
            seen.calls.set((ok + u64::from(answered), all + 1));
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });
}

/// Pauses the publisher and waits until the node acknowledged everything it sent.
async fn every_sent_outcome_learned(seen: &Seen, timeout: Duration, log: impl Fn() -> String) {
    seen.pause.set(true);
    until(
        "every sent outcome acknowledged",
        timeout,
        || {
            format!(
                "{} acknowledged of {} sent\n{}",
                seen.acked.get(),
                seen.sent.get(),
                log()
            )
        },
        || seen.acked.get() == seen.sent.get(),
    )
    .await;
}

/// Waits for the publisher tasks to finish (their publishers stay alive until
/// the check is done) and until the node acknowledged every outcome counted in
/// `seen.sent`, stops it (exit 0) and checks that its restore equals a replay,
/// that each sent outcome was journaled once and that it logged no loss;
/// returns the outcomes journaled and the node's log.
async fn stop_with_nothing_lost(
    publishers: Vec<tokio::task::JoinHandle<Publisher<GraspOutcome>>>,
    learner: &mut Learner,
    seen: &Seen,
    state: &Path,
) -> (u64, String) {
    let mut alive = Vec::new();
    for p in publishers {
        alive.push(p.await.expect("publisher task"));
    }
    every_sent_outcome_learned(seen, Duration::from_secs(120), || learner.log()).await;
    assert_eq!(learner.interrupt(), Some(0), "{}", learner.log());
    let (_, outcomes, _) = check_restores_exactly(state);
    assert_eq!(outcomes, seen.sent.get(), "sent = journaled");
    let log = learner.log();
    assert!(
        !log.contains("never arrived") && !log.contains("overloaded"),
        "{log}"
    );
    drop(alive);
    (outcomes, log)
}

async fn until(what: &str, timeout: Duration, log: impl Fn() -> String, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(
            start.elapsed() < timeout,
            "timed out waiting for {what}\n--- node log\n{}",
            log()
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn run_local<F: std::future::Future<Output = ()>>(f: F) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    tokio::task::LocalSet::new().block_on(&rt, f);
}

/// The comparable content of a state: snapshot bytes (every store slot, bit
/// for bit, and the trial-id windows) and each tree as printed exactly.
fn fingerprint(state: &FeasibilityState, seq: u64) -> (Vec<u8>, Vec<String>) {
    let trees = state
        .maps()
        .maps()
        .iter()
        .map(|m| format!("{:?}", m.learner().tree()))
        .collect();
    (state.snapshot(seq).encode(), trees)
}

/// Opens the state of a stopped node and checks restore == full replay.
/// Returns the restored state and the number of outcomes it holds.
fn check_restores_exactly(dir: &Path) -> (FeasibilityState, u64, u64) {
    let db = StateDb::open(dir, &fresh().unwrap().maps_fingerprint()).expect("open the state");
    let restored = restore(&db).expect("restore");
    assert!(restored.skipped.is_empty(), "{:?}", restored.skipped);
    let (reference, n) = replay_journal(&db).expect("replay");
    assert_eq!(restored.seq, n);
    assert!(
        fingerprint(&restored.state, n) == fingerprint(&reference, n),
        "the restored state differs from the replay of {n} entries"
    );
    let accepted = restored.state.counters.accepted;
    (restored.state, accepted, n)
}

#[test]
fn kill_9_under_load_restores_exactly_and_loses_nothing() {
    if !isolated("kill_9_under_load_restores_exactly_and_loses_nothing") {
        return;
    }
    let kills = 20;
    let seed: u64 = std::env::var("DARLING_FAULT_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now().elapsed().map_or(1, |_| 1) + std::process::id() as u64
        });
    eprintln!("fault test seed {seed} (set DARLING_FAULT_SEED to repeat)");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state");
    run_local(async {
        let seen = Rc::new(Seen::default());
        let mut t = TestNode::new(95);
        let publisher = t.publisher();
        let client = t.client();
        // A second client that stays idle through every restart, for the
        // final check of the answers.
        let probe = t.client();
        t.follow_diagnostics(Rc::clone(&seen));
        let node = Rc::new(t.node);
        spawn_publisher(publisher, Rc::clone(&node), Rc::clone(&seen), "robot_a", seed);
        spawn_caller(client, Rc::clone(&seen));
        let mut prev_outcomes = 0;
        for round in 0..=kills {
            let log = tmp.path().join(format!("node{round}.log"));
            let mut learner = Learner::start_fast(95, &state, log);
            let started = Instant::now();
            let log = || learner_log(&tmp.path().join(format!("node{round}.log")));
            until(
                "the restarted node's /diagnostics",
                Duration::from_secs(30),
                log,
                || seen.diag_at.get().is_some_and(|t| t > started),
            )
            .await;
            until(
                "an answer to the client that kept calling through the restart",
                Duration::from_secs(15),
                log,
                || seen.answer_at.get().is_some_and(|t| t > started),
            )
            .await;
            if round == kills {
                // Stop sending; the restarted node has caught up from the re-sent history.
                every_sent_outcome_learned(&seen, Duration::from_secs(60), log).await;
                assert_eq!(learner.interrupt(), Some(0), "{}", learner.log());
                break;
            }
            tokio::time::sleep(Duration::from_millis(rng.random_range(300..1500))).await;
            let acked = seen.acked.get();
            learner.kill9();
            let (_, outcomes, _) = check_restores_exactly(&state);
            assert!(
                outcomes >= acked,
                "round {round}: {acked} outcomes were acknowledged but only {outcomes} are in the journal"
            );
            // Never fewer than before: a restart loses nothing committed.
            assert!(
                outcomes >= prev_outcomes,
                "round {round}: {outcomes} < {prev_outcomes}"
            );
            prev_outcomes = outcomes;
            eprintln!(
                "round {round}: killed with {acked} acknowledged, {outcomes} committed, {} sent",
                seen.sent.get()
            );
        }
        let (restored, outcomes, _) = check_restores_exactly(&state);
        assert_eq!(
            outcomes,
            seen.sent.get(),
            "sent outcomes must all be committed, once"
        );
        let (ok, all) = seen.calls.get();
        eprintln!(
            "{outcomes} outcomes sent and committed across {kills} kills; {ok} of {all} calls answered"
        );

        // The trees served after a restart are those built over the restored stores.
        let mut learner = Learner::start_fast(95, &state, tmp.path().join("final.log"));
        let started = Instant::now();
        until(
            "the final node",
            Duration::from_secs(30),
            || learner.log(),
            || seen.answer_at.get().is_some_and(|t| t > started),
        )
        .await;
        tokio::time::timeout(Duration::from_secs(20), probe.wait_for_service(&node))
            .await
            .expect("service");
        let mut expected = restored;
        let mut qrng = ChaCha8Rng::seed_from_u64(seed + 1);
        for _ in 0..40 {
            let o = outcome(&mut qrng, "q", 0);
            let req = GraspFeasibilityRequest {
                object_extents: o.object_extents.clone(),
                ..Default::default()
            };
            let got = loop {
                if let Ok(Ok(r)) =
                    tokio::time::timeout(Duration::from_secs(2), probe.async_call_service(req.clone())).await
                {
                    break r;
                }
            };
            let want = expected.query(&req);
            let key = |r: &GraspFeasibilityResponse| {
                r.candidates
                    .iter()
                    .map(|c| {
                        (
                            c.orientation.clone(),
                            c.approach.clone(),
                            c.feasible,
                            c.p_lower.to_bits(),
                            c.p_upper.to_bits(),
                            c.support,
                        )
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(key(&got), key(&want), "query {:?}", req.object_extents);
        }
        seen.stop.set(true);
        assert_eq!(learner.interrupt(), Some(0), "{}", learner.log());
    });
}

/// A clean stop commits the entries still waiting for the commit interval:
/// with `commit_interval` at its maximum (1 s) and outcomes streaming in,
/// SIGINT finds entries waiting, and the journal must end with every entry
/// the node had admitted.
#[test]
fn a_clean_stop_commits_what_waits_for_the_commit_interval() {
    if !isolated("a_clean_stop_commits_what_waits_for_the_commit_interval") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state");
    run_local(async {
        let stream = Streaming::start(98, "robot_c", 7);
        let seen = Rc::clone(&stream.seen);
        let log = tmp.path().join("interval.log");
        let args = ["-p", "commit_interval:=1.0"];
        let mut learner = Learner::start_bin(&release_learner(), 98, &state, log, &args);
        until(
            "an acknowledged outcome",
            Duration::from_secs(30),
            || learner.log(),
            || seen.acked.get() > 0,
        )
        .await;
        tokio::time::sleep(Duration::from_millis(1500)).await;
        let code = learner.interrupt();
        seen.stop.set(true);
        let log = learner.log();
        assert_eq!(code, Some(0), "{log}");
        let line = log
            .lines()
            .find(|l| l.contains("waiting entries before stopping"))
            .unwrap_or_else(|| panic!("no drain line:\n{log}"));
        let number_after = |key: &str| -> u64 {
            let rest = &line[line.find(key).unwrap_or_else(|| panic!("{line}")) + key.len()..];
            rest.split(|c: char| !c.is_ascii_digit())
                .next()
                .and_then(|n| n.parse().ok())
                .unwrap_or_else(|| panic!("{line}"))
        };
        let waiting = number_after("committing ");
        let admitted = number_after("entries up to ");
        assert!(
            waiting > 0,
            "nothing waited at the stop, so nothing was tested: {line}"
        );
        let (_, outcomes, last) = check_restores_exactly(&state);
        assert_eq!(
            last, admitted,
            "the journal ends at {last}, {admitted} were admitted: {line}"
        );
        assert!(
            outcomes >= seen.acked.get(),
            "{outcomes} committed, {} acknowledged",
            seen.acked.get()
        );
        eprintln!("clean stop: {waiting} entries committed at the stop, journal at {last}");
    });
}

/// Two publishers as fast as they can for a few seconds (a short run of
/// `scripts/overload.sh`): the node takes every outcome off its reader
/// before learning, so every acknowledged outcome is journaled, once.
#[test]
fn two_publishers_flat_out_lose_nothing() {
    if !isolated("two_publishers_flat_out_lose_nothing") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state");
    run_local(async {
        let seen = Rc::new(Seen::default());
        let mut diag = TestNode::new(93);
        diag.follow_diagnostics(Rc::clone(&seen));
        let mut learner = Learner::start_fast(93, &state, tmp.path().join("flat_out.log"));
        let mut nodes = Vec::new();
        let mut tasks = Vec::new();
        for (k, source) in ["fast_a", "fast_b"].into_iter().enumerate() {
            let (publisher, t) = TestNode::new(93)
                .matched_publisher(qos::outcome_publisher())
                .await;
            let seen = Rc::clone(&seen);
            tasks.push(tokio::task::spawn_local(async move {
                let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
                let start = Instant::now();
                let mut id = 0;
                while start.elapsed() < Duration::from_secs(5) {
                    for _ in 0..200 {
                        id += 1;
                        publish_patiently(&publisher, outcome(&mut rng, source, id))
                            .await
                            .expect("publish");
                    }
                    seen.sent.set(seen.sent.get() + 200);
                    tokio::task::yield_now().await;
                }
                publisher
            }));
            nodes.push(t);
        }
        let (outcomes, _) = stop_with_nothing_lost(tasks, &mut learner, &seen, &state).await;
        eprintln!(
            "flat out: {} sent by two publishers in 5 s, {outcomes} journaled",
            seen.sent.get()
        );
    });
}

/// Publishers faster than the node can learn are pushed back, and nothing
/// is lost: the node may hold only `max_unlearned` = 2,000 outcomes not yet
/// learned and commits every 0.5 s, so it takes at most about 4,000 a second,
/// while two keep-all publishers offer as many as they can write (about
/// 15,000 a second together here when nothing holds them) for 5 s. The node
/// stops taking while its queue is full, its keep-all reader acknowledges
/// only what it took, so the publishers' send windows fill and their writes
/// wait; every outcome written is journaled, once, and none is refused or
/// missing.
#[test]
fn publishers_faster_than_learning_are_pushed_back_and_lose_nothing() {
    if !isolated("publishers_faster_than_learning_are_pushed_back_and_lose_nothing") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state");
    run_local(async {
        let seen = Rc::new(Seen::default());
        let mut diag = TestNode::new(94);
        diag.follow_diagnostics(Rc::clone(&seen));
        let mut learner = Learner::start_bin(
            &release_learner(),
            94,
            &state,
            tmp.path().join("push_back.log"),
            &["-p", "max_unlearned:=2000", "-p", "commit_interval:=0.5"],
        );
        let waits = Rc::new(Cell::new(0u64));
        let mut nodes = Vec::new();
        let mut tasks = Vec::new();
        for (k, source) in ["held_a", "held_b"].into_iter().enumerate() {
            // A full send window fails the write at once, so the test sees
            // each time a publisher is held back.
            let (publisher, t) = TestNode::new(94)
                .matched_publisher(qos::outcomes().reliability_reliable(ros2_client::qos::WhenFull::Fail))
                .await;
            let seen = Rc::clone(&seen);
            let waits = Rc::clone(&waits);
            tasks.push(tokio::task::spawn_local(async move {
                let mut rng = ChaCha8Rng::seed_from_u64(10 + k as u64);
                let start = Instant::now();
                let mut id = 0;
                while start.elapsed() < Duration::from_secs(5) {
                    id += 1;
                    let mut o = outcome(&mut rng, source, id);
                    loop {
                        match publisher.async_publish(o).await {
                            Ok(()) => break,
                            Err(ros2_client::WriteError::WouldBlock { data }) => {
                                waits.set(waits.get() + 1);
                                o = data;
                                tokio::time::sleep(Duration::from_millis(1)).await;
                            }
                            Err(e) => panic!("publish: {e:?}"),
                        }
                    }
                    seen.sent.set(seen.sent.get() + 1);
                    if id % 200 == 0 {
                        tokio::task::yield_now().await;
                    }
                }
                publisher
            }));
            nodes.push(t);
        }
        let (outcomes, log) = stop_with_nothing_lost(tasks, &mut learner, &seen, &state).await;
        eprintln!(
            "pushed back: {} sent by two publishers in 5 s, {} writes found the window full, \
             {outcomes} journaled; push-backs logged (the first ten, then every 1,000th): {}",
            seen.sent.get(),
            waits.get(),
            log.matches("taking no more").count()
        );
        assert!(waits.get() > 0, "the publishers were never held back");
        assert!(
            log.contains("taking no more"),
            "the node never stopped taking\n{log}"
        );
    });
}

/// The node's resident memory in KiB.
fn rss_kib(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .expect("VmRSS")
}

/// Oversized outcomes cost bounded memory: 10,000 of them (half with
/// 10,000 extents, half with a 64 KiB source, 80 KB and 64 KB each, 720 MB
/// in all) are each refused and counted, and leave the node's RSS within
/// twice its idle value (the DDS history of a topic is capped at 8 MiB of
/// payload; it held 10,000 samples whatever their size).
#[test]
fn oversized_outcomes_are_refused_and_counted_in_bounded_memory() {
    if !isolated("oversized_outcomes_are_refused_and_counted_in_bounded_memory") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state");
    run_local(async {
        let seen = Rc::new(Seen::default());
        let mut t = TestNode::new(92);
        let publisher =
            t.publisher_with(qos::outcomes().history(ros2_client::qos::History::KeepLast { depth: 64 }));
        t.follow_diagnostics(Rc::clone(&seen));
        let rejected = || seen.rejected.get();
        let node = Rc::new(t.node);
        let mut learner = Learner::start_fast(92, &state, tmp.path().join("oversized.log"));
        let pid = learner.child.id();
        until(
            "the node's /diagnostics",
            Duration::from_secs(30),
            || learner.log(),
            || seen.diag_at.get().is_some(),
        )
        .await;
        tokio::time::timeout(Duration::from_secs(30), publisher.wait_for_subscription(&node))
            .await
            .expect("the node's outcome reader");
        tokio::time::sleep(Duration::from_secs(2)).await;
        let idle = rss_kib(pid);
        let n = 10_000u64;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for id in 1..=n {
            let mut o = outcome(&mut rng, "big", id);
            if id % 2 == 0 {
                o.object_extents = vec![0.01; 10_000];
            } else {
                o.source = "s".repeat(64 * 1024);
            }
            publish_patiently(&publisher, o).await.expect("publish");
        }
        until(
            "every oversized outcome counted",
            Duration::from_secs(120),
            || format!("{} of {n} rejected\n{}", rejected(), learner.log()),
            || rejected() >= n,
        )
        .await;
        let after = rss_kib(pid);
        eprintln!("oversized: RSS idle {idle} KiB, after {n} oversized outcomes {after} KiB");
        assert_eq!(rejected(), n, "each refused exactly once");
        assert!(after <= 2 * idle, "RSS {after} KiB after, {idle} KiB idle");
        let log = learner.log();
        assert!(
            log.contains("source_too_long") && log.contains("wrong_length"),
            "{log}"
        );
        assert_eq!(learner.interrupt(), Some(0), "{log}");
    });
}

/// Stops every thread of process `pid` as `strace -p` does (ptrace seize
/// and interrupt, which interrupts each blocking system call with EINTR),
/// holds it for `hold`, then lets it go.
fn ptrace_hold(pid: u32, hold: Duration) {
    std::thread::spawn(move || {
        let tids: Vec<libc::pid_t> = std::fs::read_dir(format!("/proc/{pid}/task"))
            .expect("the node's threads")
            .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
            .collect();
        let mut held = Vec::new();
        for &tid in &tids {
            // SAFETY: plain ptrace calls on a child's threads; no memory is shared.
            unsafe {
                if libc::ptrace(libc::PTRACE_SEIZE, tid, 0, 0) == 0 {
                    libc::ptrace(libc::PTRACE_INTERRUPT, tid, 0, 0);
                    let mut status = 0;
                    libc::waitpid(tid, &mut status, libc::__WALL);
                    held.push(tid);
                }
            }
        }
        assert!(!held.is_empty(), "could not ptrace any of {tids:?}");
        std::thread::sleep(hold);
        for tid in held {
            // SAFETY: as above; detaching resumes the thread.
            unsafe {
                libc::ptrace(libc::PTRACE_DETACH, tid, 0, 0);
            }
        }
    })
    .join()
    .expect("ptrace thread");
}

/// A paused node comes back: after SIGSTOP/SIGCONT and a ptrace attach it
/// answers calls and learns new outcomes again, the same process, and every
/// outcome sent meanwhile is learned once the publisher re-sends it. The
/// 15 s stop outlasts the node's 10 s lease at its peers, so they drop it
/// and must match it again when it comes back; the test asks that every
/// outcome sent is acknowledged after each stop, those sent during it too.
#[test]
fn a_paused_or_traced_node_answers_and_learns_again() {
    if !isolated("a_paused_or_traced_node_answers_and_learns_again") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let state = tmp.path().join("state");
    run_local(async {
        let stream = Streaming::start(91, "robot_p", 13);
        let seen = Rc::clone(&stream.seen);
        let mut t = TestNode::new(91);
        spawn_caller(t.client(), Rc::clone(&seen));
        let mut learner = Learner::start_fast(91, &state, tmp.path().join("pause.log"));
        let pid = learner.child.id();
        until(
            "a first acknowledged outcome",
            Duration::from_secs(30),
            || learner.log(),
            || seen.acked.get() > 0 && seen.answer_at.get().is_some(),
        )
        .await;
        let kill = |sig: &str, pid: u32| sh(&format!("kill -{sig} {pid}"));
        let pauses: [(&str, Duration); 5] = [
            ("SIGSTOP", Duration::from_secs(1)),
            ("ptrace", Duration::from_secs(1)),
            ("SIGSTOP", Duration::from_secs(3)),
            ("SIGSTOP", Duration::from_secs(15)),
            ("ptrace", Duration::from_secs(15)),
        ];
        let mut long_stops = 0;
        for (how, hold) in pauses {
            if how == "ptrace" {
                ptrace_hold(pid, hold);
            } else {
                kill("STOP", pid);
                tokio::time::sleep(hold).await;
                kill("CONT", pid);
            }
            let resumed = Instant::now();
            let acked = seen.acked.get();
            until(
                &format!("an answer after {how} for {hold:?}"),
                Duration::from_secs(60),
                || learner.log(),
                || seen.answer_at.get().is_some_and(|t| t > resumed),
            )
            .await;
            let answering = resumed.elapsed();
            until(
                &format!("new outcomes learned after {how} for {hold:?}"),
                Duration::from_secs(60),
                || {
                    format!(
                        "{} acknowledged before, now {}\n{}",
                        acked,
                        seen.acked.get(),
                        learner.log()
                    )
                },
                || seen.acked.get() > acked,
            )
            .await;
            let sent = seen.sent.get();
            every_sent_outcome_learned(&seen, Duration::from_secs(90), || learner.log()).await;
            seen.pause.set(false);
            assert_eq!(learner.exit_code(Duration::ZERO), None, "{}", learner.log());
            if hold > Duration::from_secs(10) {
                // The node saw the stop (its liveness watch did) and carried on.
                let log = learner.log();
                assert!(
                    log.matches("may have dropped it").count() > long_stops,
                    "the stop went unnoticed:\n{log}"
                );
                long_stops += 1;
            }
            eprintln!(
                "{how} for {hold:?}: answering again after {answering:?}; every one of {sent} sent \
                 outcomes acknowledged after {:?}",
                resumed.elapsed()
            );
        }
        seen.pause.set(true);
        let (ok, all) = seen.calls.get();
        eprintln!(
            "pauses: {} of {} outcomes sent learned; {ok} of {all} calls answered",
            seen.acked.get(),
            seen.sent.get()
        );
        seen.stop.set(true);
        assert_eq!(learner.interrupt(), Some(0), "{}", learner.log());
    });
}

fn learner_log(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

/// A small valid state: 2,100 outcomes, snapshots every 500 entries (the
/// last at entry 2,000, so 101 entries follow it).
fn seed_state(dir: &Path) -> u64 {
    let mut db = StateDb::open(dir, &fresh().unwrap().maps_fingerprint()).unwrap();
    let params = LearnerParams::default().check().unwrap();
    let mut state = FeasibilityState::new(params.clone()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut seq = 1;
    db.append(&[(1, Entry::Params(params.clone()))]).unwrap();
    state.apply_committed(&Entry::Params(params));
    for id in 1..=2100 {
        let rec = state.admit(&outcome(&mut rng, "seed", id)).unwrap();
        seq += 1;
        let e = Entry::Outcome(rec);
        db.append(&[(seq, e.clone())]).unwrap();
        state.apply_committed(&e);
        if seq % 500 == 0 {
            db.save_snapshot(&state.snapshot(seq)).unwrap();
        }
    }
    seq
}

fn digest(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_default()
}

#[test]
fn a_full_disk_stops_the_node_with_what_is_committed_intact() {
    if !isolated("a_full_disk_stops_the_node_with_what_is_committed_intact") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let mnt = tmp.path().join("small");
    std::fs::create_dir(&mnt).unwrap();
    sh(&format!("mount -t tmpfs -o size=2m tmpfs {}", mnt.display()));
    let state = mnt.join("state");
    run_local(async {
        let stream = Streaming::start(96, "robot_b", 5);
        let seen = Rc::clone(&stream.seen);
        let mut learner = Learner::start_fast(96, &state, tmp.path().join("full.log"));
        let code = loop {
            if let Some(c) = learner.exit_code(Duration::from_millis(50)) {
                break c;
            }
            assert!(
                seen.sent.get() < 400_000,
                "the disk never filled:\n{}",
                learner.log()
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        let log = learner.log();
        assert_eq!(code, 1, "{log}");
        assert!(log.contains("full"), "no clear reason:\n{log}");
        assert!(log.contains("are durable and intact"), "{log}");
        let acked = seen.acked.get();
        seen.stop.set(true);
        // Room again: everything acknowledged is there, and restores exactly.
        sh(&format!("mount -o remount,size=64m {}", mnt.display()));
        let (_, outcomes, _) = check_restores_exactly(&state);
        assert!(
            outcomes >= acked && acked > 0,
            "acknowledged {acked}, committed {outcomes}"
        );
        eprintln!("disk full after {outcomes} committed outcomes ({acked} acknowledged)");
    });
    sh(&format!("umount {}", mnt.display()));
}

#[test]
fn read_only_truncated_and_damaged_state_is_refused_and_intact_parts_kept() {
    if !isolated("read_only_truncated_and_damaged_state_is_refused_and_intact_parts_kept") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good");
    let entries = seed_state(&good);
    let db_file = |d: &Path| d.join("state.sqlite3");
    let refused = |dir: &Path, name: &str| -> String {
        let mut l = Learner::start(97, dir, tmp.path().join(format!("{name}.log")), &[]);
        let code = l.exit_code(Duration::from_secs(20));
        let log = l.log();
        assert_eq!(code, Some(1), "{name}: the node must refuse to start:\n{log}");
        log
    };
    let copy = |name: &str| -> PathBuf {
        let d = tmp.path().join(name);
        std::fs::create_dir(&d).unwrap();
        std::fs::copy(db_file(&good), db_file(&d)).unwrap();
        d
    };

    // Read-only directory.
    let ro = tmp.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    sh(&format!("mount -t tmpfs -o size=16m tmpfs {}", ro.display()));
    std::fs::create_dir(ro.join("state")).unwrap();
    std::fs::copy(db_file(&good), db_file(&ro.join("state"))).unwrap();
    sh(&format!("mount -o remount,ro {}", ro.display()));
    let log = refused(&ro.join("state"), "read_only");
    assert!(log.to_lowercase().contains("read-only file system"), "{log}");
    // The offline tools read it all the same.
    let darling = |args: &[&str], dir: &Path, extra: &[&Path]| {
        let mut c = Command::new(DARLING);
        c.args(args).arg(dir);
        for (flag, p) in ["--out"].iter().zip(extra) {
            c.arg(flag).arg(p);
        }
        let out = c.output().unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "darling {args:?}: {text}");
        text
    };
    let text = darling(&["verify", "--state-dir"], &ro.join("state"), &[]);
    assert!(
        text.contains(&format!("ok: {entries} journal entries intact")),
        "{text}"
    );
    let export = tmp.path().join("export_ro");
    darling(&["export", "--state-dir"], &ro.join("state"), &[&export]);
    let rows = std::fs::read_to_string(export.join("journal.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows as u64, entries + 1, "header and every entry");
    sh(&format!("mount -o remount,rw {}", ro.display()));
    let (_, outcomes, n) = check_restores_exactly(&ro.join("state"));
    assert_eq!((outcomes, n), (2100, entries));
    sh(&format!("umount {}", ro.display()));

    // Truncated database file: refused, and left as it was.
    let cut = copy("truncated");
    let len = std::fs::metadata(db_file(&cut)).unwrap().len();
    File::options()
        .write(true)
        .open(db_file(&cut))
        .unwrap()
        .set_len(len * 6 / 10)
        .unwrap();
    let before = digest(&db_file(&cut));
    let log = refused(&cut, "truncated");
    assert!(log.contains("cannot"), "{log}");
    assert!(
        digest(&db_file(&cut)) == before,
        "the node changed a damaged file"
    );

    // Not a database at all.
    let junk = tmp.path().join("junk");
    std::fs::create_dir(&junk).unwrap();
    std::fs::write(db_file(&junk), vec![0x5a; 64 * 1024]).unwrap();
    let log = refused(&junk, "junk");
    assert!(log.contains("not a database"), "{log}");

    // A damaged entry after the last snapshot: refused with its number; the
    // intact prefix is recovered with `darling recover`.
    let bad = copy("damaged");
    let conn = rusqlite::Connection::open(db_file(&bad)).unwrap();
    conn.execute(
        "UPDATE journal SET a_y = a_y + 0.001 WHERE seq = ?1",
        [entries as i64 - 3],
    )
    .unwrap();
    drop(conn);
    let log = refused(&bad, "damaged");
    let needle = format!("journal entry {} is damaged", entries - 3);
    assert!(log.contains(&needle) && log.contains("darling recover"), "{log}");
    let out = tmp.path().join("recovered");
    let r = Command::new(DARLING)
        .args(["recover", "--state-dir"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let msg = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{msg}");
    assert!(
        msg.contains(&format!("recovered entries 1..={}", entries - 4)),
        "{msg}"
    );
    let (_, _, n) = check_restores_exactly(&out);
    assert_eq!(n, entries - 4);
    assert!(msg.contains("darling verify --state-dir"), "no next step: {msg}");

    // A damaged entry that the newest snapshot covers: recover keeps the
    // snapshot and every entry after it (nothing lost), writing nothing into
    // the damaged directory (no -shm/-wal left there).
    let old = copy("damaged_old");
    let conn = rusqlite::Connection::open(db_file(&old)).unwrap();
    conn.execute("UPDATE journal SET a_x = a_x * 1.5 WHERE seq = 100", [])
        .unwrap();
    drop(conn);
    let listing = |d: &Path| {
        let mut names: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        names
    };
    let (files, bytes) = (listing(&old), digest(&db_file(&old)));
    let out = tmp.path().join("recovered_old");
    let text = darling(&["recover", "--state-dir"], &old, &[&out]);
    assert!(
        text.contains(&format!(
            "the snapshot at entry 2000 and the {} entries after it",
            entries - 2000
        )) && text.contains("2100 outcomes")
            && !text.contains("lost entries"),
        "{text}"
    );
    assert_eq!(listing(&old), files, "recover wrote into the damaged directory");
    assert!(
        digest(&db_file(&old)) == bytes,
        "recover changed the damaged file"
    );
    let reference = restore(&StateDb::open(&good, &fresh().unwrap().maps_fingerprint()).unwrap()).unwrap();
    let recovered = restore(&StateDb::open(&out, &fresh().unwrap().maps_fingerprint()).unwrap()).unwrap();
    assert_eq!(recovered.seq, entries);
    assert!(
        fingerprint(&recovered.state, entries) == fingerprint(&reference.state, entries),
        "the recovered state differs from the intact one"
    );
    let text = darling(&["verify", "--state-dir"], &out, &[]);
    assert!(text.contains("ok: snapshot at entry 2000 intact"), "{text}");

    // A damaged snapshot: passed over with a warning; the journal replaces it.
    let snap = copy("snapshot");
    let conn = rusqlite::Connection::open(db_file(&snap)).unwrap();
    let (seq, mut body): (i64, Vec<u8>) = conn
        .query_row(
            "SELECT seq, body FROM snapshots ORDER BY seq DESC LIMIT 1",
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    body[200] ^= 0xff;
    conn.execute(
        "UPDATE snapshots SET body = ?1 WHERE seq = ?2",
        rusqlite::params![body, seq],
    )
    .unwrap();
    drop(conn);
    let mut l = Learner::start(97, &snap, tmp.path().join("snapshot.log"), &[]);
    let start = Instant::now();
    while !l.log().contains("ready on domain") {
        assert!(start.elapsed() < Duration::from_secs(30), "{}", l.log());
        assert!(l.exit_code(Duration::from_millis(50)).is_none(), "{}", l.log());
    }
    assert_eq!(l.interrupt(), Some(0), "{}", l.log());
    let log = l.log();
    assert!(log.contains("passed over the snapshot at entry"), "{log}");
    assert!(log.contains("restored 2100 outcomes"), "{log}");
}
