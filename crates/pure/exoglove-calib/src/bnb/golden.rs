//! The frozen oracle of the branch and bound: seeded random problems with
//! the certified optimum, lower bound and point found for them, in
//! `tests/golden/bnb_cases.txt`.
//!
//! Each case stores the problem itself (the block angles, the measured
//! `alpha`s, the bounds, the relations and, for minimax, the start points), so
//! re-solving it does not depend on the generator, the linear program or the
//! core's forward model. The test re-solves every case and checks that the
//! certified optimum is the frozen one within the gap tolerance and that
//! neither lower bound exceeds the other solve's value; and, at the frozen
//! point, that the residuals give the frozen value and the family is
//! feasible (so a bug in either shows up even where the search hides it).
//!
//! The problems come from the generator of the random-joint property tests
//! (a valid geometry inside the paper's range, bounds around it, the
//! relations it satisfies with room, up to 0.5 deg of noise per posture),
//! drawn with fixed seeds. `regenerate_golden_cases` (ignored) writes the
//! file again from the solver of the day: run it only when the solver's
//! results are meant to change (a regenerated file no longer checks them).

use super::{BnbOutcome, solve};
use crate::family;
use crate::problem::{
    Bounds, HParam, JointProblem, Objective, Options, Posture, Prepared, Relation,
};
use crate::residual;
use exoglove_core::{Angle, Geometry, JointModel};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// The frozen cases.
const CASES: &str = include_str!("../../tests/golden/bnb_cases.txt");

/// Boxes allowed per solve.
const BUDGET: usize = 5_000;

/// Gap tolerance (rad, of E_max or of the RMS error), as `Options::default()`.
const TOL: f64 = 1e-5 * core::f64::consts::PI / 180.0;

/// Random geometries drawn (each solved for both objectives).
const GEOMETRIES: u64 = 160;

const H: [HParam; 4] = [HParam::H1, HParam::H2, HParam::H3, HParam::H4];

/// One frozen problem and what the solver certified for it.
#[derive(Debug, Clone, PartialEq)]
struct Case {
    seed: u64,
    obj: Objective,
    l1_mm: f64,
    theta_deg: [f64; 4],
    alpha_rad: [f64; 4],
    bounds_mm: [(f64, f64); 4],
    /// `(lhs, rhs)` indices into `h1..h4`.
    relations: Vec<(usize, usize)>,
    start: Vec<(f64, f64)>,
    outcome: Frozen,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Frozen {
    Found {
        value: f64,
        lower: f64,
        r1: f64,
        r2: f64,
        phi: f64,
        boxes: usize,
    },
    Infeasible,
    NoneFound,
}

impl Case {
    fn problem(&self) -> JointProblem {
        JointProblem {
            name: format!("golden.{}", self.seed),
            l1_mm: self.l1_mm,
            postures: self
                .theta_deg
                .iter()
                .zip(self.alpha_rad)
                .map(|(t, a)| Posture {
                    theta: Angle::from_deg(*t),
                    alpha_samples: vec![Angle::from_rad(a)],
                })
                .collect(),
            bounds: Bounds {
                h_mm: self.bounds_mm,
            },
            relations: self
                .relations
                .iter()
                .map(|&(l, r)| Relation {
                    lhs: H[l],
                    rhs: H[r],
                })
                .collect(),
            nominal_mm: None,
        }
    }

    fn prepared(&self) -> Prepared {
        self.problem()
            .prepare(&Options::default())
            .unwrap_or_else(|e| panic!("case {}: {e}", self.seed))
    }

    fn line(&self) -> String {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(",")
        };
        let pairs = |v: &[(f64, f64)]| {
            if v.is_empty() {
                "-".to_owned()
            } else {
                v.iter()
                    .map(|(a, b)| format!("{a:?},{b:?}"))
                    .collect::<Vec<_>>()
                    .join(";")
            }
        };
        let rel = if self.relations.is_empty() {
            "-".to_owned()
        } else {
            let r = self.relations.iter();
            r.map(|(l, r)| format!("h{}<h{}", l + 1, r + 1))
                .collect::<Vec<_>>()
                .join(",")
        };
        let obj = match self.obj {
            Objective::Minimax => "minimax",
            Objective::LeastSquares => "lsq",
        };
        let out = match self.outcome {
            Frozen::Found {
                value,
                lower,
                r1,
                r2,
                phi,
                boxes,
            } => format!(
                "out=found value={value:?} lower={lower:?} r1={r1:?} r2={r2:?} phi={phi:?} boxes={boxes}"
            ),
            Frozen::Infeasible => "out=infeasible".to_owned(),
            Frozen::NoneFound => "out=none".to_owned(),
        };
        format!(
            "seed={} obj={obj} l1={:?} theta_deg={} alpha_rad={} h_mm={} rel={rel} start={} {out}",
            self.seed,
            self.l1_mm,
            list(&self.theta_deg),
            list(&self.alpha_rad),
            pairs(&self.bounds_mm),
            pairs(&self.start),
        )
    }

