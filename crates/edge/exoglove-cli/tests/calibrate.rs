//! `exoglove calibrate`, run as a user would: the paper's golden figures,
//! the constraints checked on the printed h, determinism, and every kind of
//! bad input (exit status 2, one line on stderr naming joint and field,
//! nothing on stdout).

mod support;

use exoglove_core::{Angle, Geometry, JointModel};
use serde_json::Value;
use std::path::{Path, PathBuf};
use support::{exoglove, json};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../examples/calibration")
}

fn example(name: &str) -> String {
    examples().join(name).to_str().unwrap().to_owned()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// Checks the printed h against the bounds, relations and Eqs 7-10 of the
/// file, independently of the engine, and the residuals against the core model.
fn check_joint(
    j: &Value,
    l1: f64,
    bounds: [(f64, f64); 4],
    relations: &[(usize, usize)],
    postures: &[(f64, f64)],
) {
    let h: Vec<f64> = j["h_mm"].as_array().unwrap().iter().map(f).collect();
    let h: [f64; 4] = h.try_into().unwrap();
    for (k, (lo, hi)) in bounds.iter().enumerate() {
        assert!(
            *lo <= h[k] && h[k] <= *hi,
            "h{} = {} outside [{lo}, {hi}]",
            k + 1,
            h[k]
        );
    }
    for &(a, b) in relations {
        assert!(h[a] < h[b], "h{} < h{} fails: {h:?}", a + 1, b + 1);
    }
    let g = Geometry::new(l1, h);
    assert!(g.constraints().all_hold(), "{:?}", g.constraints());
    assert_eq!(j["constraints_satisfied"], Value::Bool(true));
    let model = JointModel::new("t", &g).unwrap();
    let mut emax = 0.0_f64;
    for (i, (t, a)) in postures.iter().enumerate() {
        let err = model.theta(Angle::from_deg(*a)).unwrap().deg() - t;
        assert!((err - f(&j["residuals_deg"][i])).abs() < 1e-9);
        emax = emax.max(err.abs());
    }
    assert!((emax - f(&j["e_max_deg"])).abs() < 1e-9);
    // The returned h lies in its own range.
    for k in 0..4 {
        let r = &j["h_range_mm"][k];
        assert!(f(&r[0]) <= h[k] + 1e-12 && h[k] <= f(&r[1]) + 1e-12);
    }
}

const PIP_BOUNDS: [(f64, f64); 4] = [(20.0, 30.0), (5.0, 12.0), (20.0, 30.0), (7.0, 15.0)];
const PIP_POSTURES: [(f64, f64); 4] = [(0.0, 34.43), (30.0, 58.34), (60.0, 81.04), (90.0, 100.01)];
const MP_BOUNDS: [(f64, f64); 4] = [(24.99, 26.0), (20.0, 25.0), (25.0, 30.0), (10.0, 16.0)];
const MP_POSTURES: [(f64, f64); 4] = [(0.0, 60.08), (30.0, 85.41), (60.0, 109.3), (90.0, 128.4)];

#[test]
fn optimal_pip_golden() {
    let v = json(&["calibrate", &example("index_pip.toml"), "--json"]);
    let j = &v["joints"][0];
    assert_eq!(j["name"], "index.pip");
    assert_eq!(j["method"], "optimal");
    assert!(f(&j["e_max_deg"]) <= 0.1195, "{}", j["e_max_deg"]);
    check_joint(j, 30.0, PIP_BOUNDS, &[(0, 2), (1, 3)], &PIP_POSTURES);
    let c = &j["certificate"];
    assert_eq!(c["closed"], Value::Bool(true));
    assert!(f(&c["lower_bound_deg"]) > 0.1191);
    assert!(f(&c["certified_gap_deg"]) < 1e-6);
    // h4 is not determined: about 8.7 .. 12.7 mm fit equally well.
    assert!(f(&j["h_range_mm"][3][0]) < 8.8 && f(&j["h_range_mm"][3][1]) > 12.6);
}

#[test]
fn optimal_mp_golden() {
    let v = json(&["calibrate", &example("index_mp.toml"), "--json"]);
    let j = &v["joints"][0];
    assert!(f(&j["e_max_deg"]) <= 0.345, "{}", j["e_max_deg"]);
    check_joint(j, 35.0, MP_BOUNDS, &[(0, 2), (3, 1)], &MP_POSTURES);
    let c = &j["certificate"];
    assert_eq!(c["kind"], "branch-and-bound");
    assert_eq!(c["closed"], Value::Bool(true));
    assert!(f(&c["lower_bound_deg"]) > 0.3442);
    assert!(c["boxes"].as_u64().unwrap() > 0);
}

#[test]
fn ga_default_seed_no_worse_than_table_1() {
    for (file, paper, bounds, rel, post, l1) in [
        (
            "index_pip.toml",
            0.3,
            PIP_BOUNDS,
            [(0, 2), (1, 3)],
            PIP_POSTURES,
            30.0,
        ),
        (
            "index_mp.toml",
            1.0,
            MP_BOUNDS,
            [(0, 2), (3, 1)],
            MP_POSTURES,
            35.0,
        ),
    ] {
        let v = json(&["calibrate", &example(file), "--method", "ga", "--json"]);
        assert_eq!(v["seed"], 2008);
        let j = &v["joints"][0];
        assert!(f(&j["e_max_deg"]) <= paper, "{file}: {}", j["e_max_deg"]);
        check_joint(j, l1, bounds, &rel, &post);
        assert!(j["ga"]["evaluations"].as_u64().unwrap() > 1000);
        assert!(j["ga"]["generations"].as_u64().unwrap() > 10);
    }
}

#[test]
fn human_output_prints_the_seed_and_a_table() {
    let o = exoglove(&[
        "calibrate",
        &example("index_pip.toml"),
        "--method",
        "ga",
        "--seed",
        "7",
    ]);
    assert!(o.status.success());
    let s = String::from_utf8(o.stdout).unwrap();
    assert!(s.contains("seed 7"), "{s}");
    assert!(s.contains("E_max(deg)") && s.contains("index.pip"), "{s}");
}

/// Table 1's index PIP h as a ruler would read them.
const RULER_MM: [f64; 4] = [22.4, 7.0, 25.0, 10.5];

/// The paper's PIP example with `nominal_mm = RULER_MM`, in a temporary
/// directory (kept alive by the returned guard).
fn pip_with_ruler() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("ruler.toml");
    let text = std::fs::read_to_string(examples().join("index_pip.toml"))
        .unwrap()
        .replace(
            "l1_mm = 30.0",
            &format!("l1_mm = 30.0\nnominal_mm = {RULER_MM:?}"),
        );
    std::fs::write(&file, text).unwrap();
    (dir, file)
}

