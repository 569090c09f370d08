//! The constants of the improved variant's rules, as checked parameters.
//!
//! The improved variant adds a local change test
//! ([`crate::core::forgetting::improved::change_test`]), a store-wide change alarm
//! ([`crate::core::forgetting::improved::prequential_alarm`]), a recently-reached
//! neighbourhood size ([`crate::core::forgetting::improved::recently_reached`]), and
//! answers with a boundary cut and a reach for the evidence since a change
//! ([`crate::core::learner::live`]). Each rule has a few constants; they were chosen on the tuning drift streams
//! (the four streams of `cargo bench --bench drift_streams`, seeds 0 and 1)
//! and are the defaults here. They are parameters so that their effect can
//! be measured (`cargo bench --bench drift_streams -- --sensitivity`, whose
//! results are in docs/LEARNING.md) and changed without a rebuild.
//!
//! [`ImprovedRules`] is valid by construction: [`ImprovedRules::set`] checks
//! each value against its declared range, so the core reads the rules
//! without checking them again. Under the paper variant they are not read.
//!
//! Durations are written as multiples of 1/β observations: new observations
//! reach each exemplar of a stationary store about once per 1/β of them
//! (m = β·N each), so a multiple of 1/β means the same at every store size.

use super::ParamError;

/// One rule constant as the command line, the journal and ROS declare it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RuleSpec {
    /// Name as users write it (`alarm_z`, ...).
    pub name: &'static str,
    /// What it sets, and where its default was chosen.
    pub description: &'static str,
    /// Whether the value is a whole number.
    pub count: bool,
    /// Default value.
    pub default: f64,
    /// Lower end of the range: exclusive for reals, inclusive for counts.
    pub low: f64,
    /// Upper end of the range, inclusive.
    pub high: f64,
    /// The range as an interval, for messages.
    pub range: &'static str,
}

/// How a rule's value is stored and checked.
trait RuleValue: Sized {
    /// Checks `value` against `spec` and converts it.
    fn checked(spec: &RuleSpec, value: f64) -> Result<Self, ParamError>;
}

impl RuleValue for f64 {
    fn checked(spec: &RuleSpec, value: f64) -> Result<Self, ParamError> {
        if value > spec.low && value <= spec.high {
            Ok(value)
        } else {
            Err(ParamError::OutOfRange {
                name: spec.name,
                range: spec.range,
                value,
            })
        }
    }
}

impl RuleValue for usize {
    fn checked(spec: &RuleSpec, value: f64) -> Result<Self, ParamError> {
        if value.fract() == 0.0 && value >= spec.low && value <= spec.high {
            Ok(value as usize)
        } else {
            Err(ParamError::OutOfRange {
                name: spec.name,
                range: spec.range,
                value,
            })
        }
    }
}

trait IsCount {
    const COUNT: bool;
}
impl IsCount for f64 {
    const COUNT: bool = false;
}
impl IsCount for usize {
    const COUNT: bool = true;
}

macro_rules! rules {
    ($( $name:ident : $ty:ty = $default:expr, $low:expr, $high:expr, $range:literal, $doc:literal; )*) => {
        /// The improved variant's rule constants (see the module documentation).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct ImprovedRules {
            $( $name: $ty, )*
        }

        impl Default for ImprovedRules {
            fn default() -> Self {
                Self { $( $name: $default, )* }
            }
        }

        impl ImprovedRules {
            /// Every rule constant, in the order they are listed to users.
            pub const SPECS: &'static [RuleSpec] = &[
                $( RuleSpec {
                    name: stringify!($name),
                    description: $doc,
                    count: <$ty as IsCount>::COUNT,
                    default: $default as f64,
                    low: $low,
                    high: $high,
                    range: $range,
                }, )*
            ];

            $(
                #[doc = $doc]
                pub fn $name(&self) -> $ty {
                    self.$name
                }
            )*

            /// The value of the rule called `name`, if there is one.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($name) => Some(self.$name as f64), )*
                    _ => None,
                }
            }

            /// Sets the rule called `name` to `value` after checking it
            /// against the rule's range (counts must be whole numbers).
            pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
                let spec = Self::spec(name).ok_or_else(|| ParamError::UnknownRule {
                    name: name.to_string(),
                })?;
                match name {
                    $( stringify!($name) => self.$name = <$ty as RuleValue>::checked(spec, value)?, )*
                    _ => unreachable!("every spec has a field"),
                }
                Ok(())
            }
        }
    };
}