    fn parse(line: &str) -> Case {
        let mut kv = std::collections::HashMap::new();
        for tok in line.split_whitespace() {
            let (k, v) = tok
                .split_once('=')
                .unwrap_or_else(|| panic!("token {tok:?}"));
            kv.insert(k, v);
        }
        let get = |k: &str| *kv.get(k).unwrap_or_else(|| panic!("no {k} in {line:?}"));
        let num = |s: &str| s.parse::<f64>().unwrap_or_else(|e| panic!("{s:?}: {e}"));
        let four = |k: &str| -> [f64; 4] {
            let v: Vec<f64> = get(k).split(',').map(num).collect();
            v.try_into()
                .unwrap_or_else(|_| panic!("{k} needs four values"))
        };
        let pairs = |k: &str| -> Vec<(f64, f64)> {
            let v = get(k);
            if v == "-" {
                return Vec::new();
            }
            v.split(';')
                .map(|p| {
                    let (a, b) = p.split_once(',').unwrap_or_else(|| panic!("pair {p:?}"));
                    (num(a), num(b))
                })
                .collect()
        };
        let relations = match get("rel") {
            "-" => Vec::new(),
            r => r
                .split(',')
                .map(|x| {
                    let (l, r) = x
                        .split_once('<')
                        .unwrap_or_else(|| panic!("relation {x:?}"));
                    let ix = |h: &str| -> usize {
                        h.trim_start_matches('h').parse::<usize>().expect("h index") - 1
                    };
                    (ix(l), ix(r))
                })
                .collect(),
        };
        let outcome = match get("out") {
            "found" => Frozen::Found {
                value: num(get("value")),
                lower: num(get("lower")),
                r1: num(get("r1")),
                r2: num(get("r2")),
                phi: num(get("phi")),
                boxes: get("boxes").parse().expect("boxes"),
            },
            "infeasible" => Frozen::Infeasible,
            "none" => Frozen::NoneFound,
            o => panic!("outcome {o:?}"),
        };
        Case {
            seed: get("seed").parse().expect("seed"),
            obj: match get("obj") {
                "minimax" => Objective::Minimax,
                "lsq" => Objective::LeastSquares,
                o => panic!("objective {o:?}"),
            },
            l1_mm: num(get("l1")),
            theta_deg: four("theta_deg"),
            alpha_rad: four("alpha_rad"),
            bounds_mm: pairs("h_mm")
                .try_into()
                .unwrap_or_else(|_| panic!("h_mm needs four pairs")),
            relations,
            start: pairs("start"),
            outcome,
        }
    }
}

fn frozen(o: BnbOutcome) -> Frozen {
    match o {
        BnbOutcome::Found(r) => Frozen::Found {
            value: r.value,
            lower: r.lower,
            r1: r.r1,
            r2: r.r2,
            phi: r.phi,
            boxes: r.boxes,
        },
        BnbOutcome::Infeasible { .. } => Frozen::Infeasible,
        BnbOutcome::NoneFound { .. } => Frozen::NoneFound,
    }
}

/// `value` and `lower` in the gap metric (rad): E_max, or the RMS error.
fn metric(obj: Objective, n: f64, v: f64) -> f64 {
    match obj {
        Objective::Minimax => v,
        Objective::LeastSquares => (v.max(0.0) / n).sqrt(),
    }
}

/// The generator's problem for one seed (the geometry, bounds, relations and
/// noise of the random-joint property tests), not solved yet, or `None` when
/// the geometry is not a valid linkage or a posture is out of reach.
fn generated(seed: u64) -> Option<Case> {
    let strategy = (
        25.0..35.0f64,
        [15.0..30.0f64, 4.0..25.0, 15.0..30.0, 4.0..20.0],
        [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        [0.05..4.0f64, 0.05..4.0, 0.05..4.0, 0.05..4.0],
        [-0.5..0.5f64, -0.5..0.5, -0.5..0.5, -0.5..0.5],
    );
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &key);
    let mut runner = TestRunner::new_with_rng(Config::default(), rng);
    let (l1, h, below, above, noise) = strategy.new_tree(&mut runner).ok()?.current();
    let g = Geometry::new(l1, h);
    let m = JointModel::new("t", &g).ok()?;
    if !g.constraints().all_hold() || g.constraints().eq9_margin_mm < 1e-3 {
        return None;
    }
    let bounds = Bounds {
        h_mm: core::array::from_fn(|k| ((h[k] - below[k]).max(0.0), h[k] + above[k])),
    };
    let mut relations = Vec::new();
    for (a, b) in [
        (HParam::H1, HParam::H3),
        (HParam::H2, HParam::H4),
        (HParam::H4, HParam::H2),
    ] {
        if h[a.index()] < h[b.index()] - 0.05 {
            relations.push((a.index(), b.index()));
        }
    }
    let theta = [0.0, 30.0, 60.0, 90.0];
    let mut alpha = [0.0; 4];
    for k in 0..4 {
        alpha[k] = (m.alpha(Angle::from_deg(theta[k])).ok()? + Angle::from_deg(noise[k])).rad();
    }
    Some(Case {
        seed,
        obj: Objective::Minimax,
        l1_mm: l1,
        theta_deg: theta,
        alpha_rad: alpha,
        bounds_mm: bounds.h_mm,
        relations,
        start: Vec::new(),
        outcome: Frozen::NoneFound,
    })
}

