//! The machine-readable outputs of `calibrate --json`, `evaluate --json` and
//! `design` (JSON, CSV, SVG and PNG files) are pinned byte for byte against
//! files under `tests/golden/outputs/`. A change of any number, key or pixel
//! fails here; refactors must leave them as they are.
//!
//! When an output is meant to change, regenerate the files with
//! `EXOGLOVE_BLESS=1 cargo test -p exoglove-cli --test outputs_unchanged` and
//! say why in the commit.

mod support;

use std::fs;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    let mut p = Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf();
    while !p.join("Cargo.lock").exists() {
        assert!(p.pop(), "no Cargo.lock above the crate");
    }
    p
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/outputs")
}

fn bless() -> bool {
    std::env::var_os("EXOGLOVE_BLESS").is_some()
}

/// Compares `bytes` with the golden file `name` (or writes it when blessing).
fn check(name: &str, bytes: &[u8]) {
    let path = golden_dir().join(name);
    if bless() {
        fs::create_dir_all(golden_dir()).unwrap();
        fs::write(&path, bytes).unwrap();
        return;
    }
    let want = fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if want != bytes {
        let got = path.with_extension("actual");
        let _ = fs::write(&got, bytes);
        panic!(
            "{name} changed (the new output is in {}); regenerate with EXOGLOVE_BLESS=1 only if the change is meant",
            got.display()
        );
    }
}

/// `solve_time_us` is the one field that is measured, not computed.
fn without_solve_times(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    for line in json.split_inclusive('\n') {
        let mut rest = line;
        while let Some(i) = rest.find("\"solve_time_us\":") {
            let (head, tail) = rest.split_at(i + "\"solve_time_us\":".len());
            out.push_str(head);
            let tail = tail.trim_start();
            let end = tail
                .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                .unwrap_or(tail.len());
            out.push_str(" 0");
            rest = &tail[end..];
        }
        out.push_str(rest);
    }
    out
}

fn example(name: &str) -> String {
    repo()
        .join("examples/calibration")
        .join(name)
        .to_str()
        .unwrap()
        .to_owned()
}

#[test]
fn calibrate_json_is_unchanged() {
    let pip = example("index_pip.toml");
    let mp = example("index_mp.toml");
    let finger = example("index_finger.toml");
    let ruler = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden/inputs/pip_ruler.toml")
        .to_str()
        .unwrap()
        .to_owned();
    let cases: [(&str, Vec<&str>); 8] = [
        ("calibrate_pip.json", vec![&pip]),
        ("calibrate_mp.json", vec![&mp]),
        ("calibrate_finger.json", vec![&finger]),
        ("calibrate_pip_lsq.json", vec![&pip, "--objective", "lsq"]),
        (
            "calibrate_pip_ga.json",
            vec![&pip, "--method", "ga", "--seed", "7"],
        ),
        ("calibrate_pip_map.json", vec![&ruler, "--method", "map"]),
        (
            "calibrate_pip_two_posture.json",
            vec![&ruler, "--method", "two-posture"],
        ),
        (
            "calibrate_pip_expected_error.json",
            vec![
                &pip,
                "--objective",
                "lsq",
                "--expected-error",
                "--expected-error-trials",
                "20",
                "--seed",
                "3",
            ],
        ),
    ];
    for (name, extra) in cases {
        let mut args = vec!["calibrate"];
        args.extend(extra);
        args.push("--json");
        check(name, without_solve_times(&support::ok(&args)).as_bytes());
    }
}

#[test]
fn evaluate_json_is_unchanged() {
    let compare = support::ok(&[
        "evaluate",
        "--trials",
        "12",
        "--methods",
        "optimal,ga,three-posture,two-posture,ruler-map,optimal-lsq,seven-posture",
        "--seed",
        "7",
        "--json",
        "--threads",
        "2",
    ]);
    check("evaluate_methods.json", compare.as_bytes());
    let advise = support::ok(&[
        "evaluate",
        "--advise-postures",
        "--sizes",
        "3",
        "--trials",
        "8",
        "--keep",
        "2",
        "--seed",
        "5",
        "--json",
        "--threads",
        "2",
    ]);
    check("evaluate_advise.json", advise.as_bytes());
}

/// Runs a `design` command writing into a fresh directory and pins its JSON
/// (with the directory replaced by `OUT`) and every file it wrote.
fn design_case(prefix: &str, args: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap().to_owned();
    let mut all: Vec<&str> = vec!["design"];
    all.extend(args);
    all.extend(["--out", &out, "--json"]);
    let json = support::ok(&all).replace(&out, "OUT");
    check(&format!("{prefix}.json"), json.as_bytes());
    let mut files: Vec<PathBuf> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "design {args:?} wrote no file");
    for f in files {
        let name = f.file_name().unwrap().to_str().unwrap().to_owned();
        check(&format!("{prefix}.{name}"), &fs::read(&f).unwrap());
    }
}

#[test]
fn design_outputs_are_unchanged() {
    for preset in ["fig4", "fig5", "fig6"] {
        design_case(&format!("design_{preset}"), &["sweep", "--preset", preset]);
    }
    design_case(
        "design_optimize",
        &[
            "optimize",
            "--grid",
            "5",
            "--rounds",
            "2",
            "--samples",
            "3",
            "--seed",
            "3",
            "--points",
            "0",
        ],
    );
}
