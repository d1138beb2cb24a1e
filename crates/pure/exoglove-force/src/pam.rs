//! The static model of a McKibben pneumatic artificial muscle (PAM) after
//! Chou and Hannaford.
//!
//! C.-P. Chou and B. Hannaford, "Measurement and modeling of McKibben
//! pneumatic artificial muscles", *IEEE Transactions on Robotics and
//! Automation* 12(1):90-102, 1996: treating the braided sleeve as a
//! cylinder of inextensible threads, the virtual work `F dL = -P dV` gives
//! `F = (pi D0^2 P / 4) (3 cos^2(theta) - 1)`, with `theta` the braid angle
//! and `D0` the diameter at `theta = 90 deg`. Written with the resting braid
//! angle `theta0`, resting diameter `D` and contraction ratio
//! `epsilon = (L0 - L) / L0` (so `cos theta = (1 - epsilon) cos theta0`), as in
//! B. Tondu and P. Lopez, "Modeling and control of McKibben artificial muscle
//! robot actuators", *IEEE Control Systems Magazine* 20(2):15-38, 2000:
//!
//! ```text
//! F(P, epsilon) = (pi D^2 / 4) P [a (1 - epsilon)^2 - b],   a = 3 / tan^2(theta0),  b = 1 / sin^2(theta0)
//! ```
//!
//! The force is linear and increasing in the gauge pressure `P`, and
//! decreasing in the contraction, reaching zero at the largest contraction
//! `epsilon_max = 1 - 1 / (sqrt(3) cos theta0)`. The model ignores the sleeve's
//! thickness, friction and end effects, so a real muscle gives somewhat less
//! force: the force loop closes on the measured force, the model only feeds
//! forward. Units: kPa x mm^2 = 1e-3 N.

use crate::error::{ForceError, invalid};
use exoglove_core::Angle;
use exoglove_glove::MuscleSpec;

/// A pneumatic artificial muscle's static parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Pam {
    name: String,
    /// `muscle NAME`, for error messages (built once: the loop runs at 1 kHz).
    location: String,
    resting_length_mm: f64,
    braid_angle: Angle,
    diameter_mm: f64,
    area_mm2: f64,
    a: f64,
    b: f64,
    max_contraction: f64,
}

impl Pam {
    /// A muscle `name` of resting length `resting_length_mm`, resting braid
    /// angle `braid_angle` (between the threads and the muscle's axis; below
    /// 54.74 deg, else it cannot contract) and resting diameter `diameter_mm`.
    pub fn new(
        name: impl Into<String>,
        resting_length_mm: f64,
        braid_angle: Angle,
        diameter_mm: f64,
    ) -> Result<Pam, ForceError> {
        let name = name.into();
        let loc = format!("muscle {name}");
        if !(resting_length_mm.is_finite() && resting_length_mm > 0.0) {
            return Err(invalid(
                loc,
                "resting_length_mm",
                resting_length_mm,
                "must be > 0",
            ));
        }
        if !(diameter_mm.is_finite() && diameter_mm > 0.0) {
            return Err(invalid(loc, "diameter_mm", diameter_mm, "must be > 0"));
        }
        // 3 cos^2 - 1 > 0  <=>  theta0 < acos(1/sqrt 3) = 54.7356 deg.
        let limit = (1.0 / 3f64.sqrt()).acos();
        let th = braid_angle.rad();
        if !(th.is_finite() && th > 0.0 && th < limit) {
            return Err(invalid(
                loc,
                "braid_angle_deg",
                braid_angle.deg(),
                "must be in (0, 54.74) deg: at or above it the muscle cannot pull",
            ));
        }
        let (s, t) = (th.sin(), th.tan());
        Ok(Pam {
            location: loc,
            name,
            resting_length_mm,
            braid_angle,
            diameter_mm,
            area_mm2: core::f64::consts::PI * diameter_mm * diameter_mm / 4.0,
            a: 3.0 / (t * t),
            b: 1.0 / (s * s),
            max_contraction: 1.0 - 1.0 / (3f64.sqrt() * th.cos()),
        })
    }

    /// The muscle `name` the glove description describes (its resting
    /// length, braid angle and diameter; the limits and operating contraction
    /// are the controller's business).
    pub fn from_spec(name: impl Into<String>, spec: &MuscleSpec) -> Result<Pam, ForceError> {
        Pam::new(
            name,
            spec.resting_length_mm,
            spec.braid_angle,
            spec.diameter_mm,
        )
    }

    /// The muscle's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Resting length, mm.
    pub fn resting_length_mm(&self) -> f64 {
        self.resting_length_mm
    }

    /// Resting braid angle.
    pub fn braid_angle(&self) -> Angle {
        self.braid_angle
    }

