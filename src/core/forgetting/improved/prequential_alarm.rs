//! A store-wide change alarm from prequential error, the improved variant's
//! answer to an abrupt change over a whole densely sampled region.
//!
//! The [`change_test`](super::change_test) reads one neighbourhood, so it
//! needs several recent exemplars there before it can speak: at a store of
//! N it waits for about 3·N/(4m) new observations. After the gripper jams,
//! the world changes everywhere at once, and every region waits that long.
//! What says more, and sooner, is how often the store has been wrong lately:
//! each new observation is first predicted by the majority of its m nearest
//! (test, then train). When the recent misses rise far above their long-run
//! rate the world has changed somewhere in the sampled region, and until
//! they fall back the older exemplars that a new observation contradicts
//! within its own neighbourhood are deleted at once, as a positive change
//! test would.
//!
//! Deleting reaches the `alarm_reach`·m nearest, not only eq. 4's m: the
//! change is known, and m is small (β·N, about 8), so the m nearest alone
//! clear an old region at the pace of its sampling. Twice that still stays
//! inside the region the new observation samples (the locality tests of
//! `forgetting::improved` and `tests/core_improved.rs` hold; four times does not).
//!
//! Only observations inside the store's support count and act: those whose
//! m-th neighbour is no farther than `alarm_support` times the typical distance.
//! The first observations of a newly sampled region are far from every
//! stored exemplar; their misses say nothing about change, and their
//! neighbourhoods reach into regions they know nothing of.

use crate::core::ImprovedRules;

// The constants (the `alarm_*` and `episode_*` rules) are parameters,
// documented with their defaults in `ImprovedRules`.

/// Supported observations the recent miss rate is taken over:
/// ⌈`alarm_window`/β⌉ (default ⌈1/(2β)⌉, half the time in which new
/// observations reach each exemplar once).
pub fn window(rules: &ImprovedRules, beta: f64) -> usize {
    ImprovedRules::per_beta(rules.alarm_window(), beta)
}

/// Rate at which the baseline follows the misses that leave the window:
/// over `alarm_memory` windows (default ten).
pub fn baseline_rate(rules: &ImprovedRules, beta: f64) -> f64 {
    1.0 / (rules.alarm_memory() * window(rules, beta)) as f64
}

/// Quiet observations (no raised alarm) that end a change episode,
/// ⌈`episode_gap`/β⌉ (default ⌈3/β⌉): an alarm raised sooner again belongs
/// to the same change.
pub fn episode_gap(rules: &ImprovedRules, beta: f64) -> usize {
    ImprovedRules::per_beta(rules.episode_gap(), beta)
}

/// Observations for which the evidence since a change takes precedence
/// where it covers a query, ⌈`episode_horizon`/β⌉ (default ⌈10/β⌉): by then
/// new observations have reached every exemplar of a sampled region about
/// ten times (m = β·N each), so what is older and still stored there has
/// been confirmed, not overruled.
pub fn episode_horizon(rules: &ImprovedRules, beta: f64) -> usize {
    ImprovedRules::per_beta(rules.episode_horizon(), beta)
}

/// A change episode: ids of the observation at which the alarm was first
/// raised and of the last one at which it was raised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Episode {
    /// The first observation of the episode's evidence.
    pub start: u64,
    /// The latest observation at which the alarm was raised.
    pub last_raised: u64,
}

/// Misses of the last `window` supported observations against their
/// long-run rate, the typical neighbourhood radius, and the change episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PrequentialAlarm {
    /// Miss or not, per recent supported observation, oldest first.
    recent: std::collections::VecDeque<bool>,
    misses: u32,
    /// Long-run miss rate of the observations that left `recent`.
    baseline: Option<f64>,
    /// Running mean of ln d²_m over all observations (geometric, so one far
    /// observation moves it little).
    log_d2_m: Option<f64>,
    /// The change being followed, if any.
    episode: Option<Episode>,
}

