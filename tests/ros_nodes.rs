//! Both nodes as real processes on private ROS domains over loopback, driven
//! by a ros2-client test node: trials flow, queries answer, the map adapts
//! after a jam, remapping and parameter files take effect, bad input gets
//! error statuses, and a jammed gripper of a fleet is named on /diagnostics.
//!
//! Each DDS test runs in a private network namespace (see
//! [`run_in_private_netns`]): as root, plain `cargo test` re-runs each one
//! under `unshare -n`; without root they print a skip line and pass, and
//! `scripts/test.sh` runs them all in one namespace, skipping none.

use std::io::Write as _;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use darling_grasp::ros::msgs::{GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome};
use darling_grasp::ros::qos;
use darling_grasp::test_utils::fleet_outcome;
use ros2_client::{Client, Context, Name, Node, Publisher, ServiceMapping};

mod common;

const LEARNER: &str = env!("CARGO_BIN_EXE_feasibility_node");
const GRIPPER: &str = env!("CARGO_BIN_EXE_gripper_sim_node");

fn in_private_netns() -> bool {
    let dev = std::fs::read_to_string("/proc/net/dev").expect("/proc/net/dev");
    let interfaces: Vec<&str> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .collect();
    interfaces == ["lo"]
}

/// DDS tests must not flood the host network, nor see each other's traffic:
/// each runs in a private network namespace with only loopback. Already in
/// one (as under `scripts/ros_test.sh`), this returns true and the test runs
/// here. Otherwise the test binary re-runs just this test under `unshare -n`
/// (needs root), checks that it passed, and returns false; without root it
/// says it skips the test and returns false (never under `scripts/test.sh`).
fn run_in_private_netns(test: &str) -> bool {
    if in_private_netns() {
        return true;
    }
    if !common::netns::can_unshare(test, &["-n"]) {
        return false;
    }
    let exe = std::env::current_exe().expect("test executable");
    let out = Command::new("unshare")
        .args(["-n", "sh", "-c", "ip link set lo up && ip link set lo multicast on && exec \"$0\" \"$@\""])
        .arg(&exe)
        .args(["--exact", test, "--nocapture", "--test-threads", "1"])
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run `unshare -n` ({e}): these tests need util-linux, iproute2 and root, or scripts/ros_test.sh")
        });
    assert!(
        out.status.success(),
        "{test} failed inside its private network namespace ({}); if unshare was refused, \
         run as root or through scripts/ros_test.sh\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    false
}

/// A node process that is interrupted (SIGINT) when dropped.
struct Proc {
    child: Child,
    name: &'static str,
    /// A private data directory (`XDG_DATA_HOME`), so the learner's durable
    /// state starts empty and no two tests share one.
    _data: tempfile::TempDir,
}

impl Proc {
    fn spawn(bin: &str, name: &'static str, domain: u16, args: &[&str]) -> Proc {
        let data = tempfile::tempdir().expect("data dir");
        let child = Command::new(bin)
            .args(args)
            .env("XDG_DATA_HOME", data.path())
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {bin}: {e}"));
        Proc {
            child,
            name,
            _data: data,
        }
    }

    fn alive(&mut self) -> bool {
        self.child.try_wait().ok().flatten().is_none()
    }

    fn interrupt(&mut self) {
        // SAFETY-free: `kill` through the command line keeps this test free of libc.
        let _ = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .status();
    }

    fn finish(mut self, timeout: Duration) -> Output {
        let start = Instant::now();
        while self.alive() && start.elapsed() < timeout {
            std::thread::sleep(Duration::from_millis(50));
        }
        if self.alive() {
            let _ = self.child.kill();
        }
        let child = std::mem::replace(&mut self.child, Command::new("true").spawn().expect("true"));
        child.wait_with_output().expect("wait")
    }

    fn stop(mut self) -> Output {
        self.interrupt();
        let name = self.name;
        let out = self.finish(Duration::from_secs(10));
        assert!(
            out.status.success(),
            "{name} did not exit cleanly on SIGINT: {:?}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.alive() {
            self.interrupt();
            std::thread::sleep(Duration::from_millis(200));
            let _ = self.child.kill();
        }
    }
}

