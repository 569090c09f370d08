//! The per-source state of a snapshot (format version 6): the fleet's
//! parameters, then per map the fleet-wide miss rate and every source's own
//! store, departure test and held-back outcomes.

use super::{Decoder, Encoder, decode_store, encode_store};
use crate::core::fleet::departure::{Scored, TestParts};
use crate::core::fleet::{Departure, Direction, FleetParts, FleetValidParams, SourceParts};
use crate::persist::entry::{fleet_text, parse_fleet};

/// The fleet half of a snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetSnapshot {
    /// The departure test's parameters in force.
    pub params: FleetValidParams,
    /// One per map, in the maps' order.
    pub maps: Vec<FleetParts>,
}

pub(super) fn encode(e: &mut Encoder, f: &FleetSnapshot) {
    e.str(&fleet_text(&f.params));
    e.len(f.maps.len());
    for m in &f.maps {
        e.f64(m.fleet_rate);
        e.len(m.sources.len());
        for s in &m.sources {
            encode_source(e, s);
        }
    }
}

fn encode_source(e: &mut Encoder, s: &SourceParts) {
    e.str(&s.name);
    e.u64(s.observations);
    encode_store(e, &s.store);
    e.len(s.test.recent.len());
    for r in &s.test.recent {
        e.u8(u8::from(r.success));
        e.u8(u8::from(r.miss));
        e.u64(r.trial);
        e.u64(r.id);
        e.len(r.location.len());
        r.location.iter().for_each(|&v| e.f64(v));
    }
    e.u64(s.test.trials);
    e.u8(u8::from(s.test.departure.is_some()));
    if let Some(d) = &s.test.departure {
        e.u8(u8::from(d.direction == Direction::SuccessRose));
        e.len(d.region.len());
        for &(lo, hi) in &d.region {
            e.f64(lo);
            e.f64(hi);
        }
        e.u64(d.since_trial);
        e.u64(d.since_id);
        e.u64(d.misses as u64);
        e.u64(d.window as u64);
    }
    e.len(s.held.len());
    for (x, success) in &s.held {
        e.u8(u8::from(*success));
        e.len(x.len());
        x.iter().for_each(|&v| e.f64(v));
    }
}

pub(super) fn decode(d: &mut Decoder<'_>, version: u32) -> Result<FleetSnapshot, String> {
    let params = parse_fleet(&d.str()?)?;
    let mut maps = Vec::new();
    for _ in 0..d.len(16)? {
        let fleet_rate = d.f64()?;
        let mut sources = Vec::new();
        for _ in 0..d.len(8)? {
            sources.push(decode_source(d, version)?);
        }
        maps.push(FleetParts { fleet_rate, sources });
    }
    Ok(FleetSnapshot { params, maps })
}

fn floats(d: &mut Decoder<'_>) -> Result<Vec<f64>, String> {
    let n = d.len(8)?;
    (0..n).map(|_| d.f64()).collect()
}

fn count(d: &mut Decoder<'_>) -> Result<usize, String> {
    let n = d.u64()?;
    usize::try_from(n).map_err(|_| format!("count {n} is too large"))
}

fn decode_source(d: &mut Decoder<'_>, version: u32) -> Result<SourceParts, String> {
    let name = d.str()?;
    let observations = d.u64()?;
    let store = decode_store(d, version)?;
    let mut recent = Vec::new();
    for _ in 0..d.len(26)? {
        let (success, miss, trial, id) = (d.bool()?, d.bool()?, d.u64()?, d.u64()?);
        recent.push(Scored {
            location: floats(d)?,
            success,
            miss,
            trial,
            id,
        });
    }
    let trials = d.u64()?;
    let departure = if d.bool()? {
        let direction = if d.bool()? {
            Direction::SuccessRose
        } else {
            Direction::SuccessFell
        };
        let region = (0..d.len(16)?)
            .map(|_| Ok((d.f64()?, d.f64()?)))
            .collect::<Result<_, String>>()?;
        Some(Departure {
            direction,
            region,
            since_trial: d.u64()?,
            since_id: d.u64()?,
            misses: count(d)?,
            window: count(d)?,
        })
    } else {
        None
    };
    let mut held = Vec::new();
    for _ in 0..d.len(9)? {
        let success = d.bool()?;
        held.push((floats(d)?, success));
    }
    Ok(SourceParts {
        name,
        observations,
        store,
        test: TestParts {
            recent,
            trials,
            departure,
        },
        held,
    })
}
