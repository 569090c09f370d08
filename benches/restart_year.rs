//! Restart time of the feasibility node after a year of trials at one trial
//! per second (31,536,000 outcomes), with a full journal replay over the
//! same database as the baseline measured in the same run.
//!
//! 1. Builds a state database through the persist API the node uses: the
//!    node's default learning parameters and `snapshot_every` (read from its
//!    parameter declarations, so they cannot drift from the node's), one
//!    `Entry::Params` first as a fresh node journals it, then every outcome
//!    admitted and learned as the node does (`admit`, commit, then
//!    `apply_committed`), and a snapshot whenever `snapshot_every` entries
//!    were applied since the last. The outcomes are the simulated gripper's
//!    at its defaults (`gripper_sim` parameters: URDF gripper, all nine
//!    orientation/approach pairs chosen uniformly, the object distribution,
//!    seed, source name, the finger jammed after `jam_after_trials`), with
//!    trial ids from a fixed base so the database is reproducible.
//!    Commits hold 10,000 entries: at one trial per second the node commits
//!    one entry per transaction, which writes the same rows, only slower.
//!    Trees are not built while building: they are not part of the durable
//!    state (a restore builds them over the restored stores).
//! 2. Times the node's restart path several times: from opening the database
//!    (`StateDb::open`, as `persistence::open` does) to `restore` returning
//!    the state with every map's tree built: first with the database in the
//!    page cache (a restart of the process after a crash), then as many
//!    times with the database file's pages dropped from the cache before
//!    each (as after a reboot: the snapshot and the journal suffix are read
//!    from disk).
//! 3. Times `replay_journal` (every entry from the first, trees built at the
//!    end) once over the same database, and checks that both give the same
//!    stores bit for bit.
//!
//! The last periodic snapshot of a year is at entry 31,500,000, so the
//! restart replays the 36,001 entries after it: the state after a kill or a
//! power cut (a clean shutdown writes a snapshot, leaving nothing to replay).
//!
//! Environment: `DARLING_RESTART_OUTCOMES` (default 31,536,000) for quicker
//! runs, `DARLING_RESTART_REPS` (default 5) restart repetitions,
//! `DARLING_RESTART_DIR` a directory for the database (default: a temporary
//! directory, deleted at the end; a given directory is kept and a database
//! already in it with the wanted number of outcomes is reused instead of
//! being built again). Run with
//! `cargo bench --bench restart_year`.

use std::error::Error;
use std::path::Path;
use std::time::Instant;

use darling_grasp::persist::{Entry, StateDb};
use darling_grasp::ros::feasibility::params::{learner_params, specs as feasibility_specs};
use darling_grasp::ros::feasibility::restore::{fresh, replay_journal, restore};
use darling_grasp::ros::feasibility::state::FeasibilityState;
use darling_grasp::ros::feasibility::writer::Pending;
use darling_grasp::ros::gripper_sim::params::specs as gripper_sim_specs;
use darling_grasp::ros::gripper_sim::sim::{GripperSim, parse_combinations};
use darling_grasp::ros::gripper_sim::urdf::load_gripper;
use darling_grasp::ros::param_store::ParamStore;

/// A year of trials at one per second.
const YEAR: u64 = 365 * 24 * 3600;
/// Entries per commit while building.
const BATCH: usize = 10_000;
/// Trial ids start after this (2026-01-01T00:00:00Z in microseconds, as
/// `trial_id_base = -1` would number a simulator started then).
const TRIAL_ID_BASE: u64 = 1_767_225_600_000_000;

type Result<T> = std::result::Result<T, Box<dyn Error>>;

fn env_u64(name: &str, default: u64) -> Result<u64> {
    match std::env::var(name) {
        Ok(v) => Ok(v
            .replace('_', "")
            .parse()
            .map_err(|e| format!("{name}={v}: {e}"))?),
        Err(_) => Ok(default),
    }
}