/// A ros2-client node for the test side.
struct TestNode {
    node: Node,
    _context: Context,
}

impl TestNode {
    fn new(domain: u16) -> TestNode {
        let (node, context) = common::spinning_node(domain, "ros_nodes_test");
        TestNode {
            node,
            _context: context,
        }
    }

    async fn publisher(&mut self, topic: &str) -> Publisher<GraspOutcome> {
        let t = self
            .node
            .create_topic(
                &Name::parse(topic).expect("topic"),
                GraspOutcome::type_name(),
                &qos::outcomes(),
            )
            .expect("topic");
        let p = self
            .node
            .create_publisher(&t, Some(qos::outcome_publisher()))
            .expect("publisher");
        tokio::time::timeout(Duration::from_secs(20), p.wait_for_subscription(&self.node))
            .await
            .unwrap_or_else(|_| panic!("nobody subscribed to {topic}"));
        tokio::time::sleep(Duration::from_millis(300)).await;
        p
    }

    async fn client(&mut self, service: &str) -> Client<GraspFeasibilityRequest, GraspFeasibilityResponse> {
        let c = self
            .node
            .create_client(
                ServiceMapping::Enhanced,
                &Name::parse(service).expect("service"),
                &GraspFeasibilityResponse::service_type_name(),
                qos::services(),
                qos::services(),
            )
            .expect("client");
        tokio::time::timeout(Duration::from_secs(20), c.wait_for_service(&self.node))
            .await
            .unwrap_or_else(|_| panic!("service {service} never appeared"));
        c
    }
}

async fn ask(
    client: &Client<GraspFeasibilityRequest, GraspFeasibilityResponse>,
    extents: &[f64],
    orientation: &str,
    approach: &str,
) -> GraspFeasibilityResponse {
    let req = GraspFeasibilityRequest {
        object_extents: extents.to_vec(),
        orientation: orientation.into(),
        approach: approach.into(),
        mode: GraspFeasibilityRequest::MODE_EXPLOIT,
        source: String::new(),
    };
    for _ in 0..5 {
        if let Ok(Ok(r)) =
            tokio::time::timeout(Duration::from_secs(2), client.async_call_service(req.clone())).await
        {
            return r;
        }
    }
    panic!("no answer to {req:?}");
}

fn outcome(source: &str, id: u64, width: f64) -> GraspOutcome {
    GraspOutcome {
        source: source.into(),
        trial_id: id,
        orientation: "z_up".into(),
        approach: "z".into(),
        object_extents: vec![width, 0.07, 0.075],
        success: width < 0.038,
        ..GraspOutcome::default()
    }
}

fn run_local<F: std::future::Future<Output = ()>>(f: F) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    tokio::task::LocalSet::new().block_on(&rt, f);
}

#[test]
fn bad_command_lines_exit_2_with_a_reason() {
    let cases: &[(&str, &[&str], &str)] = &[
        (LEARNER, &["--bogus"], "unknown argument '--bogus'"),
        (
            LEARNER,
            &["--ros-args", "--frob"],
            "unknown ROS argument '--frob'",
        ),
        (LEARNER, &["--ros-args", "-p", "alpha:=2.0"], "alpha"),
        (LEARNER, &["--ros-args", "-p", "p_max:=0.9"], "p_max"),
        (LEARNER, &["--ros-args", "-p", "departure_z:=2.0"], "departure_z"),
        (LEARNER, &["--ros-args", "-r", "__ns:=relative"], "namespace"),
        (
            LEARNER,
            &["--ros-args", "--params-file", "/no/such.yaml"],
            "/no/such.yaml",
        ),
        (
            GRIPPER,
            &["--ros-args", "-p", "combinations:=[z_up/w]"],
            "approach",
        ),
        (GRIPPER, &["--ros-args", "-p", "rate_hz:=-1.0"], "rate_hz"),
    ];
    for (bin, args, needle) in cases {
        let out = Command::new(bin).args(*args).output().expect("run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(needle),
            "{args:?}: expected '{needle}' in: {stderr}"
        );
    }
    let help = Command::new(LEARNER).arg("--help").output().expect("run");
    assert!(help.status.success());
    assert!(String::from_utf8_lossy(&help.stdout).contains("rebuild_every"));
}

