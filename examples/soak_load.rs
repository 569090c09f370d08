//! Load generators for the soak test (`scripts/soak.sh`): grasp-outcome
//! publishers paced open-loop at a fixed rate, and a feasibility-service
//! prober that calls at a fixed rate and records every call's latency next
//! to the node's /diagnostics.
//!
//! They are Rust (ros2-client), not rclpy, because on a 2-core machine one
//! rclpy publisher cannot hold 2,500 outcomes/s next to the node and a second
//! publisher, and an rclpy prober's own scheduling jitter under that load
//! would show up in the p99 that the soak compares; what the soak measures is
//! the node, so the clients should cost as little as possible.
//!
//! ```text
//! soak_load publish --source S --rate R --seconds T --start-at UNIX_MS --out FILE
//! soak_load probe   --rate R --out-calls FILE --out-diag FILE
//! ```
//!
//! A publisher's writer is reliable keep-all (the node's outcome QoS), so
//! its send window holds 8,192 samples the node has not acknowledged; the
//! node acknowledges only what it took, so when it falls behind a write
//! waits, as long as it takes (push-back), and the publisher falls behind
//! its schedule instead of dropping anything (`window_full_waits` in its
//! summary counts the writes that found the window full).
//!
//! Both run until SIGINT/SIGTERM after their work (a publisher must stay
//! alive until the node has every sample: a reliable writer that exits
//! takes its unacknowledged samples with it).

use std::cell::{Cell, RefCell};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::rc::Rc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use clap::{Parser, Subcommand};
use darling_grasp::gripper::selection_map_specs;
use darling_grasp::ros::msgs::{GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome};
use darling_grasp::ros::qos;
use darling_grasp::ros::std_msgs::{DiagnosticArray, Time};
use futures::StreamExt;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ros2_client::{
    Client, Context, Name, Node, NodeName, NodeOptions, Publisher, ServiceMapping, WriteError,
    dds::rustdds::DomainParticipantBuilder,
};

#[derive(Parser)]
#[command(about = "Load generators for scripts/soak.sh")]
struct Cli {
    /// DDS domain (the node's ROS_DOMAIN_ID).
    #[arg(long, default_value_t = 0)]
    domain: u16,
    #[command(subcommand)]
    mode: Mode,
}

#[derive(Subcommand)]
enum Mode {
    /// Publish `rate` outcomes a second for `seconds`, open loop.
    Publish {
        /// The outcomes' `source` (trial ids 1, 2, ... within it).
        #[arg(long)]
        source: String,
        /// Outcomes per second.
        #[arg(long)]
        rate: f64,
        /// How long to publish.
        #[arg(long)]
        seconds: f64,
        /// Start at this Unix time in milliseconds (after the node matched).
        #[arg(long)]
        start_at: u64,
        /// Outcome topic.
        #[arg(long, default_value = "/grasp_outcomes")]
        topic: String,
        /// Summary (key=value lines), written when publishing ends.
        #[arg(long)]
        out: PathBuf,
        /// Seed of the outcome stream.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Call the feasibility service `rate` times a second until stopped,
    /// recording each call, and follow /diagnostics.
    Probe {
        /// Calls per second.
        #[arg(long)]
        rate: f64,
        /// Clients used in turn, so a slow answer does not delay the next call.
        #[arg(long, default_value_t = 4)]
        clients: usize,
        /// Per call: send time (Unix µs), latency (µs), start lag (µs), status.
        #[arg(long)]
        out_calls: PathBuf,
        /// Per /diagnostics message: time (Unix µs) and the node's counters.
        #[arg(long)]
        out_diag: PathBuf,
        /// Service name.
        #[arg(long, default_value = "/grasp_feasibility")]
        service: String,
    },
}

fn unix_us() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

fn spinning_node(domain: u16, name: &str) -> anyhow::Result<(Node, Context)> {
    let participant = DomainParticipantBuilder::new(domain)
        .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
        .build()
        .map_err(|e| anyhow::anyhow!("participant: {e:?}"))?;
    let context =
        Context::from_domain_participant(participant).map_err(|e| anyhow::anyhow!("context: {e:?}"))?;
    let mut node = context
        .new_node(
            NodeName::new("/", name).map_err(|e| anyhow::anyhow!("{e:?}"))?,
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .map_err(|e| anyhow::anyhow!("node: {e:?}"))?;
    let spinner = node.spinner().map_err(|e| anyhow::anyhow!("spinner: {e:?}"))?;
    tokio::task::spawn_local(async move {
        let _ = spinner.spin().await;
    });
    Ok((node, context))
}

/// A valid outcome of a random map, as a robot would report it.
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
        stamp: Time::now(),
        source: source.into(),
        trial_id: id,
        orientation: spec.orientation.clone(),
        approach: spec.approach.clone(),
        object_extents: e.to_vec(),
        success: e[0] < 0.038 && rng.random_bool(0.9),
    }
}

