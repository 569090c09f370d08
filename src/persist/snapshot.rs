//! Snapshots: the learned state after a given journal entry, so a restart
//! replays only the entries after it.

mod fleet;

pub use fleet::FleetSnapshot;

use super::codec::{Decoder, Encoder};
use super::entry::{params_text, parse_params};
use crate::core::LearnerValidParams;
use crate::core::forgetting::StoreParts;
use crate::core::forgetting::improved::prequential_alarm::{AlarmParts, Episode};

/// Format version of [`Snapshot::encode`]; bumped on any layout change.
///
/// Version 6 adds the fleet ([`FleetSnapshot`]: the departure test's
/// parameters and every source's own store and test, per map); a version 5
/// snapshot is read with no per-source state, so after the restart every
/// source starts agreeing with the fleet and its own map starts empty.
/// Version 5 adds each store's change episode (the improved variant's
/// evidence since a change); a version 4 snapshot is read with none, so
/// after the restart the whole store answers until the alarm is raised
/// again. Version 4 adds each store's change alarm (the improved variant's recent
/// prediction misses, their baseline and the typical neighbourhood radius);
/// a version 2 or 3 snapshot is read with the alarm empty, so under
/// `variant = improved` its first window of observations after the restart
/// raises no alarm. Version 3 stores each source's seen trial ids as runs of consecutive ids
/// (a robot numbering its trials 1, 2, 3, ... costs 16 bytes instead of 8 per
/// id); version 2, a list of ids, is still read. Version 2 added each
/// store's recently-reached state (the improved variant's neighbourhood
/// count). Version 1 snapshots are not read: a store restored without that
/// state continues differently from the journal under `variant = improved`,
/// so the journal (after an older readable snapshot, or from the start) is
/// replayed instead, once, and the next snapshot is written in this version.
pub const SNAPSHOT_VERSION: u32 = 6;

/// Oldest format version [`Snapshot::decode`] reads.
pub const OLDEST_READABLE_VERSION: u32 = 2;

/// Whether [`Snapshot::decode`] reads format `version`.
pub fn readable_version(version: i64) -> bool {
    (i64::from(OLDEST_READABLE_VERSION)..=i64::from(SNAPSHOT_VERSION)).contains(&version)
}

/// Why a snapshot of another format version is passed over.
pub fn unreadable_version(version: i64) -> String {
    if version < i64::from(OLDEST_READABLE_VERSION) {
        format!(
            "format version {version} is from an older program (this one reads \
             {OLDEST_READABLE_VERSION} to {SNAPSHOT_VERSION}: version 1 lacks the recently-reached \
             exemplars of the improved variant)"
        )
    } else {
        format!(
            "format version {version} is from a newer program, this one reads \
             {OLDEST_READABLE_VERSION} to {SNAPSHOT_VERSION}"
        )
    }
}
const MAGIC: &[u8; 8] = b"DGSNAP\r\n";

/// One selection map's store.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSnapshot {
    /// Orientation name.
    pub orientation: String,
    /// Approach name.
    pub approach: String,
    /// Outcomes the map has learned.
    pub observations: u64,
    /// The store, slot by slot.
    pub store: StoreParts,
}

/// The trial ids remembered for one source (for duplicate detection).
#[derive(Debug, Clone, PartialEq)]
pub struct SourceIds {
    /// The source.
    pub source: String,
    /// Ids at or below this count as seen (the window moved past them).
    pub floor: Option<u64>,
    /// Ids seen above the floor, as runs `(first, last)` of consecutive ids:
    /// ascending, disjoint and not adjacent.
    pub seen: Vec<(u64, u64)>,
}

/// The learned state after journal entry `seq`.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Last journal entry included.
    pub seq: u64,
    /// Parameters in force.
    pub params: LearnerValidParams,
    /// Outcomes learned in total.
    pub accepted: u64,
    /// Every map.
    pub maps: Vec<MapSnapshot>,
    /// Every source's remembered trial ids.
    pub sources: Vec<SourceIds>,
    /// The per-source state; `None` from a snapshot older than version 6.
    pub fleet: Option<FleetSnapshot>,
}

