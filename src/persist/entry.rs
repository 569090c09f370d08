//! Journal entries: what changed the learned state, in commit order.

use super::codec::Encoder;
use crate::core::fleet::{FleetParams, FleetValidParams};
use crate::core::{ImprovedRules, LearnerParams, LearnerValidParams};

/// One accepted grasp outcome, as it was learned.
#[derive(Debug, Clone, PartialEq)]
pub struct OutcomeRecord {
    /// Who ran the trial (robot or simulator name).
    pub source: String,
    /// The source's trial number; (source, trial_id) is learned at most once.
    pub trial_id: u64,
    /// Orientation name of the selection map.
    pub orientation: String,
    /// Approach name of the selection map.
    pub approach: String,
    /// Object extents a_x <= a_y <= a_z in meters.
    pub extents: [f64; 3],
    /// Whether the grasp held.
    pub success: bool,
}

/// A change to the learned state.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// An outcome was learned.
    Outcome(OutcomeRecord),
    /// Learning parameters changed; forgetting uses them from the next outcome.
    Params(LearnerValidParams),
    /// The fleet's departure test changed; it judges the next outcome by it.
    Fleet(FleetValidParams),
}

impl Entry {
    /// Journal `kind` column: 0 outcome, 1 parameters, 2 fleet parameters.
    pub fn kind(&self) -> i64 {
        match self {
            Entry::Outcome(_) => 0,
            Entry::Params(_) => 1,
            Entry::Fleet(_) => 2,
        }
    }

    /// The `params` column: the parameters as text, `None` for an outcome.
    pub fn params_column(&self) -> Option<String> {
        match self {
            Entry::Outcome(_) => None,
            Entry::Params(p) => Some(params_text(p)),
            Entry::Fleet(f) => Some(fleet_text(f)),
        }
    }

    /// CRC-32 of the entry with its sequence number, over a canonical
    /// encoding, so a changed field or a moved row is detected.
    pub fn checksum(&self, seq: u64) -> u32 {
        let mut e = Encoder::default();
        e.u64(seq);
        match self {
            Entry::Outcome(o) => {
                e.u8(0);
                e.str(&o.source);
                e.u64(o.trial_id);
                e.str(&o.orientation);
                e.str(&o.approach);
                for v in o.extents {
                    e.f64(v);
                }
                e.u8(u8::from(o.success));
            }
            Entry::Params(p) => {
                e.u8(1);
                e.str(&params_text(p));
            }
            Entry::Fleet(f) => {
                e.u8(2);
                e.str(&fleet_text(f));
            }
        }
        crc32fast::hash(&e.buf)
    }
}

/// Parameters as `name=value` pairs; Rust prints f64 so that it parses back
/// to the same bits. Entries written before a parameter existed lack it and
/// parse with its default, which is what they were learned with.
pub fn params_text(p: &LearnerValidParams) -> String {
    let mut text = format!(
        "alpha={};p_min={};p_max={};tau={};beta={};theta={};rebuild_every={};bin_size={};max_depth={};max_split_dims={};\
         variant={};tau_contradicted={}",
        p.alpha(),
        p.p_min(),
        p.p_max(),
        p.tau(),
        p.beta(),
        p.theta(),
        p.rebuild_every(),
        p.bin_size(),
        p.max_depth(),
        p.max_split_dims(),
        p.variant(),
        p.tau_contradicted()
    );
    text += &format!(
        ";answer_neighbours={};answer_min_new={}",
        p.answer_neighbours(),
        p.answer_min_new()
    );
    for spec in ImprovedRules::SPECS {
        let value = p.rules().get(spec.name).unwrap_or(spec.default);
        text += &format!(";{}={value}", spec.name);
    }
    text
}

/// Fleet parameters as `name=value` pairs (see [`params_text`]).
pub fn fleet_text(f: &FleetValidParams) -> String {
    format!(
        "window={};z_raise={};z_clear={};min_misses={};min_rate={};rate_memory={};max_sources={}",
        f.window(),
        f.z_raise(),
        f.z_clear(),
        f.min_misses(),
        f.min_rate(),
        f.rate_memory(),
        f.max_sources()
    )
}

