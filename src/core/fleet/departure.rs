//! Does one source's evidence still agree with the fleet's?
//!
//! Every outcome a source reports is first predicted by the fleet's map
//! (test, then train). A healthy source misses at the fleet's own rate: label
//! noise plus the map's error near its boundaries. A source whose gripper
//! changed misses far more often, but only where the change is, so the test
//! counts the misses of the source's last `window` outcomes and compares them
//! with the fleet-wide rate by a one-sided binomial z-score. Where it departs,
//! the misses name the region and the direction of the change.

use super::FleetValidParams;

/// One outcome of a source as the fleet's map predicted it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scored {
    /// Where it was tried.
    pub location: Vec<f64>,
    /// Its outcome.
    pub success: bool,
    /// Whether the fleet's map mispredicted it.
    pub miss: bool,
    /// The source's outcome count (1-based) on this map at it.
    pub trial: u64,
    /// The caller's id of the outcome (the node: its `trial_id`).
    pub id: u64,
}

/// Which way a departed source's outcomes differ from the fleet's map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// The fleet predicts success where this source now fails.
    SuccessFell,
    /// The fleet predicts failure where this source now succeeds.
    SuccessRose,
}

/// A departure of one source from the fleet, as first detected.
#[derive(Debug, Clone, PartialEq)]
pub struct Departure {
    /// Which way its outcomes changed.
    pub direction: Direction,
    /// Per attribute, the smallest and largest value among the misses of that
    /// direction in the window: where the change was seen.
    pub region: Vec<(f64, f64)>,
    /// The source's own trial count (1-based) at the first of those misses.
    pub since_trial: u64,
    /// The caller's id of that first miss (the node: its `trial_id`).
    pub since_id: u64,
    /// Misses in the window when it was raised.
    pub misses: usize,
    /// The window's length.
    pub window: usize,
}

/// The windowed miss test of one source in one map.
#[derive(Debug, Clone, PartialEq)]
pub struct DepartureTest {
    recent: std::collections::VecDeque<Scored>,
    misses: usize,
    trials: u64,
    departure: Option<Departure>,
}

/// What one scored outcome changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// Nothing: still agreeing, or still departed.
    None,
    /// The source departed with this outcome.
    Raised,
    /// The source agrees with the fleet again.
    Cleared,
}

impl Default for DepartureTest {
    fn default() -> Self {
        Self::new()
    }
}

impl DepartureTest {
    /// A test that has seen nothing.
    pub fn new() -> Self {
        Self {
            recent: std::collections::VecDeque::new(),
            misses: 0,
            trials: 0,
            departure: None,
        }
    }

    /// The departure in force, if any.
    pub fn departure(&self) -> Option<&Departure> {
        self.departure.as_ref()
    }

    /// Outcomes of this source scored so far.
    pub fn trials(&self) -> u64 {
        self.trials
    }

    /// Misses and outcomes in the window now.
    pub fn window_counts(&self) -> (usize, usize) {
        (self.misses, self.recent.len())
    }

    /// Whether the window's misses already exceed the fleet's rate by more
    /// than `z_clear` standard deviations: not a departure yet, but the
    /// source's surprising outcomes should wait before the fleet learns them.
    pub fn suspicious(&self, fleet_rate: Option<f64>, params: &FleetValidParams) -> bool {
        let Some(fleet_rate) = fleet_rate else {
            return false;
        };
        !self.recent.is_empty()
            && excess_z(self.misses, self.recent.len(), fleet_rate, params.min_rate()) > params.z_clear()
    }

    /// Records one outcome (`id` is the caller's) and whether the fleet's
    /// map mispredicted it; `fleet_rate` is the miss rate it is judged
    /// against, `None` when there is no fleet to judge it against (no other
    /// source agrees with the map over a window): then nothing changes but
    /// the window, so a lone source never departs from itself.
    pub fn record(
        &mut self,
        outcome: (&[f64], bool, u64),
        miss: bool,
        fleet_rate: Option<f64>,
        params: &FleetValidParams,
    ) -> Transition {
        let (location, success, id) = outcome;
        self.trials += 1;
        self.push(location, success, miss, id, params.window());
        let Some(fleet_rate) = fleet_rate else {
            return Transition::None;
        };
        if self.recent.len() < params.window() {
            return Transition::None;
        }
        let z = excess_z(self.misses, self.recent.len(), fleet_rate, params.min_rate());
        match self.departure {
            None if z > params.z_raise() && self.misses >= params.min_misses() => {
                self.departure = Some(self.describe());
                Transition::Raised
            }
            Some(_) if z < params.z_clear() => {
                self.departure = None;
                Transition::Cleared
            }
            _ => Transition::None,
        }
    }

