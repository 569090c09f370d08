//! Restores the feasibility state from a state database: the newest intact
//! snapshot plus the journal entries after it, then one tree per map built
//! over the restored store. [`replay_journal`] is the reference it must
//! equal: every committed entry replayed from the first.

use super::state::FeasibilityState;
use crate::core::LearnerValidParams;
use crate::persist::{PersistError, StateDb};

/// What a restore found.
pub struct Restored {
    /// The state, trees built.
    pub state: FeasibilityState,
    /// Last journal entry applied (0 for an empty journal).
    pub seq: u64,
    /// The snapshot it started from, if any.
    pub snapshot_seq: Option<u64>,
    /// Journal entries replayed after the snapshot.
    pub replayed: u64,
    /// Snapshots passed over, with the reason (each is a warning: the journal
    /// still holds everything they did).
    pub skipped: Vec<String>,
}

/// Newest intact snapshot + journal suffix. A damaged snapshot is passed
/// over for an older one (or the start of the journal); a damaged journal
/// entry is an error.
pub fn restore(db: &StateDb) -> Result<Restored, PersistError> {
    let last = db.last_seq()?;
    let mut skipped = Vec::new();
    let start = db.first_snapshot(|stored| {
        let checked = stored.snapshot.and_then(|s| {
            if s.seq > last {
                return Err(format!("covers entry {} but the journal ends at {last}", s.seq));
            }
            FeasibilityState::from_snapshot(&s).map(|state| (s.seq, state))
        });
        checked
            .map_err(|reason| skipped.push(format!("snapshot at entry {}: {reason}", stored.seq)))
            .ok()
    })?;
    let snapshot_seq = start.as_ref().map(|(seq, _)| *seq);
    let (from, mut state) = match start {
        Some(found) => found,
        None => (0, fresh()?),
    };
    let replayed = db.for_each_entry(from, |_, entry| state.replay(&entry))?;
    state.rebuild_all_now();
    Ok(Restored {
        state,
        seq: from + replayed,
        snapshot_seq,
        replayed,
        skipped,
    })
}

/// The reference state: every journal entry replayed from the first, trees
/// built over the final stores.
pub fn replay_journal(db: &StateDb) -> Result<(FeasibilityState, u64), PersistError> {
    let mut state = fresh()?;
    let n = db.for_each_entry(0, |_, entry| state.replay(&entry))?;
    state.rebuild_all_now();
    Ok((state, n))
}

/// The empty state a journal starts from (its first entry sets the parameters).
pub fn fresh() -> Result<FeasibilityState, PersistError> {
    FeasibilityState::new(LearnerValidParams::default()).map_err(|e| PersistError::Incompatible {
        path: Default::default(),
        reason: e.to_string(),
    })
}
