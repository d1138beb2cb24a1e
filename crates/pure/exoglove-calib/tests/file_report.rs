//! `calibrate_file`: a whole calibration file into the report that
//! `exoglove calibrate FILE --json` prints, byte for byte, the same for any
//! number of threads, with the first error in file order.

#![allow(
    clippy::float_cmp,
    reason = "the same computation must give the same bits: the report is compared byte for byte"
)]

use exoglove_calib::file::{
    CalibrationFile, FileReport, FileRun, PriorReport, Stopwatch, Untimed, calibrate_file,
};
use exoglove_calib::{CalibError, GaOptions, MapOptions, Method, Objective, Options};
use std::sync::atomic::{AtomicUsize, Ordering};

const PIP: &str = include_str!("../../../../examples/calibration/index_pip.toml");
const FINGER: &str = include_str!("../../../../examples/calibration/index_finger.toml");
const RULER: &str = include_str!("../../../edge/exoglove-cli/tests/golden/inputs/pip_ruler.toml");

/// The CLI's pinned `--json` outputs (their `solve_time_us` written as 0).
const CLI_PIP: &str =
    include_str!("../../../edge/exoglove-cli/tests/golden/outputs/calibrate_pip.json");
const CLI_FINGER: &str =
    include_str!("../../../edge/exoglove-cli/tests/golden/outputs/calibrate_finger.json");
const CLI_GA: &str =
    include_str!("../../../edge/exoglove-cli/tests/golden/outputs/calibrate_pip_ga.json");
const CLI_MAP: &str =
    include_str!("../../../edge/exoglove-cli/tests/golden/outputs/calibrate_pip_map.json");

/// A stopwatch that always reads 0 us, and counts the joints it timed.
#[derive(Default)]
struct Zero(AtomicUsize);

impl Stopwatch for Zero {
    type Started = ();
    fn start(&self) {}
    fn elapsed_us(&self, (): ()) -> Option<u64> {
        self.0.fetch_add(1, Ordering::Relaxed);
        Some(0)
    }
}

fn parse(text: &str) -> CalibrationFile {
    exoglove_calib::parse_calibration_file(text).unwrap()
}

/// The run of `exoglove calibrate` with its defaults and `method`.
fn cli_run(method: Method, seed: u64) -> FileRun {
    FileRun {
        method,
        options: Options {
            max_spread: exoglove_core::Angle::from_deg(1.0),
            ..Options::default()
        },
        seed,
        prior: PriorReport {
            placement_sd_deg: MapOptions::REFERENCE.placement_sd.deg(),
            sensor_sd_deg: MapOptions::REFERENCE.sensor_sd.deg(),
            ruler_sd_mm: MapOptions::REFERENCE.ruler_sd_mm,
        },
    }
}

/// The document as `exoglove calibrate --json` writes it (pretty, one
/// newline at the end).
fn json(report: &FileReport) -> String {
    serde_json::to_string_pretty(report).unwrap() + "\n"
}

#[test]
fn the_papers_index_pip_report_is_what_the_cli_prints() {
    let file = parse(PIP);
    let zero = Zero::default();
    let report: FileReport = calibrate_file(&file, &cli_run(Method::Optimal, 2008), &zero).unwrap();
    assert_eq!(json(&report), CLI_PIP);
    assert_eq!(zero.0.load(Ordering::Relaxed), 1);
    // The typed values behind the document.
    let pip = &report.joints[0];
    assert_eq!(pip.calibration.e_max.deg(), pip.e_max_deg);
    assert_eq!(pip.problem, file.joints[0].problem);
    assert!(pip.calibration.certificate.is_some_and(|c| c.closed));
}

#[test]
fn the_finger_ga_and_map_reports_are_what_the_cli_prints() {
    let zero = Zero::default();
    let finger: FileReport =
        calibrate_file(&parse(FINGER), &cli_run(Method::Optimal, 2008), &zero).unwrap();
    assert_eq!(json(&finger), CLI_FINGER);
    assert_eq!(zero.0.load(Ordering::Relaxed), 3);
    // Chained joints: the bounds as solved are narrowed by the PIP's result.
    let file = parse(FINGER);
    assert!(
        finger
            .joints
            .iter()
            .zip(&file.joints)
            .any(|(j, fj)| !fj.chain.is_empty() && j.problem != fj.problem)
    );
    let ga = Method::Ga(GaOptions {
        seed: 7,
        ..GaOptions::default()
    });
    let report: FileReport = calibrate_file(&parse(PIP), &cli_run(ga, 7), &zero).unwrap();
    assert_eq!(json(&report), CLI_GA);
    let map = Method::Map(MapOptions::REFERENCE);
    let report: FileReport = calibrate_file(&parse(RULER), &cli_run(map, 2008), &zero).unwrap();
    assert_eq!(json(&report), CLI_MAP);
}

