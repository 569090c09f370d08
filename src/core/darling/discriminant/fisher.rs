//! Fisher's linear discriminant of a cell: the direction along which its
//! successes and failures are farthest apart for their spread.

use nalgebra::{DMatrix, DVector};

use super::Entry;
use crate::core::exemplar::TrainingSet;

/// Relative ridge added to the pooled scatter, so that a degenerate cell
/// (all exemplars on a line) still has a discriminant.
const RIDGE: f64 = 1e-9;

/// Fisher's discriminant of the cell, `S_w^-1 (mean_success - mean_failure)`,
/// normalised; `None` if it is not finite.
///
/// One pass gathers each outcome's count, sum and sum of outer products,
/// taken about the first member so that coordinates far from the origin
/// lose no precision to the subtraction of the means.
pub(super) fn fisher_direction(
    set: &TrainingSet,
    members: &[Entry],
    moments: &mut Vec<f64>,
) -> Option<Vec<f64>> {
    let d = set.dims();
    let origin = set.location(members.first()?.index as usize);
    // Per outcome: count, d sums, d·d products (upper triangle used).
    let stride = 1 + d + d * d;
    moments.clear();
    moments.resize(2 * stride, 0.0);
    // The robot's maps have 2 to 4 attributes: fixed-size accumulators
    // unroll (the pass is most of a build's cost over a curved boundary).
    match d {
        2 => accumulate::<2>(set, members, origin, moments),
        3 => accumulate::<3>(set, members, origin, moments),
        4 => accumulate::<4>(set, members, origin, moments),
        _ => accumulate_any(set, members, origin, moments),
    }
    let (failure, success) = moments.split_at(stride);
    let mean = |m: &[f64], r: usize| m[1 + r] / m[0];
    // Pooled within-outcome scatter: sum over outcomes of S - n·mean·meanᵀ.
    let pooled = |r: usize, k: usize| {
        let (r, k) = (r.min(k), r.max(k));
        [failure, success]
            .iter()
            .map(|m| m[1 + d + r * d + k] - m[0] * mean(m, r) * mean(m, k))
            .sum::<f64>()
    };
    let trace: f64 = (0..d).map(|k| pooled(k, k)).sum();
    let ridge = RIDGE * trace / d as f64 + f64::MIN_POSITIVE;
    let scatter = DMatrix::from_fn(d, d, |r, k| pooled(r, k) + if r == k { ridge } else { 0.0 });
    let gap = DVector::from_fn(d, |r, _| mean(success, r) - mean(failure, r));
    let w = scatter.cholesky()?.solve(&gap);
    let norm = w.norm();
    (norm.is_finite() && norm > 0.0).then(|| w.iter().map(|v| v / norm).collect())
}

/// Adds each member's count, coordinates and products (about `origin`)
/// to `moments`, laid out per outcome as count, D sums, D·D products.
fn accumulate<const D: usize>(set: &TrainingSet, members: &[Entry], origin: &[f64], moments: &mut [f64]) {
    let mut count = [0.0; 2];
    let mut sums = [[0.0; D]; 2];
    let mut products = [[[0.0; D]; D]; 2];
    let origin: [f64; D] = origin.try_into().expect("D attributes");
    for e in members {
        let c = usize::from(e.success);
        let x: [f64; D] = set.location(e.index as usize).try_into().expect("D attributes");
        let x: [f64; D] = std::array::from_fn(|r| x[r] - origin[r]);
        count[c] += 1.0;
        for r in 0..D {
            sums[c][r] += x[r];
            for k in r..D {
                products[c][r][k] += x[r] * x[k];
            }
        }
    }
    for (c, m) in moments.chunks_exact_mut(1 + D + D * D).enumerate() {
        m[0] = count[c];
        m[1..=D].copy_from_slice(&sums[c]);
        for r in 0..D {
            m[1 + D + r * D..1 + D + (r + 1) * D].copy_from_slice(&products[c][r]);
        }
    }
}

/// [`accumulate`] for any number of attributes.
fn accumulate_any(set: &TrainingSet, members: &[Entry], origin: &[f64], moments: &mut [f64]) {
    let d = set.dims();
    let stride = 1 + d + d * d;
    for e in members {
        let m = &mut moments[usize::from(e.success) * stride..][..stride];
        m[0] += 1.0;
        let x = set.location(e.index as usize);
        for r in 0..d {
            let xr = x[r] - origin[r];
            m[1 + r] += xr;
            for k in r..d {
                m[1 + d + r * d + k] += xr * (x[k] - origin[k]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn uniform_set(n: usize, dims: usize, seed: u64) -> TrainingSet {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        let mut set = TrainingSet::new(dims);
        for _ in 0..n {
            let x: Vec<f64> = (0..dims).map(|_| r.random::<f64>()).collect();
            set.push(&x, x[0] > 0.5).unwrap();
        }
        set
    }

    /// Every exemplar of `set` as a cell member.
    fn members_of(set: &TrainingSet) -> Vec<Entry> {
        (0..set.len() as u32)
            .map(|index| Entry {
                key: 0,
                index,
                success: set.success(index as usize),
            })
            .collect()
    }

    #[test]
    fn unrolled_moments_equal_the_general_ones() {
        for dims in 2..=4 {
            let set = uniform_set(300, dims, 7);
            let members = members_of(&set);
            let origin = set.location(0).to_vec();
            let stride = 1 + dims + dims * dims;
            let (mut unrolled, mut general) = (vec![0.0; 2 * stride], vec![0.0; 2 * stride]);
            match dims {
                2 => accumulate::<2>(&set, &members, &origin, &mut unrolled),
                3 => accumulate::<3>(&set, &members, &origin, &mut unrolled),
                _ => accumulate::<4>(&set, &members, &origin, &mut unrolled),
            }
            accumulate_any(&set, &members, &origin, &mut general);
            for (u, g) in unrolled.iter().zip(&general) {
                assert!((u - g).abs() <= 1e-12 * g.abs().max(1.0), "{dims}-D: {u} vs {g}");
            }
        }
    }

    #[test]
    fn the_discriminant_of_a_tilted_half_space_is_its_normal() {
        let mut r = ChaCha8Rng::seed_from_u64(8);
        let mut set = TrainingSet::new(3);
        for _ in 0..3000 {
            let x: Vec<f64> = (0..3).map(|_| r.random::<f64>()).collect();
            set.push(&x, x[0] + 2.0 * x[1] - x[2] > 1.0).unwrap();
        }
        let members = members_of(&set);
        let w = fisher_direction(&set, &members, &mut Vec::new()).unwrap();
        let normal = [1.0, 2.0, -1.0].map(|v: f64| v / 6f64.sqrt());
        let cos: f64 = w.iter().zip(normal).map(|(a, b)| a * b).sum();
        assert!(cos > 0.99, "w {w:?}");
    }
}
