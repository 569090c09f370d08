//! What both nodes need around ros2-client: a DDS context that honours
//! `ROS_DOMAIN_ID` and `ROS_AUTOMATIC_DISCOVERY_RANGE`, logging to stderr and
//! `/rosout`, absolute names, and a shutdown signal.

use std::net::{IpAddr, Ipv4Addr};
use std::sync::Mutex;
use std::time::Duration;

use anyhow::{Context as _, anyhow};
use ros2_client::{
    Context, Name, Node, NodeName, NodeOptions, dds::rustdds::DomainParticipantBuilder,
    log::LogLevel as RosLevel, rosout::NodeLoggingHandle, rosout::RosoutRaw,
};

use super::args::{DiscoveryRange, LogLevel, NodeSetup};

/// How often a node's participant announces itself; the lease it announces
/// is five periods (10 s), RustDDS's default being 10 s (lease 50 s).
///
/// The lease is how long a peer keeps a node killed with `kill -9` matched,
/// and a reliable publisher keeps every sample that matched reader has not
/// acknowledged: at 2,000 outcomes/s a dead learner pinned 100,000 samples
/// (a publisher's whole window, [`super::qos::OUTCOME_PUBLISHER_DEPTH`])
/// within a 50 s lease, so the restarted learner got nothing more; see
/// docs/DURABILITY.md for the measurement. The cost is one ~300-byte
/// announcement every 2 s per node.
pub const ANNOUNCEMENT_PERIOD: Duration = Duration::from_secs(2);

/// The most payload bytes the node's participant keeps per topic in its DDS
/// history (8 MiB).
///
/// RustDDS keeps a reader topic's last `depth` samples whether they were
/// taken or not; at the outcome reader's depth that was 900 MB for 1,000
/// outcomes of 100,000 extents each. A valid outcome's payload is about
/// 100 bytes (at most about 400 with the longest source), so this bounds
/// mainly oversized ones (already taken and refused by then).
pub const MAX_RETAINED_BYTES_PER_TOPIC: usize = 8 << 20;

/// Creates the DDS participant for `setup`.
///
/// With `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` only the loopback
/// interface is used for multicast and advertised, so the node is not
/// discoverable from other hosts, as Fast DDS does for rclcpp/rclpy nodes.
pub fn create_context(setup: &NodeSetup) -> anyhow::Result<Context> {
    let mut builder = DomainParticipantBuilder::new(setup.domain_id)
        .with_participant_announcement_period(ANNOUNCEMENT_PERIOD)
        .with_max_retained_bytes_per_topic(MAX_RETAINED_BYTES_PER_TOPIC);
    if setup.discovery == DiscoveryRange::Localhost {
        builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
    }
    let participant = builder.build().map_err(|e| {
        anyhow!(
            "cannot create the DDS participant on domain {}: {e:?}",
            setup.domain_id
        )
    })?;
    Context::from_domain_participant(participant).map_err(|e| anyhow!("cannot create the ROS context: {e:?}"))
}

/// Creates the node named by `setup`. Parameter services are served by
/// [`super::param_server`], so ros2-client's are turned off. With
/// `use_sim_time:=true` the process's stamps follow `/clock` from here on
/// (call inside a `LocalSet`).
pub fn create_node(context: &Context, setup: &NodeSetup) -> anyhow::Result<Node> {
    let name = NodeName::new(&setup.namespace, &setup.node_name)
        .map_err(|e| anyhow!("bad node name {}: {e:?}", setup.fully_qualified_name()))?;
    let options = NodeOptions::new()
        .enable_rosout(setup.rosout_logs)
        .start_parameter_services(false);
    let mut node = context
        .new_node(name, options)
        .map_err(|e| anyhow!("cannot create node {}: {e:?}", setup.fully_qualified_name()))?;
    // The start-up parameters were checked already, so a given value is a bool.
    if setup.parameter("use_sim_time") == Some(&ros2_client::ParameterValue::Boolean(true)) {
        super::clock::follow_sim_time(&mut node)?;
    }
    Ok(node)
}

