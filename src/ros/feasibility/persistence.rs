//! The node's durable state: where it lives, opening and restoring it at
//! start, and the bookkeeping of what is committed and applied.
//!
//! The contract (docs/STATE.md): an outcome is learned — and counted
//! in /diagnostics as `outcomes_accepted` — only after the transaction that
//! journals it has committed with fsync. Parameter changes are journaled the
//! same way, in the same order, so a replay of the journal reproduces every
//! store exactly.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::anyhow;
use ros2_client::ParameterValue;
use tokio::sync::mpsc;

use super::restore::restore;
use super::state::FeasibilityState;
use super::writer::{Done, Pending, Writer};
use crate::core::LearnerValidParams;
use crate::core::fleet::FleetValidParams;
use crate::persist::{Entry, StateDb};
use crate::ros::param_store::ParamStore;

/// Commit bookkeeping of a running node.
pub struct Durability {
    /// The writer thread; `None` when `persist` is false.
    pub writer: Option<Writer>,
    /// Entries admitted and not yet applied.
    pub pending: Pending,
    /// Last entry applied to the state.
    pub applied: u64,
    snapshot_every: u64,
    last_snapshot: u64,
}

impl Durability {
    /// A snapshot to write now, when `snapshot_every` entries were applied since the last.
    pub fn snapshot_due(&mut self, state: &FeasibilityState, force: bool) {
        let Some(writer) = &self.writer else { return };
        let since = self.applied - self.last_snapshot;
        if since > 0 && (force || since >= self.snapshot_every) {
            // Trial ids admitted but not yet committed are held apart from
            // the committed ones, so this is the state after entry `applied`.
            let snapshot = state.snapshot(self.applied);
            writer.snapshot(snapshot);
            self.last_snapshot = self.applied;
        }
    }
}

/// The opened state: restored learner, commit bookkeeping, and the writer's reports.
pub struct Opened {
    /// The learner state, trees built.
    pub state: FeasibilityState,
    /// Commit bookkeeping.
    pub durability: Durability,
    /// The writer's reports (never yields when `persist` is false).
    pub done: mpsc::UnboundedReceiver<Done>,
    /// The state directory in use.
    pub dir: Option<PathBuf>,
}

/// `$XDG_DATA_HOME/darling_grasp/<node>` (or `~/.local/share/...`), one
/// directory per fully qualified node name, so two nodes never share one.
pub fn default_state_dir(fqn: &str) -> PathBuf {
    let base = std::env::var_os("XDG_DATA_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
        .unwrap_or_else(|| PathBuf::from("."));
    base.join("darling_grasp").join(fqn.trim_start_matches('/'))
}

/// The state directory the parameters ask for, `None` for no persistence.
pub fn state_dir(store: &ParamStore, fqn: &str) -> Option<PathBuf> {
    if matches!(store.get("persist"), Some(ParameterValue::Boolean(false))) {
        return None;
    }
    match store.string("state_dir") {
        Some(d) if !d.is_empty() => Some(PathBuf::from(d)),
        _ => Some(default_state_dir(fqn)),
    }
}

/// Opens and restores the state, or starts empty without persistence.
/// Start-up parameters (learning and `departure_z`) that differ from the
/// restored ones are journaled as a change, so they apply from here on.
pub fn open(
    store: &ParamStore,
    fqn: &str,
    startup: LearnerValidParams,
    fleet: FleetValidParams,
) -> anyhow::Result<Opened> {
    let every = u64::try_from(store.i64("snapshot_every").unwrap_or(50_000)).unwrap_or(50_000);
    let interval = super::params::commit_interval(store);
    let max_sources = super::params::max_sources(store).map_err(|e| anyhow!(e))?;
    let Some(dir) = state_dir(store, fqn) else {
        // No writer: the channel only ever reports that it is closed.
        let (_, done) = mpsc::unbounded_channel();
        log::info!("persist is false: the learned state lives in memory only");
        let mut state =
            FeasibilityState::new(startup).map_err(|e| anyhow!("cannot build the selection maps: {e}"))?;
        state.set_max_sources(max_sources);
        state.set_fleet_params(fleet);
        return Ok(Opened {
            state,
            durability: Durability {
                writer: None,
                pending: Pending::after(0, interval),
                applied: 0,
                snapshot_every: every,
                last_snapshot: 0,
            },
            done,
            dir: None,
        });
    };
    let started = Instant::now();
    let fingerprint = super::restore::fresh()?.maps_fingerprint();
    let db = StateDb::open(&dir, &fingerprint).map_err(|e| anyhow!("cannot open the state: {e}"))?;
    let mut restored = restore(&db).map_err(|e| anyhow!("cannot restore the state: {e}"))?;
    restored.state.set_max_sources(max_sources);
    if restored.state.sources_tracked() >= max_sources.get() {
        log::warn!(
            "{} sources are tracked, max_sources is {max_sources}: outcomes from new sources are refused",
            restored.state.sources_tracked()
        );
    }
    for s in &restored.skipped {
        log::warn!(
            "{}: passed over the {s}; the journal replaces it",
            db.path().display()
        );
    }
    log::info!(
        "restored {} outcomes from {} in {:.3} s (snapshot at entry {}, {} entries replayed)",
        restored.state.counters.accepted,
        db.path().display(),
        started.elapsed().as_secs_f64(),
        restored.snapshot_seq.map_or("none".to_owned(), |s| s.to_string()),
        restored.replayed
    );
    let mut pending = Pending::after(restored.seq, interval);
    if restored.seq == 0 || restored.state.params() != &startup {
        pending.push(Entry::Params(startup));
    }
    if restored.seq == 0 || restored.state.fleet().params() != &fleet {
        pending.push(Entry::Fleet(fleet));
    }
    let (writer, done) = Writer::spawn(db).map_err(|e| anyhow!("cannot start the state writer: {e}"))?;
    Ok(Opened {
        state: restored.state,
        durability: Durability {
            writer: Some(writer),
            pending,
            applied: restored.seq,
            snapshot_every: every,
            last_snapshot: restored.snapshot_seq.unwrap_or(0),
        },
        done,
        dir: Some(dir),
    })
}
