//! The improved variant's answer: one coherent reading of the live store.
//!
//! A tree answers with what the store held at its last rebuild; a robot
//! asks between rebuilds too, and on the drift streams the answers given
//! between rebuilds were the wrong ones right after a change. So the
//! improved variant answers from the forgetting-filtered store itself, which
//! every observation updates at once: the `answer_neighbours` stored
//! exemplars nearest the query are the evidence. During a change episode
//! they are the nearest of those stored since the change, looked for among
//! the `answer_reach · answer_neighbours` nearest (at most 64), where at
//! least `answer_min_new` are there: after a change the new evidence is
//! sparse, and the old evidence around a query outnumbers it long after the
//! world changed. Where one axis-aligned cut separates the evidence's
//! successes from its failures, only its side of the query speaks
//! (`learner::boundary`). Everything in the answer is read from that one evidence:
//!
//! - `successes` of `support` exemplars, the interval of eq. 2 over them;
//! - `feasible` by the paper's labelling rule over that interval: p− > p_min
//!   is feasible, p+ < p_max is infeasible, an indeterminate interval takes
//!   the majority (as the paper's deepest regions do);
//! - no stored exemplar: support 0, no interval, not feasible.
//!
//! So p− > p_min implies feasible and p+ < p_max implies infeasible for every
//! answer, whatever the parameters, and the ranking and the exploration rule,
//! which read these fields, read the same evidence that decided `feasible`.

use super::{Learner, boundary};
use crate::core::darling::Prediction;
use crate::core::interval::{Interval, wilson_interval};
use crate::core::params::{ANSWER_NEIGHBOURS_LIMIT, LearnerValidParams};

/// The answer of `learner`'s live store at an already checked `query`.
pub fn answer<'a>(learner: &Learner, query: &[f64]) -> Prediction<'a> {
    let params = &learner.params;
    let store = &learner.store;
    let k = params.answer_neighbours();
    let mut evidence = Vec::with_capacity(k);
    match learner.improved.episode_start() {
        Some(start) => {
            let reach = params.rules().answer_reach() * k;
            store.nearest_evidence(query, reach.min(ANSWER_NEIGHBOURS_LIMIT), &mut evidence);
            store.keep_since_change(&mut evidence, params.answer_min_new(), start);
            evidence.truncate(k);
        }
        None => store.nearest_evidence(query, k, &mut evidence),
    }
    boundary::narrow_to_side(
        query,
        &mut evidence,
        |slot| store.location(slot),
        |slot| store.success(slot),
        params.rules().answer_split(),
    );
    let support = evidence.len() as u32;
    let successes = evidence.iter().filter(|nb| store.success(nb.slot)).count() as u32;
    let Some(interval) = wilson_interval(u64::from(successes), u64::from(support), params.coefficient())
    else {
        return Prediction::NO_TREE;
    };
    Prediction {
        feasible: label(interval, successes, support, params),
        interval: Some(interval),
        support,
        successes,
        region: None,
    }
}

/// The paper's labelling rule (fig. 4) for `successes` of `n` with `interval`.
pub fn label(interval: Interval, successes: u32, n: u32, params: &LearnerValidParams) -> bool {
    if interval.lower > params.p_min() {
        true
    } else if interval.upper < params.p_max() {
        false
    } else {
        2 * u64::from(successes) > u64::from(n)
    }
}