    /// Drops the oldest outcomes beyond `window` (a shorter window set).
    pub fn trim(&mut self, window: usize) {
        while self.recent.len() > window
            && let Some(old) = self.recent.pop_front()
        {
            self.misses -= usize::from(old.miss);
        }
    }

    fn push(&mut self, location: &[f64], success: bool, miss: bool, id: u64, window: usize) {
        if self.recent.len() == window
            && let Some(old) = self.recent.pop_front()
        {
            self.misses -= usize::from(old.miss);
        }
        self.misses += usize::from(miss);
        self.recent.push_back(Scored {
            location: location.to_vec(),
            success,
            miss,
            trial: self.trials,
            id,
        });
    }

    /// The region and direction of the misses now in the window: the
    /// direction most of them share, and the box they span.
    fn describe(&self) -> Departure {
        let fell = self.recent.iter().filter(|s| s.miss && !s.success).count();
        let direction = if 2 * fell >= self.misses {
            Direction::SuccessFell
        } else {
            Direction::SuccessRose
        };
        let wanted = direction == Direction::SuccessRose;
        let chosen: Vec<&Scored> = self
            .recent
            .iter()
            .filter(|s| s.miss && s.success == wanted)
            .collect();
        let dims = chosen.first().map_or(0, |s| s.location.len());
        let region = (0..dims)
            .map(|d| {
                chosen
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                        (lo.min(s.location[d]), hi.max(s.location[d]))
                    })
            })
            .collect();
        Departure {
            direction,
            region,
            since_trial: chosen.first().map_or(self.trials, |s| s.trial),
            since_id: chosen.first().map_or(0, |s| s.id),
            misses: self.misses,
            window: self.recent.len(),
        }
    }
}

/// Everything that decides a [`DepartureTest`]'s future, for snapshots.
#[derive(Debug, Clone, PartialEq)]
pub struct TestParts {
    /// The window, oldest first.
    pub recent: Vec<Scored>,
    /// Outcomes scored so far.
    pub trials: u64,
    /// The departure in force.
    pub departure: Option<Departure>,
}

impl DepartureTest {
    /// The test's state (see [`TestParts`]).
    pub fn to_parts(&self) -> TestParts {
        TestParts {
            recent: self.recent.iter().cloned().collect(),
            trials: self.trials,
            departure: self.departure.clone(),
        }
    }

    /// A test from saved parts over `dims` attributes, after checking that
    /// a test could have them.
    pub fn from_parts(parts: TestParts, dims: usize, params: &FleetValidParams) -> Result<Self, String> {
        if parts.recent.len() > params.window() {
            return Err(format!(
                "{} outcomes in a window of {}",
                parts.recent.len(),
                params.window()
            ));
        }
        let mut previous = 0;
        for s in &parts.recent {
            if s.location.len() != dims || s.location.iter().any(|v| !v.is_finite()) {
                return Err(format!("outcome {}: not {dims} finite attributes", s.trial));
            }
            if s.trial <= previous || s.trial > parts.trials {
                return Err(format!(
                    "outcome {} out of order or after the count {}",
                    s.trial, parts.trials
                ));
            }
            previous = s.trial;
        }
        if let Some(d) = &parts.departure
            && (d.region.len() > dims
                || d.region
                    .iter()
                    .any(|(lo, hi)| lo.is_nan() || hi.is_nan() || lo > hi))
        {
            return Err("a departure's region is not a box over the map's attributes".into());
        }
        Ok(Self {
            misses: parts.recent.iter().filter(|s| s.miss).count(),
            recent: parts.recent.into(),
            trials: parts.trials,
            departure: parts.departure,
        })
    }
}