rules! {
    change_z: f64 = 3.0, 0.0, 100.0, "(0, 100]",
        "Change test: z above which the recent exemplars around a new observation agree with it \
         significantly more often than the older ones (3: about one stationary neighbourhood in 700 \
         by chance).";
    change_size: usize = 4, 1.0, 64.0, "[1, 64]",
        "Change test: it compares the change_size * m nearest exemplars of the new observation \
         (4: about four of them are recent under stationary sampling).";
    change_horizon: f64 = 1.0, 0.0, 1000.0, "(0, 1000]",
        "Change test: an exemplar counts as recent for ceil(change_horizon / beta) observations \
         (1: the time in which new observations reach each exemplar about once).";
    change_min_recent: usize = 3, 1.0, 1000.0, "[1, 1000]",
        "Change test: fewest recent exemplars (the new one included) for the test to speak.";
    change_min_obsolete: usize = 2, 1.0, 1000.0, "[1, 1000]",
        "Fewest older contradicting exemplars in the neighbourhood before the change test runs \
         (2: one alone is a boundary or a mislabelled trial, which outcome-aware decay handles).";
    alarm_z: f64 = 4.0, 0.0, 100.0, "(0, 100]",
        "Change alarm: z above which the recent miss rate counts as a change (4: stationary label \
         noise at a 15 % miss rate crosses it about once per 30,000 windows).";
    alarm_window: f64 = 0.5, 0.0, 1000.0, "(0, 1000]",
        "Change alarm: recent misses are taken over ceil(alarm_window / beta) supported \
         observations (0.5: half the time in which new observations reach each exemplar once).";
    alarm_memory: usize = 10, 1.0, 1_000_000.0, "[1, 1000000]",
        "Change alarm: the long-run miss rate follows the misses leaving the window over \
         alarm_memory windows.";
    alarm_support: f64 = 2.0, 1.0, 1000.0, "(1, 1000]",
        "Change alarm: an observation counts only if its m-th neighbour is at most alarm_support \
         times the typical distance away (2: the first observations of a newly sampled region say \
         nothing about change).";
    alarm_reach: usize = 2, 1.0, 64.0, "[1, 64]",
        "Under a raised alarm, the older contradicting exemplars among the alarm_reach * m nearest \
         are deleted (2: jam error 0.031 to 0.023 against 1; 4 reaches outside a changed patch).";
    episode_gap: f64 = 3.0, 0.0, 1000.0, "(0, 1000]",
        "An alarm raised within ceil(episode_gap / beta) observations of the last one belongs to \
         the same change.";
    episode_horizon: f64 = 10.0, 0.0, 10000.0, "(0, 10000]",
        "The evidence since a change takes precedence in answers for ceil(episode_horizon / beta) \
         observations (10: new observations have reached every exemplar about ten times by then).";
    answer_split: f64 = 0.05, 0.0, 1.0, "(0, 1]",
        "Answer: the evidence is narrowed to the query's side of an axis-aligned cut that separates \
         its successes from its failures, where a random labelling would give such a cut with \
         probability at most answer_split (0.05: on the tuning streams, gripper jam error every 10 \
         observations 0.017 and 0.013 against 0.027 and 0.020 without the cut).";
    answer_reach: usize = 4, 1.0, 64.0, "[1, 64]",
        "Answer during a change episode: the evidence since the change is looked for among the \
         answer_reach * answer_neighbours nearest, at most 64 (4: gripper jam error every 10 \
         observations 0.017 and 0.013 against 0.024 and 0.021 with 1).";
    reached_window: f64 = 3.0, 0.0, 1000.0, "(0, 1000]",
        "m counts the exemplars some observation reached within the last ceil(reached_window / beta) \
         observations (3: about e^-3 = 5 % of a stationary store is missed).";
}

impl ImprovedRules {
    /// The spec of the rule called `name`.
    pub fn spec(name: &str) -> Option<&'static RuleSpec> {
        Self::SPECS.iter().find(|s| s.name == name)
    }

    /// These rules with `name` set to `value`, checked.
    pub fn with(mut self, name: &str, value: f64) -> Result<Self, ParamError> {
        self.set(name, value)?;
        Ok(self)
    }

    /// `ceil(factor / beta)` observations, at least 1: how the rules turn a
    /// multiple of 1/β into a count.
    pub fn per_beta(factor: f64, beta: f64) -> usize {
        ((factor / beta).ceil() as usize).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/IMPROVED.md lists every rule with its default and range.
    #[test]
    fn the_documented_table_matches_the_specs() {
        let doc = include_str!("../../../docs/IMPROVED.md");
        for s in ImprovedRules::SPECS {
            let row = format!("| `{}` | {} | {} |", s.name, s.default, s.range);
            assert!(doc.contains(&row), "docs/IMPROVED.md lacks {row}");
        }
    }

    #[test]
    fn defaults_lie_in_their_ranges_and_round_trip_through_set() {
        let mut rules = ImprovedRules::default();
        for spec in ImprovedRules::SPECS {
            assert_eq!(rules.get(spec.name), Some(spec.default), "{}", spec.name);
            rules.set(spec.name, spec.default).unwrap();
        }
        assert_eq!(rules, ImprovedRules::default());
    }

    #[test]
    fn out_of_range_fractional_and_unknown_values_are_refused() {
        let r = ImprovedRules::default();
        assert!(r.with("alarm_z", 0.0).is_err());
        assert!(r.with("alarm_z", f64::NAN).is_err());
        assert!(r.with("alarm_z", f64::INFINITY).is_err());
        assert!(r.with("alarm_reach", 2.5).is_err());
        assert!(r.with("alarm_reach", 0.0).is_err());
        assert!(r.with("alarm_support", 1.0).is_err());
        let e = r.with("alarm_zz", 1.0).unwrap_err();
        assert!(e.to_string().contains("alarm_zz"), "{e}");
        assert_eq!(r.with("alarm_reach", 3.0).unwrap().alarm_reach(), 3);
    }

    #[test]
    fn per_beta_matches_the_former_constants() {
        assert_eq!(ImprovedRules::per_beta(0.5, 0.01), 50);
        assert_eq!(ImprovedRules::per_beta(3.0, 0.3), 10);
        assert_eq!(ImprovedRules::per_beta(1.0, 0.01), 100);
        assert_eq!(ImprovedRules::per_beta(0.5, 1.0), 1);
    }
}