/// Resolves `name` with the node's namespace and remapping rules and turns it
/// into a ros2-client name (always absolute).
pub fn ros_name(setup: &NodeSetup, name: &str) -> anyhow::Result<Name> {
    let resolved = setup
        .resolve(name)
        .with_context(|| format!("resolving '{name}'"))?;
    Name::parse(&resolved).map_err(|e| anyhow!("bad name '{resolved}': {e:?}"))
}

struct Logger {
    level: log::LevelFilter,
    /// Level for other crates (DDS internals), from `DARLING_DDS_LOG`; errors by default.
    dds_level: log::LevelFilter,
    stderr: bool,
    logger_name: String,
    rosout: Mutex<Option<NodeLoggingHandle>>,
}

impl log::Log for Logger {
    fn enabled(&self, metadata: &log::Metadata<'_>) -> bool {
        if metadata.target().starts_with(env!("CARGO_CRATE_NAME")) {
            metadata.level() <= self.level
        } else {
            // DDS internals: only errors unless asked; they are rarely actionable.
            metadata.level() <= self.dds_level
        }
    }

    fn log(&self, record: &log::Record<'_>) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let now = super::std_msgs::Time::wall();
        if self.stderr {
            eprintln!(
                "[{}] [{}.{:09}] [{}]: {}",
                record.level(),
                now.sec,
                now.nanosec,
                self.logger_name,
                record.args()
            );
        }
        if !record.target().starts_with(env!("CARGO_CRATE_NAME")) {
            return;
        }
        let level = match record.level() {
            log::Level::Error => RosLevel::Error,
            log::Level::Warn => RosLevel::Warn,
            log::Level::Info => RosLevel::Info,
            _ => RosLevel::Debug,
        };
        if let Ok(guard) = self.rosout.lock()
            && let Some(handle) = guard.as_ref()
        {
            handle.rosout_raw(
                ros2_client::builtin_interfaces::Time::new(now.sec, now.nanosec),
                level,
                &self.logger_name,
                &record.args().to_string(),
                record.file().unwrap_or(""),
                record.module_path().unwrap_or(""),
                record.line().unwrap_or(0),
            );
        }
    }

    fn flush(&self) {}
}

static LOGGER: std::sync::OnceLock<Logger> = std::sync::OnceLock::new();

/// Routes `log` records to stderr and, once [`attach_rosout`] is called, to
/// `/rosout` under the rcl logger name (`ns.node`).
pub fn init_logging(setup: &NodeSetup) {
    let level = match setup.log_level {
        LogLevel::Debug => log::LevelFilter::Debug,
        LogLevel::Info => log::LevelFilter::Info,
        LogLevel::Warn => log::LevelFilter::Warn,
        LogLevel::Error | LogLevel::Fatal => log::LevelFilter::Error,
    };
    let logger_name = setup
        .fully_qualified_name()
        .trim_start_matches('/')
        .replace('/', ".");
    let dds_level = std::env::var("DARLING_DDS_LOG")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(log::LevelFilter::Error);
    let logger = LOGGER.get_or_init(|| Logger {
        level,
        dds_level,
        stderr: setup.stdout_logs,
        logger_name,
        rosout: Mutex::new(None),
    });
    if log::set_logger(logger).is_ok() {
        log::set_max_level(level.max(dds_level));
    }
}

/// Starts copying log records to the node's `/rosout` publisher.
pub fn attach_rosout(node: &Node) {
    if let Some(logger) = LOGGER.get()
        && let Ok(mut guard) = logger.rosout.lock()
    {
        *guard = Some(node.logging_handle());
    }
}

/// Resolves on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                log::warn!("cannot watch SIGTERM: {e}");
                std::future::pending::<()>().await;
            }
        }
    };
    tokio::select! {
        r = tokio::signal::ctrl_c() => {
            if let Err(e) = r {
                log::warn!("cannot watch SIGINT: {e}");
                std::future::pending::<()>().await;
            }
        }
        () = term => {}
    }
}