/// How far `misses` of `n` exceed what the fleet's rate predicts, in standard
/// deviations of a binomial count. The rate is floored at `min_rate`: a fleet
/// that has not missed lately would otherwise make a single miss significant.
pub fn excess_z(misses: usize, n: usize, fleet_rate: f64, min_rate: f64) -> f64 {
    let p = fleet_rate.clamp(min_rate, 1.0 - min_rate);
    let n = n as f64;
    (misses as f64 - n * p) / (n * p * (1.0 - p)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fleet::FleetParams;

    fn params() -> FleetValidParams {
        FleetParams::default().check().unwrap()
    }

    #[test]
    fn a_source_missing_at_the_fleet_rate_never_departs() {
        let p = params();
        let mut test = DepartureTest::new();
        for i in 0..10_000 {
            // One miss in 20: the fleet's own rate.
            let t = test.record((&[0.5], true, i), i % 20 == 0, Some(0.05), &p);
            assert_eq!(t, Transition::None, "at outcome {i}");
        }
    }

    #[test]
    fn misses_in_one_region_raise_a_departure_that_names_it() {
        let p = params();
        let mut test = DepartureTest::new();
        for _ in 0..p.window() {
            test.record((&[0.9, 0.5], true, 0), false, Some(0.05), &p);
        }
        let mut raised = None;
        for i in 0..p.window() {
            let x = 0.1 + 0.01 * (i % 10) as f64;
            if test.record((&[x, 0.5], false, 1000 + i as u64), true, Some(0.05), &p) == Transition::Raised {
                raised = Some(i);
                break;
            }
        }
        let at = raised.expect("consistent misses must raise a departure");
        assert!(at < p.window(), "raised after {at} misses");
        let d = test.departure().unwrap();
        assert_eq!(d.direction, Direction::SuccessFell);
        assert!(d.region[0].0 >= 0.1 && d.region[0].1 <= 0.2, "{:?}", d.region);
        assert_eq!(d.since_trial, p.window() as u64 + 1);
        assert_eq!(d.since_id, 1000);
    }

    #[test]
    fn a_departure_clears_when_the_source_agrees_again() {
        let p = params();
        let mut test = DepartureTest::new();
        for _ in 0..2 * p.window() {
            test.record((&[0.1], false, 0), true, Some(0.05), &p);
        }
        assert!(test.departure().is_some());
        let cleared = (0..2 * p.window())
            .any(|_| test.record((&[0.1], true, 0), false, Some(0.05), &p) == Transition::Cleared);
        assert!(cleared);
        assert!(test.departure().is_none());
    }

    #[test]
    fn without_a_fleet_to_compare_with_nothing_departs() {
        let p = params();
        let mut test = DepartureTest::new();
        for i in 0..4 * p.window() as u64 {
            assert_eq!(test.record((&[0.1], false, i), true, None, &p), Transition::None);
        }
        assert!(test.departure().is_none() && !test.suspicious(None, &p));
    }

    #[test]
    fn parts_round_trip_and_bad_ones_are_refused() {
        let p = params();
        let mut test = DepartureTest::new();
        for i in 0..3 * p.window() as u64 {
            test.record((&[0.1, 0.2], i % 2 == 0, i), i > 50, Some(0.05), &p);
        }
        assert!(test.departure().is_some());
        let parts = test.to_parts();
        assert_eq!(DepartureTest::from_parts(parts.clone(), 2, &p).unwrap(), test);
        assert!(
            DepartureTest::from_parts(parts.clone(), 3, &p).is_err(),
            "wrong dims"
        );
        let mut late = parts.clone();
        late.trials = 3;
        assert!(DepartureTest::from_parts(late, 2, &p).is_err(), "after the count");
        let mut nan = parts;
        nan.recent[0].location[0] = f64::NAN;
        assert!(DepartureTest::from_parts(nan, 2, &p).is_err(), "not finite");
    }

    #[test]
    fn the_z_score_grows_with_the_excess() {
        assert!(excess_z(10, 40, 0.05, 0.02) > excess_z(5, 40, 0.05, 0.02));
        assert!(excess_z(1, 40, 0.05, 0.02) < 0.0);
        // A fleet rate of 0 is floored, so the score stays finite.
        assert!(excess_z(1, 40, 0.0, 0.02).is_finite());
    }
}
