//! The calibration file (TOML): plain data as written, parsed here at the
//! edge. Degrees are converted to `Angle` here and nowhere else.
//!
//! ```toml
//! [phalanx]                 # optional
//! base_mm = 10.0
//! dip_to_pip_ratio = 0.6909
//!
//! [[joint]]
//! name = "index.pip"
//! l1_mm = 30.0
//! relations = ["h1 < h3", "h2 < h4"]
//! nominal_mm = [25.0, 8.0, 25.0, 11.0]   # optional ruler values
//! bounds_mm = { h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }
//! posture = [ { theta_deg = 0.0, alpha_deg = [34.43] }, { theta_deg = 30.0, alpha_deg = [58.34] } ]
//! # a DIP joint may give the PIP block angle instead (Eq 16): { pip_theta_deg = 30.0, alpha_deg = [...] }
//! # chain = [ { from = "index.pip", param = "h3", to = "h1", margin_mm = 0.5 } ]
//! ```
//!
//! Unknown keys are errors (`deny_unknown_fields`), and every error names the
//! joint and the field.

use anyhow::{Result, anyhow, bail};
use exoglove_calib::finger::{PhalanxOptions, dip_posture};
use exoglove_calib::{Bounds, CalibError, HParam, JointProblem, Posture, Relation};
use exoglove_core::Angle;
use serde::Deserialize;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalFile {
    /// Phalanx-length options.
    #[serde(default)]
    pub phalanx: Option<PhalanxDto>,
    /// The joints, calibrated in this order.
    #[serde(default)]
    pub joint: Vec<toml::Value>,
}

/// `[phalanx]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhalanxDto {
    /// Distance between the two axes of a base, mm.
    pub base_mm: Option<f64>,
    /// DIP phalanx / PIP phalanx.
    pub dip_to_pip_ratio: Option<f64>,
}

/// One `[[joint]]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointDto {
    /// Name, `finger.joint` (e.g. `index.pip`).
    pub name: String,
    /// Link length, mm.
    pub l1_mm: f64,
    /// Strict relations, e.g. `"h1 < h3"`.
    #[serde(default)]
    pub relations: Vec<String>,
    /// Ruler values of h1..h4, mm.
    pub nominal_mm: Option<[f64; 4]>,
    /// Bounds of h1..h4, mm.
    pub bounds_mm: BoundsDto,
    /// The block postures.
    pub posture: Vec<PostureDto>,
    /// Bounds narrowed from a joint calibrated earlier in the file.
    #[serde(default)]
    pub chain: Vec<ChainDto>,
}

/// `bounds_mm = { h1 = [lo, hi], ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsDto {
    /// h1 `[lo, hi]`, mm.
    pub h1: [f64; 2],
    /// h2 `[lo, hi]`, mm.
    pub h2: [f64; 2],
    /// h3 `[lo, hi]`, mm.
    pub h3: [f64; 2],
    /// h4 `[lo, hi]`, mm.
    pub h4: [f64; 2],
}

/// One posture.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostureDto {
    /// The block angle of this joint, degrees.
    pub theta_deg: Option<f64>,
    /// For a DIP joint: the PIP block angle, degrees (DIP flexion by Eq 16).
    pub pip_theta_deg: Option<f64>,
    /// Link-angle samples, degrees.
    pub alpha_deg: Vec<f64>,
}

/// `chain = [ { from, param, to, margin_mm } ]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainDto {
    /// A joint calibrated earlier in the file.
    pub from: String,
    /// Its parameter whose range is used (e.g. `h3`).
    pub param: String,
    /// This joint's parameter whose bounds are narrowed (e.g. `h1`).
    pub to: String,
    /// Widening of the range on both sides, mm (default 0).
    #[serde(default)]
    pub margin_mm: f64,
}

/// A chained bound, resolved.
#[derive(Debug, Clone)]
pub struct Chain {
    /// Index of the source joint in the file.
    pub from_index: usize,
    /// Source parameter.
    pub param: HParam,
    /// Target parameter.
    pub to: HParam,
    /// Widening, mm.
    pub margin_mm: f64,
}

/// One joint ready for the engine.
#[derive(Debug, Clone)]
pub struct JointSpec {
    /// The problem (bounds before chaining).
    pub problem: JointProblem,
    /// Chained bounds to apply once the sources are calibrated.
    pub chain: Vec<Chain>,
}

/// The parsed file.
#[derive(Debug, Clone)]
pub struct Parsed {
    /// The joints in file order.
    pub joints: Vec<JointSpec>,
    /// Phalanx options.
    pub phalanx: PhalanxOptions,
}

/// Error messages are printed on one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn parse_param(joint: &str, field: &str, s: &str) -> Result<HParam> {
    HParam::parse(s)
        .ok_or_else(|| anyhow!("{joint}: {field} = {s:?} names no parameter (h1, h2, h3 or h4)"))
}