#[test]
fn least_squares_and_two_posture_run() {
    let v = json(&[
        "calibrate",
        &example("index_pip.toml"),
        "--objective",
        "lsq",
        "--json",
    ]);
    let j = &v["joints"][0];
    assert_eq!(j["objective"], "lsq");
    assert_eq!(j["certificate"]["closed"], Value::Bool(true));
    check_joint(j, 30.0, PIP_BOUNDS, &[(0, 2), (1, 3)], &PIP_POSTURES);
    // Least squares has the smaller RMS, minimax the smaller maximum.
    let m = json(&["calibrate", &example("index_pip.toml"), "--json"]);
    assert!(f(&j["e_rms_deg"]) <= f(&m["joints"][0]["e_rms_deg"]) + 1e-9);
    assert!(f(&j["e_max_deg"]) >= f(&m["joints"][0]["e_max_deg"]) - 1e-9);

    let (_dir, file) = pip_with_ruler();
    let v = json(&[
        "calibrate",
        file.to_str().unwrap(),
        "--method",
        "two-posture",
        "--json",
    ]);
    let j = &v["joints"][0];
    assert_eq!(j["method"], "two-posture");
    assert!((f(&j["h_mm"][0]) - 22.4).abs() < 1e-12 && (f(&j["h_mm"][2]) - 25.0).abs() < 1e-12);
    // Exact at 0 and 90 deg, worse than optimal in between.
    assert!(f(&j["residuals_deg"][0]).abs() < 1e-6 && f(&j["residuals_deg"][3]).abs() < 1e-6);
    assert!(f(&j["e_max_deg"]) > 0.1192);
    check_joint(j, 30.0, PIP_BOUNDS, &[(0, 2), (1, 3)], &PIP_POSTURES);
}

