//! The probability interval of eq. 2 and the normal quantile it needs.
//!
//! Eq. 2 as printed has extraction typos; it is the Wilson score interval
//! (the "same 1 − α confidence bound computation utilized by Kaelbling"):
//!
//! p± = (g²/(2n) + x/n ± (g/√n)·√(g²/(4n) + (x/n)(1 − x/n))) / (1 + g²/n),
//! with g = Φ⁻¹(1 − α/2).

/// A closed interval [lower, upper] on a success probability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Pessimistic bound p−.
    pub lower: f64,
    /// Optimistic bound p+.
    pub upper: f64,
}

/// The Wilson score interval for `successes` out of `n` with coefficient `g`.
///
/// `None` when `n == 0`: an empty region has no evidence, which is different
/// from evidence of failure. The bounds are clamped to [0, x/n] and [x/n, 1]
/// so that floating-point rounding at x = 0 or x = n cannot leave [0, 1].
pub fn wilson_interval(successes: u64, n: u64, g: f64) -> Option<Interval> {
    if n == 0 {
        return None;
    }
    let x = successes.min(n) as f64;
    let n = n as f64;
    let p_hat = x / n;
    let g2n = g * g / n;
    let centre = g2n / 2.0 + p_hat;
    let half_width = (g / n.sqrt()) * (g2n / 4.0 + p_hat * (1.0 - p_hat)).sqrt();
    let scale = 1.0 + g2n;
    Some(Interval {
        lower: ((centre - half_width) / scale).clamp(0.0, p_hat),
        upper: ((centre + half_width) / scale).clamp(p_hat, 1.0),
    })
}

/// The standard normal quantile Φ⁻¹(p), accurate to about 1e-16 relative.
///
/// Wichura's algorithm AS 241 (PPND16, Applied Statistics 37, 1988), the one
/// behind R's `qnorm`. Returns NaN outside (0, 1) and ±∞ at 0 and 1.
pub fn inverse_normal_cdf(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        return q * rational(r, &CENTRAL_NUM, &CENTRAL_DEN);
    }
    let tail = if q < 0.0 { p } else { 1.0 - p };
    let r = (-tail.ln()).sqrt();
    let value = if r <= 5.0 {
        rational(r - 1.6, &NEAR_NUM, &NEAR_DEN)
    } else {
        rational(r - 5.0, &FAR_NUM, &FAR_DEN)
    };
    if q < 0.0 { -value } else { value }
}

/// Evaluates num(r)/den(r) by Horner's rule; coefficients run from degree 0 up.
fn rational(r: f64, num: &[f64; 8], den: &[f64; 8]) -> f64 {
    let horner = |c: &[f64; 8]| c.iter().rev().fold(0.0, |acc, &k| acc * r + k);
    horner(num) / horner(den)
}

