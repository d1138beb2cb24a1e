//! `exoglove design sweep` and `exoglove design optimize`, run as a user
//! would: exit status, stdout, and the files they write.

mod support;

use exoglove_core::{ConstraintReport, Geometry};
use exoglove_design::ThetaGrid;
use exoglove_design::checks;
use serde_json::Value;
use std::path::Path;
use support::{bad_input, json, ok};

/// The SVG parses as XML with an `svg` root of the expected size and
/// contains `text`.
fn assert_svg(path: &Path, size: (u32, u32), text: &str) {
    let s = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&s).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some(size.0.to_string().as_str()));
    assert_eq!(root.attribute("height"), Some(size.1.to_string().as_str()));
    let texts: String = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .collect();
    assert!(texts.contains(text), "{path:?} lacks {text:?}");
    assert!(
        doc.descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .count()
            >= 3
    );
}

/// The PNG has the PNG signature, an IHDR of the expected size and enough
/// bytes to hold a drawing rather than a blank page.
fn assert_png(path: &Path, size: (u32, u32)) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{path:?}");
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    assert_eq!((w, h), size);
    assert!(b.len() > 20_000, "{path:?} is only {} bytes", b.len());
}

#[test]
fn sweep_fig4_writes_csv_svg_png_and_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figs");
    let stdout = ok(&[
        "design",
        "sweep",
        "--preset",
        "fig4",
        "--out",
        out.to_str().unwrap(),
    ]);
    for ext in ["csv", "svg", "png"] {
        let p = out.join(format!("fig4.{ext}"));
        assert!(stdout.contains(&p.display().to_string()), "{stdout}");
    }
    assert!(
        stdout.contains("k:      decreasing on 0.00..90.00 deg"),
        "{stdout}"
    );
    assert!(
        stdout.contains("torque: unchanged on 0.00..90.00 deg"),
        "{stdout}"
    );
    assert_svg(&out.join("fig4.svg"), (1400, 560), "Fig 4");
    assert_png(&out.join("fig4.png"), (1400, 560));

    let mut r = csv::Reader::from_path(out.join("fig4.csv")).unwrap();
    let headers = r.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (k, theta, ok_col) = (col("k"), col("theta_deg"), col("ok"));
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 3 * 181);
    // l1 = 25 mm at 90 deg: k = 0.2 exactly (see the design crate's golden test).
    let at90 = rows
        .iter()
        .find(|r| &r[0] == "1" && (r[theta].parse::<f64>().unwrap() - 90.0).abs() < 1e-9)
        .unwrap();
    assert!((at90[k].parse::<f64>().unwrap() - 0.2).abs() < 1e-9);
    assert!(rows.iter().all(|r| &r[ok_col] == "true"));
}

#[test]
fn sweep_json_reports_the_fig6_finding() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&[
        "design",
        "sweep",
        "--preset",
        "fig6",
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    let k = v["trend"]["k"].as_array().unwrap();
    let dirs: Vec<&str> = k.iter().map(|s| s["direction"].as_str().unwrap()).collect();
    assert_eq!(dirs, ["increasing", "mixed", "decreasing"]);
    let end = k[0]["to_deg"].as_f64().unwrap();
    assert!((end - 22.657).abs() < 1e-3, "{end}");
    let t = v["trend"]["torque"].as_array().unwrap();
    assert_eq!(t[0]["direction"], "unchanged");
    assert_eq!(t[1]["direction"], "decreasing");
    assert!(v["paper_claim"].as_str().unwrap().contains("h2, h4"));
    assert_eq!(v["curves"].as_array().unwrap().len(), 3);
    assert!(Path::new(v["files"]["png"].as_str().unwrap()).exists());
}