#[test]
#[ignore = "writes tests/golden/bnb_cases.txt from the solver of the day; only when its results are meant to change"]
fn regenerate_golden_cases() {
    let mut lines = vec![
        "# Frozen branch-and-bound cases: seeded random joints (see src/bnb/golden.rs),".to_owned(),
        format!("# solved with a budget of {BUDGET} boxes and a gap tolerance of 1e-5 deg."),
    ];
    for seed in 0..GEOMETRIES {
        let Some(generated) = generated(seed) else {
            continue;
        };
        for obj in [Objective::Minimax, Objective::LeastSquares] {
            let mut case = Case {
                obj,
                ..generated.clone()
            };
            let Ok(p) = case.problem().prepare(&Options::default()) else {
                break;
            };
            if obj == Objective::Minimax {
                case.start = crate::lp::unconstrained_minimax(&p)
                    .map(|r| vec![(r.r1, r.r2), (r.r2, r.r1)])
                    .unwrap_or_default();
            }
            case.outcome = frozen(solve(&p, obj, TOL, BUDGET, &case.start));
            let line = case.line();
            assert_eq!(Case::parse(&line), case, "the format round-trips");
            lines.push(line);
        }
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/bnb_cases.txt");
    std::fs::write(path, lines.join("\n") + "\n").expect("writes the golden file");
}

/// Every frozen case re-solved: the same kind of outcome; where the frozen
/// solve closed its gap, a closed gap at the same optimum within the
/// tolerance; neither lower bound above the other solve's value.
#[test]
fn certified_optimum_equals_the_frozen_one() {
    let cases: Vec<Case> = CASES
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(Case::parse)
        .collect();
    assert!(cases.len() >= 100, "{} cases", cases.len());
    let mut closed = 0;
    for c in &cases {
        let p = c.prepared();
        let n = p.t.len() as f64;
        let m = |v: f64| metric(c.obj, n, v);
        let new = frozen(solve(&p, c.obj, TOL, BUDGET, &c.start));
        let tag = format!("case {} ({:?})", c.seed, c.obj);
        match (new, c.outcome) {
            (
                Frozen::Found {
                    value: nv,
                    lower: nl,
                    ..
                },
                Frozen::Found {
                    value: fv,
                    lower: fl,
                    r1,
                    r2,
                    phi,
                    ..
                },
            ) => {
                let (nv, nl, fv, fl) = (m(nv), m(nl), m(fv), m(fl));
                assert!(
                    nl <= fv + 1e-12,
                    "{tag}: bound {nl} above the frozen optimum {fv}"
                );
                assert!(
                    fl <= nv + 1e-12,
                    "{tag}: value {nv} below the frozen bound {fl}"
                );
                if fv - fl <= TOL {
                    closed += 1;
                    assert!(
                        nv - nl <= TOL,
                        "{tag}: open gap {nv} >= {nl}, frozen closed"
                    );
                    assert!((nv - fv).abs() <= TOL, "{tag}: optimum {nv} vs frozen {fv}");
                }
                // The frozen point, evaluated afresh, is feasible and has the frozen value.
                let mut a = Vec::new();
                assert!(
                    residual::a_values(&p, r1, r2, &mut a),
                    "{tag}: frozen point out of reach"
                );
                let v = m(residual::objective(&a, phi, c.obj));
                assert!(
                    (v - fv).abs() <= 1e-12,
                    "{tag}: frozen point evaluates to {v}, frozen {fv}"
                );
                assert!(
                    family::is_feasible(&p, r1, r2, phi),
                    "{tag}: frozen point infeasible"
                );
            }
            (a, b) => assert_eq!(
                core::mem::discriminant(&a),
                core::mem::discriminant(&b),
                "{tag}: outcome {a:?}, frozen {b:?}"
            ),
        }
    }
    assert!(
        closed * 10 >= cases.len() * 9,
        "only {closed} of {} frozen cases closed",
        cases.len()
    );
}