fn main() -> Result<()> {
    let outcomes = env_u64("DARLING_RESTART_OUTCOMES", YEAR)?;
    let reps = env_u64("DARLING_RESTART_REPS", 5)?.max(1);
    let temp;
    let dir = match std::env::var_os("DARLING_RESTART_DIR") {
        Some(d) => std::path::PathBuf::from(d),
        None => {
            temp = tempfile::tempdir()?;
            temp.path().to_owned()
        }
    };
    println!(
        "restart_year: {outcomes} outcomes, {reps} restarts, state in {}",
        dir.display()
    );

    let maps = fresh()?.maps_fingerprint();
    let reused = match StateDb::open_read_only(&dir, Some(&maps)) {
        Ok(db) => db.last_seq()? == outcomes + 1,
        Err(_) => false,
    };
    if reused {
        println!("build: reusing the database already there");
    } else {
        let started = Instant::now();
        let snapshots = build(&dir, outcomes)?;
        println!(
            "build: {outcomes} outcomes, {snapshots} snapshots written, {:.1} s ({:.0} outcomes/s)",
            started.elapsed().as_secs_f64(),
            outcomes as f64 / started.elapsed().as_secs_f64()
        );
    }
    println!("database on disk: {}", disk_size(&dir)?);

    let (mut warm, restored, seq) = restarts(&dir, reps, false)?;
    let (median, max) = median_max(&mut warm);
    println!("restart, warm page cache (open + restore, trees built): median {median:.3} s, max {max:.3} s");
    match restarts(&dir, reps, true) {
        Ok((mut cold, ..)) => {
            let (median, max) = median_max(&mut cold);
            println!(
                "restart, database file evicted from the page cache first: median {median:.3} s, max {max:.3} s"
            );
        }
        Err(e) => println!("restart from a cold page cache: not measured ({e})"),
    }
    let stored: usize = restored.map_report().iter().map(|m| m.stored).sum();
    println!(
        "restored: {stored} exemplars in {} maps, {} sources; one snapshot is {} bytes",
        restored.maps().maps().len(),
        restored.sources_tracked(),
        restored.snapshot(seq).encode().len()
    );

    let started = Instant::now();
    let db = StateDb::open(&dir, &maps)?;
    let (replayed, n) = replay_journal(&db)?;
    let full = started.elapsed().as_secs_f64();
    println!(
        "full journal replay ({n} entries, trees built): {full:.1} s; {:.0}x the median restart",
        full / median
    );
    if replayed.snapshot(seq).encode() != restored.snapshot(seq).encode() {
        return Err("the restored state differs from the full replay".into());
    }
    println!("restored state equals the full replay: yes");
    Ok(())
}

/// Times `reps` restarts as the node does them: from opening the database to
/// the restored state with its trees. With `cold`, the database file's pages
/// are dropped from the page cache before each (`dd iflag=nocache count=0`,
/// which asks the kernel to drop that file's cached pages only), as after a
/// reboot. Returns the times and the last restored state.
fn restarts(dir: &Path, reps: u64, cold: bool) -> Result<(Vec<f64>, FeasibilityState, u64)> {
    let mut times = Vec::new();
    let mut restored = None;
    for rep in 0..reps {
        if cold {
            evict(&dir.join("state.sqlite3"))?;
        }
        let started = Instant::now();
        // What `persistence::open` does before it spawns the writer.
        let fingerprint = fresh()?.maps_fingerprint();
        let db = StateDb::open(dir, &fingerprint)?;
        let r = restore(&db)?;
        let t = started.elapsed().as_secs_f64();
        println!(
            "restart {}{}: {t:.3} s (snapshot at entry {}, {} entries replayed, {} outcomes, {} skipped)",
            rep + 1,
            if cold { " (cold)" } else { "" },
            r.snapshot_seq.map_or("none".to_owned(), |s| s.to_string()),
            r.replayed,
            r.state.counters.accepted,
            r.skipped.len()
        );
        if !r.skipped.is_empty() {
            return Err(format!("snapshots passed over: {:?}", r.skipped).into());
        }
        times.push(t);
        restored = Some((r.state, r.seq));
    }
    let (state, seq) = restored.ok_or("no restart")?;
    Ok((times, state, seq))
}

