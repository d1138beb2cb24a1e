//! `exoglove calibrate FILE`: four-posture calibration of every joint in a
//! TOML file (`exoglove_calib::file` parses and calibrates it into its report;
//! see the README), with the identifiability report, optimality certificate
//! and, for complete fingers, phalanx lengths. This module turns the
//! arguments into the run and renders the report (the table, or `--json`).
//!
//! Everything is computed before anything is printed: an error in any joint
//! leaves stdout empty (exit status 2).

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use exoglove_calib::file::{
    FileReport, FileRequest, MethodName, Stopwatch, calibrate_file, parse_calibration_file,
};
use exoglove_calib::{GaOptions, MapOptions, Objective, Options};
use std::path::PathBuf;
use std::time::Instant;

use crate::out;
use exoglove_eval::expected::ExpectedReport;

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
                .then_some((request(args).noise(), args.expected_error_trials)),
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
    let pool = crate::cmd::common::pool(Some(threads))?;
    let parsed = pool
        .install(|| parse_calibration_file(&text))
        .with_context(|| file.display().to_string())?;
    let request = request(args);
    let run = request
        .run()
        .map_err(|e| anyhow::anyhow!("--{}", e.to_string().replace('_', "-")))?;
    // The joints are calibrated on the same threads.
    let mut report: FileReport<ExpectedReport> =
        pool.install(|| calibrate_file(&parsed, &run, &WallClock))?;
    if args.expected_error {
        let noise = request.noise();
        let bar = crate::cmd::common::progress(
            report.joints.len() as u64,
            "expected error (joints)",
            args.json,
        );
        for j in &mut report.joints {
            bar.inc(1);
            let e = exoglove_eval::expected_error(
                &j.calibration,
                &j.problem,
                &run.method,
                request.objective,
                &noise,
                args.expected_error_trials,
                args.seed,
            )
            .with_context(|| format!("{}: --expected-error", j.name))?;
            j.expected_error = Some(ExpectedReport::stated(
                &e,
                args.placement_sd_deg,
                args.sensor_sd_deg,
            ));
        }
        bar.finish_and_clear();
    }
    // The joints whose E_max is implausible for block postures, with the
    // likely cause (in `--json` also as `warnings`).
    for w in &report.warnings {
        eprintln!("warning: {}", w.message);
    }
    if args.json {
        out::json(&report)
    } else {
        out::line(&human(&report, args))
    }
}

/// The wall time of each joint's solve (`solve_time_us`).
struct WallClock;

impl Stopwatch for WallClock {
    type Started = Instant;
    fn start(&self) -> Instant {
        Instant::now()
    }
    fn elapsed_us(&self, started: Instant) -> Option<u64> {
        Some(u64::try_from(started.elapsed().as_micros()).unwrap_or(u64::MAX))
    }
}

/// The whole-file calibration the arguments ask for.
fn request(args: &CalibrateArgs) -> FileRequest {
    FileRequest {
        method: match args.method {
            MethodArg::Optimal => MethodName::Optimal,
            MethodArg::Ga => MethodName::Ga,
            MethodArg::TwoPosture => MethodName::TwoPosture,
            MethodArg::Map => MethodName::Map,
        },
        objective: match args.objective {
            ObjectiveArg::Minimax => Objective::Minimax,
            ObjectiveArg::Lsq => Objective::LeastSquares,
        },
        seed: args.seed,
        generations: args.generations,
        population: args.population,
        max_spread_deg: args.max_spread_deg,
        gap_tol_deg: args.gap_tol_deg,
        max_boxes: args.max_boxes,
        placement_sd_deg: args.placement_sd_deg,
        sensor_sd_deg: args.sensor_sd_deg,
        ruler_sd_mm: args.ruler_sd_mm,
    }
}

fn human(o: &FileReport<ExpectedReport>, args: &CalibrateArgs) -> String {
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
        let _ = write!(
            s,
            "  bounds, relations, Eqs 7-10 hold (margins mm: Eq7 {:.3}, Eq8 {:.3}, Eq9 {:.3}, Eq10 {:.3})",
            m.eq7_mm, m.eq8_mm, m.eq9_mm, m.eq10_mm
        );
        if let Some(us) = j.solve_time_us {
            let _ = write!(s, "; {us} us");
        }
        s.push('\n');
        if let Some(e) = &j.expected_error {
            let _ = writeln!(s, "  {}", crate::accuracy::describe(e));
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