/// Parses [`fleet_text`] back and checks the parameters again.
pub fn parse_fleet(text: &str) -> Result<FleetValidParams, String> {
    let mut p = FleetParams::default();
    for pair in text.split(';') {
        let (name, value) = pair
            .split_once('=')
            .ok_or_else(|| format!("fleet parameter entry '{pair}' is not name=value"))?;
        let f = || {
            value
                .parse::<f64>()
                .map_err(|_| format!("{name}: '{value}' is not a number"))
        };
        let n = || {
            value
                .parse::<usize>()
                .map_err(|_| format!("{name}: '{value}' is not a count"))
        };
        match name {
            "window" => p.window = n()?,
            "z_raise" => p.z_raise = f()?,
            "z_clear" => p.z_clear = f()?,
            "min_misses" => p.min_misses = n()?,
            "min_rate" => p.min_rate = f()?,
            "rate_memory" => p.rate_memory = n()?,
            "max_sources" => p.max_sources = n()?,
            other => return Err(format!("unknown fleet parameter '{other}'")),
        }
    }
    p.check().map_err(|e| e.to_string())
}

/// Parses [`params_text`] back and checks the parameters again.
pub fn parse_params(text: &str) -> Result<LearnerValidParams, String> {
    let mut p = LearnerParams::default();
    let mut rules = ImprovedRules::default();
    for pair in text.split(';') {
        let (name, value) = pair
            .split_once('=')
            .ok_or_else(|| format!("parameter entry '{pair}' is not name=value"))?;
        let f = || {
            value
                .parse::<f64>()
                .map_err(|_| format!("{name}: '{value}' is not a number"))
        };
        let n = || {
            value
                .parse::<usize>()
                .map_err(|_| format!("{name}: '{value}' is not a count"))
        };
        p = match name {
            "alpha" => p.alpha(f()?),
            "p_min" => p.p_min(f()?),
            "p_max" => p.p_max(f()?),
            "tau" => p.tau(f()?),
            "beta" => p.beta(f()?),
            "theta" => p.theta(f()?),
            "rebuild_every" => p.rebuild_every(n()?),
            "bin_size" => p.bin_size(n()?),
            "max_depth" => p.max_depth(u32::try_from(n()?).map_err(|_| format!("max_depth: '{value}'"))?),
            "max_split_dims" => p.max_split_dims(n()?),
            "variant" => p.variant(
                value
                    .parse()
                    .map_err(|e: crate::core::ParamError| e.to_string())?,
            ),
            "tau_contradicted" => p.tau_contradicted(f()?),
            "answer_neighbours" => p.answer_neighbours(n()?),
            "answer_min_new" => p.answer_min_new(n()?),
            rule if ImprovedRules::spec(rule).is_some() => {
                rules.set(rule, f()?).map_err(|e| e.to_string())?;
                p
            }
            other => return Err(format!("unknown parameter '{other}'")),
        };
    }
    p.rules(rules).check().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_round_trip_bit_for_bit() {
        let p = LearnerParams::default()
            .tau(0.1 + 0.2)
            .beta(1.0 / 3.0)
            .rebuild_every(7)
            .check()
            .unwrap();
        assert_eq!(parse_params(&params_text(&p)).unwrap(), p);
        let improved = p
            .to_params()
            .variant(crate::core::params::Variant::Improved)
            .tau_contradicted(0.3)
            .answer_neighbours(15)
            .answer_min_new(4)
            .rules(
                ImprovedRules::default()
                    .with("alarm_z", 0.1 + 0.2)
                    .and_then(|r| r.with("alarm_reach", 3.0))
                    .unwrap(),
            )
            .check()
            .unwrap();
        assert_eq!(parse_params(&params_text(&improved)).unwrap(), improved);
        // An entry written before the rules were parameters reads with their defaults.
        let older = "variant=improved;tau_contradicted=0.5";
        assert_eq!(parse_params(older).unwrap().rules(), &ImprovedRules::default());
        assert!(parse_params("alarm_reach=2.5").is_err());
        assert!(parse_params("variant=other").is_err());
        assert!(parse_params("alpha=2").is_err());
        assert!(parse_params("bogus=1").is_err());
        let fleet = FleetParams {
            z_raise: 4.0 + 1.0 / 3.0,
            ..FleetParams::default()
        }
        .check()
        .unwrap();
        assert_eq!(parse_fleet(&fleet_text(&fleet)).unwrap(), fleet);
        assert!(parse_fleet("z_raise=1").is_err(), "below z_clear");
        assert!(parse_fleet("bogus=1").is_err());
    }

    #[test]
    fn checksum_covers_fields_and_position() {
        let o = Entry::Outcome(OutcomeRecord {
            source: "a".into(),
            trial_id: 1,
            orientation: "z_up".into(),
            approach: "z".into(),
            extents: [0.01, 0.02, 0.03],
            success: true,
        });
        let mut changed = o.clone();
        if let Entry::Outcome(r) = &mut changed {
            r.success = false;
        }
        assert_ne!(o.checksum(1), changed.checksum(1));
        assert_ne!(o.checksum(1), o.checksum(2));
    }
}
