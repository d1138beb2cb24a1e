//! `exoglove evaluate`, run as a user would: reproducibility, the
//! reference Monte Carlo table's figures (as re-implemented independently
//! in `crates/pure/exoglove-eval/cross-check/reference_mc.py`), the files it
//! writes, posture advice, old flag spellings, and bad input.
//!
//! Trial counts are chosen so the suite stays quick in debug builds while
//! every check below can still fail: the tolerances are several sampling
//! standard deviations of a median at that count, no more.

mod support;

use serde_json::Value;
use support::{bad_input, json, ok};

/// `method -> (median RMS, median max)` in deg.
fn medians(v: &Value) -> std::collections::HashMap<String, (f64, f64)> {
    v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["id"].as_str().unwrap().to_owned(),
                (
                    m["rms"]["median_deg"].as_f64().unwrap(),
                    m["max"]["median_deg"].as_f64().unwrap(),
                ),
            )
        })
        .collect()
}

#[test]
fn json_is_byte_reproducible_across_runs_and_thread_counts() {
    let args = |threads: &'static str| {
        [
            "evaluate",
            "--trials",
            "10",
            "--methods",
            "optimal,ga,three-posture,two-posture,ruler-map",
            "--seed",
            "7",
            "--json",
            "--threads",
            threads,
        ]
    };
    let one = ok(&args("1"));
    let two = ok(&args("2"));
    let again = ok(&args("2"));
    assert_eq!(one, two, "thread count changed the result");
    assert_eq!(two, again, "two runs differ");
    let v: Value = serde_json::from_str(&one).unwrap();
    assert_eq!(v["seed"], 7);
    assert_eq!(v["methods"].as_array().unwrap().len(), 5);
    let mut other = args("2");
    other[6] = "8";
    assert_ne!(ok(&other), one, "the seed must matter");
}

#[test]
fn reference_setting_matches_the_reference_table() {
    // Table 1 PIP truth, 0.5 deg placement, 0.1 deg sensor noise, 10 samples,
    // ruler sd 1 mm (the defaults). The reference: 7 postures 0.22 / 0.45,
    // 4 postures 0.29 / 0.52, 2 postures with ruler 0.48 / 0.78,
    // 3 postures 0.51 / 1.16 (median RMS / max, deg).
    let v = json(&[
        "evaluate",
        "--trials",
        "150",
        "--methods",
        "seven-posture,optimal-lsq,two-posture,three-posture,ruler-map",
        "--seed",
        "11",
        "--json",
    ]);
    let m = medians(&v);
    let (seven, four, two, three, map) = (
        m["seven-posture"],
        m["optimal-lsq"],
        m["two-posture"],
        m["three-posture"],
        m["ruler-map"],
    );
    // Four-posture optimal (least squares, as in the reference's fit) within 10%
    // of 0.29 deg or better; and not implausibly good either.
    assert!(
        four.0 <= 0.29 * 1.10 && four.0 > 0.18,
        "4 postures: {four:?}"
    );
    // RMS order: 7 < 4 < {2, 3}. The reference puts 2 (0.48) just below 3 (0.51),
    // a gap inside the Monte Carlo error of their own medians; here the two
    // are tied or swap with the seed (README, Accuracy).
    assert!(
        seven.0 < four.0 && four.0 < two.0 && four.0 < three.0,
        "{m:?}"
    );
    // Pair by pair, our order is consistent with the reference's: every pair
    // either agrees or is one the reference's own precision cannot order.
    let checks = v["reference_order"].as_array().unwrap();
    assert_eq!(checks.len(), 6, "4 columns, 6 pairs: {checks:?}");
    for c in checks {
        assert_eq!(c["consistent"], true, "{c}");
        let pair = (
            c["better_by_reference"].as_str().unwrap(),
            c["worse_by_reference"].as_str().unwrap(),
        );
        if pair != ("two-posture", "three-posture") {
            assert_eq!(c["verdict"], "agrees", "{c}");
        } else {
            let gap = c["reference_gap_deg"].as_f64().unwrap();
            let err = c["reference_error_deg"].as_f64().unwrap();
            assert!((gap - 0.03).abs() < 1e-9 && err > gap, "{c}");
        }
    }
    let text = v["ranking_by_rms_text"].as_str().unwrap();
    assert!(text.starts_with("seven-posture"), "{text}");
    // Max order as in the reference: 7 < 4 < 2 < 3.
    assert!(
        seven.1 < four.1 && four.1 < two.1 && two.1 < three.1,
        "{m:?}"
    );
    // The reference figure is reported next to each.
    let lsq = v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["id"] == "optimal-lsq")
        .unwrap();
    assert_eq!(lsq["reference"]["rms_median_deg"], 0.29);
    // The ruler prior beats plain least squares on the same sessions.
    assert!(
        map.0 < four.0 && map.1 < four.1,
        "map {map:?} vs lsq {four:?}"
    );
    assert_eq!(v["ranking_by_rms"][0], "seven-posture");
}

