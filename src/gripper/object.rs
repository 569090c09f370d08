//! Objects as reduced superquadrics: three extents along their own axes.
//!
//! The learner sees an object only through its bounding-box extents
//! a_x <= a_y <= a_z (the paper's "reduced superquadric description"). Here an
//! extent is the object's full size along that axis, so "a_x fits between the
//! jaws" means a_x <= jaw opening, as in the paper's fig. 10, whose feasible strip
//! is exactly as wide as the 38 mm jaw opening.

use nalgebra::Vector3;
use rand::Rng;

use super::error::{GripperError, positive_length};
use super::pose::Axis;

/// An object described by its extents, in meters, in canonical order
/// a_x <= a_y <= a_z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuperquadricObject {
    extents_m: Vector3<f64>,
}

impl SuperquadricObject {
    /// An object with extents `a_x <= a_y <= a_z` (meters), each finite and > 0.
    pub fn new(a_x: f64, a_y: f64, a_z: f64) -> Result<Self, GripperError> {
        positive_length("a_x", a_x)?;
        positive_length("a_y", a_y)?;
        positive_length("a_z", a_z)?;
        if a_x <= a_y && a_y <= a_z {
            Ok(SuperquadricObject {
                extents_m: Vector3::new(a_x, a_y, a_z),
            })
        } else {
            Err(GripperError::UnsortedExtents { a_x, a_y, a_z })
        }
    }

    /// An object from three extents in any order: they are sorted so that the
    /// object's axes follow the canonical convention (x smallest, z largest).
    pub fn from_unsorted(extents_m: [f64; 3]) -> Result<Self, GripperError> {
        for (name, v) in ["first extent", "second extent", "third extent"]
            .into_iter()
            .zip(extents_m)
        {
            positive_length(name, v)?;
        }
        let mut e = extents_m;
        e.sort_by(f64::total_cmp);
        SuperquadricObject::new(e[0], e[1], e[2])
    }

    /// The extent along `axis`, in meters.
    pub fn extent(&self, axis: Axis) -> f64 {
        self.extents_m[axis.index()]
    }

    /// Smallest extent a_x, in meters.
    pub fn a_x(&self) -> f64 {
        self.extents_m.x
    }

    /// Middle extent a_y, in meters.
    pub fn a_y(&self) -> f64 {
        self.extents_m.y
    }

    /// Largest extent a_z, in meters.
    pub fn a_z(&self) -> f64 {
        self.extents_m.z
    }

    /// The object description `[a_x, a_y, a_z]`, in meters, in the order of
    /// [`OBJECT_DESCRIPTION`](super::OBJECT_DESCRIPTION).
    pub fn description(&self) -> [f64; 3] {
        [self.a_x(), self.a_y(), self.a_z()]
    }

    /// All three extents in the object frame, in meters.
    pub fn extents_m(&self) -> Vector3<f64> {
        self.extents_m
    }
}

/// The distribution objects are drawn from: each of three extents independently
/// uniform in [`min_extent_m`, `max_extent_m`], then sorted.
///
/// Sorting makes (a_x, a_y, a_z) the order statistics of three uniforms. With
/// u = (a - min) / (max - min), the smallest has density 3(1 - u)^2, the middle
/// 6u(1 - u) and the largest 3u^2; the pair (a_x, a_y) has density 6(1 - u_y) on
/// the triangle u_x <= u_y. So points fill only the upper-left triangle of an
/// (a_x, a_y) map and crowd towards small a_y, which is the "upper diagonal
/// distribution" of the paper's fig. 11. The default range 5..80 mm spans the
/// paper's maps; the 5 mm floor stands for the smallest object a vision system
/// would segment.
///
/// [`min_extent_m`]: ObjectDistribution::min_extent_m
/// [`max_extent_m`]: ObjectDistribution::max_extent_m
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectDistribution {
    min_extent_m: f64,
    max_extent_m: f64,
}

