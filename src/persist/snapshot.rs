//! Snapshots: the learned state after a given journal entry, so a restart
//! replays only the entries after it.

use super::codec::{Decoder, Encoder};
use super::entry::{params_text, parse_params};
use crate::core::LearnerValidParams;
use crate::core::forgetting::StoreParts;

/// Format version of [`Snapshot::encode`]; bumped on any layout change.
///
/// Version 2 added each store's recently-reached state (the improved
/// variant's neighbourhood count). Version 1 snapshots are not read: a
/// store restored without that state continues differently from the
/// journal under `variant = improved`, so the journal (after an older
/// version-2 snapshot, or from the start) is replayed instead, once, and
/// the next snapshot is written in this version.
pub const SNAPSHOT_VERSION: u32 = 2;

/// Why a snapshot of another format version is passed over.
pub fn unreadable_version(version: i64) -> String {
    if version < i64::from(SNAPSHOT_VERSION) {
        format!(
            "format version {version} is from an older program (this one reads {SNAPSHOT_VERSION}: \
             version 1 lacks the recently-reached exemplars of the improved variant)"
        )
    } else {
        format!("format version {version} is from a newer program, this one reads {SNAPSHOT_VERSION}")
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
    /// Ids seen above the floor, ascending.
    pub seen: Vec<u64>,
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
            for &id in &s.seen {
                e.u64(id);
            }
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
        if version != SNAPSHOT_VERSION {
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
                store: decode_store(&mut d)?,
            });
        }
        let mut sources = Vec::new();
        for _ in 0..d.len(1)? {
            let source = d.str()?;
            let has_floor = d.bool()?;
            let floor = d.u64()?;
            let n = d.len(8)?;
            let seen = (0..n).map(|_| d.u64()).collect::<Result<_, _>>()?;
            sources.push(SourceIds {
                source,
                floor: has_floor.then_some(floor),
                seen,
            });
        }
        if !d.finished() {
            return Err("trailing bytes after the snapshot".into());
        }
        Ok(Self {
            seq,
            params,
            accepted,
            maps,
            sources,
        })
    }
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
}

fn decode_store(d: &mut Decoder<'_>) -> Result<StoreParts, String> {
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
    Ok(s)
}
