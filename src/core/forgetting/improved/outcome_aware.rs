//! Outcome-aware forgetting, the improved variant's rule.
//!
//! Eq. 4 decays every neighbour of a new observation at the rate τ, whether
//! the new outcome agrees with it or not, so after an abrupt change the
//! obsolete exemplars need as many new observations to disappear as
//! confirmed ones do, and a mislabelled exemplar lives as long as a right
//! one. Here a neighbour whose outcome the new observation contradicts
//! decays with the same truncated quadratic of eq. 4 but the faster rate
//! `tau_contradicted`.
//!
//! A confirmed neighbour decays at τ as in the paper where the whole
//! neighbourhood agrees with the new outcome: there one exemplar says what
//! many would. Where the neighbourhood is mixed — a boundary, or label
//! noise — it decays at the slower rate √τ (two confirmations count as one
//! elsewhere), because that is where the map needs more evidence: the
//! resolution of a boundary is the spacing of the exemplars on either side,
//! and under noise a label is a vote of many. So the store grows denser
//! where the outcome changes and stays sparse where it does not.
//!
//! The shape of the neighbourhood (the m nearest, eq. 4's rim) is unchanged,
//! so the rule stays local: an exemplar that no new observation's
//! neighbourhood reaches keeps its weight forever. Every neighbour decays at
//! least as fast as in the paper with √τ, so the store stays bounded by that
//! τ's asymptote (fig. 8).

use crate::core::forgetting::forgetting_coefficient;

/// Whether every one of the new observation's m nearest has its outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Neighbourhood {
    /// Every neighbour agrees with the new outcome.
    Agreeing,
    /// Some neighbour contradicts it: a boundary, or a mislabelled trial.
    Mixed,
}

impl Neighbourhood {
    /// The kind of a neighbourhood of `total` exemplars of which `agreeing`
    /// have the new observation's outcome.
    pub fn of(agreeing: usize, total: usize) -> Self {
        if agreeing == total {
            Self::Agreeing
        } else {
            Self::Mixed
        }
    }
}

/// γ for a neighbour at squared distance `d2_k` (rim at `d2_m`) whose stored
/// outcome `agrees` with the new observation's or not, in a neighbourhood
/// of the given kind.
pub fn coefficient(
    d2_k: f64,
    d2_m: f64,
    tau: f64,
    tau_contradicted: f64,
    agrees: bool,
    kind: Neighbourhood,
) -> f64 {
    let rate = match (agrees, kind) {
        (false, _) => tau_contradicted.min(tau),
        (true, Neighbourhood::Agreeing) => tau,
        (true, Neighbourhood::Mixed) => tau.sqrt(),
    };
    forgetting_coefficient(d2_k, d2_m, rate)
}

#[cfg(test)]
mod tests {
    use super::Neighbourhood::{Agreeing, Mixed};
    use super::*;

    #[test]
    fn contradicted_neighbours_decay_faster_confirmed_ones_as_in_eq4() {
        assert_eq!(coefficient(0.0, 4.0, 0.8, 0.5, true, Agreeing), 0.8);
        assert_eq!(coefficient(0.0, 4.0, 0.8, 0.5, false, Mixed), 0.5);
        assert!((coefficient(1.0, 4.0, 0.8, 0.5, false, Mixed) - 0.625).abs() < 1e-15);
        assert_eq!(coefficient(4.0, 4.0, 0.8, 0.5, false, Mixed), 1.0);
        assert_eq!(coefficient(5.0, 4.0, 0.8, 0.5, false, Mixed), 1.0);
    }

    #[test]
    fn confirmed_neighbours_in_a_mixed_neighbourhood_decay_at_the_root_of_tau() {
        assert!((coefficient(0.0, 4.0, 0.81, 0.5, true, Mixed) - 0.9).abs() < 1e-15);
        // Halfway to the rim, as eq. 4 with the slower rate.
        assert!((coefficient(1.0, 4.0, 0.81, 0.5, true, Mixed) - 0.925).abs() < 1e-15);
    }

    #[test]
    fn one_contradiction_makes_a_neighbourhood_mixed() {
        assert_eq!(Neighbourhood::of(2, 2), Agreeing);
        assert_eq!(Neighbourhood::of(1, 2), Mixed);
        assert_eq!(Neighbourhood::of(0, 1), Mixed);
        assert_eq!(Neighbourhood::of(0, 0), Agreeing);
    }

    #[test]
    fn never_slower_than_the_paper_for_a_contradicted_neighbour() {
        // A contradiction rate above τ would make contradicted evidence outlive
        // confirmed evidence; it is capped at τ.
        assert_eq!(coefficient(0.0, 4.0, 0.8, 0.9, false, Mixed), 0.8);
    }
}