impl Snapshot {
    /// The binary form (little-endian, versioned).
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Encoder::default();
        e.buf.extend_from_slice(MAGIC);
        e.u32(SNAPSHOT_VERSION);
        e.u64(self.seq);
        e.str(&params_text(&self.params));
        e.u64(self.accepted);
        e.len(self.maps.len());
        for m in &self.maps {
            e.str(&m.orientation);
            e.str(&m.approach);
            e.u64(m.observations);
            encode_store(&mut e, &m.store);
        }
        e.len(self.sources.len());
        for s in &self.sources {
            e.str(&s.source);
            e.u8(u8::from(s.floor.is_some()));
            e.u64(s.floor.unwrap_or(0));
            e.len(s.seen.len());
            for &(first, last) in &s.seen {
                e.u64(first);
                e.u64(last);
            }
        }
        e.u8(u8::from(self.fleet.is_some()));
        if let Some(f) = &self.fleet {
            fleet::encode(&mut e, f);
        }
        e.buf
    }

    /// Parses [`Snapshot::encode`]'s output; any damage is an error.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        let mut d = Decoder::new(bytes);
        if bytes.get(..MAGIC.len()) != Some(MAGIC.as_slice()) {
            return Err("not a snapshot (bad magic bytes)".into());
        }
        for _ in 0..MAGIC.len() {
            d.u8()?;
        }
        let version = d.u32()?;
        if !readable_version(i64::from(version)) {
            return Err(unreadable_version(i64::from(version)));
        }
        let seq = d.u64()?;
        let params = parse_params(&d.str()?)?;
        let accepted = d.u64()?;
        let mut maps = Vec::new();
        for _ in 0..d.len(1)? {
            maps.push(MapSnapshot {
                orientation: d.str()?,
                approach: d.str()?,
                observations: d.u64()?,
                store: decode_store(&mut d, version)?,
            });
        }
        let mut sources = Vec::new();
        for _ in 0..d.len(1)? {
            let source = d.str()?;
            let has_floor = d.bool()?;
            let floor = d.u64()?;
            let seen = if version == 2 {
                let n = d.len(8)?;
                runs_of((0..n).map(|_| d.u64()).collect::<Result<_, _>>()?)
            } else {
                let n = d.len(16)?;
                let runs: Vec<(u64, u64)> = (0..n)
                    .map(|_| Ok((d.u64()?, d.u64()?)))
                    .collect::<Result<_, String>>()?;
                check_runs(&runs).map_err(|e| format!("source '{source}': {e}"))?;
                runs
            };
            sources.push(SourceIds {
                source,
                floor: has_floor.then_some(floor),
                seen,
            });
        }
        let fleet = if version >= 6 && d.bool()? {
            Some(fleet::decode(&mut d, version)?)
        } else {
            None
        };
        if !d.finished() {
            return Err("trailing bytes after the snapshot".into());
        }
        Ok(Self {
            seq,
            params,
            accepted,
            maps,
            sources,
            fleet,
        })
    }
}

/// Runs of consecutive ids of `ids` (a version 2 list), ascending.
fn runs_of(mut ids: Vec<u64>) -> Vec<(u64, u64)> {
    ids.sort_unstable();
    ids.dedup();
    let mut runs: Vec<(u64, u64)> = Vec::new();
    for id in ids {
        match runs.last_mut() {
            Some((_, last)) if last.checked_add(1) == Some(id) => *last = id,
            _ => runs.push((id, id)),
        }
    }
    runs
}

/// Checks that runs are well formed: each `first <= last`, ascending,
/// disjoint and not adjacent (as [`Snapshot::encode`] writes them).
pub fn check_runs(runs: &[(u64, u64)]) -> Result<(), String> {
    let mut previous: Option<u64> = None;
    for &(first, last) in runs {
        if first > last {
            return Err(format!(
                "a run of trial ids ends ({last}) before it starts ({first})"
            ));
        }
        if previous.is_some_and(|p| p.checked_add(1).is_none_or(|next| first <= next)) {
            return Err(format!("trial-id runs out of order or adjacent at {first}"));
        }
        previous = Some(last);
    }
    Ok(())
}

