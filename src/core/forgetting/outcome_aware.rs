//! Outcome-aware forgetting, the improved variant's rule.
//!
//! Eq. 4 decays every neighbour of a new observation at the rate τ, whether
//! the new outcome agrees with it or not, so after an abrupt change the
//! obsolete exemplars need as many new observations to disappear as
//! confirmed ones do, and a mislabelled exemplar lives as long as a right
//! one. Here a neighbour whose outcome the new observation contradicts
//! decays with the same truncated quadratic of eq. 4 but the faster rate
//! `tau_contradicted`; a confirmed neighbour decays at τ as in the paper.
//!
//! The shape of the neighbourhood (the m nearest, eq. 4's rim) is unchanged,
//! so the rule stays local: an exemplar that no new observation's
//! neighbourhood reaches keeps its weight forever. For the same m every
//! neighbour decays at least as fast as in the paper, so this rule alone
//! never lets the store outgrow the paper's asymptote (fig. 8).

use super::forgetting_coefficient;

/// γ for a neighbour at squared distance `d2_k` (rim at `d2_m`) whose stored
/// outcome `agrees` with the new observation's or not.
pub fn coefficient(d2_k: f64, d2_m: f64, tau: f64, tau_contradicted: f64, agrees: bool) -> f64 {
    let rate = if agrees { tau } else { tau_contradicted.min(tau) };
    forgetting_coefficient(d2_k, d2_m, rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contradicted_neighbours_decay_faster_confirmed_ones_as_in_eq4() {
        assert_eq!(coefficient(0.0, 4.0, 0.8, 0.5, true), 0.8);
        assert_eq!(coefficient(0.0, 4.0, 0.8, 0.5, false), 0.5);
        assert!((coefficient(1.0, 4.0, 0.8, 0.5, false) - 0.625).abs() < 1e-15);
        assert_eq!(coefficient(4.0, 4.0, 0.8, 0.5, false), 1.0);
        assert_eq!(coefficient(5.0, 4.0, 0.8, 0.5, false), 1.0);
    }

    #[test]
    fn never_slower_than_the_paper() {
        // A contradiction rate above τ would make contradicted evidence outlive
        // confirmed evidence; it is capped at τ.
        assert_eq!(coefficient(0.0, 4.0, 0.8, 0.9, false), 0.8);
    }
}
