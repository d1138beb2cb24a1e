//! `exoglove calibrate FILE`: four-posture calibration of every joint in a
//! TOML file (`exoglove_calib::file` parses it; see the README), with the
//! identifiability report, optimality certificate and, for complete fingers,
//! phalanx lengths.
//!
//! Everything is computed before anything is printed: an error in any joint
//! leaves stdout empty (exit status 2).

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use exoglove_calib::file::parse_calibration_file;
use exoglove_calib::finger::Phalanges;
use exoglove_calib::{GaOptions, JointCalibration, MapOptions, Method, Objective, Options};
use exoglove_core::{Angle, Finger};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::cmd::calibrate_all::calibrate_all;
use crate::out;

/// Calibration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Exact global optimum inside bounds, relations and Eqs 7-10, with a certificate.
    Optimal,
    /// The paper's real-coded genetic algorithm (reproducible with --seed).
    Ga,
    /// The earlier two-posture method (h1, h3 from nominal_mm; h2, h4 from 0 and 90 deg).
    TwoPosture,
    /// Least squares with the ruler values (nominal_mm) as a prior, weighted by
    /// --placement-sd-deg, --sensor-sd-deg and --ruler-sd-mm.
    Map,
}

/// Objective of `optimal` and `ga`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    /// The paper's E_max: the largest |theta error| over the postures.
    Minimax,
    /// The sum of squared theta errors.
    Lsq,
}

/// Arguments of `exoglove calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Calibration file (TOML, one or more `[[joint]]` tables). Omit it with --device.
    #[arg(
        value_name = "FILE",
        required_unless_present = "device",
        conflicts_with = "device"
    )]
    pub file: Option<PathBuf>,
    /// Guided calibration on a live glove instead of a file: serial:PATH, udp:HOST:PORT or sim.
    #[arg(long, value_name = "DEVICE", requires = "user")]
    pub device: Option<String>,
    /// With --device: whose profile to save.
    #[arg(long, value_name = "NAME")]
    pub user: Option<String>,
    /// With --device: which of the user's two gloves this is (`left` or
    /// `right`); the profile is saved in the hand's own place
    /// (`profiles/NAME/hands/HAND/`, where `exoglove run --hands` loads it),
    /// so the two gloves of one user never overwrite each other's.
    #[arg(long, value_name = "HAND", value_parser = ["left", "right"], requires = "device")]
    pub hand: Option<String>,
    /// With --device: where profiles live (default: $EXOGLOVE_DATA_DIR or the platform data directory).
    #[arg(long, value_name = "DIR")]
    pub profile_dir: Option<PathBuf>,
    /// With --device: glove description (TOML); default: the shipped one.
    #[arg(long, value_name = "FILE")]
    pub glove: Option<PathBuf>,
    /// With --device: alpha samples captured per posture.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    /// Calibration method.
    #[arg(long, value_enum, default_value = "optimal")]
    pub method: MethodArg,
    /// What to minimise.
    #[arg(long, value_enum, default_value = "minimax")]
    pub objective: ObjectiveArg,
    /// Seed of the GA's ChaCha8 generator.
    #[arg(long, default_value_t = GaOptions::DEFAULT_SEED)]
    pub seed: u64,
    /// GA generations.
    #[arg(long, default_value_t = GaOptions::default().generations)]
    pub generations: usize,
    /// GA population size.
    #[arg(long, default_value_t = GaOptions::default().population)]
    pub population: usize,
    /// A posture whose samples spread more than this (degrees, after outlier
    /// rejection) is rejected: the finger moved.
    #[arg(
        long = "max-spread-deg",
        alias = "max-spread",
        value_name = "DEG",
        default_value_t = 1.0
    )]
    pub max_spread_deg: f64,
    /// Branch and bound: stop when the certified gap is below this (degrees).
    #[arg(
        long = "gap-tol-deg",
        alias = "gap-tol",
        value_name = "DEG",
        default_value_t = Options::default().gap_tol.deg()
    )]
    pub gap_tol_deg: f64,
    /// Also estimate each joint's expected full-range theta error: a Monte
    /// Carlo of this protocol (the file's blocks, this method) on the
    /// calibrated linkage, with the noise of --placement-sd-deg,
    /// --sensor-sd-deg and --ruler-sd-mm, seeded by --seed.
    #[arg(long)]
    pub expected_error: bool,
    /// With --expected-error: simulated sessions per joint.
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub expected_error_trials: usize,
    /// With --method map or --expected-error: how far the finger sits off a block, one sd, degrees.
    #[arg(long, value_name = "DEG", default_value_t = MapOptions::REFERENCE.placement_sd.deg())]
    pub placement_sd_deg: f64,
    /// With --method map or --expected-error: sensor noise of one alpha sample, one sd, degrees.
    #[arg(long, value_name = "DEG", default_value_t = MapOptions::REFERENCE.sensor_sd.deg())]
    pub sensor_sd_deg: f64,
    /// With --method map or --expected-error: error of each ruler value in nominal_mm, one sd, mm.
    #[arg(long, value_name = "MM", default_value_t = MapOptions::REFERENCE.ruler_sd_mm)]
    pub ruler_sd_mm: f64,
    /// Branch and bound: budget of boxes per joint.
    #[arg(long, default_value_t = Options::default().max_boxes)]
    pub max_boxes: usize,
    /// Machine-readable output (unit-suffixed keys).
    #[arg(long)]
    pub json: bool,
    /// Threads for decoding the file and calibrating its joints (default:
    /// one per core); the results are the same for any number, only the
    /// per-joint times change.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Debug, Serialize)]