#[test]
fn order_at_low_and_high_placement_error_matches_the_reference() {
    // The reference: s = 0.25: 4 (0.15) < 3 (0.29) < 2 (0.37);
    //            s = 1.0:  4 (0.56) < 2 (0.81) < 3 (1.03).
    for (s, two_first) in [("0.25", false), ("1.0", true)] {
        let v = json(&[
            "evaluate",
            "--placement-sd-deg",
            s,
            "--trials",
            "60",
            "--methods",
            "optimal-lsq,two-posture,three-posture",
            "--seed",
            "3",
            "--json",
        ]);
        let m = medians(&v);
        let (four, two, three) = (m["optimal-lsq"].0, m["two-posture"].0, m["three-posture"].0);
        assert!(four < two && four < three, "s = {s}: {m:?}");
        assert_eq!(two < three, two_first, "s = {s}: {m:?}");
        for c in v["reference_order"].as_array().unwrap() {
            assert_eq!(c["consistent"], true, "s = {s}: {c}");
        }
    }
}

#[test]
fn table_csv_and_plots_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let text = ok(&[
        "evaluate",
        "--trials",
        "4",
        "--methods",
        "optimal,two-posture",
        "--out",
        out,
    ]);
    assert!(text.starts_with("seed 1; truth pip"), "{text}");
    assert!(text.contains("4 postures: 0.29 / 0.52"), "{text}");
    assert!(text.contains("ranking by median RMS"), "{text}");
    assert!(
        text.contains("vs the cross-check reference (median RMS / max)"),
        "{text}"
    );
    let trials = std::fs::read_to_string(dir.path().join("evaluate-trials.csv")).unwrap();
    assert!(trials.starts_with("trial,method,status,rms_deg,max_deg"));
    assert_eq!(trials.lines().count(), 1 + 4 * 2);
    let summary = std::fs::read_to_string(dir.path().join("evaluate-summary.csv")).unwrap();
    assert!(summary.contains("optimal,0/30/60/90,0,"), "{summary}");
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for row in summary.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        let num = |name: &str| f[col(name)].parse::<f64>().unwrap();
        let (lo, med, hi) = (
            num("rms_median_ci95_lo_deg"),
            num("rms_median_deg"),
            num("rms_median_ci95_hi_deg"),
        );
        assert!(lo <= med && med <= hi, "{row}");
    }
    let svg = std::fs::read_to_string(dir.path().join("evaluate.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(svg.contains("full-range RMS error"));
    let png = std::fs::read(dir.path().join("evaluate.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn posture_advice_reports_sets_and_the_paper_baseline() {
    let v = json(&[
        "evaluate",
        "--advise-postures",
        "--sizes",
        "3,4",
        "--trials",
        "30",
        "--min-gap-deg",
        "8",
        "--seed",
        "2",
        "--json",
    ]);
    assert_eq!(
        v["paper_0_30_60_90"]["blocks_deg"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    let sizes = v["sizes"].as_array().unwrap();
    assert_eq!(sizes.len(), 2);
    let best = |i: usize| &sizes[i]["best"][0];
    for (i, n) in [(0, 3), (1, 4)] {
        let b: Vec<f64> = best(i)["blocks_deg"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(b.len(), n);
        assert!(b.windows(2).all(|w| w[1] - w[0] >= 8.0 - 1e-6), "{b:?}");
        assert!(b.iter().all(|x| (0.0..=90.0).contains(x)), "{b:?}");
    }
    // Four blocks beat three on the same validation trials.
    assert!(best(1)["mean_rms_deg"].as_f64() < best(0)["mean_rms_deg"].as_f64());
    let text = ok(&[
        "evaluate",
        "--advise-postures",
        "--sizes",
        "3",
        "--trials",
        "10",
        "--seed",
        "2",
    ]);
    assert!(text.contains("paper        0/30/60/90"), "{text}");
    assert!(
        text.contains("check with: exoglove evaluate --methods optimal-lsq,lsq@"),
        "{text}"
    );
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let e = bad_input(&["evaluate", "--truth", "30,1,2"]);
    assert!(e.contains("five values"), "{e}");
    let e = bad_input(&["evaluate", "--methods", "best"]);
    assert!(e.contains("unknown method"), "{e}");
    let e = bad_input(&["evaluate", "--placement-sd-deg", "-1"]);
    assert!(e.contains("placement sd"), "{e}");
    let e = bad_input(&["evaluate", "--sensor-sd-deg", "-1"]);
    assert!(e.contains("sensor noise sd"), "{e}");
    let e = bad_input(&["evaluate", "--truth", "30,1,1,1,1", "--trials", "1"]);
    assert!(e.contains("true geometry"), "{e}");
    let e = bad_input(&[
        "evaluate",
        "--truth",
        "30,22,7,25,10.5",
        "--bounds",
        "paper",
    ]);
    assert!(e.contains("--bounds paper"), "{e}");
    let e = bad_input(&["evaluate", "--trials", "0"]);
    assert!(e.contains("trials"), "{e}");
}

#[test]
fn old_flag_spellings_give_the_same_result() {
    let compare = |placement: &str, sensor: &str| {
        ok(&[
            "evaluate",
            placement,
            "0.25",
            sensor,
            "0.2",
            "--trials",
            "4",
            "--methods",
            "optimal-lsq,two-posture",
            "--seed",
            "4",
            "--json",
        ])
    };
    let new = compare("--placement-sd-deg", "--sensor-sd-deg");
    assert_eq!(new, compare("--placement-deg", "--sensor-noise-deg"));
    let v: Value = serde_json::from_str(&new).unwrap();
    assert_eq!(v["setting"]["placement_sd_deg"], 0.25);
    assert_eq!(v["setting"]["sensor_sd_deg"], 0.2);
    let advise = |range: &str| {
        ok(&[
            "evaluate",
            "--advise-postures",
            "--sizes",
            "3",
            "--trials",
            "4",
            "--keep",
            "1",
            range,
            "0..80",
            "--json",
        ])
    };
    let new = advise("--block-range-deg");
    assert_eq!(new, advise("--block-range"));
    let v: Value = serde_json::from_str(&new).unwrap();
    assert_eq!(v["block_to_deg"], 80.0);
    // The old spellings are hidden aliases: --help shows the new ones only,
    // and cites nothing a user cannot look up.
    let help = ok(&["evaluate", "--help"]);
    assert!(help.contains("--placement-sd-deg") && help.contains("--sensor-sd-deg"));
    assert!(help.contains("--block-range-deg"), "{help}");
    assert!(!help.contains("--placement-deg") && !help.contains("--sensor-noise-deg"));
    assert!(!help.contains("issue") && !help.contains("notes"), "{help}");
}