/// The simulated gripper's error curve against a learner started with
/// `learner_args` on `domain`: 1200 trials, the finger jams after 500.
fn jam_curve(learner_args: &[&str], domain: u16) -> (f64, f64, f64, String) {
    let dir = tempfile::tempdir().expect("tempdir");
    let learner = Proc::spawn(LEARNER, "feasibility_node", domain, learner_args);
    let plot = format!("plot_dir:={}", dir.path().display());
    let gripper = Proc::spawn(
        GRIPPER,
        "gripper_sim",
        domain,
        &[
            "--ros-args",
            "-p",
            "max_trials:=1200",
            "-p",
            "jam_after_trials:=500",
            "-p",
            "rate_hz:=1000.0",
            "-p",
            "eval_every:=100",
            "-p",
            "eval_objects:=100",
            "-p",
            "combinations:=[z_up/z]",
            "-p",
            &plot,
        ],
    );
    let out = gripper.finish(Duration::from_secs(300));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "gripper_sim failed: {:?}\n{stderr}",
        out.status
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("summary: trials=1200"), "{stdout}");
    let csv = std::fs::read_to_string(dir.path().join("error_curve.csv")).expect("error_curve.csv");
    assert!(dir.path().join("error_curve.png").is_file());
    learner.stop();
    let curve: Vec<(u64, f64)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect();
    let at = |t: u64| {
        curve
            .iter()
            .find(|p| p.0 == t)
            .map(|p| p.1)
            .unwrap_or_else(|| panic!("no point at {t}: {csv}"))
    };
    (at(500), at(600).max(at(700)), at(1200), csv)
}

#[test]
fn trials_flow_and_the_map_adapts_after_a_jam() {
    if !run_in_private_netns("trials_flow_and_the_map_adapts_after_a_jam") {
        return;
    }
    // The paper's rules (fig. 12): the jam raises the error, forgetting
    // brings it down again.
    let (before, peak, end, csv) = jam_curve(&["--ros-args", "-p", "variant:=paper"], 91);
    assert!(before < 0.1, "paper: learned badly before the jam: {csv}");
    assert!(peak > 0.2, "paper: the jam should raise the error: {csv}");
    assert!(
        end < peak - 0.1,
        "paper: the map should adapt after the jam: {csv}"
    );
    // The node's default, the improved rules: learned before, and recovered
    // by the end to below the level that counts as "raised" above. How much
    // less the jam costs than under the paper's rules depends on when the
    // node's background rebuilds land, so `scripts/ros_bench.sh jam`
    // measures and reports that (docs/BENCHMARKS.md).
    let (before_i, _, end_i, csv_i) = jam_curve(&[], 94);
    assert!(before_i < 0.1, "improved: learned badly before the jam: {csv_i}");
    assert!(
        end_i < 0.2,
        "improved: the map should recover after the jam: {csv_i}"
    );
}

#[test]
fn remapping_and_parameter_files_take_effect() {
    if !run_in_private_netns("remapping_and_parameter_files_take_effect") {
        return;
    }
    let mut file = tempfile::NamedTempFile::new().expect("temp file");
    write!(
        file,
        "/cell/feasibility_node:\n  ros__parameters:\n    outcome_topics: [/robot_a/outcomes, /robot_b/outcomes]\n    \
         rebuild_every: 5\n/**:\n  ros__parameters:\n    not_ours: 1\n"
    )
    .expect("write");
    let path = file.path().display().to_string();
    let learner = Proc::spawn(
        LEARNER,
        "feasibility_node",
        92,
        &[
            "--ros-args",
            "-r",
            "__ns:=/cell",
            "-r",
            "grasp_feasibility:=feasibility",
            "--params-file",
            &path,
        ],
    );
    run_local(async {
        let mut t = TestNode::new(92);
        let a = t.publisher("/robot_a/outcomes").await;
        let b = t.publisher("/robot_b/outcomes").await;
        for i in 0..40u64 {
            let width = 0.005 + 0.06 * ((i * 7) % 40) as f64 / 40.0;
            let publisher = if i % 2 == 0 { &a } else { &b };
            publisher
                .publish(outcome(if i % 2 == 0 { "a" } else { "b" }, i, width))
                .expect("publish");
        }
        let client = t.client("/cell/feasibility").await;
        let start = Instant::now();
        loop {
            let r = ask(&client, &[0.01, 0.07, 0.075], "z_up", "z").await;
            assert_eq!(r.status, GraspFeasibilityResponse::STATUS_OK, "{}", r.message);
            // Both topics feed the map, and rebuild_every = 5 builds trees early.
            if r.candidates[0].support > 0 && r.candidates[0].feasible {
                break;
            }
            assert!(start.elapsed() < Duration::from_secs(20), "never learned: {r:?}");
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    });
    let out = learner.stop();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        log.contains("learning from /robot_a/outcomes") && log.contains("learning from /robot_b/outcomes"),
        "{log}"
    );
    assert!(log.contains("/cell/feasibility_node ready"), "{log}");
    assert!(log.contains("ignoring parameter 'not_ours'"), "{log}");
}