    /// Resting diameter, mm.
    pub fn diameter_mm(&self) -> f64 {
        self.diameter_mm
    }

    /// The contraction at which the force vanishes, `1 - 1/(sqrt 3 cos theta0)`.
    pub fn max_contraction(&self) -> f64 {
        self.max_contraction
    }

    /// The contraction ratio of the muscle at length `length_mm`.
    pub fn contraction_at_length(&self, length_mm: f64) -> Result<f64, ForceError> {
        let l = crate::error::finite(&self.location, "length_mm", length_mm)?;
        self.check_contraction((self.resting_length_mm - l) / self.resting_length_mm)
    }

    fn check_contraction(&self, eps: f64) -> Result<f64, ForceError> {
        crate::error::finite(&self.location, "contraction", eps)?;
        if !(0.0..=self.max_contraction).contains(&eps) {
            return Err(ForceError::OutOfRange {
                location: self.location.clone(),
                quantity: "contraction",
                value: eps,
                min: 0.0,
                max: self.max_contraction,
            });
        }
        Ok(eps)
    }

    /// Force per kPa at contraction `eps` (already checked), N/kPa.
    #[inline]
    fn gain_n_per_kpa(&self, eps: f64) -> f64 {
        let c = 1.0 - eps;
        1e-3 * self.area_mm2 * (self.a * c * c - self.b)
    }

    /// The pulling force at gauge pressure `pressure_kpa` (>= 0) and
    /// contraction `contraction` (in `[0, max_contraction]`), N.
    pub fn force_n(&self, pressure_kpa: f64, contraction: f64) -> Result<f64, ForceError> {
        let p = crate::error::finite(&self.location, "pressure_kpa", pressure_kpa)?;
        if p < 0.0 {
            return Err(ForceError::OutOfRange {
                location: self.location.clone(),
                quantity: "pressure_kpa",
                value: p,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let eps = self.check_contraction(contraction)?;
        Ok(p * self.gain_n_per_kpa(eps))
    }

    /// The gauge pressure that gives `force_n` (>= 0) at `contraction` (the
    /// inverse of [`Pam::force_n`]), kPa. Singular at the largest contraction,
    /// where no pressure gives a positive force.
    pub fn pressure_kpa_for_force(
        &self,
        force_n: f64,
        contraction: f64,
    ) -> Result<f64, ForceError> {
        let f = crate::error::finite(&self.location, "force_n", force_n)?;
        if f < 0.0 {
            return Err(ForceError::OutOfRange {
                location: self.location.clone(),
                quantity: "force_n (a muscle only pulls)",
                value: f,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let eps = self.check_contraction(contraction)?;
        let g = self.gain_n_per_kpa(eps);
        if f == 0.0 {
            return Ok(0.0);
        }
        if g <= 1e-12 {
            return Err(ForceError::OutOfRange {
                location: self.location.clone(),
                quantity: "contraction (no force left)",
                value: eps,
                min: 0.0,
                max: self.max_contraction,
            });
        }
        Ok(f / g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_at_rest_matches_the_closed_form() {
        // D = 10 mm, theta0 = 30 deg: a = 3 / (1/3) = 9, b = 4; at rest a - b = 5;
        // area = 78.54 mm^2, so 100 kPa gives 78.54 * 0.1 * 5 = 39.27 N.
        let m = Pam::new("t", 150.0, Angle::from_deg(30.0), 10.0).unwrap();
        let f = m.force_n(100.0, 0.0).unwrap();
        assert!((f - 39.269_908).abs() < 1e-5, "{f}");
        // epsilon_max = 1 - 1/(sqrt3 cos 30) = 1 - 1/1.5 = 1/3.
        assert!((m.max_contraction() - 1.0 / 3.0).abs() < 1e-12);
        assert!(m.force_n(100.0, 1.0 / 3.0).unwrap().abs() < 1e-9);
    }

    #[test]
    fn bad_parameters_and_inputs_are_errors() {
        assert!(Pam::new("t", 150.0, Angle::from_deg(60.0), 10.0).is_err());
        assert!(Pam::new("t", f64::NAN, Angle::from_deg(20.0), 10.0).is_err());
        let m = Pam::new("t", 150.0, Angle::from_deg(25.0), 6.0).unwrap();
        assert!(m.force_n(f64::NAN, 0.0).is_err());
        assert!(m.force_n(-1.0, 0.0).is_err());
        assert!(m.force_n(100.0, 0.9).is_err());
        assert!(m.pressure_kpa_for_force(-1.0, 0.0).is_err());
        assert!(m.pressure_kpa_for_force(1.0, m.max_contraction()).is_err());
        assert!((m.contraction_at_length(135.0).unwrap() - 0.1).abs() < 1e-12);
    }
}