/// Parses and checks the text of a calibration file.
pub fn parse(text: &str) -> Result<Parsed> {
    let file: CalFile = toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
        let msg = one_line(e.message());
        match line {
            Some(l) => anyhow!("line {l}: {msg}"),
            None => anyhow!("{msg}"),
        }
    })?;
    let mut phalanx = PhalanxOptions::default();
    if let Some(p) = file.phalanx {
        if let Some(b) = p.base_mm {
            if !(b.is_finite() && b >= 0.0) {
                bail!("phalanx.base_mm = {b} must be finite and >= 0");
            }
            phalanx.base_mm = b;
        }
        if let Some(r) = p.dip_to_pip_ratio {
            if !(r.is_finite() && r > 0.0) {
                bail!("phalanx.dip_to_pip_ratio = {r} must be finite and > 0");
            }
            phalanx.dip_to_pip_ratio = r;
        }
    }
    if file.joint.is_empty() {
        bail!("calibration file: no [[joint]] table");
    }
    let mut joints: Vec<JointSpec> = Vec::with_capacity(file.joint.len());
    for (i, value) in file.joint.into_iter().enumerate() {
        let label = value
            .get("name")
            .and_then(|v| v.as_str())
            .map_or_else(|| format!("joint[{i}]"), |n| format!("joint[{i}] ({n})"));
        let dto: JointDto = value
            .try_into()
            .map_err(|e: toml::de::Error| anyhow!("{label}: {}", one_line(e.message())))?;
        let name = dto.name.clone();
        if joints.iter().any(|j| j.problem.name == name) {
            bail!("{label}: name {name:?} is used by an earlier joint");
        }
        joints.push(convert(dto, &joints)?);
    }
    Ok(Parsed { joints, phalanx })
}

fn convert(dto: JointDto, earlier: &[JointSpec]) -> Result<JointSpec> {
    let j = dto.name.as_str();
    let mut relations = Vec::with_capacity(dto.relations.len());
    for (k, text) in dto.relations.iter().enumerate() {
        let r = Relation::parse(text).map_err(|reason| CalibError::BadRelation {
            joint: j.to_owned(),
            index: k,
            text: text.clone(),
            reason,
        })?;
        relations.push(r);
    }
    let b = &dto.bounds_mm;
    let bounds = Bounds {
        h_mm: [b.h1, b.h2, b.h3, b.h4].map(|[lo, hi]| (lo, hi)),
    };
    let mut postures = Vec::with_capacity(dto.posture.len());
    for (k, p) in dto.posture.iter().enumerate() {
        let alphas: Vec<Angle> = p.alpha_deg.iter().map(|a| Angle::from_deg(*a)).collect();
        let posture = match (p.theta_deg, p.pip_theta_deg) {
            (Some(t), None) => Posture {
                theta: Angle::from_deg(t),
                alpha_samples: alphas,
            },
            (None, Some(t)) => {
                if !t.is_finite() {
                    bail!("{j}: posture[{k}].pip_theta_deg = {t} is not a finite angle");
                }
                dip_posture(Angle::from_deg(t), alphas)
            }
            _ => bail!("{j}: posture[{k}] needs exactly one of theta_deg or pip_theta_deg"),
        };
        postures.push(posture);
    }
    let mut chain = Vec::with_capacity(dto.chain.len());
    for (k, c) in dto.chain.iter().enumerate() {
        let Some(from_index) = earlier.iter().position(|e| e.problem.name == c.from) else {
            return Err(CalibError::BadChain {
                joint: j.to_owned(),
                index: k,
                from: c.from.clone(),
                reason: "no joint of that name earlier in the file (list the source joint first)",
            }
            .into());
        };
        chain.push(Chain {
            from_index,
            param: parse_param(j, &format!("chain[{k}].param"), &c.param)?,
            to: parse_param(j, &format!("chain[{k}].to"), &c.to)?,
            margin_mm: c.margin_mm,
        });
    }
    Ok(JointSpec {
        problem: JointProblem {
            name: dto.name,
            l1_mm: dto.l1_mm,
            postures,
            bounds,
            relations,
            nominal_mm: dto.nominal_mm,
        },
        chain,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PIP: &str = r#"
[[joint]]
name = "index.pip"
l1_mm = 30.0
relations = ["h1 < h3", "h2 < h4"]
bounds_mm = { h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }
posture = [ { theta_deg = 0.0, alpha_deg = [34.43] }, { theta_deg = 30.0, alpha_deg = [58.34] },
            { theta_deg = 60.0, alpha_deg = [81.04] }, { theta_deg = 90.0, alpha_deg = [100.01] } ]
"#;

    #[test]
    fn the_issue_example_parses() {
        let p = parse(PIP).unwrap();
        assert_eq!(p.joints.len(), 1);
        let j = &p.joints[0].problem;
        assert_eq!(j.postures.len(), 4);
        assert!((j.postures[1].alpha_samples[0].deg() - 58.34).abs() < 1e-12);
    }

    #[test]
    fn unknown_keys_name_the_joint() {
        let e = parse(&PIP.replace("l1_mm", "l1_mm = 30.0\nfoo")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(msg.contains("index.pip") && msg.contains("foo"), "{msg}");
    }

    #[test]
    fn a_relation_naming_no_parameter_is_an_error() {
        let e = parse(&PIP.replace("h2 < h4", "h2 < x4")).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            msg.contains("index.pip") && msg.contains("relations[1]"),
            "{msg}"
        );
    }
}