#[test]
fn bad_requests_get_statuses_and_bad_outcomes_are_survived() {
    if !run_in_private_netns("bad_requests_get_statuses_and_bad_outcomes_are_survived") {
        return;
    }
    let mut learner = Proc::spawn(LEARNER, "feasibility_node", 93, &[]);
    run_local(async {
        let mut t = TestNode::new(93);
        let p = t.publisher("/grasp_outcomes").await;
        let bad = [
            GraspOutcome {
                object_extents: vec![f64::NAN, 0.02, 0.03],
                ..outcome("bad", 1, 0.01)
            },
            GraspOutcome {
                object_extents: vec![],
                ..outcome("bad", 2, 0.01)
            },
            GraspOutcome {
                object_extents: vec![-0.01, 0.02, 0.03],
                ..outcome("bad", 3, 0.01)
            },
            GraspOutcome {
                orientation: "sideways".into(),
                ..outcome("bad", 4, 0.01)
            },
            GraspOutcome {
                approach: "w".into(),
                ..outcome("bad", 5, 0.01)
            },
            GraspOutcome {
                source: String::new(),
                ..outcome("bad", 6, 0.01)
            },
            outcome("bad", 7, 0.01),
            outcome("bad", 7, 0.01),
        ];
        for m in bad {
            p.publish(m).expect("publish");
        }
        let client = t.client("/grasp_feasibility").await;
        type R = GraspFeasibilityResponse;
        let cases: [(&[f64], &str, &str, u8); 6] = [
            (&[0.01, 0.02, 0.03], "", "", R::STATUS_OK),
            (&[0.01, 0.02], "", "", R::STATUS_BAD_EXTENTS),
            (&[0.01, f64::INFINITY, 0.03], "", "", R::STATUS_BAD_EXTENTS),
            (&[0.03, 0.02, 0.01], "", "", R::STATUS_BAD_EXTENTS),
            (
                &[0.01, 0.02, 0.03],
                "upside_down",
                "",
                R::STATUS_UNKNOWN_ORIENTATION,
            ),
            (&[0.01, 0.02, 0.03], "z_up", "w", R::STATUS_UNKNOWN_APPROACH),
        ];
        for (extents, o, a, status) in cases {
            let r = ask(&client, extents, o, a).await;
            assert_eq!(r.status, status, "{extents:?} {o:?} {a:?}: {}", r.message);
            assert_eq!(r.message.is_empty(), status == R::STATUS_OK, "{}", r.message);
        }
    });
    assert!(learner.alive(), "the node died on bad input");
    let out = learner.stop();
    let log = String::from_utf8_lossy(&out.stderr);
    for reason in [
        "not_finite",
        "wrong_length",
        "not_positive",
        "unknown_orientation",
        "unknown_approach",
        "empty_source",
        "duplicate",
    ] {
        assert!(log.contains(reason), "no logged rejection '{reason}':\n{log}");
    }
}