#[test]
fn map_takes_the_ruler_values_as_a_prior() {
    let (_dir, file) = pip_with_ruler();
    let ruler = RULER_MM;
    let path = file.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["calibrate", path, "--method", "map", "--json"];
        args.extend_from_slice(extra);
        json(&args)
    };
    let v = run(&[]);
    assert_eq!(v["method"], "map");
    assert_eq!(v["objective"], "lsq + ruler prior");
    assert_eq!(v["prior"]["ruler_sd_mm"], 1.0);
    assert_eq!(v["prior"]["placement_sd_deg"], 0.5);
    let j = &v["joints"][0];
    check_joint(j, 30.0, PIP_BOUNDS, &[(0, 2), (1, 3)], &PIP_POSTURES);
    let h = |v: &Value, k: usize| f(&v["joints"][0]["h_mm"][k]);
    // Near the ruler (the postures pull it less than a millimetre), and a
    // member of the equally good family the output reports.
    for k in 0..4 {
        assert!((h(&v, k) - ruler[k]).abs() < 0.2, "{j}");
        let r = &j["h_range_mm"][k];
        assert!(f(&r[0]) <= h(&v, k) && h(&v, k) <= f(&r[1]), "{j}");
    }
    // A tighter ruler pulls h closer to it; a vaguer one lets the postures
    // fit better.
    let dist = |v: &Value| (0..4).map(|k| (h(v, k) - ruler[k]).powi(2)).sum::<f64>();
    let tight = run(&["--ruler-sd-mm", "0.1"]);
    let vague = run(&["--ruler-sd-mm", "10"]);
    assert!(dist(&tight) < dist(&v) && dist(&v) < dist(&vague));
    let rms = |v: &Value| f(&v["joints"][0]["e_rms_deg"]);
    assert!(rms(&vague) < rms(&v) && rms(&v) < rms(&tight));
    // The human output says what chose h.
    let o = exoglove(&["calibrate", path, "--method", "map"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("ruler sd 1 mm"), "{text}");
    assert!(
        text.contains("the ruler values (nominal_mm) chose h"),
        "{text}"
    );
}

