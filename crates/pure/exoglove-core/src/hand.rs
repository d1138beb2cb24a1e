//! Hand-level relations: joint names and the DIP-PIP coupling of Eq 16.

use crate::angle::Angle;

/// Eq 16 (Lee and Rim): `theta_DIP = 0.46 theta_PIP + 0.083 theta_PIP^2`,
/// with both angles in **radians**. (Read in degrees the formula gives
/// 713 deg at 90 deg, which is absurd; in radians it gives 53.13 deg.)
pub fn dip_from_pip(theta_pip: Angle) -> Angle {
    let t = theta_pip.rad();
    Angle::from_rad(0.46 * t + 0.083 * t * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq16_in_radians_matches_the_notes() {
        // measurement-model.md section 2: 15.10, 32.82, 53.13 deg at 30, 60, 90 deg.
        for (pip, dip) in [(30.0, 15.10), (60.0, 32.82), (90.0, 53.13)] {
            let got = dip_from_pip(Angle::from_deg(pip)).deg();
            assert!((got - dip).abs() < 0.005, "pip {pip}: {got}");
        }
    }
}
