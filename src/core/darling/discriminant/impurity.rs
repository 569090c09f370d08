//! Scoring the cuts along one direction: the least Gini impurity over
//! projections sorted once ([`least_impure`]) or binned first
//! ([`binned_least_impure`]).

use super::super::build::{partition, split_between};

/// Bins the discriminant's projections are counted in; the cut is then
/// sought exactly among the projections either side of the best bin edge,
/// so only those are sorted.
const BINS: usize = 64;
/// The least impure threshold over `keys` ([`ordered_bits`] of the
/// projections, ascending), between two neighbouring distinct projections:
/// (impurity, threshold).
///
/// Impurity is the Gini sum `s·f/n` over both sides, `s` and `f` their
/// successes and failures. Only boundary points are scored: cuts next to
/// which the outcome changes or a run of equal projections is mixed, since
/// a concave impurity is never least strictly inside a run of one outcome
/// (Fayyad and Irani, 1992). On a clean boundary that skips nearly every
/// division.
pub(super) fn least_impure(
    keys: impl Iterator<Item = (u64, bool)>,
    n: usize,
    total: f64,
) -> Option<(f64, f64)> {
    least_impure_after(keys, (0.0, 0.0), n, total)
}

/// [`least_impure`] over a run of `keys` that `before` = (exemplars,
/// successes) of the cell precede; the cuts scored lie inside the run.
fn least_impure_after(
    keys: impl Iterator<Item = (u64, bool)>,
    before: (f64, f64),
    n: usize,
    total: f64,
) -> Option<(f64, f64)> {
    let n = n as f64;
    let score = |seen: f64, left: f64| {
        let (nr, sr) = (n - seen, total - left);
        left * (seen - left) / seen + sr * (nr - sr) / nr
    };
    let mut best: Option<(f64, u64, u64)> = None;
    let mut offer = |impurity: f64, below: u64, above: u64| {
        if best.is_none_or(|(b, _, _)| impurity < b) {
            best = Some((impurity, below, above));
        }
    };
    let (mut seen, mut left_successes) = before;
    let mut previous: Option<(u64, bool)> = None;
    // The run of equal projections being read has mixed outcomes.
    let mut run_mixed = false;
    // A cut between two pure runs of one outcome, scored only if the run
    // after it turns out mixed.
    let mut pending: Option<(f64, f64, u64, u64)> = None;
    for (key, success) in keys {
        if let Some((below, last)) = previous {
            if key > below {
                pending = None;
                if run_mixed || success != last {
                    offer(score(seen, left_successes), below, key);
                } else {
                    pending = Some((seen, left_successes, below, key));
                }
                run_mixed = false;
            } else if success != last {
                run_mixed = true;
                if let Some((at_seen, at_left, b, a)) = pending.take() {
                    offer(score(at_seen, at_left), b, a);
                }
            }
        }
        previous = Some((key, success));
        seen += 1.0;
        left_successes += f64::from(u8::from(success));
    }
    let (impurity, below, above) = best?;
    let at = split_between(from_ordered_bits(below), from_ordered_bits(above));
    Some((impurity, at))
}

/// [`least_impure`] over unsorted `keys` (projections as [`ordered_bits`],
/// the outcome in the lowest bit): counted in [`BINS`] equal bins, then
/// sorted and scanned only in the two non-empty bins either side of the
/// purest bin edge. Where the bins cannot split (one value, or a spread that
/// overflows), every key is sorted.
pub(super) fn binned_least_impure(keys: &mut [u64], total: f64) -> Option<(f64, f64)> {
    let n = keys.len();
    let value = |k: u64| from_ordered_bits(k & !1);
    let (low, high) = keys
        .iter()
        .fold((u64::MAX, 0), |(a, b), &k| (a.min(k & !1), b.max(k & !1)));
    let (min, width) = (value(low), value(high) - value(low));
    let scale = BINS as f64 / width;
    let bin = |k: u64| (((value(k) - min) * scale) as usize).min(BINS - 1);
    let edge = (width > 0.0 && width.is_finite())
        .then(|| best_bin_edge(keys.iter().map(|&k| (bin(k), k & 1 == 1)), n, total))
        .flatten();
    let Some((a, b, before)) = edge else {
        keys.sort_unstable();
        return least_impure(keys.iter().map(|&k| (k & !1, k & 1 == 1)), n, total);
    };
    let near = partition(keys, |k| {
        let at = bin(k);
        at == a || at == b
    });
    let run = &mut keys[..near];
    run.sort_unstable();
    least_impure_after(run.iter().map(|&k| (k & !1, k & 1 == 1)), before, n, total)
}