#[test]
fn whole_finger_reports_phalanges() {
    let v = json(&["calibrate", &example("index_finger.toml"), "--json"]);
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 3);
    let names: Vec<&str> = joints.iter().map(|j| j["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["index.pip", "index.mp", "index.dip"]);
    let fing = &v["fingers"][0];
    assert_eq!(fing["finger"], "index");
    let pip = &joints[0];
    let mp = &joints[1];
    let dip = &joints[2];
    // MP = h4(PIP) + h2(MP) + 10, PIP = h4(DIP) + h2(PIP) + 10.
    let mpl = f(&pip["h_mm"][3]) + f(&mp["h_mm"][1]) + 10.0;
    let pipl = f(&dip["h_mm"][3]) + f(&pip["h_mm"][1]) + 10.0;
    assert!((f(&fing["phalanx_mm"]["mp"]) - mpl).abs() < 1e-12);
    assert!((f(&fing["phalanx_mm"]["pip"]) - pipl).abs() < 1e-12);
    assert!((f(&fing["phalanx_mm"]["dip"]) - 0.6909 * pipl).abs() < 1e-9);
    assert!((f(&mp["phalanx_mm"]) - mpl).abs() < 1e-12);
    for k in ["mp", "pip", "dip"] {
        let r = &fing["phalanx_range_mm"][k];
        let x = f(&fing["phalanx_mm"][k]);
        assert!(f(&r[0]) <= x && x <= f(&r[1]), "{k}");
    }
    // DIP postures come from Eq 16 in radians: 15.10, 32.82, 53.13 deg.
    for (i, want) in [(1, 15.10), (2, 32.82), (3, 53.13)] {
        assert!((f(&dip["postures"][i]["theta_deg"]) - want).abs() < 0.005);
    }
    // Chaining: h1(MP) within the PIP's h3 range + 0.5 mm, h3(DIP) within the PIP's h1 range + 0.5.
    assert!(f(&mp["h_mm"][0]) <= f(&pip["h_range_mm"][2][1]) + 0.5 + 1e-9);
    assert!(f(&dip["h_mm"][2]) >= f(&pip["h_range_mm"][0][0]) - 0.5 - 1e-9);
    assert!(f(&dip["h_mm"][2]) <= f(&pip["h_range_mm"][0][1]) + 0.5 + 1e-9);
    // Three samples per DIP posture were combined.
    assert_eq!(dip["postures"][0]["samples_used"], 3);
}

#[test]
fn thumb_three_postures_and_phalanges_without_mp() {
    let text = r#"
[[joint]]
name = "thumb.pip"
l1_mm = 35.0
bounds_mm = { h1 = [15.0, 30.0], h2 = [5.0, 20.0], h3 = [15.0, 30.0], h4 = [5.0, 20.0] }
posture = [ { theta_deg = 0.0, alpha_deg = [45.0] }, { theta_deg = 30.0, alpha_deg = [70.0] }, { theta_deg = 60.0, alpha_deg = [92.0] } ]

[[joint]]
name = "thumb.dip"
l1_mm = 25.0
bounds_mm = { h1 = [15.0, 25.0], h2 = [4.0, 12.0], h3 = [15.0, 25.0], h4 = [4.0, 12.0] }
posture = [ { pip_theta_deg = 0.0, alpha_deg = [33.5] }, { pip_theta_deg = 30.0, alpha_deg = [46.7] }, { pip_theta_deg = 60.0, alpha_deg = [61.9] } ]
"#;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("thumb.toml");
    std::fs::write(&file, text).unwrap();
    let v = json(&["calibrate", file.to_str().unwrap(), "--json"]);
    let f0 = &v["fingers"][0];
    assert_eq!(f0["finger"], "thumb");
    assert!(f0["phalanx_mm"].get("mp").is_none());
    assert!(f(&f0["phalanx_mm"]["pip"]) > 0.0 && f(&f0["phalanx_mm"]["dip"]) > 0.0);
    // Three postures, three unknowns: the DIP fits exactly.
    assert!(f(&v["joints"][1]["e_max_deg"]) < 1e-6);
    let o = exoglove(&["calibrate", file.to_str().unwrap()]);
    assert!(
        String::from_utf8(o.stdout)
            .unwrap()
            .contains("three postures")
    );
}

fn strip_time(mut v: Value) -> Value {
    for j in v["joints"].as_array_mut().unwrap() {
        j.as_object_mut().unwrap().remove("solve_time_us");
    }
    v
}

#[test]
fn json_is_deterministic_apart_from_solve_time() {
    for args in [
        vec!["calibrate", "FILE", "--json"],
        vec![
            "calibrate",
            "FILE",
            "--json",
            "--method",
            "ga",
            "--seed",
            "11",
        ],
        vec!["calibrate", "FILE", "--json", "--objective", "lsq"],
    ] {
        let file = example("index_finger.toml");
        let args: Vec<&str> = args
            .iter()
            .map(|a| if *a == "FILE" { file.as_str() } else { a })
            .collect();
        let a = exoglove(&args);
        let b = exoglove(&args);
        assert!(a.status.success() && b.status.success());
        // Byte-identical once the timing lines are dropped.
        let drop_time = |o: &[u8]| -> String {
            String::from_utf8_lossy(o)
                .lines()
                .filter(|l| !l.contains("solve_time_us"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(drop_time(&a.stdout), drop_time(&b.stdout), "{args:?}");
        let va: Value = serde_json::from_slice(&a.stdout).unwrap();
        let vb: Value = serde_json::from_slice(&b.stdout).unwrap();
        assert_eq!(strip_time(va), strip_time(vb));
    }
    // Another seed gives another GA run.
    let file = example("index_pip.toml");
    let a = json(&[
        "calibrate",
        &file,
        "--json",
        "--method",
        "ga",
        "--seed",
        "1",
    ]);
    let b = json(&[
        "calibrate",
        &file,
        "--json",
        "--method",
        "ga",
        "--seed",
        "2",
    ]);
    assert_ne!(a["joints"][0]["h_mm"], b["joints"][0]["h_mm"]);
}

const BASE: &str = r#"
[[joint]]
name = "index.pip"
l1_mm = 30.0
relations = ["h1 < h3", "h2 < h4"]
bounds_mm = { h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }
posture = [
  { theta_deg = 0.0,  alpha_deg = [34.43] },
  { theta_deg = 30.0, alpha_deg = [58.34] },
  { theta_deg = 60.0, alpha_deg = [81.04] },
  { theta_deg = 90.0, alpha_deg = [100.01] },
]
"#;

/// Runs `calibrate` on `text` and expects bad input: exit 2, empty stdout,
/// one line on stderr containing every one of `needles`.
fn rejects(text: &str, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, text).unwrap();
    let mut args = vec!["calibrate", file.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = exoglove(&args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{text}\n{err}");
    assert!(
        o.stdout.is_empty(),
        "partial stdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err}");
    }
}

#[test]
fn expected_error_is_a_seeded_monte_carlo_that_grows_with_the_noise() {
    let file = example("index_pip.toml");
    let run = |extra: &[&str]| {
        let mut args = vec!["calibrate", &file, "--json", "--expected-error"];
        args.extend_from_slice(extra);
        let v = json(&args);
        v["joints"][0]["expected_error"].clone()
    };
    let e = run(&[]);
    assert_eq!(e["trials"], 200);
    assert_eq!(
        (e["scored_from_deg"].as_f64(), e["scored_to_deg"].as_f64()),
        (Some(0.0), Some(90.0))
    );
    // The reference Monte Carlo (0.5 deg placement, 4 postures): about 0.29 deg RMS
    // for least squares; minimax is a little worse.
    let rms = f(&e["rms_median_deg"]);
    assert!(rms > 0.2 && rms < 0.45, "{e}");
    assert!(
        f(&e["rms_p90_deg"]) > rms && f(&e["max_median_deg"]) > rms,
        "{e}"
    );
    // Seeded: the same again; another seed, another draw.
    assert_eq!(run(&[]), e);
    assert_ne!(run(&["--seed", "7"])["rms_median_deg"], e["rms_median_deg"]);
    // A steadier hand on the block, a smaller error; a shakier one, larger.
    let steady = f(&run(&["--placement-sd-deg", "0.1"])["rms_median_deg"]);
    let shaky = f(&run(&["--placement-sd-deg", "1.0"])["rms_median_deg"]);
    assert!(
        steady < 0.5 * rms && shaky > 1.5 * rms,
        "{steady} {rms} {shaky}"
    );
    // Off unless asked for.
    let v = json(&["calibrate", &file, "--json"]);
    assert!(v["joints"][0].get("expected_error").is_none());
    // And said in words.
    let o = exoglove(&["calibrate", &file, "--expected-error"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("expected full-range error over 0..90 deg"),
        "{text}"
    );
}

#[test]
fn map_without_ruler_values_or_with_a_bad_sd_is_named() {
    rejects(
        BASE,
        &["--method", "map"],
        &["index.pip", "nominal_mm", "map"],
    );
    let with_ruler = BASE.replace(
        "l1_mm = 30.0",
        "l1_mm = 30.0\nnominal_mm = [22.4, 7.0, 25.0, 10.5]",
    );
    rejects(
        &with_ruler,
        &["--method", "map", "--ruler-sd-mm=-1"],
        &["index.pip", "ruler_sd_mm"],
    );
    rejects(
        &with_ruler,
        &["--method", "map", "--placement-sd-deg", "nan"],
        &["index.pip", "placement_sd_deg"],
    );
}

#[test]
fn bad_inputs_are_named_and_exit_2() {
    rejects(
        &BASE.replace("[58.34]", "[nan]"),
        &[],
        &["index.pip", "posture[1].alpha_deg[0]"],
    );
    // With h3 <= 21 and h4 <= 8 no linkage reaches |AC| = 60 sin 85 deg = 59.8 mm.
    rejects(
        &BASE.replace("[100.01]", "[170.0]").replace(
            "h3 = [20.0, 30.0], h4 = [7.0, 15.0]",
            "h3 = [20.0, 21.0], h4 = [7.0, 8.0]",
        ),
        &[],
        &["index.pip", "posture[3].alpha_deg", "reach"],
    );
    rejects(
        &BASE.replace("h2 = [5.0, 12.0]", "h2 = [12.0, 5.0]"),
        &[],
        &["index.pip", "bounds_mm"],
    );
    // Bounds that relations make empty: h1 in [28, 30] but h1 < h3 with h3 in [20, 22].
    rejects(
        &BASE
            .replace("h1 = [20.0, 30.0]", "h1 = [28.0, 30.0]")
            .replace("h3 = [20.0, 30.0]", "h3 = [20.0, 22.0]"),
        &[],
        &["index.pip", "bounds_mm", "no h1..h4"],
    );
    rejects(
        &BASE.replace("  { theta_deg = 60.0, alpha_deg = [81.04] },\n  { theta_deg = 90.0, alpha_deg = [100.01] },\n", ""),
        &[],
        &["index.pip", "posture", "at least 3"],
    );
    rejects(
        &BASE.replace("theta_deg = 60.0", "theta_deg = 30.0"),
        &[],
        &["index.pip", "posture[1]", "posture[2]", "same block angle"],
    );
    rejects(
        &BASE.replace("l1_mm = 30.0", "l1_mm = 30.0\nl2_mm = 3.0"),
        &[],
        &["index.pip", "l2_mm"],
    );
    rejects(
        &BASE.replace("theta_deg = 0.0,", "theta_deg = 0.0, weight = 1,"),
        &[],
        &["index.pip", "weight"],
    );
    rejects(
        &BASE.replace("\"h2 < h4\"", "\"h2 < h5\""),
        &[],
        &["index.pip", "relations[1]"],
    );
    rejects(
        &BASE.replace("[58.34]", "[57.0, 58.0, 59.0, 60.0]"),
        &[],
        &["index.pip", "posture[1]", "finger moved"],
    );
    rejects(
        &BASE.replace("l1_mm = 30.0", "l1_mm = -30.0"),
        &[],
        &["index.pip", "l1_mm"],
    );
    rejects(
        &BASE.replace("theta_deg = 90.0", "theta_deg = inf"),
        &[],
        &["index.pip", "posture[3].theta_deg"],
    );
    rejects(
        BASE,
        &["--method", "two-posture"],
        &["index.pip", "nominal_mm"],
    );
    rejects(
        &format!(
            "{BASE}\n[[joint]]\nname = \"index.mp\"\nl1_mm = 35.0\nbounds_mm = {{ h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }}\nchain = [ {{ from = \"index.dip\", param = \"h3\", to = \"h1\" }} ]\nposture = []\n"
        ),
        &[],
        &["index.mp", "chain[0]", "index.dip"],
    );
    // An error in the second joint leaves stdout empty, though the first one solved.
    rejects(
        &format!(
            "{BASE}{}",
            BASE.replace("index.pip", "index.dip")
                .replace("[58.34]", "[nan]")
        ),
        &[],
        &["index.dip"],
    );
    rejects("[[joint]]\nname = \"x\"\n", &[], &["joint[0]", "x"]);
    // A name that starts with a finger is a joint of the hand, spelled
    // finger.joint in lower case.
    for bad in ["Index.PIP", "index.mcp", "index"] {
        rejects(
            &BASE.replace("\"index.pip\"", &format!("{bad:?}")),
            &[],
            &["joint[0]", bad, "lower case"],
        );
    }
}

#[test]
fn a_glitch_sample_is_rejected_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("glitch.toml");
    std::fs::write(
        &file,
        BASE.replace("[58.34]", "[58.33, 58.35, 58.34, 75.0, 58.34]"),
    )
    .unwrap();
    let v = json(&["calibrate", file.to_str().unwrap(), "--json"]);
    let p = &v["joints"][0]["postures"][1];
    assert_eq!(p["samples_rejected"], 1);
    assert!((f(&p["alpha_deg"]) - 58.34).abs() < 1e-9);
    assert!(f(&v["joints"][0]["e_max_deg"]) <= 0.1195);
}

/// 1000 joints in one file (random true geometries inside the PIP bounds,
/// exact alphas): every one calibrated, inside its constraints, with
/// E_max at rounding level. Speed of the same file is measured with the
/// release binary (README), not here.
#[test]
fn a_thousand_joints() {
    use std::fmt::Write;
    let mut text = String::new();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        // SplitMix64: a fixed, dependency-free sequence for the test file.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    let mut count = 0;
    while count < 1000 {
        let h = [
            21.0 + 8.0 * next(),
            6.0 + 5.0 * next(),
            21.0 + 8.0 * next(),
            8.0 + 6.0 * next(),
        ];
        if !(h[0] < h[2] - 0.01 && h[1] < h[3] - 0.01) {
            continue;
        }
        let g = Geometry::new(30.0, h);
        let Ok(m) = JointModel::new("g", &g) else {
            continue;
        };
        if !g.constraints().all_hold() {
            continue;
        }
        let alphas: Option<Vec<f64>> = [0.0, 30.0, 60.0, 90.0]
            .iter()
            .map(|t| m.alpha(Angle::from_deg(*t)).ok().map(|a| a.deg()))
            .collect();
        let Some(alphas) = alphas else { continue };
        let _ = writeln!(
            text,
            "[[joint]]\nname = \"j{count}.pip\"\nl1_mm = 30.0\nrelations = [\"h1 < h3\", \"h2 < h4\"]\n\
             bounds_mm = {{ h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }}\n\
             posture = [ {{ theta_deg = 0.0, alpha_deg = [{:.17}] }}, {{ theta_deg = 30.0, alpha_deg = [{:.17}] }}, \
             {{ theta_deg = 60.0, alpha_deg = [{:.17}] }}, {{ theta_deg = 90.0, alpha_deg = [{:.17}] }} ]\n",
            alphas[0], alphas[1], alphas[2], alphas[3]
        );
        count += 1;
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("thousand.toml");
    std::fs::write(&file, &text).unwrap();
    let v = json(&["calibrate", file.to_str().unwrap(), "--json"]);
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 1000);
    for j in joints {
        assert_eq!(j["constraints_satisfied"], Value::Bool(true));
        assert!(
            f(&j["e_max_deg"]) < 1e-6,
            "{}: {}",
            j["name"],
            j["e_max_deg"]
        );
    }
}

/// Joints are calibrated on several threads (`--threads`, one per core by
/// default), a chained joint once its source is done: the output is the same
/// for any number of threads, and so is the error, the first in file order.
#[test]
fn threads_change_nothing_but_the_times() {
    let finger = std::fs::read_to_string(examples().join("index_finger.toml")).unwrap();
    // The whole finger (PIP, then MP and DIP chained from it), then plain
    // joints under other names.
    let mut text = finger.clone();
    for k in 0..6 {
        text.push_str(&BASE.replace("index.pip", &format!("j{k}.pip")));
    }
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("many.toml");
    std::fs::write(&file, &text).unwrap();
    let file = file.to_str().unwrap();
    let one = strip_time(json(&["calibrate", file, "--json", "--threads", "1"]));
    assert_eq!(one["joints"].as_array().unwrap().len(), 9);
    for threads in ["2", "5", "64"] {
        let many = strip_time(json(&["calibrate", file, "--json", "--threads", threads]));
        assert_eq!(one, many, "--threads {threads}");
    }
    assert_eq!(
        strip_time(json(&["calibrate", file, "--json"])),
        one,
        "the default"
    );

    // Two bad joints: the first in the file is reported, whatever finishes first.
    let bad = |name: &str| {
        BASE.replace("index.pip", name)
            .replace("alpha_deg = [58.34]", "alpha_deg = [300.0]")
    };
    let text = format!(
        "{finger}{}{}{}",
        BASE.replace("index.pip", "ok.pip"),
        bad("first.pip"),
        bad("second.pip")
    );
    std::fs::write(dir.path().join("bad.toml"), &text).unwrap();
    let bad_file = dir.path().join("bad.toml");
    for threads in ["1", "2", "8"] {
        let o = exoglove(&[
            "calibrate",
            bad_file.to_str().unwrap(),
            "--json",
            "--threads",
            threads,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--threads {threads}: {err}");
        assert!(o.stdout.is_empty());
        assert!(
            err.contains("first.pip") && !err.contains("second.pip"),
            "--threads {threads}: {err}"
        );
    }
    let o = exoglove(&["calibrate", file, "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads"));
}
