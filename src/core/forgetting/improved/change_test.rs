//! Local change detection, the improved variant's answer to abrupt change.
//!
//! Outcome-aware forgetting decays a contradicted neighbour faster, but only
//! the m nearest of each new observation, and mostly the nearest few: after
//! the gripper jams, a densely sampled region holds hundreds of exemplars of
//! the old world and needs hundreds of new observations to lose them. A
//! contradiction alone cannot say more, because near a stable boundary
//! every observation contradicts the exemplars across it. What does say
//! more is *when* the evidence was gathered: if, around a new observation,
//! the recent exemplars agree with its outcome far more often than the older
//! ones do, the world there has changed, and the older exemplars that
//! contradict it are obsolete. Near a stable boundary, or under label noise,
//! recent and older exemplars agree equally often and nothing happens.
//!
//! The test looks at the [`test_size`] nearest exemplars of the new
//! observation X (4·m by default, for statistical power), counts an
//! exemplar as recent when it arrived within the last [`horizon`]
//! observations (X itself is recent and agrees), and compares the two
//! agreement rates with a two-proportion z-test. Above `change_z` the older contradicting
//! exemplars among X's m nearest — the neighbourhood eq. 4 decays anyway —
//! are deleted. So the rule reaches no farther than the paper's forgetting
//! (an exemplar that no new observation's m-neighbourhood reaches keeps its
//! weight forever, and a region no longer sampled keeps what it learned),
//! and it is deterministic (it reads exemplar ids, not clocks).

use crate::core::ImprovedRules;

// The constants (the `change_*` rules) are parameters, documented with
// their defaults in `ImprovedRules`. The test runs only where at least
// `change_min_obsolete` older exemplars contradict the new one (default 2:
// same errors on the drift streams as testing every contradiction, within
// 0.0003, and about 10 % more observations per second).

/// Observations during which an exemplar counts as recent:
/// ⌈`change_horizon`/β⌉ (default ⌈1/β⌉, the time in which new observations
/// reach each exemplar about once, m = β·N).
pub fn horizon(rules: &ImprovedRules, beta: f64) -> u64 {
    ImprovedRules::per_beta(rules.change_horizon(), beta) as u64
}

/// Exemplars the test compares, for a forgetting neighbourhood of `m`:
/// `change_size`·m (default 4·m, so that about 4 of them are recent under
/// stationary sampling).
pub fn test_size(rules: &ImprovedRules, m: usize) -> usize {
    rules.change_size() * m
}

/// Exemplars of one age class and how many of them agree with the new outcome.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// Exemplars counted.
    pub count: u32,
    /// Of them, those whose outcome is the new observation's.
    pub agreeing: u32,
}

impl Tally {
    /// Counts one more exemplar.
    pub fn add(&mut self, agrees: bool) {
        self.count += 1;
        self.agreeing += u32::from(agrees);
    }
}

/// Whether the recent exemplars (`recent`, the new observation included)
/// agree with the new outcome significantly more often than the `older` ones.
pub fn changed(recent: Tally, older: Tally, rules: &ImprovedRules) -> bool {
    if (recent.count as usize) < rules.change_min_recent() || older.count == 0 {
        return false;
    }
    let (nr, no) = (f64::from(recent.count), f64::from(older.count));
    let (pr, po) = (f64::from(recent.agreeing) / nr, f64::from(older.agreeing) / no);
    let pooled = f64::from(recent.agreeing + older.agreeing) / (nr + no);
    let se = (pooled * (1.0 - pooled) * (1.0 / nr + 1.0 / no)).sqrt();
    se > 0.0 && (pr - po) / se > rules.change_z()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tally(count: u32, agreeing: u32) -> Tally {
        Tally { count, agreeing }
    }

    #[test]
    fn recent_agreement_against_old_contradiction_is_a_change() {
        // Four recent exemplars (X among them) agree, 36 older contradict.
        assert!(changed(tally(4, 4), tally(36, 0), &ImprovedRules::default()));
        assert!(changed(tally(5, 5), tally(35, 5), &ImprovedRules::default()));
    }

    #[test]
    fn like_rates_or_too_few_recent_are_not() {
        // A stable boundary: both halves mixed alike.
        assert!(!changed(tally(5, 3), tally(35, 20), &ImprovedRules::default()));
        // Label noise: a mislabelled X with one mislabelled recent neighbour.
        assert!(!changed(tally(2, 2), tally(38, 8), &ImprovedRules::default()));
        // Everything agrees: no evidence of anything.
        assert!(!changed(tally(4, 4), tally(36, 36), &ImprovedRules::default()));
        assert!(!changed(tally(4, 4), tally(0, 0), &ImprovedRules::default()));
    }

    #[test]
    fn horizon_and_size_follow_beta_and_m() {
        assert_eq!(horizon(&ImprovedRules::default(), 0.01), 100);
        assert_eq!(horizon(&ImprovedRules::default(), 0.3), 4);
        assert_eq!(test_size(&ImprovedRules::default(), 8), 32);
    }
}