struct PostureOut {
    theta_deg: f64,
    alpha_deg: f64,
    samples_used: usize,
    samples_rejected: usize,
    spread_deg: f64,
}

#[derive(Debug, Serialize)]
struct CertificateOut {
    kind: &'static str,
    lower_bound_deg: f64,
    certified_gap_deg: f64,
    closed: bool,
    boxes: usize,
}

#[derive(Debug, Serialize)]
struct GaOut {
    seed: u64,
    generations: usize,
    evaluations: usize,
}

#[derive(Debug, Serialize)]
struct MarginsOut {
    eq7_mm: f64,
    eq8_mm: f64,
    eq9_mm: f64,
    eq10_mm: f64,
}

#[derive(Debug, Serialize)]
struct JointOut {
    name: String,
    method: &'static str,
    objective: &'static str,
    l1_mm: f64,
    h_mm: [f64; 4],
    r1_mm: f64,
    r2_mm: f64,
    phi_deg: f64,
    e_max_deg: f64,
    e_rms_deg: f64,
    residuals_deg: Vec<f64>,
    h_range_mm: [[f64; 2]; 4],
    constraints_satisfied: bool,
    constraint_margins_mm: MarginsOut,
    postures: Vec<PostureOut>,
    certificate: Option<CertificateOut>,
    ga: Option<GaOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    phalanx_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    phalanx_range_mm: Option<[f64; 2]>,
    /// With --expected-error.
    #[serde(skip_serializing_if = "Option::is_none")]
    expected_error: Option<crate::accuracy::ExpectedOut>,
    solve_time_us: u64,
}

#[derive(Debug, Serialize)]
struct FingerOut {
    finger: String,
    phalanx_mm: BTreeMap<&'static str, f64>,
    phalanx_range_mm: BTreeMap<&'static str, [f64; 2]>,
}

#[derive(Debug, Serialize)]
struct Output {
    method: &'static str,
    objective: &'static str,
    /// With `map`: the noise model the prior weighs with.
    #[serde(skip_serializing_if = "Option::is_none")]
    prior: Option<PriorOut>,
    seed: u64,
    joints: Vec<JointOut>,
    fingers: Vec<FingerOut>,
    /// Joints whose E_max is implausible for block postures (absent when
    /// none is, so the outputs of good data are unchanged).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    warnings: Vec<WarningOut>,
}

/// An implausible joint ([`exoglove_calib::plausibility`]).
#[derive(Debug, Serialize)]
struct WarningOut {
    joint: String,
    e_max_deg: f64,
    threshold_deg: f64,
    message: String,
}

#[derive(Debug, Serialize)]
struct PriorOut {
    placement_sd_deg: f64,
    sensor_sd_deg: f64,
    ruler_sd_mm: f64,
}

fn method_name(m: MethodArg) -> &'static str {
    match m {
        MethodArg::Optimal => "optimal",
        MethodArg::Ga => "ga",
        MethodArg::TwoPosture => "two-posture",
        MethodArg::Map => "map",
    }
}