/// Drops `file`'s pages from the page cache (nothing else's).
fn evict(file: &Path) -> Result<()> {
    let status = std::process::Command::new("dd")
        .arg(format!("if={}", file.display()))
        .args(["iflag=nocache", "count=0", "status=none"])
        .status()?;
    if !status.success() {
        return Err(format!("dd iflag=nocache failed: {status}").into());
    }
    Ok(())
}

fn median_max(times: &mut [f64]) -> (f64, f64) {
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[times.len() - 1])
}

/// Journals `outcomes` trials of the simulated gripper like the node would,
/// snapshotting at the node's default cadence; returns the snapshots written.
fn build(dir: &Path, outcomes: u64) -> Result<u64> {
    let node = ParamStore::new(feasibility_specs());
    let params = learner_params(&node, &[])?;
    let snapshot_every = node.i64("snapshot_every").ok_or("no snapshot_every")? as u64;
    let sim_params = ParamStore::new(gripper_sim_specs());
    let gripper = load_gripper(Path::new(sim_params.string("urdf_path").unwrap_or_default()))?;
    let combos = parse_combinations(sim_params.strings("combinations").unwrap_or_default())?;
    let mut sim = GripperSim::new(
        gripper,
        combos,
        sim_params.f64("p_flip").unwrap_or(0.0),
        sim_params.i64("seed").unwrap_or(1) as u64,
        sim_params.string("source").unwrap_or("gripper_sim").to_owned(),
        1,
    )?;
    sim.number_trials_after(TRIAL_ID_BASE);
    let jam_after = sim_params.i64("jam_after_trials").unwrap_or(0) as u64;

    let mut state = FeasibilityState::new(params.clone())?;
    let mut db = StateDb::open(dir, &state.maps_fingerprint())?;
    if db.last_seq()? != 0 {
        return Err(format!("{}: holds another journal; remove it first", db.path().display()).into());
    }
    let mut pending = Pending::after(0, std::time::Duration::ZERO);
    pending.push(Entry::Params(params));
    let (mut applied, mut last_snapshot, mut snapshots) = (0, 0, 0);
    let started = Instant::now();
    let mut sent = 0;
    while sent < outcomes || pending.backlog() > 0 {
        while sent < outcomes && pending.backlog() < BATCH {
            let (outcome, _) = sim.next_outcome(jam_after);
            sent += 1;
            let admitted = state.admit(&outcome).map_err(|r| format!("trial {sent}: {r}"))?;
            pending.push(Entry::Outcome(admitted));
        }
        let batch = pending
            .take_batch_now(std::time::Instant::now())
            .expect("nothing in flight");
        db.append(&batch)?;
        pending.landed();
        for (seq, entry) in &batch {
            // The rebuild jobs are dropped: trees are not durable state.
            drop(state.apply_committed(entry));
            applied = *seq;
        }
        if applied - last_snapshot >= snapshot_every {
            db.save_snapshot(&state.snapshot(applied))?;
            last_snapshot = applied;
            snapshots += 1;
        }
        if sent % 1_000_000 < BATCH as u64 {
            eprintln!(
                "  {sent} outcomes, {:.0} s, {:.0}/s",
                started.elapsed().as_secs_f64(),
                sent as f64 / started.elapsed().as_secs_f64()
            );
        }
    }
    Ok(snapshots)
}

/// Size of the database files (main file, and the write-ahead log and its
/// index while they exist).
fn disk_size(dir: &Path) -> Result<String> {
    let mut parts = Vec::new();
    let mut total = 0;
    for name in ["state.sqlite3", "state.sqlite3-wal", "state.sqlite3-shm"] {
        if let Ok(m) = std::fs::metadata(dir.join(name)) {
            total += m.len();
            parts.push(format!("{name} {}", m.len()));
        }
    }
    Ok(format!(
        "{total} bytes = {:.2} GiB ({})",
        total as f64 / f64::from(1 << 30),
        parts.join(", ")
    ))
}
