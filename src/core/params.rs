//! Learning parameters, validated once into [`LearnerValidParams`].
//!
//! The shape follows linfa's hyper-parameter pattern: [`LearnerParams`] is a
//! builder anyone may fill with anything; [`LearnerParams::check`] turns it into
//! a [`LearnerValidParams`] that the core trusts without re-checking. The
//! command line, configuration files and ROS parameter updates all go through
//! the same `check`, so they accept and refuse exactly the same values.

use std::num::NonZeroUsize;

use super::error::ParamError;
use super::interval::inverse_normal_cdf;

mod rules;
pub use rules::{ImprovedRules, RuleSpec};

/// The significance level α of the interval of eq. 2, in the open interval (0, 1).
///
/// A newtype (like linfa's `Pr`) so that a confidence level cannot be passed
/// where a probability threshold is expected.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Confidence(f64);

impl Confidence {
    /// Checks that `alpha` lies in (0, 1).
    pub fn new(alpha: f64) -> Result<Self, ParamError> {
        if alpha > 0.0 && alpha < 1.0 {
            Ok(Self(alpha))
        } else {
            Err(out_of_range("alpha", "(0, 1)", alpha))
        }
    }

    /// α itself.
    pub fn alpha(self) -> f64 {
        self.0
    }

    /// The interval coefficient g = Φ⁻¹(1 − α/2) (0.6744897501960817 for α = 0.5).
    pub fn coefficient(self) -> f64 {
        inverse_normal_cdf(1.0 - self.0 / 2.0)
    }
}

/// Which forgetting rule a learner follows.
///
/// `Paper` is the algorithm exactly as published. `Improved` changes the
/// forgetting rules and the answer: a neighbour whose outcome the new
/// observation contradicts decays at the faster rate `tau_contradicted`
/// ([`crate::core::forgetting::improved::outcome_aware`]); m counts only the part of
/// the store new observations recently reached
/// ([`crate::core::forgetting::improved::recently_reached`]), so a newly sampled region
/// is not starved; and answers are read from the live store, not from the
/// last tree ([`crate::core::learner::live`]). Regions no new observation
/// reaches keep their weight under both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Variant {
    /// The 1993 rules, bit for bit. The core's default.
    #[default]
    Paper,
    /// Outcome-aware forgetting.
    Improved,
}

impl Variant {
    /// Every variant, in the order their names are listed in messages.
    pub const ALL: [Variant; 2] = [Variant::Paper, Variant::Improved];

    /// The name users write (`paper`, `improved`).
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::Improved => "improved",
        }
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Variant {
    type Err = ParamError;

    fn from_str(s: &str) -> Result<Self, ParamError> {
        Variant::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| ParamError::UnknownVariant { value: s.to_string() })
    }
}

/// Parameters as given by a user, not yet checked. Defaults are the paper's (§3.1).
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerParams(LearnerValidParams);

/// Parameters that passed [`LearnerParams::check`]; the core relies on their ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerValidParams {
    alpha: f64,
    coefficient: f64,
    p_min: f64,
    p_max: f64,
    tau: f64,
    beta: f64,
    theta: f64,
    rebuild_every: usize,
    bin_size: usize,
    max_depth: u32,
    max_split_dims: usize,
    variant: Variant,
    tau_contradicted: f64,
    answer_neighbours: usize,
    answer_min_new: usize,
    rules: ImprovedRules,
}

/// Largest accepted `max_depth`; deeper 2^k trees only split noise.
pub const MAX_DEPTH_LIMIT: u32 = 32;
/// Largest accepted `max_split_dims`: 2^8 = 256 children per split.
pub const MAX_SPLIT_DIMS_LIMIT: usize = 8;
/// Largest accepted `answer_neighbours` (the live search keeps a sorted array of them).
pub const ANSWER_NEIGHBOURS_LIMIT: usize = 64;
/// Largest accepted `bin_size` and `rebuild_every`, a guard against absurd values.
pub const COUNT_LIMIT: usize = 1 << 30;