/// The alarm's state as plain data, for saving a store (see `StoreParts`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AlarmParts {
    /// Miss or not, per recent supported observation, oldest first.
    pub recent: Vec<bool>,
    /// Long-run miss rate, once an observation has left the window.
    pub baseline: Option<f64>,
    /// Running mean of ln d²_m, once there was an observation.
    pub log_d2_m: Option<f64>,
    /// The change episode being followed (`start <= last_raised`).
    pub episode: Option<Episode>,
}

impl AlarmParts {
    /// Whether the values are ones an alarm can hold.
    pub fn check(&self) -> Result<(), String> {
        if self.baseline.is_some_and(|b| !(0.0..=1.0).contains(&b)) {
            return Err(format!("alarm baseline {:?} is outside [0, 1]", self.baseline));
        }
        if self.log_d2_m.is_some_and(|l| !l.is_finite()) {
            return Err(format!("alarm radius {:?} is not finite", self.log_d2_m));
        }
        if self.episode.is_some_and(|e| e.start > e.last_raised) {
            return Err(format!("alarm episode {:?} ends before it starts", self.episode));
        }
        if u32::try_from(self.recent.len()).is_err() {
            return Err("alarm window is too long".into());
        }
        Ok(())
    }
}

impl PrequentialAlarm {
    /// The state as plain data.
    pub fn to_parts(&self) -> AlarmParts {
        AlarmParts {
            recent: self.recent.iter().copied().collect(),
            baseline: self.baseline,
            log_d2_m: self.log_d2_m,
            episode: self.episode,
        }
    }

    /// The alarm of checked parts ([`AlarmParts::check`]).
    pub fn from_parts(parts: AlarmParts) -> Self {
        Self {
            misses: parts.recent.iter().filter(|&&m| m).count() as u32,
            recent: parts.recent.into(),
            baseline: parts.baseline,
            log_d2_m: parts.log_d2_m,
            episode: parts.episode,
        }
    }

    /// Whether an observation whose m-th neighbour lies at squared distance
    /// `d2_m` is inside the support (within `support` times the typical
    /// distance); updates the typical radius with rate `rate`.
    pub fn supported(&mut self, d2_m: f64, rate: f64, support: f64) -> bool {
        let ln = d2_m.max(f64::MIN_POSITIVE).ln();
        let typical = *self.log_d2_m.get_or_insert(ln);
        self.log_d2_m = Some(typical + rate * (ln - typical));
        ln <= typical + 2.0 * support.ln()
    }

    /// Records whether a supported observation was `missed`, in a window of
    /// `window` observations whose leavers feed the baseline at `rate`.
    pub fn record(&mut self, missed: bool, window: usize, rate: f64) {
        self.recent.push_back(missed);
        self.misses += u32::from(missed);
        while self.recent.len() > window {
            // The first baseline is the first full window's rate, not one
            // observation's 0 or 1.
            let first = f64::from(self.misses) / self.recent.len() as f64;
            let left = self.recent.pop_front().is_some_and(|m| m);
            self.misses -= u32::from(left);
            let p = f64::from(u8::from(left));
            self.baseline = Some(self.baseline.map_or(first, |base| base + rate * (p - base)));
        }
    }

    /// Follows the change episode after observation `id`: one starts where
    /// the alarm is raised after [`episode_gap`] quiet observations, and
    /// ends [`episode_horizon`] observations after its start.
    pub fn track_episode(&mut self, id: u64, rules: &ImprovedRules, beta: f64) {
        if self.raised(rules.alarm_z()) {
            let quiet = |e: &Episode| id.saturating_sub(e.last_raised) > episode_gap(rules, beta) as u64;
            match &mut self.episode {
                Some(e) if !quiet(e) => e.last_raised = id,
                _ => {
                    self.episode = Some(Episode {
                        start: id,
                        last_raised: id,
                    })
                }
            }
        }
        let over = |e: &Episode| id.saturating_sub(e.start) > episode_horizon(rules, beta) as u64;
        if self.episode.as_ref().is_some_and(over) {
            self.episode = None;
        }
    }

    /// The change episode being followed, if any.
    pub fn episode(&self) -> Option<Episode> {
        self.episode
    }