#[allow(clippy::excessive_precision)] // AS 241 publishes 20 digits; keep them verbatim.
const CENTRAL_NUM: [f64; 8] = [
    3.387_132_872_796_366_608,
    1.331_416_678_917_843_774_5e2,
    1.971_590_950_306_551_442_7e3,
    1.373_169_376_550_946_112_5e4,
    4.592_195_393_154_987_145_7e4,
    6.726_577_092_700_870_085_3e4,
    3.343_057_558_358_812_810_5e4,
    2.509_080_928_730_122_672_7e3,
];
#[allow(clippy::excessive_precision)] // AS 241 publishes 20 digits; keep them verbatim.
const CENTRAL_DEN: [f64; 8] = [
    1.0,
    4.231_333_070_160_091_125_2e1,
    6.871_870_074_920_579_083e2,
    5.394_196_021_424_751_107_7e3,
    2.121_379_430_158_659_586_7e4,
    3.930_789_580_009_271_061e4,
    2.872_908_573_572_194_267_4e4,
    5.226_495_278_852_854_561e3,
];
#[allow(clippy::excessive_precision)] // AS 241 publishes 20 digits; keep them verbatim.
const NEAR_NUM: [f64; 8] = [
    1.423_437_110_749_683_577_34,
    4.630_337_846_156_545_295_9,
    5.769_497_221_460_691_405_5,
    3.647_848_324_763_204_605_04,
    1.270_458_252_452_368_382_58,
    2.417_807_251_774_506_117_7e-1,
    2.272_384_498_926_918_458_33e-2,
    7.745_450_142_783_414_076_4e-4,
];
#[allow(clippy::excessive_precision)] // AS 241 publishes 20 digits; keep them verbatim.
const NEAR_DEN: [f64; 8] = [
    1.0,
    2.053_191_626_637_758_821_87,
    1.676_384_830_183_803_849_4,
    6.897_673_349_851_000_045_5e-1,
    1.481_039_764_274_800_745_9e-1,
    1.519_866_656_361_645_719_66e-2,
    5.475_938_084_995_344_946e-4,
    1.050_750_071_644_416_843_24e-9,
];
#[allow(clippy::excessive_precision)] // AS 241 publishes 20 digits; keep them verbatim.
const FAR_NUM: [f64; 8] = [
    6.657_904_643_501_103_777_2,
    5.463_784_911_164_114_369_9,
    1.784_826_539_917_291_335_8,
    2.965_605_718_285_048_912_3e-1,
    2.653_218_952_657_612_309_3e-2,
    1.242_660_947_388_078_438_6e-3,
    2.711_555_568_743_487_578_15e-5,
    2.010_334_399_292_288_132_65e-7,
];
#[allow(clippy::excessive_precision)] // AS 241 publishes 20 digits; keep them verbatim.
const FAR_DEN: [f64; 8] = [
    1.0,
    5.998_322_065_558_879_376_9e-1,
    1.369_298_809_227_358_053_1e-1,
    1.487_536_129_085_061_485_25e-2,
    7.868_691_311_456_132_591e-4,
    1.846_318_317_510_054_681_8e-5,
    1.421_511_758_316_445_888_7e-7,
    2.044_263_103_389_939_785_64e-15,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Tabulated quantiles (e.g. Abramowitz & Stegun 26.2, R's qnorm to 16 digits).
    #[test]
    fn quantile_matches_tabulated_values() {
        let table = [
            (0.5, 0.0),
            (0.75, 0.674_489_750_196_081_7),
            (0.9, 1.281_551_565_544_600_4),
            (0.95, 1.644_853_626_951_472_2),
            (0.975, 1.959_963_984_540_054),
            (0.995, 2.575_829_303_548_900_4),
            (0.999, 3.090_232_306_167_813_5),
            (0.25, -0.674_489_750_196_081_7),
            (1e-10, -6.361_340_902_404_056),
            (1e-300, -37.047_096_299_361_2),
        ];
        for (p, z) in table {
            let got = inverse_normal_cdf(p);
            assert!(
                (got - z).abs() <= 1e-12 * z.abs().max(1.0),
                "p = {p}: {got} vs {z}"
            );
        }
    }

    /// Φ by Simpson integration of the density, independent of AS 241.
    fn normal_cdf_by_quadrature(z: f64) -> f64 {
        let steps = 20_000;
        let h = z / steps as f64;
        let density = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let inner: f64 = (1..steps)
            .map(|i| density(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
            .sum();
        0.5 + h / 3.0 * (density(0.0) + inner + density(z))
    }

    #[test]
    fn quantile_inverts_the_cdf_to_1e12() {
        for p in [0.5001, 0.6, 0.7, 0.8, 0.9, 0.97, 0.99, 0.999, 0.99999] {
            let back = normal_cdf_by_quadrature(inverse_normal_cdf(p));
            assert!((back - p).abs() < 1e-12, "p = {p}: cdf(quantile) = {back}");
        }
    }

    #[test]
    fn quantile_outside_unit_interval() {
        assert!(inverse_normal_cdf(-0.1).is_nan());
        assert!(inverse_normal_cdf(f64::NAN).is_nan());
        assert_eq!(inverse_normal_cdf(0.0), f64::NEG_INFINITY);
        assert_eq!(inverse_normal_cdf(1.0), f64::INFINITY);
    }

    /// Wilson bounds as the roots of (p̂ − p)² = g² p (1 − p) / n, solved
    /// as a quadratic in p: a form independent of the one above.
    fn wilson_by_quadratic(x: f64, n: f64, g: f64) -> (f64, f64) {
        let p_hat = x / n;
        let a = 1.0 + g * g / n;
        let b = -(2.0 * p_hat + g * g / n);
        let c = p_hat * p_hat;
        let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
        ((-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a))
    }

    #[test]
    fn wilson_matches_quadratic_roots() {
        let g = inverse_normal_cdf(0.75);
        for n in [1u64, 2, 3, 10, 17, 100, 1000] {
            for x in 0..=n.min(20) {
                let got = wilson_interval(x, n, g).unwrap();
                let (lo, hi) = wilson_by_quadratic(x as f64, n as f64, g);
                assert!(
                    (got.lower - lo).abs() < 1e-12,
                    "x={x} n={n}: {} vs {lo}",
                    got.lower
                );
                assert!(
                    (got.upper - hi).abs() < 1e-12,
                    "x={x} n={n}: {} vs {hi}",
                    got.upper
                );
            }
        }
    }

    /// Values computed by hand from the formula for α = 0.5 (g = 0.67449).
    #[test]
    fn wilson_known_values() {
        let g = 0.674_489_750_196_081_7;
        let i = wilson_interval(7, 10, g).unwrap();
        assert!((i.lower - 0.595_309_3).abs() < 1e-6, "{}", i.lower);
        assert!((i.upper - 0.787_285_1).abs() < 1e-6, "{}", i.upper);
        assert_eq!(wilson_interval(0, 0, g), None);
        let none = wilson_interval(0, 5, g).unwrap();
        assert_eq!(none.lower, 0.0);
        let all = wilson_interval(5, 5, g).unwrap();
        assert_eq!(all.upper, 1.0);
    }
}