#[test]
fn without_a_stopwatch_the_joints_have_no_time() {
    let report: FileReport =
        calibrate_file(&parse(PIP), &cli_run(Method::Optimal, 2008), &Untimed).unwrap();
    assert_eq!(report.joints[0].solve_time_us, None);
    let text = json(&report);
    assert!(!text.contains("solve_time_us"));
    // Nothing else changes.
    assert_eq!(text, CLI_PIP.replace(",\n      \"solve_time_us\": 0", ""));
}

/// The finger (PIP, then MP and DIP chained from it) and plain joints.
fn many_joints() -> String {
    let mut text = FINGER.to_owned();
    for k in 0..6 {
        text.push_str(&PIP.replace("index.pip", &format!("j{k}.pip")));
    }
    text
}

/// Two bad joints after the finger: the first in the file is the error.
fn two_bad_joints() -> String {
    let bad = |name: &str| {
        PIP.replace("index.pip", name)
            .replace("alpha_deg = [58.34]", "alpha_deg = [300.0]")
    };
    let text = format!(
        "{FINGER}{}{}{}",
        PIP.replace("index.pip", "ok.pip"),
        bad("first.pip"),
        bad("second.pip")
    );
    assert_eq!(
        text.matches("alpha_deg = [300.0]").count(),
        2,
        "the example changed"
    );
    text
}

#[test]
fn the_first_error_in_file_order_is_reported() {
    let run = cli_run(Method::Optimal, 2008);
    let e = calibrate_file::<(), _>(&parse(&two_bad_joints()), &run, &Untimed).unwrap_err();
    assert!(
        matches!(&e, CalibError::InvalidValue { joint, .. } if joint == "first.pip"),
        "{e:?}"
    );
    // A joint chained from a failing one: the source's error.
    let bad_pip = FINGER.replacen("alpha_deg = [58.34]", "alpha_deg = [300.0]", 1);
    let file = parse(&bad_pip);
    assert!(!file.joints[1].chain.is_empty());
    let e = calibrate_file::<(), _>(&file, &run, &Untimed).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&format!("{}:", file.joints[0].problem.name)),
        "{e}"
    );
}

#[test]
fn independent_joints_of_one_file_are_calibrated_alike() {
    let report: FileReport = calibrate_file(
        &parse(&many_joints()),
        &cli_run(Method::Optimal, 2008),
        &Untimed,
    )
    .unwrap();
    assert_eq!(report.joints.len(), 9);
    let pip = &report.joints[0];
    for j in &report.joints[3..] {
        assert!(
            j.name.starts_with('j') && j.h_mm == pip.h_mm && j.phalanx_mm.is_none(),
            "{}",
            j.name
        );
    }
}

#[cfg(feature = "parallel")]
#[test]
fn the_report_and_the_error_are_the_same_on_one_and_three_threads() {
    let on = |threads: usize, text: &str| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                calibrate_file::<(), _>(&parse(text), &cli_run(Method::Optimal, 2008), &Untimed)
            })
    };
    let text = many_joints();
    let one = on(1, &text).unwrap();
    assert_eq!(one.joints.len(), 9);
    assert_eq!(one.fingers.len(), 1);
    for threads in [2, 3, 8] {
        assert_eq!(on(threads, &text).unwrap(), one, "{threads} threads");
    }
    let bad = two_bad_joints();
    let first = on(1, &bad).unwrap_err();
    assert!(first.to_string().starts_with("first.pip:"), "{first}");
    for threads in [3, 8] {
        assert_eq!(on(threads, &bad).unwrap_err(), first, "{threads} threads");
    }
}

#[test]
fn the_objective_and_prior_follow_the_method() {
    let mut run = cli_run(Method::Optimal, 5);
    run.options.objective = Objective::LeastSquares;
    let report: FileReport = calibrate_file(&parse(PIP), &run, &Untimed).unwrap();
    assert_eq!(
        (report.method, report.objective, report.seed),
        ("optimal", "lsq", 5)
    );
    assert_eq!(report.prior, None);
    // Map reports the prior as stated, not converted back from radians.
    let stated = PriorReport {
        placement_sd_deg: 0.3,
        sensor_sd_deg: 0.7,
        ruler_sd_mm: 2.0,
    };
    let run = FileRun {
        method: Method::Map(MapOptions {
            placement_sd: exoglove_core::Angle::from_deg(0.3),
            sensor_sd: exoglove_core::Angle::from_deg(0.7),
            ruler_sd_mm: 2.0,
        }),
        prior: stated,
        ..cli_run(Method::Optimal, 5)
    };
    let report: FileReport = calibrate_file(&parse(RULER), &run, &Untimed).unwrap();
    assert_eq!(
        (report.method, report.objective),
        ("map", "lsq + ruler prior")
    );
    assert_eq!(report.prior, Some(stated));
}