/// How often the liveness watch ([`participant_stopped`]) checks the DDS
/// participant.
pub const LIVENESS_PERIOD: Duration = Duration::from_secs(1);

/// How much longer than [`LIVENESS_PERIOD`] a check may come before the
/// time in between counts as a stop of the process (SIGSTOP, a debugger, a
/// frozen container, or a starved machine) rather than as running time.
pub const STOP_NOTICE: Duration = Duration::from_millis(500);

/// How long the participant's event loop may make no turn while the process
/// runs before the node calls its DDS machinery dead: 20 s. The loop turns
/// at least every 2 s even when idle (RustDDS's poll cap), so this is ten
/// missed turns; time the process stood still does not count.
pub const EVENT_LOOP_LIMIT: Duration = Duration::from_secs(20);

/// What one liveness check concludes.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// The DDS machinery runs.
    Alive,
    /// The process stood still this long between two checks and carries on.
    /// Its peers may have dropped it meanwhile (their lease is
    /// [`ANNOUNCEMENT_PERIOD`] × 5); they match it again from its next
    /// announcement (patch 0010 of `vendor/rustdds`), and publishers that
    /// re-send to a new reader fill the gap.
    Stood(Duration),
    /// The DDS machinery stopped: the node can no longer send or receive.
    Dead(String),
}

/// The liveness check's memory between checks: tells a process that was
/// not running (every thread stopped, so the check itself came late) from
/// a participant whose threads ended or whose event loop stopped turning
/// while the process ran.
#[derive(Debug, Default)]
pub struct Liveness {
    turns: u64,
    /// Running time since the event loop last turned.
    still_for: Duration,
}

impl Liveness {
    /// One check, `elapsed` after the previous one (which was meant to be
    /// `period` ago), seeing the participant's `running` threads and its
    /// event loop's `turns` so far.
    pub fn check(&mut self, running: bool, turns: u64, period: Duration, elapsed: Duration) -> Verdict {
        if !running {
            return Verdict::Dead("the DDS participant's event loop or discovery thread stopped".to_owned());
        }
        let moved = turns != self.turns;
        self.turns = turns;
        let late = elapsed.saturating_sub(period);
        if moved {
            self.still_for = Duration::ZERO;
        } else if late <= STOP_NOTICE {
            self.still_for += elapsed;
            if self.still_for > EVENT_LOOP_LIMIT {
                return Verdict::Dead(format!(
                    "the DDS participant's event loop made no turn in {:.0} s of running time",
                    self.still_for.as_secs_f64()
                ));
            }
        }
        if late > STOP_NOTICE {
            Verdict::Stood(late)
        } else {
            Verdict::Alive
        }
    }
}