#[test]
fn a_sweep_over_l1_and_h_reports_one_trend_per_group() {
    // Regression: an l1 x h sweep had no single swept parameter and so
    // reported no trend at all. Fig 4's claim (k falls as l1 grows, torque
    // does not change) must hold for each h; Fig 5's (k and torque grow
    // with h1, h3) for each l1.
    let dir = tempfile::tempdir().unwrap();
    let v = json(&[
        "design",
        "sweep",
        "--l1",
        "25,30,35",
        "--h",
        "12,10,12,10",
        "--h",
        "15,10,15,10",
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    assert!(v["trend"].is_null());
    let groups = v["trends_by_group"].as_array().unwrap();
    assert_eq!(groups.len(), 2 + 3, "one per h, one per l1: {groups:?}");
    let only = |g: &Value, q: &str| {
        let spans = g[q].as_array().unwrap();
        assert_eq!(spans.len(), 1, "{g}");
        spans[0]["direction"].as_str().unwrap().to_owned()
    };
    for g in groups {
        match g["swept"].as_str().unwrap() {
            "l1" => {
                assert!(g["fixed"].as_str().unwrap().starts_with("h = "), "{g}");
                assert_eq!(only(g, "k"), "decreasing", "{g}");
                assert_eq!(only(g, "torque"), "unchanged", "{g}");
            }
            "h" => {
                assert!(g["fixed"].as_str().unwrap().starts_with("l1 = "), "{g}");
                assert_eq!(only(g, "k"), "increasing", "{g}");
                assert_eq!(only(g, "torque"), "increasing", "{g}");
            }
            other => panic!("swept {other}"),
        }
    }
    // One parameter swept: no groups.
    let v = json(&[
        "design",
        "sweep",
        "--l1",
        "25,30",
        "--h",
        "15,10,15,10",
        "--out",
        dir.path().to_str().unwrap(),
        "--json",
    ]);
    assert!(v.get("trends_by_group").is_none() && !v["trend"].is_null());
}

#[test]
fn sweep_of_lists_marks_where_the_links_cannot_close() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&[
        "design",
        "sweep",
        "--l1",
        "17,25",
        "--h",
        "15,10,15,10",
        "--out",
        dir.path().to_str().unwrap(),
        "--name",
        "short",
        "--json",
    ]);
    let c = &v["curves"][0];
    assert_eq!(c["label"], "l1 = 17 mm");
    let checks: Vec<&str> = c["violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["check"].as_str().unwrap())
        .collect();
    assert_eq!(checks, ["eq8", "eq7-8_along"]);
    // |AC(theta)| reaches 2 l1 = 34 mm at 73.74 deg.
    let from = c["violations"][1]["from_deg"].as_f64().unwrap();
    assert!((from - 73.74).abs() < 0.01, "{from}");
    assert!(v["curves"][1]["violations"].as_array().unwrap().is_empty());

    let mut r = csv::Reader::from_path(dir.path().join("short.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let last_of_first = rows.iter().rfind(|r| &r[0] == "1").unwrap();
    assert_eq!(&last_of_first[13], "false");
    assert_eq!(&last_of_first[14], "eq8;eq7-8_along");
    assert_eq!(
        &last_of_first[9], "",
        "k is undefined where the links cannot close"
    );
    assert_svg(
        &dir.path().join("short.svg"),
        (1400, 560),
        "fails eq8, eq7-8_along",
    );
}

#[test]
fn sweep_from_a_toml_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    std::fs::write(
        &file,
        "title = \"Table 1 joints\"\n\
         [[curve]]\nlabel = \"PIP\"\nl1_mm = 30\nh_mm = [22.4364, 7.0564, 24.9915, 10.5156]\n\
         [[curve]]\nlabel = \"MP\"\nl1_mm = 35\nh_mm = [24.9985, 22.4404, 28.6205, 11.9180]\n",
    )
    .unwrap();
    let stdout = ok(&[
        "design",
        "sweep",
        "--file",
        file.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(stdout.contains("sweep: Table 1 joints"), "{stdout}");
    assert!(stdout.contains("PIP: min k"), "{stdout}");
    assert_png(&dir.path().join("sweep.png"), (1400, 560));
}

#[test]
fn sweep_rejects_bad_input_with_one_line_and_status_2() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().to_str().unwrap();
    let e = bad_input(&[
        "design",
        "sweep",
        "--l1",
        "-5",
        "--h",
        "15,10,15,10",
        "--out",
        out,
    ]);
    assert!(e.contains("l1"), "{e}");
    let e = bad_input(&[
        "design", "sweep", "--l1", "30", "--h", "15,10,15", "--out", out,
    ]);
    assert!(e.contains("four values"), "{e}");
    let e = bad_input(&["design", "sweep", "--preset", "fig7", "--out", out]);
    assert!(e.contains("fig7"), "{e}");
    let e = bad_input(&[
        "design", "sweep", "--preset", "fig4", "--step", "0", "--out", out,
    ]);
    assert!(e.contains("theta step"), "{e}");
    let e = bad_input(&[
        "design", "sweep", "--preset", "fig4", "--name", "../x", "--out", out,
    ]);
    assert!(e.contains("--name"), "{e}");
    bad_input(&["design", "sweep", "--out", out]);
}

fn optimize_json(out: &Path, seed: &str) -> String {
    ok(&[
        "design",
        "optimize",
        "--grid",
        "5",
        "--rounds",
        "2",
        "--samples",
        "3",
        "--seed",
        seed,
        "--points",
        "0",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ])
}

#[test]
fn optimize_front_is_non_dominated_and_satisfies_eqs_7_to_10() {
    let dir = tempfile::tempdir().unwrap();
    let v: Value = serde_json::from_str(&optimize_json(dir.path(), "3")).unwrap();
    assert_eq!(v["seed"], 3);
    let shown = v["shown"].as_array().unwrap();
    assert_eq!(shown.len() as u64, v["front_size"].as_u64().unwrap());
    let obj: Vec<(f64, f64, f64)> = shown
        .iter()
        .map(|d| {
            (
                d["min_k"].as_f64().unwrap(),
                d["min_torque_per_newton_nmm"].as_f64().unwrap(),
                d["size_mm"].as_f64().unwrap(),
            )
        })
        .collect();
    for (i, a) in obj.iter().enumerate() {
        for (j, b) in obj.iter().enumerate() {
            let dominates =
                a.0 >= b.0 && a.1 >= b.1 && a.2 <= b.2 && (a.0 > b.0 || a.1 > b.1 || a.2 < b.2);
            assert!(i == j || !dominates, "{i} dominates {j}");
        }
    }
    // Every design, read back from the CSV, satisfies Eqs 7-10 (printed and
    // along theta) over 0..90 deg.
    let mut r = csv::Reader::from_path(dir.path().join("front.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), shown.len());
    let grid = ThetaGrid::paper();
    for row in &rows {
        let f = |i: usize| row[i].parse::<f64>().unwrap();
        let g = Geometry::new(f(1), [f(2), f(3), f(4), f(5)]);
        // The CSV rounds to 1e-6 mm; the margin of 1 mm absorbs that.
        assert!(ConstraintReport::of(&g).all_hold(), "{g:?}");
        assert!(checks::violations(&g, &grid).is_empty(), "{g:?}");
        assert!(checks::all_hold(&g, &grid, 0.99), "{g:?}");
    }
    assert_svg(&dir.path().join("front.svg"), (1800, 600), "Pareto front");
    assert_png(&dir.path().join("front.png"), (1800, 600));
}

#[test]
fn optimize_is_reproducible_from_its_seed_and_prints_it() {
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    let strip = |s: String| -> Value {
        let mut v: Value = serde_json::from_str(&s).unwrap();
        v["files"] = Value::Null;
        v
    };
    let a = strip(optimize_json(d1.path(), "11"));
    let b = strip(optimize_json(d2.path(), "11"));
    assert_eq!(a, b);
    assert_eq!(
        std::fs::read(d1.path().join("front.csv")).unwrap(),
        std::fs::read(d2.path().join("front.csv")).unwrap()
    );
    let human = ok(&[
        "design",
        "optimize",
        "--grid",
        "4",
        "--rounds",
        "1",
        "--seed",
        "11",
        "--out",
        d1.path().to_str().unwrap(),
    ]);
    assert!(human.starts_with("seed 11;"), "{human}");
    assert!(human.contains("min_tau/F"), "{human}");
    assert!(human.contains("front.png"), "{human}");
}

#[test]
fn optimize_rejects_bad_ranges_and_a_zero_margin() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().to_str().unwrap();
    let e = bad_input(&["design", "optimize", "--h1", "30..20", "--out", out]);
    assert!(e.contains("h1"), "{e}");
    let e = bad_input(&["design", "optimize", "--h2", "abc", "--out", out]);
    assert!(e.contains("h2"), "{e}");
    let e = bad_input(&["design", "optimize", "--margin", "0", "--out", out]);
    assert!(e.contains("margin"), "{e}");
    let e = bad_input(&[
        "design", "optimize", "--h1", "5..8", "--h2", "10..12", "--h3", "5..8", "--h4", "10..12",
        "--out", out,
    ]);
    assert!(e.contains("Eq 10"), "{e}");
}

#[test]
fn old_flag_spellings_give_the_same_result() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().to_str().unwrap();
    let sweep = |l1: &str, h: &str, from: &str, to: &str, step: &str| {
        ok(&[
            "design",
            "sweep",
            l1,
            "25,30",
            h,
            "15,10,15,10",
            from,
            "10",
            to,
            "80",
            step,
            "2",
            "--out",
            out,
            "--json",
        ])
    };
    let new = sweep(
        "--l1-mm",
        "--h-mm",
        "--theta-from-deg",
        "--theta-to-deg",
        "--step-deg",
    );
    let old = sweep("--l1", "--h", "--theta-from", "--theta-to", "--step");
    assert_eq!(new, old);
    let v: Value = serde_json::from_str(&new).unwrap();
    assert_eq!(v["theta_from_deg"], 10.0);
    assert_eq!(v["theta_step_deg"], 2.0);
    let optimize = |names: [&str; 6]| {
        let [l1, h1, h2, h3, h4, margin] = names;
        ok(&[
            "design", "optimize", l1, "28..32", h1, "20..30", h2, "5..12", h3, "20..30", h4,
            "7..15", margin, "1.5", "--grid", "3", "--rounds", "1", "--out", out, "--json",
        ])
    };
    let new = optimize([
        "--l1-mm",
        "--h1-mm",
        "--h2-mm",
        "--h3-mm",
        "--h4-mm",
        "--margin-mm",
    ]);
    let old = optimize(["--l1", "--h1", "--h2", "--h3", "--h4", "--margin"]);
    assert_eq!(new, old);
    let v: Value = serde_json::from_str(&new).unwrap();
    assert_eq!(v["margin_mm"], 1.5);
    assert_eq!(v["l1_mm"]["lo_mm"], 28.0);
    // Hidden aliases: the help shows the canonical spellings only.
    let help = ok(&["design", "optimize", "--help"]);
    assert!(
        help.contains("--margin-mm") && help.contains("--h1-mm"),
        "{help}"
    );
    assert!(
        !help.contains("--margin ") && !help.contains("--h1 "),
        "{help}"
    );
}