impl ObjectDistribution {
    /// Default smallest extent, 5 mm.
    pub const DEFAULT_MIN_EXTENT_M: f64 = 0.005;
    /// Default largest extent, 80 mm (the span of the paper's maps).
    pub const DEFAULT_MAX_EXTENT_M: f64 = 0.080;

    /// Extents uniform in [`min_extent_m`, `max_extent_m`] (meters, both > 0).
    pub fn new(min_extent_m: f64, max_extent_m: f64) -> Result<Self, GripperError> {
        positive_length("min_extent_m", min_extent_m)?;
        positive_length("max_extent_m", max_extent_m)?;
        if min_extent_m > max_extent_m {
            return Err(GripperError::EmptyRange {
                name: "object extent range",
                min: min_extent_m,
                max: max_extent_m,
            });
        }
        Ok(ObjectDistribution {
            min_extent_m,
            max_extent_m,
        })
    }

    /// Smallest extent that can be drawn, in meters.
    pub fn min_extent_m(&self) -> f64 {
        self.min_extent_m
    }

    /// Largest extent that can be drawn, in meters.
    pub fn max_extent_m(&self) -> f64 {
        self.max_extent_m
    }

    /// Draws one object.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> SuperquadricObject {
        let mut e = [0.0; 3];
        for v in &mut e {
            *v = rng.random_range(self.min_extent_m..=self.max_extent_m);
        }
        e.sort_by(f64::total_cmp);
        SuperquadricObject {
            extents_m: Vector3::new(e[0], e[1], e[2]),
        }
    }
}

impl Default for ObjectDistribution {
    fn default() -> Self {
        ObjectDistribution {
            min_extent_m: Self::DEFAULT_MIN_EXTENT_M,
            max_extent_m: Self::DEFAULT_MAX_EXTENT_M,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn rejects_bad_extents() {
        assert!(SuperquadricObject::new(0.0, 0.01, 0.02).is_err());
        assert!(SuperquadricObject::new(f64::NAN, 0.01, 0.02).is_err());
        assert!(SuperquadricObject::new(0.01, f64::INFINITY, 0.02).is_err());
        let err = SuperquadricObject::new(0.03, 0.02, 0.04).unwrap_err();
        assert!(err.to_string().contains("0.03"), "{err}");
        assert!(SuperquadricObject::from_unsorted([0.03, -0.01, 0.02]).is_err());
    }

    #[test]
    fn from_unsorted_sorts() {
        let o = SuperquadricObject::from_unsorted([0.05, 0.01, 0.03]).unwrap();
        assert_eq!((o.a_x(), o.a_y(), o.a_z()), (0.01, 0.03, 0.05));
        assert_eq!(o.extent(Axis::Y), 0.03);
    }

    #[test]
    fn rejects_bad_ranges() {
        assert!(ObjectDistribution::new(0.08, 0.005).is_err());
        assert!(ObjectDistribution::new(0.0, 0.08).is_err());
        assert!(ObjectDistribution::new(0.01, f64::NAN).is_err());
        assert!(ObjectDistribution::new(0.02, 0.02).is_ok());
    }

    #[test]
    fn samples_are_sorted_in_range_with_order_statistic_means() {
        let d = ObjectDistribution::default();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 20_000;
        let mut mean = Vector3::zeros();
        for _ in 0..n {
            let o = d.sample(&mut rng);
            assert!(o.a_x() <= o.a_y() && o.a_y() <= o.a_z());
            assert!(o.a_x() >= 0.005 && o.a_z() <= 0.080);
            mean += o.extents_m();
        }
        mean /= n as f64;
        // Order statistics of 3 uniforms on [0, 1] have means 1/4, 1/2, 3/4.
        for (k, expected_u) in [0.25, 0.5, 0.75].into_iter().enumerate() {
            let expected = 0.005 + 0.075 * expected_u;
            assert!((mean[k] - expected).abs() < 0.001, "{k}: {}", mean[k]);
        }
    }
}