    /// Whether the recent misses are significantly above the baseline (z above `z`).
    pub fn raised(&self, z: f64) -> bool {
        let (Some(base), n) = (self.baseline, self.recent.len()) else {
            return false;
        };
        let n = n as f64;
        // A rate estimated as 0 still has a miss in it now and then.
        let p = base.max(1.0 / n);
        let recent = f64::from(self.misses) / n;
        (recent - p) / (p * (1.0 - p) / n).sqrt() > z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default `alarm_z`.
    const Z: f64 = 4.0;

    #[test]
    fn a_jump_in_misses_raises_it_and_steady_noise_does_not() {
        let mut alarm = PrequentialAlarm::default();
        for i in 0..1000 {
            alarm.record(i % 7 == 0, 50, 0.002);
            assert!(!alarm.raised(Z), "steady 14 % misses raised it at {i}");
        }
        // A jam: most predictions fail from now on.
        for _ in 0..15 {
            alarm.record(true, 50, 0.002);
        }
        assert!(alarm.raised(Z));
    }

    #[test]
    fn a_store_that_was_never_wrong_is_alarmed_by_a_few_misses() {
        let mut alarm = PrequentialAlarm::default();
        for _ in 0..200 {
            alarm.record(false, 50, 0.002);
        }
        for _ in 0..4 {
            alarm.record(true, 50, 0.002);
        }
        assert!(!alarm.raised(Z), "4 in 50 against a floor of 1 in 50");
        for _ in 0..3 {
            alarm.record(true, 50, 0.002);
        }
        assert!(alarm.raised(Z));
    }

    #[test]
    fn parts_round_trip() {
        let mut alarm = PrequentialAlarm::default();
        for i in 0..120 {
            alarm.supported(1e-3 * f64::from(i % 5 + 1), 0.01, 2.0);
            alarm.record(i % 3 == 0, 50, 0.002);
        }
        let parts = alarm.to_parts();
        assert!(parts.check().is_ok());
        assert_eq!(PrequentialAlarm::from_parts(parts), alarm);
        let bad = AlarmParts {
            baseline: Some(f64::NAN),
            ..AlarmParts::default()
        };
        assert!(bad.check().is_err());
    }

    #[test]
    fn an_episode_starts_with_a_raised_alarm_and_ends_after_its_horizon() {
        let beta = 0.01;
        let mut alarm = PrequentialAlarm::default();
        let mut id = 0;
        let step = |alarm: &mut PrequentialAlarm, id: &mut u64, missed: bool| {
            alarm.record(missed, 50, 0.002);
            alarm.track_episode(*id, &ImprovedRules::default(), beta);
            *id += 1;
        };
        for _ in 0..500 {
            step(&mut alarm, &mut id, false);
        }
        assert_eq!(alarm.episode(), None);
        for _ in 0..20 {
            step(&mut alarm, &mut id, true);
        }
        let first = alarm.episode().expect("a jump in misses starts an episode");
        assert!((500..520).contains(&first.start), "{first:?}");
        // Quiet, then raised again within the gap: the same episode.
        for _ in 0..100 {
            step(&mut alarm, &mut id, false);
        }
        for _ in 0..20 {
            step(&mut alarm, &mut id, true);
        }
        assert_eq!(alarm.episode().map(|e| e.start), Some(first.start));
        assert!(alarm.episode().unwrap().last_raised > first.last_raised);
        // Quiet for the rest of the horizon: over.
        while id <= first.start + episode_horizon(&ImprovedRules::default(), beta) as u64 + 1 {
            step(&mut alarm, &mut id, false);
        }
        assert_eq!(alarm.episode(), None);
        let bad = AlarmParts {
            episode: Some(Episode {
                start: 9,
                last_raised: 3,
            }),
            ..AlarmParts::default()
        };
        assert!(bad.check().is_err());
    }

    #[test]
    fn far_observations_are_outside_the_support() {
        let mut alarm = PrequentialAlarm::default();
        for _ in 0..100 {
            assert!(alarm.supported(1e-4, 0.01, 2.0));
        }
        assert!(alarm.supported(3.9e-4, 0.01, 2.0));
        assert!(!alarm.supported(1e-2, 0.01, 2.0));
    }
}
