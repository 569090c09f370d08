//! Learning curve of grasp choice with and without the exploration answer.
//!
//! A robot meets objects from the paper's distribution and must pick one of
//! the nine orientation/approach combinations for each, learning all nine
//! selection maps from the outcomes of the grasps it tried (healthy
//! gripper, no noise). "ranked best" tries the first candidate of
//! `SelectionMaps::rank`; "interval estimation" tries `choose_to_learn`'s
//! pick (the best feasible one, else the largest p+). The curve is the
//! fraction of trials that succeeded, per block of 25, next to the fraction
//! for which some combination would have succeeded. Trees are rebuilt after
//! every trial in both arms, so neither waits for a rebuild.

use std::error::Error;
use std::io::Write;

use darling_grasp::core::{LearnerValidParams, SelectionMaps, Variant, choose_to_learn};
use darling_grasp::gripper::{
    FingerState, OBJECT_DESCRIPTION, ObjectDistribution, ParallelJawGripper, selection_map_specs,
    selection_maps,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const TRIALS: usize = 500;
const BLOCK: usize = 25;

/// Success count per block of `BLOCK` trials, and the achievable count.
fn run(seed: u64, explore: bool) -> Result<(Vec<usize>, Vec<usize>), Box<dyn Error>> {
    let params = LearnerValidParams::default()
        .to_params()
        .variant(Variant::Improved)
        .rebuild_every(1)
        .check()?;
    let mut maps = SelectionMaps::new(&OBJECT_DESCRIPTION, &selection_map_specs(), &params)?;
    let defs = selection_maps();
    let gripper = ParallelJawGripper::paper();
    let objects = ObjectDistribution::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut got, mut possible) = (vec![0; TRIALS / BLOCK], vec![0; TRIALS / BLOCK]);
    for t in 0..TRIALS {
        let object = objects.sample(&mut rng);
        let description = object.description();
        let feasible = |o: &str, a: &str| {
            defs.iter()
                .find(|d| d.to_spec().orientation == o && d.to_spec().approach == a)
                .is_some_and(|d| gripper.feasible(&object, d.orientation, d.approach, FingerState::Healthy))
        };
        let ranked = maps.rank(&description, None, None)?;
        let pick = if explore {
            choose_to_learn(&ranked).unwrap_or(0)
        } else {
            0
        };
        let (o, a) = (
            ranked[pick].orientation.to_string(),
            ranked[pick].approach.to_string(),
        );
        possible[t / BLOCK] += usize::from(
            defs.iter()
                .any(|d| gripper.feasible(&object, d.orientation, d.approach, FingerState::Healthy)),
        );
        let success = feasible(&o, &a);
        got[t / BLOCK] += usize::from(success);
        maps.observe(&o, &a, &description, success)?;
        maps.get_mut(&o, &a)?.learner_mut().rebuild();
    }
    Ok((got, possible))
}

/// Runs both arms over `seeds` seeds, writes the curve to `out` and prints it.
pub fn compare(out: &mut impl Write, seeds: u64) -> Result<(), Box<dyn Error>> {
    writeln!(out, "trials,ranked_best,interval_estimation,achievable")?;
    let blocks = TRIALS / BLOCK;
    let mut sums = [vec![0; blocks], vec![0; blocks], vec![0; blocks]];
    for seed in 0..seeds {
        let (ranked, possible) = run(seed, false)?;
        let (explored, _) = run(seed, true)?;
        for b in 0..blocks {
            sums[0][b] += ranked[b];
            sums[1][b] += explored[b];
            sums[2][b] += possible[b];
        }
    }
    let n = (BLOCK as u64 * seeds) as f64;
    println!("exploration ({seeds} seeds): success rate per {BLOCK} trials");
    println!("trials  ranked best  interval estimation  achievable");
    for b in 0..blocks {
        let rate = |s: &Vec<usize>| s[b] as f64 / n;
        let (r, e, p) = (rate(&sums[0]), rate(&sums[1]), rate(&sums[2]));
        writeln!(out, "{},{r:.4},{e:.4},{p:.4}", (b + 1) * BLOCK)?;
        println!("{:>6}  {r:>11.3}  {e:>19.3}  {p:>10.3}", (b + 1) * BLOCK);
    }
    Ok(())
}