impl Default for LearnerParams {
    fn default() -> Self {
        Self(LearnerValidParams {
            alpha: 0.5,
            coefficient: 0.0,
            p_min: 0.6,
            p_max: 0.4,
            tau: 0.8,
            beta: 0.01,
            theta: 0.5,
            rebuild_every: 100,
            bin_size: 10,
            max_depth: 6,
            max_split_dims: 4,
            variant: Variant::Paper,
            tau_contradicted: 0.5,
            answer_neighbours: 9,
            answer_min_new: 3,
            rules: ImprovedRules::default(),
        })
    }
}

macro_rules! setter {
    ($(#[$doc:meta])* $name:ident: $ty:ty) => {
        $(#[$doc])*
        pub fn $name(mut self, value: $ty) -> Self {
            self.0.$name = value;
            self
        }
    };
}

impl LearnerParams {
    setter!(
        /// Significance level α of the interval, in (0, 1). Default 0.5 (the paper's).
        alpha: f64
    );
    setter!(
        /// A region is labelled success when its lower bound p− exceeds this, in [0, 1]. Default 0.6.
        p_min: f64
    );
    setter!(
        /// A region is labelled failure when its upper bound p+ is below this, in [0, p_min]. Default 0.4.
        p_max: f64
    );
    setter!(
        /// Forgetting rate τ of eq. 4, in (0, 1]: the decay factor of a coincident neighbour. Default 0.8.
        tau: f64
    );
    setter!(
        /// Neighbourhood fraction β, in (0, 1]: m = max(1, ⌊β·N + 0.5⌋). Default 0.01.
        beta: f64
    );
    setter!(
        /// Deletion threshold θ on an exemplar's weight, in (0, 1]. Default 0.5
        /// (the paper gives no value).
        theta: f64
    );
    setter!(
        /// Observations between tree rebuilds, in [1, 2^30]. Default 100 (the paper's).
        rebuild_every: usize
    );
    setter!(
        /// k-D bin size b, in [1, 2^30]: a node splits only while it holds at least 2·b exemplars. Default 10.
        bin_size: usize
    );
    setter!(
        /// Deepest level of the 2^k sub-trees, in [0, 32]. Default 6.
        max_depth: u32
    );
    setter!(
        /// How many dimensions a 2^k split divides, in [1, 8]; above it only the widest
        /// dimensions of the region are halved. Default 4 (a full 2^k split up to k = 4).
        max_split_dims: usize
    );
    setter!(
        /// Forgetting rule, `Paper` or `Improved`. Default `Paper`.
        variant: Variant
    );
    setter!(
        /// Improved variant only: the forgetting rate, in (0, 1], of a neighbour whose
        /// outcome the new observation contradicts. Default 0.5.
        tau_contradicted: f64
    );
    setter!(
        /// Improved variant only: how many stored exemplars nearest the query
        /// give its answer ([`crate::core::learner`]'s live answer), in [1, 64].
        /// Default 9, the vote size chosen on the tuning drift streams (seeds
        /// 0 and 1; 5 and 15 were also tried there).
        answer_neighbours: usize
    );
    setter!(
        /// Improved variant only: during a change episode of the store's alarm,
        /// the answer counts only the exemplars stored since the change among
        /// the `answer_neighbours` nearest when at least this many of them
        /// are new, in [1, answer_neighbours]. Default 3 (chosen on the tuning
        /// drift streams, seeds 0 and 1: jam error every 10 observations
        /// 0.0315 and 0.0300 without, 0.0298 and 0.0254 with it).
        answer_min_new: usize
    );

    /// Improved variant only: the constants of its change test, change alarm
    /// and neighbourhood size, each already checked ([`ImprovedRules`]).
    pub fn rules(mut self, rules: ImprovedRules) -> Self {
        self.0.rules = rules;
        self
    }

    /// Validates every parameter, reporting the first one out of range.
    pub fn check_ref(&self) -> Result<&LearnerValidParams, ParamError> {
        let p = &self.0;
        Confidence::new(p.alpha)?;
        in_closed("p_min", "[0, 1]", p.p_min, 0.0, 1.0)?;
        in_closed("p_max", "[0, 1]", p.p_max, 0.0, 1.0)?;
        if p.p_max > p.p_min {
            return Err(ParamError::ThresholdsCrossed {
                p_min: p.p_min,
                p_max: p.p_max,
            });
        }
        in_half_open("tau", p.tau)?;
        in_half_open("beta", p.beta)?;
        in_half_open("theta", p.theta)?;
        in_half_open("tau_contradicted", p.tau_contradicted)?;
        count_in(
            "rebuild_every",
            "[1, 2^30]",
            p.rebuild_every as u64,
            1,
            COUNT_LIMIT as u64,
        )?;
        count_in(
            "answer_neighbours",
            "[1, 64]",
            p.answer_neighbours as u64,
            1,
            ANSWER_NEIGHBOURS_LIMIT as u64,
        )?;
        count_in(
            "answer_min_new",
            "[1, answer_neighbours]",
            p.answer_min_new as u64,
            1,
            p.answer_neighbours as u64,
        )?;
        count_in("bin_size", "[1, 2^30]", p.bin_size as u64, 1, COUNT_LIMIT as u64)?;
        count_in(
            "max_depth",
            "[0, 32]",
            u64::from(p.max_depth),
            0,
            u64::from(MAX_DEPTH_LIMIT),
        )?;
        count_in(
            "max_split_dims",
            "[1, 8]",
            p.max_split_dims as u64,
            1,
            MAX_SPLIT_DIMS_LIMIT as u64,
        )?;
        Ok(p)
    }

    /// Validates and returns the checked parameters.
    pub fn check(self) -> Result<LearnerValidParams, ParamError> {
        self.check_ref()?;
        let mut valid = self.0;
        valid.coefficient = Confidence(valid.alpha).coefficient();
        Ok(valid)
    }
}

impl Default for LearnerValidParams {
    fn default() -> Self {
        LearnerParams::default()
            .check()
            .expect("the paper's defaults are valid")
    }
}

impl LearnerValidParams {
    /// Back to a builder, to change one parameter and check again.
    pub fn to_params(&self) -> LearnerParams {
        LearnerParams(self.clone())
    }
    /// Significance level α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    /// Interval coefficient g = Φ⁻¹(1 − α/2), computed once at check time.
    pub fn coefficient(&self) -> f64 {
        self.coefficient
    }
    /// Acceptance threshold on p−.
    pub fn p_min(&self) -> f64 {
        self.p_min
    }
    /// Rejection threshold on p+.
    pub fn p_max(&self) -> f64 {
        self.p_max
    }
    /// Forgetting rate τ.
    pub fn tau(&self) -> f64 {
        self.tau
    }
    /// Neighbourhood fraction β.
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// Deletion threshold θ.
    pub fn theta(&self) -> f64 {
        self.theta
    }
    /// Observations between rebuilds.
    pub fn rebuild_every(&self) -> NonZeroUsize {
        NonZeroUsize::new(self.rebuild_every).expect("checked >= 1")
    }
    /// k-D bin size b.
    pub fn bin_size(&self) -> NonZeroUsize {
        NonZeroUsize::new(self.bin_size).expect("checked >= 1")
    }
    /// Deepest 2^k level.
    pub fn max_depth(&self) -> u32 {
        self.max_depth
    }
    /// Dimensions halved by one 2^k split.
    pub fn max_split_dims(&self) -> NonZeroUsize {
        NonZeroUsize::new(self.max_split_dims).expect("checked >= 1")
    }
    /// Forgetting rule.
    pub fn variant(&self) -> Variant {
        self.variant
    }
    /// Forgetting rate of a contradicted neighbour (improved variant).
    pub fn tau_contradicted(&self) -> f64 {
        self.tau_contradicted
    }
    /// Exemplars behind an improved-variant answer.
    pub fn answer_neighbours(&self) -> usize {
        self.answer_neighbours
    }
    /// New exemplars among them that make an answer count only the new ones.
    pub fn answer_min_new(&self) -> usize {
        self.answer_min_new
    }
    /// The improved variant's rule constants.
    pub fn rules(&self) -> &ImprovedRules {
        &self.rules
    }
}

fn out_of_range(name: &'static str, range: &'static str, value: f64) -> ParamError {
    ParamError::OutOfRange { name, range, value }
}

fn in_closed(name: &'static str, range: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(out_of_range(name, range, v))
    }
}

fn in_half_open(name: &'static str, v: f64) -> Result<(), ParamError> {
    if v > 0.0 && v <= 1.0 {
        Ok(())
    } else {
        Err(out_of_range(name, "(0, 1]", v))
    }
}

fn count_in(name: &'static str, range: &'static str, v: u64, lo: u64, hi: u64) -> Result<(), ParamError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ParamError::CountOutOfRange {
            name,
            range,
            value: v,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_check() {
        let p = LearnerParams::default().check().unwrap();
        assert_eq!(p.alpha(), 0.5);
        assert!((p.coefficient() - 0.674_489_750_196_081_7).abs() < 1e-12);
        assert_eq!((p.p_min(), p.p_max(), p.tau(), p.beta()), (0.6, 0.4, 0.8, 0.01));
        assert_eq!(p.rebuild_every().get(), 100);
        assert_eq!(p.bin_size().get(), 10);
    }

    #[test]
    fn rejects_out_of_range_with_value_in_message() {
        let cases: Vec<(LearnerParams, &str)> = vec![
            (
                LearnerParams::default().alpha(0.0),
                "alpha must be in (0, 1), got 0",
            ),
            (
                LearnerParams::default().alpha(f64::NAN),
                "alpha must be in (0, 1), got NaN",
            ),
            (
                LearnerParams::default().tau(1.5),
                "tau must be in (0, 1], got 1.5",
            ),
            (
                LearnerParams::default().beta(0.0),
                "beta must be in (0, 1], got 0",
            ),
            (
                LearnerParams::default().theta(f64::INFINITY),
                "theta must be in (0, 1], got inf",
            ),
            (
                LearnerParams::default().p_min(-0.1),
                "p_min must be in [0, 1], got -0.1",
            ),
            (
                LearnerParams::default().p_min(0.3),
                "p_max must not exceed p_min, got p_max = 0.4 > p_min = 0.3",
            ),
            (
                LearnerParams::default().tau_contradicted(0.0),
                "tau_contradicted must be in (0, 1], got 0",
            ),
            (
                LearnerParams::default().bin_size(0),
                "bin_size must be in [1, 2^30], got 0",
            ),
            (
                LearnerParams::default().rebuild_every(0),
                "rebuild_every must be in [1, 2^30], got 0",
            ),
            (
                LearnerParams::default().max_depth(33),
                "max_depth must be in [0, 32], got 33",
            ),
            (
                LearnerParams::default().max_split_dims(9),
                "max_split_dims must be in [1, 8], got 9",
            ),
        ];
        for (params, message) in cases {
            assert_eq!(params.check().unwrap_err().to_string(), message);
        }
    }

    #[test]
    fn variant_defaults_to_paper_and_parses_its_names() {
        assert_eq!(LearnerValidParams::default().variant(), Variant::Paper);
        for v in Variant::ALL {
            assert_eq!(v.name().parse::<Variant>().unwrap(), v);
        }
        assert_eq!(
            "Improved".parse::<Variant>().unwrap_err().to_string(),
            "variant must be one of paper, improved, got \"Improved\""
        );
    }

    #[test]
    fn round_trips_through_builder() {
        let p = LearnerParams::default().tau(0.9).check().unwrap();
        let q = p.to_params().beta(0.02).check().unwrap();
        assert_eq!((q.tau(), q.beta()), (0.9, 0.02));
    }
}