fn encode_store(e: &mut Encoder, s: &StoreParts) {
    e.len(s.dims);
    e.u64(s.next_id);
    e.u64(s.clock);
    e.len(s.alive.len());
    for slot in 0..s.alive.len() {
        e.u8(u8::from(s.alive[slot]));
        e.u8(u8::from(s.successes[slot]));
        e.u64(s.ids[slot]);
        e.f64(s.weights[slot]);
        // u64::MAX for "not recently reached"; no clock gets there.
        e.u64(s.reached.get(slot).copied().flatten().unwrap_or(u64::MAX));
        for &v in &s.locations[slot * s.dims..(slot + 1) * s.dims] {
            e.f64(v);
        }
    }
    e.len(s.free.len());
    for &f in &s.free {
        e.u32(f);
    }
    e.len(s.alarm.recent.len());
    for &missed in &s.alarm.recent {
        e.u8(u8::from(missed));
    }
    for value in [s.alarm.baseline, s.alarm.log_d2_m] {
        e.u8(u8::from(value.is_some()));
        e.f64(value.unwrap_or(0.0));
    }
    e.u8(u8::from(s.alarm.episode.is_some()));
    let episode = s.alarm.episode.map_or((0, 0), |ep| (ep.start, ep.last_raised));
    e.u64(episode.0);
    e.u64(episode.1);
}

