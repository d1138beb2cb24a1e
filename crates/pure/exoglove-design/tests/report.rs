//! The documents of a sweep and of a search: their keys in order, degrees
//! under `_deg` keys, the request echoed as given, and the figures of the
//! library's results unchanged.
#![allow(
    clippy::float_cmp,
    reason = "the document carries the library's figures bit for bit"
)]

use exoglove_core::{Angle, Geometry};
use exoglove_design::family::{self, Family};
use exoglove_design::optimize::{self, SearchSpec};
use exoglove_design::report::{FlexionAsGiven, OptimizeReport, SweepReport, WrittenFiles, shown};
use exoglove_design::{Preset, ThetaGrid, sweep_all};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use serde_json::{Value, json};

/// The keys of a JSON object, in the order written.
struct Keys(Vec<String>);

impl<'de> serde::Deserialize<'de> for Keys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Keys;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Keys, A::Error> {
                let mut keys = Vec::new();
                while let Some((k, _)) = m.next_entry::<String, serde::de::IgnoredAny>()? {
                    keys.push(k);
                }
                Ok(Keys(keys))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// The keys of `t`'s document in order (a `Value` would sort them).
fn keys<T: Serialize>(t: &T) -> Vec<String> {
    let text = serde_json::to_string(t).unwrap();
    serde_json::from_str::<Keys>(&text).unwrap().0
}

fn paper_range() -> FlexionAsGiven {
    FlexionAsGiven {
        from_deg: 0.0,
        to_deg: 90.0,
        step_deg: 0.5,
    }
}

#[test]
fn the_fig4_sweep_reports_its_minima_trend_and_the_paper_claim() {
    let fam = Family::preset(Preset::Fig4);
    let curves = sweep_all(&fam.members, &ThetaGrid::paper()).unwrap();
    let report = SweepReport::new(&fam, paper_range(), &curves).unwrap();
    // No groups and no files: both keys are left out.
    assert_eq!(
        keys(&report),
        [
            "name",
            "title",
            "theta_from_deg",
            "theta_to_deg",
            "theta_step_deg",
            "curves",
            "trend",
            "paper_claim"
        ]
    );
    let v = serde_json::to_value(&report).unwrap();
    assert_eq!(v["name"], "fig4");
    assert_eq!(v["paper_claim"], Preset::Fig4.paper_claim().text);
    assert_eq!(
        keys(&report.curves[0]),
        [
            "label",
            "l1_mm",
            "h_mm",
            "min_k",
            "theta_at_min_k_deg",
            "min_torque_per_newton_nmm",
            "theta_at_min_torque_deg",
            "violations"
        ]
    );
    let (at, k) = curves[0].min_k().unwrap();
    assert_eq!(v["curves"][0]["min_k"], json!(k));
    assert_eq!(v["curves"][0]["theta_at_min_k_deg"], json!(at.deg()));
    assert_eq!(v["curves"][0]["violations"], json!([]));
    // Fig 4: k falls with l1 over the whole range; the torque does not change.
    assert_eq!(
        v["trend"]["k"],
        json!([{"direction": "decreasing", "from_deg": 0.0, "to_deg": 90.0}])
    );
    assert_eq!(v["trend"]["torque"][0]["direction"], "unchanged");
}

#[test]
fn a_sweep_echoes_the_range_as_given_and_names_its_files() {
    let fam = Family::listed("one".into(), vec![("a".into(), Geometry::PAPER_INDEX_PIP)]);
    let grid = ThetaGrid::new(Angle::ZERO, Angle::from_deg(60.0), Angle::from_deg(7.5)).unwrap();
    let curves = sweep_all(&fam.members, &grid).unwrap();
    let given = FlexionAsGiven {
        from_deg: 0.0,
        to_deg: 60.0,
        step_deg: 7.5,
    };
    let mut report = SweepReport::new(&fam, given, &curves).unwrap();
    report.files = Some(WrittenFiles {
        csv: "d/sweep.csv".into(),
        svg: "d/sweep.svg".into(),
        png: "d/sweep.png".into(),
    });
    let v = serde_json::to_value(&report).unwrap();
    // 60 and 7.5, not 59.99999999999999 and 7.499999999999999.
    assert_eq!(v["theta_to_deg"], json!(60.0));
    assert_eq!(v["theta_step_deg"], json!(7.5));
    // One curve: no trend.
    assert_eq!(v["trend"], Value::Null);
    assert_eq!(v["name"], "sweep");
    assert_eq!(v["files"]["svg"], "d/sweep.svg");
    assert_eq!(keys(&report).last().map(String::as_str), Some("files"));
}

#[test]
fn a_cross_sweep_reports_a_trend_per_group() {
    let fam = Family::from(family::cross(
        &[25.0, 30.0],
        &[[15.0, 10.0, 15.0, 10.0], [12.0, 8.0, 12.0, 8.0]],
    ));
    let curves = sweep_all(&fam.members, &ThetaGrid::paper()).unwrap();
    let report = SweepReport::new(&fam, paper_range(), &curves).unwrap();
    let v = serde_json::to_value(&report).unwrap();
    assert_eq!(v["trend"], Value::Null);
    let groups = v["trends_by_group"].as_array().unwrap();
    assert_eq!(groups.len(), 4);
    assert_eq!(
        keys(&report.trends_by_group[0]),
        ["fixed", "swept", "k", "torque"]
    );
    assert_eq!(groups[0]["fixed"], "h = 15/10/15/10 mm");
    assert_eq!(groups[0]["swept"], "l1");
    assert_eq!(groups[0]["k"][0]["direction"], "decreasing");
    assert_eq!(groups[2]["swept"], "h");
}

#[test]
fn a_linkage_that_cannot_close_reports_where_in_degrees() {
    let fam = Family::listed(
        "short".into(),
        vec![("l1 10".into(), Geometry::new(10.0, [22.0, 7.0, 25.0, 10.0]))],
    );
    let curves = sweep_all(&fam.members, &ThetaGrid::paper()).unwrap();
    let report = SweepReport::new(&fam, paper_range(), &curves).unwrap();
    let v = serde_json::to_value(&report).unwrap();
    let violations = v["curves"][0]["violations"].as_array().unwrap();
    assert!(!violations.is_empty());
    let (first, lib) = (&violations[0], &curves[0].violations[0]);
    assert_eq!(
        keys(&report.curves[0].violations[0]),
        ["check", "meaning", "from_deg", "to_deg", "worst_margin_mm"]
    );
    assert_eq!(first["check"], lib.check.id());
    assert_eq!(first["meaning"], lib.check.formula());
    assert_eq!(first["from_deg"], json!(lib.from.deg()));
    assert_eq!(first["to_deg"], json!(lib.to.deg()));
    assert!(first["worst_margin_mm"].as_f64().unwrap() < 0.0);
}

#[test]
fn a_search_reports_its_ranges_counts_and_shown_designs_by_size() {
    let spec = SearchSpec {
        grid_points: 4,
        rounds: 1,
        samples: 2,
        ..SearchSpec::paper_pip()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let front = optimize::search(&spec, &mut rng, &mut |_| {}).unwrap();
    let picked = shown(&front, 5);
    assert_eq!(picked.len(), 5);
    assert_eq!(shown(&front, 0).len(), front.designs.len());
    let size = |i: usize| front.designs[i].objectives.size_mm;
    assert!(picked.windows(2).all(|w| size(w[0]) <= size(w[1])));
    let flexion = FlexionAsGiven {
        from_deg: 0.0,
        to_deg: 90.0,
        step_deg: 1.0,
    };
    let report = OptimizeReport::new(&spec, flexion, 3, &front, &picked);
    assert_eq!(
        keys(&report),
        [
            "seed",
            "l1_mm",
            "h_mm",
            "theta_from_deg",
            "theta_to_deg",
            "theta_step_deg",
            "margin_mm",
            "evaluated",
            "feasible",
            "front_size",
            "shown"
        ]
    );
    let v = serde_json::to_value(&report).unwrap();
    assert_eq!(v["l1_mm"], json!({"lo_mm": 20.0, "hi_mm": 40.0}));
    assert_eq!(v["h_mm"][1], json!({"lo_mm": 5.0, "hi_mm": 12.0}));
    assert_eq!(v["margin_mm"], json!(1.0));
    assert_eq!(v["evaluated"], json!(front.evaluated));
    assert_eq!(v["front_size"], json!(front.designs.len()));
    assert_eq!(
        keys(&report.shown[0]),
        [
            "rank",
            "l1_mm",
            "h_mm",
            "min_k",
            "theta_at_min_k_deg",
            "min_torque_per_newton_nmm",
            "theta_at_min_torque_deg",
            "size_mm",
            "alpha_from_deg",
            "alpha_to_deg"
        ]
    );
    for (i, (d, &j)) in v["shown"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&picked)
        .enumerate()
    {
        let lib = &front.designs[j];
        assert_eq!(d["rank"], json!(i + 1));
        assert_eq!(d["size_mm"], json!(lib.objectives.size_mm));
        assert_eq!(
            d["theta_at_min_k_deg"],
            json!(lib.objectives.theta_at_min_k.deg())
        );
        assert_eq!(d["alpha_to_deg"], json!(lib.alpha_to.deg()));
    }
}
