//! Golden tests on the paper's own data (Sun, Bao et al., "Angle
//! measurement and calibration of force feedback dataglove"): the theta
//! error of Table 1's h at its block postures (PIP +0.002, -0.130, +0.171,
//! -0.002 deg; MP +1.042, +0.002, -0.344, +0.113 deg), Eqs 7-10 and Eq 9
//! at phi = 90 deg, and invalid input as errors.

use exoglove_core::{Angle, Constraint, Geometry, JointModel};

/// (block theta, measured alpha) in degrees, from the paper's text.
const PIP_POSTURES: [(f64, f64); 4] = [(0.0, 34.43), (30.0, 58.34), (60.0, 81.04), (90.0, 100.01)];
const MP_POSTURES: [(f64, f64); 4] = [(0.0, 60.08), (30.0, 85.41), (60.0, 109.3), (90.0, 128.4)];

fn errors_deg(g: &Geometry, postures: &[(f64, f64)]) -> Vec<f64> {
    let joint = JointModel::new("paper", g).unwrap();
    postures
        .iter()
        .map(|&(t, a)| joint.theta(Angle::from_deg(a)).unwrap().deg() - t)
        .collect()
}

fn assert_close(got: &[f64], want: &[f64], tol: f64) {
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol,
            "posture {i}: got {g:+.4}, want {w:+.3}"
        );
    }
}

#[test]
fn table1_pip_theta_errors_at_its_own_postures() {
    let e = errors_deg(&Geometry::PAPER_INDEX_PIP, &PIP_POSTURES);
    assert_close(&e, &[0.002, -0.130, 0.171, -0.002], 0.001);
    let e_max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    assert!((e_max - 0.171).abs() < 0.001, "E_max {e_max}");
    // The paper printed 0.3 deg: its own parameters do better than it says.
    assert!(e_max < 0.3);
}

#[test]
fn table1_mp_theta_errors_at_its_own_postures() {
    let e = errors_deg(&Geometry::PAPER_INDEX_MP, &MP_POSTURES);
    assert_close(&e, &[1.042, 0.002, -0.344, 0.113], 0.001);
    let e_max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    // The paper printed 1 deg; its own parameters give 1.042 deg.
    assert!((e_max - 1.042).abs() < 0.001, "E_max {e_max}");
}

#[test]
fn table1_geometries_satisfy_eqs_7_to_10() {
    for g in [
        Geometry::PAPER_INDEX_PIP,
        Geometry::PAPER_INDEX_MP,
        Geometry::PAPER_INDEX_DIP,
    ] {
        let r = g.constraints();
        for c in Constraint::ALL {
            assert!(r.holds(c), "{g:?}: {c} margin {}", r.margin_mm(c));
        }
    }
}

#[test]
fn table1_identifiable_form_of_pip() {
    let id = Geometry::PAPER_INDEX_PIP.identifiable();
    assert!((id.r1_mm - 23.5199).abs() < 1e-4);
    assert!((id.r2_mm - 27.1137).abs() < 1e-4);
    assert!((id.phi.deg() - 139.7215).abs() < 1e-4);
}

#[test]
fn out_of_reach_alpha_is_an_error_naming_joint_and_quantity() {
    let j = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP).unwrap();
    let msg = j.theta(Angle::from_deg(5.0)).unwrap_err().to_string();
    assert!(msg.contains("index.pip") && msg.contains("alpha"), "{msg}");
    let msg = j.theta(Angle::from_rad(f64::NAN)).unwrap_err().to_string();
    assert!(msg.contains("alpha") && msg.contains("finite"), "{msg}");
    assert!(j.theta(Angle::from_deg(179.0)).is_err());
    assert!(j.alpha(Angle::from_deg(200.0)).is_err());
}

#[test]
fn eq9_fails_exactly_at_phi_90_deg() {
    // beta2 = beta3 = 45 deg: A, O1, C collinear at 90 deg flexion.
    let g = Geometry::new(30.0, [10.0, 10.0, 10.0, 10.0]);
    let r = g.constraints();
    assert!(!r.holds(Constraint::Eq9));
    assert!(r.eq9_margin_mm.abs() < 1e-9);
    let err = r.require("x").unwrap_err().to_string();
    assert!(err.contains("Eq 9"), "{err}");
    // Nudge phi off 90 deg and it holds again.
    let g = Geometry::new(30.0, [10.0, 10.0, 10.5, 10.0]);
    assert!(g.constraints().holds(Constraint::Eq9));
}

#[test]
fn invalid_geometry_is_an_error_not_a_nan() {
    let bad = [
        Geometry::new(-30.0, [1.0, 1.0, 1.0, 1.0]),
        Geometry::new(f64::NAN, [1.0, 1.0, 1.0, 1.0]),
        Geometry::new(30.0, [1.0, -1.0, 1.0, 1.0]),
        Geometry::new(30.0, [0.0, 0.0, 1.0, 1.0]),
        Geometry::new(30.0, [1.0, 1.0, f64::INFINITY, 1.0]),
        // |r1 - r2| = 70 > 2 l1 = 60: cannot be assembled.
        Geometry::new(30.0, [1.0, 1.0, 60.0, 40.0]),
    ];
    for g in bad {
        assert!(JointModel::new("j", &g).is_err(), "{g:?} accepted");
    }
}