/// The purest edge between two neighbouring non-empty bins `a < b` over
/// `(bin, success)`, with the (exemplars, successes) in the bins below `a`.
fn best_bin_edge(
    binned: impl Iterator<Item = (usize, bool)>,
    n: usize,
    total: f64,
) -> Option<(usize, usize, (f64, f64))> {
    let mut counts = [(0.0f64, 0.0f64); BINS];
    for (b, success) in binned {
        counts[b].0 += 1.0;
        counts[b].1 += f64::from(u8::from(success));
    }
    let n = n as f64;
    // (exemplars, successes) below the last non-empty bin, and through it.
    let (mut below, mut through) = ((0.0, 0.0), (0.0, 0.0));
    let mut last: Option<usize> = None;
    let mut best: Option<(f64, usize, usize, (f64, f64))> = None;
    for (b, &(count, successes)) in counts.iter().enumerate().filter(|(_, c)| c.0 > 0.0) {
        if let Some(a) = last {
            let (seen, left) = through;
            let (nr, sr) = (n - seen, total - left);
            let impurity = left * (seen - left) / seen + sr * (nr - sr) / nr;
            if best.is_none_or(|(i, ..)| impurity < i) {
                best = Some((impurity, a, b, below));
            }
        }
        below = through;
        through = (through.0 + count, through.1 + successes);
        last = Some(b);
    }
    best.map(|(_, a, b, below)| (a, b, below))
}

/// The inverse of [`ordered_bits`].
fn from_ordered_bits(bits: u64) -> f64 {
    if bits >> 63 == 1 {
        f64::from_bits(bits & !(1 << 63))
    } else {
        f64::from_bits(!bits)
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::build::ordered_bits;
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn scoring_boundary_points_only_finds_the_least_impurity_of_all_cuts() {
        let mut r = ChaCha8Rng::seed_from_u64(6);
        for case in 0..500 {
            let n = r.random_range(2..40);
            // Few distinct values, so that runs of equal projections are common.
            let mut keys: Vec<(f64, bool)> = (0..n)
                .map(|_| (f64::from(r.random_range(0..8u8)), r.random_bool(0.5)))
                .collect();
            keys.sort_by(|a, b| a.0.total_cmp(&b.0));
            let total = keys.iter().filter(|k| k.1).count() as f64;
            if total == 0.0 || total == n as f64 {
                // A pure cell is never split.
                continue;
            }
            let brute = (1..n)
                .filter(|&i| keys[i].0 > keys[i - 1].0)
                .map(|i| {
                    let (l, rt) = keys.split_at(i);
                    let s = |side: &[(f64, bool)]| {
                        let s = side.iter().filter(|k| k.1).count() as f64;
                        s * (side.len() as f64 - s) / side.len() as f64
                    };
                    s(l) + s(rt)
                })
                .fold(None, |b: Option<f64>, v| Some(b.map_or(v, |b| b.min(v))));
            let bits = keys.iter().map(|&(v, s)| (ordered_bits(v), s));
            let found = least_impure(bits, n, total).map(|(impurity, _)| impurity);
            match (brute, found) {
                (Some(b), Some(f)) => assert!((b - f).abs() < 1e-12, "case {case}: {b} vs {f} over {keys:?}"),
                (b, f) => assert_eq!(b, f, "case {case}"),
            }
        }
    }

    #[test]
    fn binning_finds_the_exact_cut_of_a_clean_boundary() {
        let mut r = ChaCha8Rng::seed_from_u64(9);
        for case in 0..300 {
            let n = r.random_range(8..2000);
            let t: f64 = r.random();
            // A few far outliers squeeze most projections into a few bins.
            let keys: Vec<u64> = (0..n)
                .map(|i| {
                    let v = if i % 97 == 0 {
                        r.random_range(-1e3..1e3)
                    } else {
                        r.random::<f64>()
                    };
                    (ordered_bits(v) & !1) | u64::from(v > t)
                })
                .collect();
            let total = keys.iter().filter(|k| *k & 1 == 1).count() as f64;
            if total == 0.0 || total == n as f64 {
                continue;
            }
            let mut sorted = keys.clone();
            sorted.sort_unstable();
            let exact = least_impure(sorted.iter().map(|&k| (k & !1, k & 1 == 1)), n, total);
            let binned = binned_least_impure(&mut keys.clone(), total);
            assert_eq!(binned, exact, "case {case}, n {n}");
        }
    }
}