/// Publishes `message`, waiting as long as the reliable send window stays
/// full (the node acknowledges only what it took: push-back). Returns how
/// many times the write found the window full.
async fn publish_waiting(publisher: &Publisher<GraspOutcome>, message: GraspOutcome) -> Result<u64, String> {
    let mut message = message;
    let mut waits = 0;
    loop {
        match publisher.async_publish(message).await {
            Ok(()) => return Ok(waits),
            Err(WriteError::WouldBlock { data }) => {
                message = data;
                waits += 1;
            }
            Err(e) => return Err(format!("{e:?}")),
        }
    }
}

async fn shutdown() {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        () = async { match &mut term { Some(t) => { t.recv().await; } None => std::future::pending().await } } => {}
    }
}

#[allow(clippy::too_many_arguments)]
async fn publish(
    domain: u16,
    source: String,
    rate: f64,
    seconds: f64,
    start_at: u64,
    topic: String,
    out: PathBuf,
    seed: u64,
) -> anyhow::Result<()> {
    let (mut node, _context) = spinning_node(domain, &format!("soak_pub_{source}"))?;
    let t = node
        .create_topic(
            &Name::parse(&topic).map_err(|e| anyhow::anyhow!("{e:?}"))?,
            GraspOutcome::type_name(),
            &qos::outcomes(),
        )
        .map_err(|e| anyhow::anyhow!("topic: {e:?}"))?;
    let publisher = node
        .create_publisher::<GraspOutcome>(&t, Some(qos::outcomes()))
        .map_err(|e| anyhow::anyhow!("publisher: {e:?}"))?;
    tokio::time::timeout(Duration::from_secs(30), publisher.wait_for_subscription(&node))
        .await
        .map_err(|_| anyhow::anyhow!("no subscriber on {topic} within 30 s"))?;
    let wait_ms = start_at.saturating_sub(unix_us() / 1000);
    tokio::time::sleep(Duration::from_millis(wait_ms)).await;

    let total = (rate * seconds).round() as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut sent, mut failed, mut max_behind, mut waits) = (0u64, 0u64, 0u64, 0u64);
    let started_us = unix_us();
    let start = Instant::now();
    // A 1 ms tick that publishes whatever is due: the schedule is a
    // function of the clock only (open loop), so a slow publish makes the
    // next tick publish more rather than the rate drop.
    let mut tick = tokio::time::interval(Duration::from_millis(1));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut attempted = 0u64;
    while attempted < total {
        tick.tick().await;
        let due = ((start.elapsed().as_secs_f64() * rate) as u64).min(total);
        max_behind = max_behind.max(due.saturating_sub(attempted));
        while attempted < due {
            attempted += 1;
            match publish_waiting(&publisher, outcome(&mut rng, &source, attempted)).await {
                Ok(w) => {
                    sent += 1;
                    waits += w;
                }
                Err(e) => {
                    failed += 1;
                    if failed <= 10 {
                        eprintln!("soak_load: publish {attempted} failed: {e}");
                    }
                }
            }
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let ended_us = unix_us();
    let mut f = BufWriter::new(File::create(&out)?);
    writeln!(f, "source={source}")?;
    writeln!(f, "target_rate={rate}")?;
    writeln!(f, "attempted={attempted}")?;
    writeln!(f, "sent={sent}")?;
    writeln!(f, "failed={failed}")?;
    writeln!(f, "seconds={elapsed:.3}")?;
    writeln!(f, "achieved_rate={:.1}", sent as f64 / elapsed)?;
    writeln!(f, "max_behind={max_behind}")?;
    writeln!(f, "window_full_waits={waits}")?;
    writeln!(f, "start_us={started_us}")?;
    writeln!(f, "end_us={ended_us}")?;
    f.flush()?;
    drop(f);
    // Keep the writer alive, repairing, until told to go.
    shutdown().await;
    drop(publisher);
    tokio::time::sleep(Duration::from_millis(100)).await;
    Ok(())
}

async fn probe(
    domain: u16,
    rate: f64,
    clients: usize,
    out_calls: PathBuf,
    out_diag: PathBuf,
    service: String,
) -> anyhow::Result<()> {
    let (mut node, _context) = spinning_node(domain, "soak_probe")?;
    let name = Name::parse(&service).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let mut pool: Vec<Client<GraspFeasibilityRequest, GraspFeasibilityResponse>> = Vec::new();
    for _ in 0..clients.max(1) {
        pool.push(
            node.create_client(
                ServiceMapping::Enhanced,
                &name,
                &GraspFeasibilityResponse::service_type_name(),
                qos::services(),
                qos::services(),
            )
            .map_err(|e| anyhow::anyhow!("client: {e:?}"))?,
        );
    }
    let t = node
        .create_topic(
            &Name::parse("/diagnostics").map_err(|e| anyhow::anyhow!("{e:?}"))?,
            DiagnosticArray::type_name(),
            &qos::status(),
        )
        .map_err(|e| anyhow::anyhow!("topic: {e:?}"))?;
    let diag_sub = node
        .create_subscription::<DiagnosticArray>(&t, Some(qos::status()))
        .map_err(|e| anyhow::anyhow!("subscription: {e:?}"))?;

    let diag_out = Rc::new(RefCell::new(BufWriter::new(File::create(&out_diag)?)));
    writeln!(
        diag_out.borrow_mut(),
        "unix_us,outcomes_accepted,journal_seq,commit_backlog,outcomes_rejected,rebuilds,building"
    )?;
    let diag_task = {
        let diag_out = Rc::clone(&diag_out);
        tokio::task::spawn_local(async move {
            let mut stream = Box::pin(diag_sub.async_stream());
            while let Some(r) = stream.next().await {
                let Ok((msg, _)) = r else { continue };
                let value = |status: &darling_grasp::ros::std_msgs::DiagnosticStatus, key: &str| {
                    status
                        .values
                        .iter()
                        .find(|kv| kv.key == key)
                        .map(|kv| kv.value.clone())
                        .unwrap_or_default()
                };
                let Some(node_status) = msg.status.first() else {
                    continue;
                };
                let (mut rebuilds, mut building) = (0u64, 0u64);
                for m in &msg.status[1..] {
                    rebuilds += value(m, "rebuilds").parse::<u64>().unwrap_or(0);
                    building += u64::from(value(m, "rebuilding") == "true");
                }
                let line = format!(
                    "{},{},{},{},{},{rebuilds},{building}",
                    unix_us(),
                    value(node_status, "outcomes_accepted"),
                    value(node_status, "journal_seq"),
                    value(node_status, "commit_backlog"),
                    value(node_status, "outcomes_rejected"),
                );
                let mut w = diag_out.borrow_mut();
                let _ = writeln!(w, "{line}");
                let _ = w.flush();
            }
        })
    };

    for c in &pool {
        tokio::time::timeout(Duration::from_secs(30), c.wait_for_service(&node))
            .await
            .map_err(|_| anyhow::anyhow!("no {service} within 30 s"))?;
    }
    let calls_out = Rc::new(RefCell::new(BufWriter::new(File::create(&out_calls)?)));
    writeln!(
        calls_out.borrow_mut(),
        "send_unix_us,latency_us,start_lag_us,status"
    )?;
    let stop = Rc::new(Cell::new(false));
    let period = Duration::from_secs_f64(1.0 / rate);
    let stride = period * u32::try_from(pool.len()).unwrap_or(1);
    let start = Instant::now() + Duration::from_millis(200);
    let mut tasks = Vec::new();
    for (i, client) in pool.into_iter().enumerate() {
        let calls_out = Rc::clone(&calls_out);
        let stop = Rc::clone(&stop);
        let first = start + period * u32::try_from(i).unwrap_or(0);
        tasks.push(tokio::task::spawn_local(async move {
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + i as u64);
            let mut due = first;
            while !stop.get() {
                tokio::time::sleep_until(due.into()).await;
                let mut e = [
                    rng.random_range(0.005..0.08),
                    rng.random_range(0.005..0.08),
                    rng.random_range(0.005..0.08),
                ];
                e.sort_by(f64::total_cmp);
                let req = GraspFeasibilityRequest {
                    object_extents: e.to_vec(),
                    ..Default::default()
                };
                let lag = Instant::now().saturating_duration_since(due);
                let sent_us = unix_us();
                let t0 = Instant::now();
                let r = tokio::time::timeout(Duration::from_secs(2), client.async_call_service(req)).await;
                let latency = t0.elapsed();
                let status = match r {
                    Ok(Ok(resp)) if resp.status == GraspFeasibilityResponse::STATUS_OK => "ok",
                    Ok(Ok(_)) => "refused",
                    Ok(Err(_)) => "error",
                    Err(_) => "timeout",
                };
                let _ = writeln!(
                    calls_out.borrow_mut(),
                    "{sent_us},{},{},{status}",
                    latency.as_micros(),
                    lag.as_micros()
                );
                // The schedule is fixed in advance (open loop): a call
                // that overran its slot starts the next one late, and the
                // lag is recorded.
                due += stride;
            }
        }));
    }
    shutdown().await;
    stop.set(true);
    for t in tasks {
        t.abort();
        let _ = t.await;
    }
    diag_task.abort();
    let _ = diag_task.await;
    calls_out.borrow_mut().flush()?;
    diag_out.borrow_mut().flush()?;
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    tokio::task::LocalSet::new().block_on(&rt, async move {
        match cli.mode {
            Mode::Publish {
                source,
                rate,
                seconds,
                start_at,
                topic,
                out,
                seed,
            } => publish(cli.domain, source, rate, seconds, start_at, topic, out, seed).await,
            Mode::Probe {
                rate,
                clients,
                out_calls,
                out_diag,
                service,
            } => probe(cli.domain, rate, clients, out_calls, out_diag, service).await,
        }
    })
}