/// Resolves, with the error to stop the node with, once the participant of
/// `context` stops working: its event loop or discovery thread ended, or
/// its event loop made no turn for [`EVENT_LOOP_LIMIT`] while the process
/// ran. A stop of the whole process, of any length, is logged and ridden
/// through.
///
/// A dead participant sends and receives nothing while the process looks
/// healthy; stopping with an error (exit code 1) lets a supervisor restart
/// the node. The checks run on a thread of their own, which a busy or
/// blocked node loop does not delay (the node's loop once lagged 7.7 s on a
/// loaded machine), but which a SIGSTOP or a debugger stops with every
/// other thread: it then wakes late, and that is how a stop is told.
pub fn participant_stopped(context: &Context) -> impl Future<Output = anyhow::Error> + use<> {
    type Shared = std::sync::Arc<std::sync::Mutex<Option<ros2_client::dds::rustdds::DomainParticipant>>>;
    /// Lends the participant to the watch's thread for as long as the
    /// returned future lives: dropping the future drops this handle of the
    /// participant there and then (a clean shutdown of the participant then
    /// follows the node's own order), and the thread ends at its next check.
    struct Lent(Shared);
    impl Drop for Lent {
        fn drop(&mut self) {
            let taken = self.0.lock().ok().and_then(|mut g| g.take());
            drop(taken);
        }
    }
    let lent = Lent(std::sync::Arc::new(std::sync::Mutex::new(Some(
        context.domain_participant().clone(),
    ))));
    let shared = std::sync::Arc::clone(&lent.0);
    let (tx, rx) = tokio::sync::oneshot::channel::<String>();
    let spawned = std::thread::Builder::new()
        .name("liveness watch".into())
        .spawn(move || {
            watch_liveness(
                || {
                    let g = shared.lock().ok()?;
                    let p = g.as_ref()?;
                    Some((p.background_threads_running(), p.event_loop_turns()))
                },
                tx,
            )
        });
    if let Err(e) = &spawned {
        log::warn!("cannot start the liveness watch (a dead participant goes unnoticed): {e}");
    }
    async move {
        let _lent = lent;
        match rx.await {
            Ok(why) => anyhow!(
                "{why}: this node can no longer send or receive; stopping so that it can be restarted"
            ),
            Err(_) => std::future::pending().await,
        }
    }
}

/// The liveness watch's thread: checks every [`LIVENESS_PERIOD`] until the
/// participant is dead (the reason sent on `tx`) or nobody listens any more
/// (`probe`, which gives whether the participant's threads run and its
/// event loop's turns, gives `None`).
fn watch_liveness(probe: impl Fn() -> Option<(bool, u64)>, tx: tokio::sync::oneshot::Sender<String>) {
    let mut liveness = Liveness::default();
    let mut last = std::time::Instant::now();
    while !tx.is_closed() {
        std::thread::sleep(LIVENESS_PERIOD);
        let now = std::time::Instant::now();
        let Some((running, turns)) = probe() else { return };
        let verdict = liveness.check(running, turns, LIVENESS_PERIOD, now - last);
        last = now;
        match verdict {
            Verdict::Alive => {}
            Verdict::Stood(d) => log::warn!(
                "this process stood still for {:.1} s (stopped, traced or starved); carrying on{}",
                d.as_secs_f64(),
                if d > ANNOUNCEMENT_PERIOD * 3 {
                    " (its DDS peers may have dropped it meanwhile; they match it again from its \
                     next announcement)"
                } else {
                    ""
                }
            ),
            Verdict::Dead(why) => {
                // A node that stopped listening meanwhile needs no reason.
                let _ = tx.send(why);
                return;
            }
        }
    }
}

/// Help text shared by both nodes' `--help`.
pub fn ros_args_help(node: &str, params: &[super::param_store::ParamSpec]) -> String {
    let mut s = format!(
        "usage: {node} [--ros-args [-r FROM:=TO] [-r __ns:=/NS] [-r __node:=NAME] \
         [-p NAME:=VALUE] [--params-file FILE.yaml] [--log-level LEVEL] [--disable-rosout-logs]]\n\n\
         Environment: ROS_DOMAIN_ID (0..232), ROS_AUTOMATIC_DISCOVERY_RANGE (SUBNET, LOCALHOST).\n\n\
         Parameters:\n"
    );
    for p in params {
        s.push_str(&format!(
            "  {:<22} {}{} (default {})\n",
            p.name,
            p.description,
            if p.read_only { " [start-up only]" } else { "" },
            super::param_store::display_value(&p.default)
        ));
    }
    s
}

/// Drives the node's spinner on the current `LocalSet`: the node only shows
/// in the ROS graph, and its built-in services only answer, while it spins.
/// Dropping the node stops it.
pub fn spawn_spinner(node: &mut Node) -> anyhow::Result<()> {
    let spinner = node
        .spinner()
        .map_err(|e| anyhow!("cannot start the spinner: {e:?}"))?;
    tokio::task::spawn_local(async move {
        if let Err(e) = spinner.spin().await {
            log::error!("spinner stopped: {e:?}");
        }
    });
    Ok(())
}

