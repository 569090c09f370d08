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

/// How often [`dds_stopped`] checks the DDS threads.
pub const LIVENESS_PERIOD: Duration = Duration::from_secs(1);

/// The longest the process may stand still (SIGSTOP, a debugger, a frozen
/// container) and still carry on: 6 s, the lease (five
/// [`ANNOUNCEMENT_PERIOD`]s) less the two periods its last announcement may
/// have been sent before the stop and a margin.
///
/// A peer that heard nothing from the node for its lease drops it, and a
/// RustDDS peer does not learn the endpoints of a participant with the same
/// identity again when it comes back (it has read them once), so the node
/// would answer no one. After a longer stop the node stops with an error so
/// that its supervisor starts it afresh (a new identity); its durable state
/// and the publishers' re-sending lose nothing. Shorter stops (and ptrace
/// attaches, EINTR anywhere) it rides through.
pub const STALL_LIMIT: Duration = Duration::from_secs(6);

/// Resolves, with the error to stop the node with, once `running` (checked
/// every `period`) says the DDS machinery stopped, or once two checks are
/// further apart than `stall_limit` (the process stood still).
///
/// A participant whose event loop or discovery thread has ended sends and
/// receives nothing, while the process looks healthy; stopping with an error
/// (exit code 1) lets a supervisor restart the node.
pub async fn dds_stopped(
    running: impl Fn() -> bool,
    period: Duration,
    stall_limit: Duration,
) -> anyhow::Error {
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut last = std::time::Instant::now();
    loop {
        tick.tick().await;
        let stood_still = last.elapsed();
        last = std::time::Instant::now();
        if !running() {
            return anyhow!(
                "the DDS participant's event loop stopped: this node can no longer send or \
                 receive; stopping so that it can be restarted"
            );
        }
        if stood_still > stall_limit {
            return anyhow!(
                "this process stood still for {:.1} s (stopped or traced), longer than {} s: its \
                 DDS peers have dropped it and would not match it again; stopping so that it can \
                 be restarted (nothing committed is lost; re-sent outcomes are learned)",
                stood_still.as_secs_f64(),
                stall_limit.as_secs()
            );
        }
    }
}

/// [`dds_stopped`] for the participant of `context`.
pub fn participant_stopped(context: &Context) -> impl Future<Output = anyhow::Error> + use<> {
    let participant = context.domain_participant().clone();
    dds_stopped(
        move || participant.background_threads_running(),
        LIVENESS_PERIOD,
        STALL_LIMIT,
    )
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
    use std::{cell::Cell, rc::Rc};

    use super::*;

    #[test]
    fn dds_stopped_resolves_once_the_threads_stop_and_not_before() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .expect("runtime");
        rt.block_on(async {
            let running = Rc::new(Cell::new(true));
            let probe = Rc::clone(&running);
            let checks = Rc::new(Cell::new(0u32));
            let counted = Rc::clone(&checks);
            let watch = dds_stopped(
                move || {
                    counted.set(counted.get() + 1);
                    probe.get()
                },
                Duration::from_millis(5),
                Duration::from_secs(3600),
            );
            tokio::pin!(watch);
            // While running it checks again and again and never resolves.
            while checks.get() < 20 {
                assert!(
                    tokio::time::timeout(Duration::from_millis(50), &mut watch)
                        .await
                        .is_err(),
                    "resolved while running"
                );
            }
            running.set(false);
            let err = tokio::time::timeout(Duration::from_secs(30), &mut watch)
                .await
                .expect("a stopped participant is reported");
            assert!(err.to_string().contains("event loop stopped"), "{err}");

            // A stop of the whole thread longer than the limit is reported too.
            let checks = Rc::new(Cell::new(0u32));
            let counted = Rc::clone(&checks);
            let watch = dds_stopped(
                move || {
                    counted.set(counted.get() + 1);
                    if counted.get() == 10 {
                        std::thread::sleep(Duration::from_millis(300));
                    }
                    true
                },
                Duration::from_millis(5),
                Duration::from_millis(200),
            );
            let err = tokio::time::timeout(Duration::from_secs(30), watch)
                .await
                .expect("a stall is reported");
            assert!(err.to_string().contains("stood still"), "{err}");
            assert!(checks.get() >= 11, "reported before the stall: {}", checks.get());
        });
    }
}