/// Runs `exoglove calibrate`.
pub fn run(args: &CalibrateArgs) -> Result<()> {
    if let (Some(device), Some(user)) = (&args.device, &args.user) {
        if args.samples < 5 {
            anyhow::bail!("--samples must be at least 5, got {}", args.samples);
        }
        return crate::cmd::calibrate_live::run(&crate::cmd::calibrate_live::LiveCalibration {
            device: device.clone(),
            user: user.clone(),
            hand: args.hand.clone(),
            profile_dir: args.profile_dir.clone(),
            glove: args.glove.clone(),
            seed: args.seed,
            samples: args.samples,
            expected: args
                .expected_error
                .then_some((noise(args), args.expected_error_trials)),
        });
    }
    let Some(file) = &args.file else {
        anyhow::bail!("give a calibration FILE, or --device DEVICE --user NAME");
    };
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let threads = match args.threads {
        Some(0) => anyhow::bail!("--threads must be at least 1, got 0"),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    // A large file's joint tables are decoded on the same number of threads.
    let parsed = crate::cmd::common::pool(Some(threads))?
        .install(|| parse_calibration_file(&text))
        .with_context(|| file.display().to_string())?;
    let objective = match args.objective {
        ObjectiveArg::Minimax => Objective::Minimax,
        ObjectiveArg::Lsq => Objective::LeastSquares,
    };
    if !(args.gap_tol_deg.is_finite() && args.gap_tol_deg > 0.0) {
        anyhow::bail!(
            "--gap-tol-deg = {} must be finite and > 0",
            args.gap_tol_deg
        );
    }
    let options = Options {
        objective,
        max_spread: Angle::from_deg(args.max_spread_deg),
        gap_tol: Angle::from_deg(args.gap_tol_deg),
        max_boxes: args.max_boxes.max(1),
        ..Options::default()
    };
    let method = match args.method {
        MethodArg::Optimal => Method::Optimal,
        MethodArg::Ga => Method::Ga(GaOptions {
            seed: args.seed,
            generations: args.generations,
            population: args.population,
            ..GaOptions::default()
        }),
        MethodArg::TwoPosture => Method::TwoPosture,
        MethodArg::Map => Method::Map(noise(args)),
    };

    let solved = calibrate_all(&parsed.joints, &method, &options, threads)?;
    let mut calibrated: Vec<JointCalibration> = Vec::with_capacity(solved.len());
    let mut solve_us: Vec<u64> = Vec::with_capacity(solved.len());
    // The problems as solved (chained bounds included), for --expected-error.
    let mut problems = Vec::with_capacity(solved.len());
    for s in solved {
        calibrated.push(s.calibration);
        solve_us.push(s.solve_us);
        problems.push(s.problem);
    }

    let fingers = parsed.complete_fingers(&calibrated)?;
    let mut joints: Vec<JointOut> = calibrated
        .iter()
        .zip(&solve_us)
        .map(|(c, us)| joint_out(c, *us))
        .collect();
    for (j, fj) in joints.iter_mut().zip(&parsed.joints) {
        let Some(hand) = fj.hand else { continue };
        if let Some((_, ph)) = fingers.iter().find(|(f, _)| *f == hand.finger)
            && let Some(l) = ph.of(hand.kind)
        {
            j.phalanx_mm = Some(l.value_mm);
            j.phalanx_range_mm = Some([l.range_mm.0, l.range_mm.1]);
        }
    }
    if args.expected_error {
        let noise = noise(args);
        for ((j, cal), problem) in joints.iter_mut().zip(&calibrated).zip(&problems) {
            let e = exoglove_eval::expected_error(
                cal,
                problem,
                &method,
                objective,
                &noise,
                args.expected_error_trials,
                args.seed,
            )
            .with_context(|| format!("{}: --expected-error", cal.name))?;
            j.expected_error = Some(crate::accuracy::ExpectedOut::stated(
                &e,
                args.placement_sd_deg,
                args.sensor_sd_deg,
            ));
        }
    }
    let warnings = implausible(&calibrated);
    let map = args.method == MethodArg::Map;
    let output = Output {
        method: method_name(args.method),
        // Map minimises the posterior: squared theta errors and squared
        // ruler deviations, each over its variance.
        objective: if map {
            "lsq + ruler prior"
        } else {
            objective.name()
        },
        prior: map.then_some(PriorOut {
            placement_sd_deg: args.placement_sd_deg,
            sensor_sd_deg: args.sensor_sd_deg,
            ruler_sd_mm: args.ruler_sd_mm,
        }),
        seed: args.seed,
        joints,
        fingers: fingers.iter().map(|(f, ph)| finger_out(*f, ph)).collect(),
        warnings,
    };
    for w in &output.warnings {
        eprintln!("warning: {}", w.message);
    }
    if args.json {
        out::json(&output)
    } else {
        out::line(&human(&output, args))
    }
}

/// The joints whose E_max is implausible for block postures, with the
/// likely cause (printed on stderr; in `--json` also as `warnings`).
fn implausible(calibrated: &[JointCalibration]) -> Vec<WarningOut> {
    calibrated
        .iter()
        .filter_map(exoglove_calib::plausibility::check)
        .map(|w| WarningOut {
            joint: w.joint.clone(),
            e_max_deg: w.e_max.deg(),
            threshold_deg: exoglove_calib::plausibility::IMPLAUSIBLE_E_MAX_DEG,
            message: w.message(),
        })
        .collect()
}

/// The noise of `--placement-sd-deg`, `--sensor-sd-deg` and `--ruler-sd-mm`.
fn noise(args: &CalibrateArgs) -> MapOptions {
    MapOptions {
        placement_sd: Angle::from_deg(args.placement_sd_deg),
        sensor_sd: Angle::from_deg(args.sensor_sd_deg),
        ruler_sd_mm: args.ruler_sd_mm,
    }
}

fn joint_out(c: &JointCalibration, us: u64) -> JointOut {
    let id = c.identifiable;
    let m = c.constraints;
    JointOut {
        name: c.name.clone(),
        method: c.method,
        objective: c.objective.name(),
        l1_mm: c.geometry.l1_mm,
        h_mm: c.geometry.h_mm,
        r1_mm: id.r1_mm,
        r2_mm: id.r2_mm,
        phi_deg: id.phi.deg(),
        e_max_deg: c.e_max.deg(),
        e_rms_deg: c.e_rms.deg(),
        residuals_deg: c.residuals.iter().map(|r| r.deg()).collect(),
        h_range_mm: c.h_range_mm.map(|(a, b)| [a, b]),
        constraints_satisfied: m.all_hold(),
        constraint_margins_mm: MarginsOut {
            eq7_mm: m.eq7_margin_mm,
            eq8_mm: m.eq8_margin_mm,
            eq9_mm: m.eq9_margin_mm,
            eq10_mm: m.eq10_margin_mm,
        },
        postures: c
            .postures
            .iter()
            .map(|p| PostureOut {
                theta_deg: p.theta.deg(),
                alpha_deg: p.alpha.deg(),
                samples_used: p.samples_used,
                samples_rejected: p.samples_rejected,
                spread_deg: p.spread.deg(),
            })
            .collect(),
        certificate: c.certificate.map(|k| CertificateOut {
            kind: k.kind.name(),
            lower_bound_deg: k.lower_bound.deg(),
            certified_gap_deg: k.gap.deg(),
            closed: k.closed,
            boxes: k.boxes,
        }),
        ga: c.ga.map(|g| GaOut {
            seed: g.seed,
            generations: g.generations,
            evaluations: g.evaluations,
        }),
        phalanx_mm: None,
        phalanx_range_mm: None,
        expected_error: None,
        solve_time_us: us,
    }
}

fn finger_out(f: Finger, ph: &Phalanges) -> FingerOut {
    let mut v = BTreeMap::new();
    let mut r = BTreeMap::new();
    for (kind, l) in ph.by_kind() {
        v.insert(kind.as_str(), l.value_mm);
        r.insert(kind.as_str(), [l.range_mm.0, l.range_mm.1]);
    }
    FingerOut {
        finger: f.as_str().to_owned(),
        phalanx_mm: v,
        phalanx_range_mm: r,
    }
}

fn human(o: &Output, args: &CalibrateArgs) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = write!(
        s,
        "{}: method {}, objective {}",
        args.file
            .as_deref()
            .unwrap_or(std::path::Path::new("-"))
            .display(),
        o.method,
        o.objective
    );
    if args.method == MethodArg::Ga {
        let _ = write!(s, ", seed {}", o.seed);
    }
    if let Some(p) = &o.prior {
        let _ = write!(
            s,
            " (ruler sd {} mm, placement sd {} deg, sensor sd {} deg per sample)",
            p.ruler_sd_mm, p.placement_sd_deg, p.sensor_sd_deg
        );
    }
    s.push_str("\n\n");
    let _ = writeln!(
        s,
        "{:<14} {:>6} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10}",
        "joint", "l1", "h1", "h2", "h3", "h4", "E_max(deg)", "E_rms(deg)"
    );
    for j in &o.joints {
        let _ = writeln!(
            s,
            "{:<14} {:>6.1} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>10.4} {:>10.4}",
            j.name, j.l1_mm, j.h_mm[0], j.h_mm[1], j.h_mm[2], j.h_mm[3], j.e_max_deg, j.e_rms_deg
        );
    }
    for j in &o.joints {
        let _ = writeln!(
            s,
            "\n{}: r1 = {:.4} mm, r2 = {:.4} mm, phi = {:.4} deg ({})",
            j.name,
            j.r1_mm,
            j.r2_mm,
            j.phi_deg,
            if o.prior.is_some() {
                "from the postures and the ruler prior"
            } else {
                "all the postures determine"
            }
        );
        let res: Vec<String> = j
            .postures
            .iter()
            .zip(&j.residuals_deg)
            .map(|(p, r)| format!("{r:+.4} at {:.2}", p.theta_deg))
            .collect();
        let _ = writeln!(s, "  residuals (deg): {}", res.join(", "));
        let rng: Vec<String> = j
            .h_range_mm
            .iter()
            .enumerate()
            .map(|(k, [a, b])| format!("h{} {a:.4}..{b:.4}", k + 1))
            .collect();
        let _ = writeln!(s, "  equally good h (mm): {}", rng.join(", "));
        if o.prior.is_some() {
            let _ = writeln!(
                s,
                "  the postures cannot choose among those; the ruler values (nominal_mm) chose h"
            );
        }
        if j.postures.len() == 3 {
            let _ = writeln!(
                s,
                "  three postures: three numbers (r1, r2, phi) from three equations, so the residuals \
                 need not show the error between the postures (the paper: the error is larger)"
            );
        }
        let rejected: usize = j.postures.iter().map(|p| p.samples_rejected).sum();
        if rejected > 0 {
            let _ = writeln!(s, "  samples rejected as outliers: {rejected}");
        }
        if let Some(c) = &j.certificate {
            let state = if c.closed {
                "proven optimal"
            } else {
                "NOT proven: budget exhausted"
            };
            let what = if o.objective == "lsq" {
                "E_rms"
            } else {
                "E_max"
            };
            let _ = writeln!(
                s,
                "  certificate ({}): {what} >= {:.6} deg for every feasible h, gap {:.1e} deg, {state}, {} boxes",
                c.kind, c.lower_bound_deg, c.certified_gap_deg, c.boxes
            );
        }
        if let Some(g) = &j.ga {
            let _ = writeln!(
                s,
                "  ga: seed {}, {} generations, {} evaluations",
                g.seed, g.generations, g.evaluations
            );
        }
        let m = &j.constraint_margins_mm;
        let _ = writeln!(
            s,
            "  bounds, relations, Eqs 7-10 hold (margins mm: Eq7 {:.3}, Eq8 {:.3}, Eq9 {:.3}, Eq10 {:.3}); {} us",
            m.eq7_mm, m.eq8_mm, m.eq9_mm, m.eq10_mm, j.solve_time_us
        );
        if let Some(e) = &j.expected_error {
            let _ = writeln!(s, "  {}", e.describe());
        }
    }
    for f in &o.fingers {
        let parts: Vec<String> = ["mp", "pip", "dip"]
            .iter()
            .filter_map(|k| {
                let v = f.phalanx_mm.get(k)?;
                let [a, b] = f.phalanx_range_mm.get(k)?;
                Some(format!("{} {v:.2} mm ({a:.2}..{b:.2})", k.to_uppercase()))
            })
            .collect();
        let _ = writeln!(s, "\n{} phalanges: {}", f.finger, parts.join(", "));
    }
    s.trim_end().to_owned()
}