/// The whole `main` of a node binary: parses the ROS 2 command line (or
/// prints `--help`), sets up logging and the start-up parameters, then drives
/// `run` on a current-thread tokio runtime with a `LocalSet`.
///
/// Exit codes: 0 after a clean stop, 2 for a bad command line or parameter,
/// 1 for any other failure.
pub fn node_main<T, Fut>(
    name: &str,
    specs: fn() -> Vec<super::param_store::ParamSpec>,
    startup: fn(&NodeSetup) -> anyhow::Result<super::param_store::ParamStore>,
    run: impl FnOnce(NodeSetup, super::param_store::ParamStore) -> Fut,
) -> std::process::ExitCode
where
    Fut: std::future::Future<Output = anyhow::Result<T>>,
{
    use std::process::ExitCode;
    let parsed = super::args::parse(std::env::args().skip(1)).and_then(|a| {
        let help = a.help;
        a.resolve(name, &super::args::RosEnv::from_process(), |p| {
            std::fs::read_to_string(p)
        })
        .map(|s| (help, s))
    });
    let setup = match parsed {
        Ok((true, _)) => {
            print!("{}", ros_args_help(name, &specs()));
            return ExitCode::SUCCESS;
        }
        Ok((false, setup)) => setup,
        Err(e) => {
            eprintln!("{name}: {e}");
            return ExitCode::from(2);
        }
    };
    init_logging(&setup);
    let store = match startup(&setup) {
        Ok(store) => store,
        Err(e) => {
            eprintln!("{name}: {e:#}");
            return ExitCode::from(2);
        }
    };
    let rt = match tokio::runtime::Builder::new_current_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("{name}: cannot start the tokio runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let local = tokio::task::LocalSet::new();
    match local.block_on(&rt, run(setup, store)) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: {e:#}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Duration = LIVENESS_PERIOD;

    #[test]
    fn a_stop_of_any_length_is_ridden_through() {
        let mut l = Liveness::default();
        assert_eq!(l.check(true, 1, P, P), Verdict::Alive);
        // Every thread stopped: the check comes late and the loop made no turn.
        for stop in [3, 15, 600, 86_400] {
            let stop = Duration::from_secs(stop);
            assert_eq!(l.check(true, 1, P, P + stop), Verdict::Stood(stop));
        }
        // Back: the loop turns again.
        assert_eq!(l.check(true, 2, P, P), Verdict::Alive);
    }

    #[test]
    fn a_loop_that_stops_turning_while_the_process_runs_is_dead() {
        let mut l = Liveness::default();
        assert_eq!(l.check(true, 5, P, P), Verdict::Alive);
        let mut checks = 0;
        let why = loop {
            checks += 1;
            assert!(checks < 1000, "never reported");
            // Checks on time, the loop stands still; a stop in between does not count.
            let elapsed = if checks == 3 {
                P + Duration::from_secs(60)
            } else {
                P
            };
            match l.check(true, 5, P, elapsed) {
                Verdict::Dead(why) => break why,
                Verdict::Stood(_) => assert_eq!(checks, 3),
                Verdict::Alive => {}
            }
        };
        assert!(why.contains("no turn"), "{why}");
        // Twenty-one seconds of running time, the stop not among them.
        assert_eq!(checks, 22);
    }

    #[test]
    fn a_turn_resets_the_count_and_ended_threads_are_dead_at_once() {
        let mut l = Liveness::default();
        for turn in 0..100 {
            // Turning every 15 s of running time (a slow loop) is alive.
            let turns = turn / 15;
            assert_ne!(
                std::mem::discriminant(&l.check(true, turns, P, P)),
                std::mem::discriminant(&Verdict::Dead(String::new()))
            );
        }
        assert!(matches!(l.check(false, 100, P, P), Verdict::Dead(w) if w.contains("stopped")));
    }
}