/// The learner's `outcomes_accepted` and `outcomes_rejected` counters for
/// each node in `fqns`, read from `/diagnostics` (absolute: one aggregator for
/// every cell).
async fn learner_counters(t: &mut TestNode, fqns: &[&str]) -> Vec<(u64, u64)> {
    let sub = common::diagnostics_subscription(&mut t.node);
    let mut found: Vec<Option<(u64, u64)>> = vec![None; fqns.len()];
    let start = Instant::now();
    while found.iter().any(Option::is_none) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "no diagnostics from {fqns:?}: {found:?}"
        );
        let Ok(Ok((array, _))) = tokio::time::timeout(Duration::from_secs(2), sub.async_take()).await else {
            continue;
        };
        for s in array.status.iter().filter(|s| s.name.ends_with(": learner")) {
            let value = |k: &str| {
                s.values
                    .iter()
                    .find(|v| v.key == k)
                    .and_then(|v| v.value.parse().ok())
                    .unwrap_or(u64::MAX)
            };
            if let Some(i) = fqns.iter().position(|f| *f == s.hardware_id) {
                found[i] = Some((value("outcomes_accepted"), value("outcomes_rejected")));
            }
        }
    }
    found.into_iter().flatten().collect()
}

#[test]
fn two_cells_in_one_domain_run_side_by_side() {
    if !run_in_private_netns("two_cells_in_one_domain_run_side_by_side") {
        return;
    }
    // Both cells use the default (relative) names; only the namespace differs.
    let domain = 95;
    let learners: Vec<Proc> = ["__ns:=/cell_1", "__ns:=/cell_2"]
        .iter()
        .map(|ns| Proc::spawn(LEARNER, "feasibility_node", domain, &["--ros-args", "-r", ns]))
        .collect();
    let grippers: Vec<Proc> = [("/cell_1", "300"), ("/cell_2", "200")]
        .iter()
        .map(|(ns, trials)| {
            let ns = format!("__ns:={ns}");
            let trials = format!("max_trials:={trials}");
            Proc::spawn(
                GRIPPER,
                "gripper_sim",
                domain,
                &[
                    "--ros-args",
                    "-r",
                    &ns,
                    "-p",
                    &trials,
                    "-p",
                    "rate_hz:=500.0",
                    "-p",
                    "eval_every:=100",
                    "-p",
                    "eval_objects:=20",
                    "-p",
                    "combinations:=[z_up/z]",
                    // Four debug-built nodes and another test share two
                    // cores: give discovery time on a loaded machine.
                    "-p",
                    "startup_timeout_s:=120.0",
                ],
            )
        })
        .collect();
    let mut failed = Vec::new();
    for (g, trials) in grippers.into_iter().zip([300, 200]) {
        let out = g.finish(Duration::from_secs(240));
        let stdout = String::from_utf8_lossy(&out.stdout);
        if !(out.status.success() && stdout.contains(&format!("summary: trials={trials} "))) {
            failed.push(format!(
                "{:?}\n{stdout}\n{}",
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    if !failed.is_empty() {
        let logs: Vec<String> = learners
            .into_iter()
            .map(|mut l| {
                l.interrupt();
                String::from_utf8_lossy(&l.finish(Duration::from_secs(10)).stderr).into_owned()
            })
            .collect();
        panic!(
            "grippers failed:\n{}\nlearners:\n{}",
            failed.join("\n"),
            logs.join("\n")
        );
    }
    run_local(async {
        let mut t = TestNode::new(domain);
        let counters =
            learner_counters(&mut t, &["/cell_1/feasibility_node", "/cell_2/feasibility_node"]).await;
        // Each learner learned exactly its own cell's trials: had the names
        // collided, each would have seen both grippers' 500.
        assert_eq!(counters[0].0, 300, "cell_1: {counters:?}");
        assert_eq!(counters[1].0, 200, "cell_2: {counters:?}");
    });
    for l in learners {
        l.stop();
    }
}

/// The fleet status (`<node>: fleet`) of the newest /diagnostics message
/// that has one, waiting up to 3 s for the first.
async fn fleet_status(
    sub: &ros2_client::Subscription<darling_grasp::ros::std_msgs::DiagnosticArray>,
) -> Option<darling_grasp::ros::std_msgs::DiagnosticStatus> {
    let mut newest = None;
    let mut wait = Duration::from_secs(3);
    while let Ok(Ok((array, _))) = tokio::time::timeout(wait, sub.async_take()).await {
        if let Some(s) = array
            .status
            .into_iter()
            .find(|s| s.name == "feasibility_node: fleet")
        {
            newest = Some(s);
            // Older ones queued: take them all, keep the last.
            wait = Duration::from_millis(100);
        }
    }
    newest
}

/// Four grippers on one learner; after 1,500 rounds gripper_2 jams. The
/// fleet status on /diagnostics turns WARN naming it, its map and the
/// region, it is answered from its own trials, the log says so once, and
/// once repaired the status is OK again and the clear is logged once.
#[test]
fn a_jammed_source_is_named_on_diagnostics_once_and_cleared() {
    if !run_in_private_netns("a_jammed_source_is_named_on_diagnostics_once_and_cleared") {
        return;
    }
    use darling_grasp::ros::std_msgs::DiagnosticStatus;
    let domain = 96;
    let learner = Proc::spawn(LEARNER, "feasibility_node", domain, &[]);
    let fleet = ["gripper_0", "gripper_1", "gripper_2", "gripper_3"];
    run_local(async {
        let mut t = TestNode::new(domain);
        let sub = common::diagnostics_subscription(&mut t.node);
        let p = t.publisher("/grasp_outcomes").await;
        let client = t.client("/grasp_feasibility").await;
        let start = Instant::now();
        let healthy = fleet_status(&sub).await.expect("no fleet status on /diagnostics");
        assert_eq!(healthy.level, DiagnosticStatus::OK, "{healthy:?}");
        // Rounds of the four grippers; from `jam` on gripper_2 jams, until
        // the node names it, then it is repaired until the node clears it.
        let id = std::cell::Cell::new(0);
        let round = |jammed: bool| {
            for g in fleet {
                p.publish(fleet_outcome(g, id.get(), jammed && g == "gripper_2"))
                    .expect("publish");
            }
            id.set(id.get() + 1);
        };
        for _ in 0..1500 {
            round(false);
            if id.get().is_multiple_of(50) {
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        }
        let mut raised = None;
        for _ in 0..30 {
            for _ in 0..50 {
                round(true);
            }
            if let Some(s) = fleet_status(&sub).await
                && s.level == DiagnosticStatus::WARN
            {
                raised = Some(s);
                break;
            }
        }
        let raised = raised.expect("the jammed gripper was never named on /diagnostics");
        assert!(
            raised
                .message
                .contains("gripper_2, z_up/z: success fell for a_x "),
            "{raised:?}"
        );
        for healthy in ["gripper_0", "gripper_1", "gripper_3"] {
            assert!(!raised.message.contains(healthy), "{raised:?}");
        }
        // Departed, gripper_2 is answered from its own trials.
        let own = client
            .async_call_service(GraspFeasibilityRequest {
                object_extents: vec![0.015, 0.05, 0.078],
                orientation: "z_up".into(),
                approach: "z".into(),
                mode: GraspFeasibilityRequest::MODE_EXPLOIT,
                source: "gripper_2".into(),
            })
            .await
            .expect("answer");
        assert_eq!(own.status, GraspFeasibilityResponse::STATUS_OK, "{}", own.message);
        assert_eq!(
            own.candidates[0].evidence,
            darling_grasp::ros::msgs::GraspCandidate::EVIDENCE_SOURCE,
            "{own:?}"
        );
        let mut cleared = false;
        for _ in 0..30 {
            for _ in 0..50 {
                round(false);
            }
            if fleet_status(&sub)
                .await
                .is_some_and(|s| s.level == DiagnosticStatus::OK)
            {
                cleared = true;
                break;
            }
        }
        assert!(cleared, "gripper_2 was never cleared ({:?})", start.elapsed());
    });
    let out = learner.stop();
    let log = String::from_utf8_lossy(&out.stderr);
    let raised = log
        .matches("departed from the fleet: gripper_2, z_up/z: success fell for a_x ")
        .count();
    assert_eq!(raised, 1, "{log}");
    assert_eq!(log.matches("departed from the fleet").count(), 1, "{log}");
    assert_eq!(
        log.matches("gripper_2, z_up/z: agrees with the fleet again")
            .count(),
        1,
        "{log}"
    );
}
