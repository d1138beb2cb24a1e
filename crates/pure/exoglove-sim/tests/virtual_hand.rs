//! The simulated hand behaves like the paper's glove on its own truth.

use exoglove_core::{Angle, Geometry, JointModel};
use exoglove_glove::{GloveDescription, HandModel, ReadingStatus};
use exoglove_sim::{NoiseModel, Script, VirtualHand};

fn quiet() -> NoiseModel {
    NoiseModel {
        sensor_sd: Angle::ZERO,
        placement_sd: Angle::ZERO,
        tremor: Angle::ZERO,
    }
}

#[test]
fn noiseless_counts_decode_to_the_true_theta_within_quantisation() {
    let d = GloveDescription::default_glove();
    let mut sim = VirtualHand::new(
        &d,
        |_| None,
        Script::Hold {
            theta: Angle::from_deg(45.0),
        },
        quiet(),
        1,
    )
    .unwrap();
    // The host knows the truth here (a perfect calibration).
    let hand = HandModel::with_geometry(&d, |n| sim.truth(n)).unwrap();
    let mut counts = Vec::new();
    sim.sample_counts(0, &mut counts);
    let mut readings = Vec::new();
    hand.evaluate(&counts, &mut readings).unwrap();
    let mut truth = Vec::new();
    sim.true_theta(0, &mut truth);
    for ((r, t), name) in readings.iter().zip(&truth).zip(hand.joint_names()) {
        assert_eq!(r.status, ReadingStatus::Ok, "{name}");
        // half a count of alpha (0.044 deg) divided by k (>= 0.5 here)
        assert!(
            (r.theta - *t).deg().abs() < 0.1,
            "{name}: {} vs {}",
            r.theta.deg(),
            t.deg()
        );
    }
    assert_eq!(sim.truth("index.pip"), Some(Geometry::PAPER_INDEX_PIP));
}

#[test]
fn placing_on_the_block_moves_smoothly_then_holds_with_dip_on_eq16() {
    let d = GloveDescription::default_glove();
    let mut sim = VirtualHand::new(
        &d,
        |_| None,
        Script::Hold { theta: Angle::ZERO },
        quiet(),
        7,
    )
    .unwrap();
    sim.place(Angle::from_deg(60.0), 1_000_000);
    let mut th = Vec::new();
    sim.true_theta(1_000_000 + 200_000, &mut th);
    let pip = sim.joint_names().position(|n| n == "index.pip").unwrap();
    let dip = sim.joint_names().position(|n| n == "index.dip").unwrap();
    assert!(
        th[pip].deg() > 5.0 && th[pip].deg() < 55.0,
        "mid-move {}",
        th[pip].deg()
    );
    sim.true_theta(1_000_000 + 500_000, &mut th);
    assert!((th[pip].deg() - 60.0).abs() < 1e-9);
    assert!(
        (th[dip].deg() - 32.82).abs() < 0.01,
        "Eq 16: {}",
        th[dip].deg()
    );
}

#[test]
fn the_same_seed_gives_the_same_samples_and_another_seed_does_not() {
    let d = GloveDescription::default_glove();
    let run = |seed| {
        let mut sim = VirtualHand::new(
            &d,
            |_| None,
            Script::OpenClose {
                lo: Angle::ZERO,
                hi: Angle::from_deg(80.0),
                period_us: 2_000_000,
            },
            NoiseModel::default(),
            seed,
        )
        .unwrap();
        let mut all = Vec::new();
        let mut c = Vec::new();
        for t in 0..100 {
            sim.sample_counts(t * 1000, &mut c);
            all.extend_from_slice(&c);
        }
        all
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn index_pip_truth_reproduces_the_papers_postures() {
    // The paper's own alphas were measured on this geometry (to its E_max).
    let j = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP).unwrap();
    let a = j.alpha(Angle::from_deg(30.0)).unwrap();
    assert!((a.deg() - 58.34).abs() < 0.2);
}