fn decode_store(d: &mut Decoder<'_>, version: u32) -> Result<StoreParts, String> {
    let dims = d.len(8)?;
    let next_id = d.u64()?;
    let clock = d.u64()?;
    let n = d.len(26 + 8 * dims)?;
    let mut s = StoreParts {
        dims,
        locations: Vec::with_capacity(n * dims),
        weights: Vec::with_capacity(n),
        successes: Vec::with_capacity(n),
        ids: Vec::with_capacity(n),
        alive: Vec::with_capacity(n),
        free: Vec::new(),
        next_id,
        clock,
        reached: Vec::with_capacity(n),
        alarm: AlarmParts::default(),
    };
    for _ in 0..n {
        s.alive.push(d.bool()?);
        s.successes.push(d.bool()?);
        s.ids.push(d.u64()?);
        s.weights.push(d.f64()?);
        s.reached.push(Some(d.u64()?).filter(|&t| t != u64::MAX));
        for _ in 0..dims {
            s.locations.push(d.f64()?);
        }
    }
    for _ in 0..d.len(4)? {
        s.free.push(d.u32()?);
    }
    if version >= 4 {
        for _ in 0..d.len(1)? {
            s.alarm.recent.push(d.bool()?);
        }
        let mut optional = || -> Result<Option<f64>, String> {
            let present = d.bool()?;
            let value = d.f64()?;
            Ok(present.then_some(value))
        };
        s.alarm.baseline = optional()?;
        s.alarm.log_d2_m = optional()?;
    }
    if version >= 5 {
        let present = d.bool()?;
        let (start, last_raised) = (d.u64()?, d.u64()?);
        s.alarm.episode = present.then_some(Episode { start, last_raised });
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snapshot(sources: Vec<SourceIds>) -> Snapshot {
        Snapshot {
            seq: 7,
            params: LearnerValidParams::default(),
            accepted: 12,
            maps: Vec::new(),
            sources,
            fleet: None,
        }
    }

    fn source(floor: Option<u64>, seen: Vec<(u64, u64)>) -> SourceIds {
        SourceIds {
            source: "robot_a".into(),
            floor,
            seen,
        }
    }

    #[test]
    fn runs_round_trip() {
        let s = snapshot(vec![source(
            Some(3),
            vec![(5, 5), (7, 100_006), (u64::MAX, u64::MAX)],
        )]);
        assert_eq!(Snapshot::decode(&s.encode()), Ok(s));
    }

    #[test]
    fn a_version_2_list_of_ids_is_read_as_runs() {
        // Without sources, a snapshot ends in the source count (8 bytes);
        // a version 2 body is the same up to there, then lists single ids.
        let mut body = snapshot(Vec::new()).encode();
        body.truncate(body.len() - 8 - 1); // the source count, version 6's fleet flag
        body[8..12].copy_from_slice(&2u32.to_le_bytes());
        let mut e = Encoder::default();
        e.len(1);
        e.str("robot_a");
        e.u8(1);
        e.u64(3);
        let ids = [9u64, 5, 6, 7, 7, 12];
        e.len(ids.len());
        for id in ids {
            e.u64(id);
        }
        body.extend_from_slice(&e.buf);
        let decoded = Snapshot::decode(&body).expect("version 2 is read");
        assert_eq!(
            decoded.sources,
            vec![source(Some(3), vec![(5, 7), (9, 9), (12, 12)])]
        );
    }

    #[test]
    fn malformed_runs_are_refused_with_a_reason() {
        for (runs, says) in [
            (vec![(9, 5)], "ends (5) before it starts (9)"),
            (vec![(5, 9), (10, 12)], "out of order or adjacent at 10"),
            (vec![(5, 9), (2, 3)], "out of order or adjacent at 2"),
            (
                vec![(u64::MAX, u64::MAX), (0, 0)],
                "out of order or adjacent at 0",
            ),
        ] {
            let err =
                Snapshot::decode(&snapshot(vec![source(None, runs.clone())]).encode()).expect_err("refused");
            assert!(err.contains(says) && err.contains("robot_a"), "{runs:?}: {err}");
        }
    }

    fn with_map(alarm: AlarmParts) -> Snapshot {
        let params = crate::core::LearnerParams::default()
            .variant(crate::core::Variant::Improved)
            .check()
            .expect("valid");
        let mut learner = crate::core::Learner::new(1, params).expect("one attribute");
        for i in 0..5 {
            learner.observe(&[f64::from(i)], i % 2 == 0).expect("finite");
        }
        let mut parts = learner.store_parts();
        parts.alarm = alarm;
        let mut s = snapshot(Vec::new());
        s.maps.push(MapSnapshot {
            orientation: "z_up".into(),
            approach: "z".into(),
            observations: 5,
            store: parts,
        });
        s
    }

    #[test]
    fn a_stores_change_alarm_round_trips() {
        let s = with_map(AlarmParts {
            recent: vec![true, false, false, true],
            baseline: Some(0.125),
            log_d2_m: Some(-3.5),
            episode: Some(Episode {
                start: 2009,
                last_raised: 2117,
            }),
        });
        assert_eq!(Snapshot::decode(&s.encode()), Ok(s));
    }

    #[test]
    fn a_version_4_store_is_read_without_an_episode() {
        // Version 5 adds the episode after the alarm: 1 + 2 × 8 bytes.
        let mut alarm = AlarmParts {
            recent: vec![false, true],
            baseline: Some(0.25),
            log_d2_m: Some(-2.0),
            episode: Some(Episode {
                start: 7,
                last_raised: 9,
            }),
        };
        let mut body = with_map(alarm.clone()).encode();
        body.pop(); // version 6's fleet flag
        let tail = body.split_off(body.len() - 8); // the source count
        body.truncate(body.len() - 17);
        body.extend_from_slice(&tail);
        body[8..12].copy_from_slice(&4u32.to_le_bytes());
        alarm.episode = None;
        assert_eq!(Snapshot::decode(&body), Ok(with_map(alarm)));
    }

    #[test]
    fn a_version_3_store_is_read_with_an_empty_alarm() {
        // Version 3 ends each store after its free list; version 4 adds the
        // alarm: an empty window (8 bytes) and two absent values (2 × 9);
        // version 5 its episode (17).
        let s = with_map(AlarmParts::default());
        let mut body = s.encode();
        body.pop(); // version 6's fleet flag
        let tail = body.split_off(body.len() - 8); // the source count
        body.truncate(body.len() - 8 - 2 * 9 - 17);
        body.extend_from_slice(&tail);
        body[8..12].copy_from_slice(&3u32.to_le_bytes());
        assert_eq!(Snapshot::decode(&body), Ok(s));
    }

    #[test]
    fn versions_outside_2_to_6_are_passed_over_with_the_reason() {
        assert!(unreadable_version(1).contains("older program"));
        assert!(unreadable_version(7).contains("newer program"));
        assert!((2..=6).all(readable_version));
        assert!(!readable_version(1) && !readable_version(7));
    }
}
