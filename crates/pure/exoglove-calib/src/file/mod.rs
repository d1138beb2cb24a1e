//! The calibration file (TOML): its text decoded into typed joint problems,
//! every structural check made, every error naming the joint and the field.
//! Degrees are converted to [`Angle`] here; reading the file from disk is the
//! caller's. [`calibrate_file`] calibrates every joint of a decoded file into
//! its [`FileReport`] (the document of `exoglove calibrate FILE --json`).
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
//! Unknown keys are errors (`deny_unknown_fields`).
//!
//! **Joint names.** A joint of the hand is named `finger.joint` in lower case
//! ([`JointName`]: `index.pip`); only such joints make up fingers and get
//! phalanx lengths. A name that starts with a finger (`Index.PIP`,
//! `index.mcp`, `index`) must be one ([`CalibError::BadJointName`]). Any
//! other name (`rig-a`, `j17.pip`) is a label: the joint is calibrated like
//! any other and belongs to no finger. Names are unique in a file.
//!
//! What the parser checks is structure: the TOML shape, names, relations,
//! chains (each naming a joint earlier in the file), the `[phalanx]` rule and
//! the DIP postures' PIP block angles; and that every number a joint gives
//! is physically plausible, each failure a [`CalibError::InvalidValue`]
//! naming the joint and the key:
//!
//! | key | range |
//! |---|---|
//! | `l1_mm`, `nominal_mm[k]` | > 0 and at most [`MAX_LENGTH_MM`] (500 mm) |
//! | `bounds_mm.hN[0]`, `bounds_mm.hN[1]`, `chain[k].margin_mm`, `phalanx.base_mm` | 0 to 500 mm |
//! | `posture[i].theta_deg`, `posture[i].pip_theta_deg` | [`MIN_FLEXION_DEG`] to [`MAX_FLEXION_DEG`] (-90 to 150 deg) |
//!
//! A value that is not a finite number is left to the checks that name it
//! so (the PIP block angle here; the rest in
//! [`calibrate_joint`](crate::calibrate_joint), with the same field names),
//! as are the relations between numbers (a lower bound below its upper
//! bound, an alpha within the linkage's reach) and the samples: a posture's
//! `alpha_deg[k]` must lie in (0, 180] deg, its physical range (the angle of
//! a triangle's corner, `|AC| = 2 l1 sin(alpha / 2)`), which the engine
//! checks when it combines the samples of each joint in turn (so that a
//! file's first error is the first joint's in file order).
//!
//! ```
//! use exoglove_calib::file::parse_calibration_file;
//!
//! let text = r#"
//! [[joint]]
//! name = "index.pip"
//! l1_mm = 30.0
//! relations = ["h1 < h3", "h2 < h4"]
//! bounds_mm = { h1 = [20.0, 30.0], h2 = [5.0, 12.0], h3 = [20.0, 30.0], h4 = [7.0, 15.0] }
//! posture = [ { theta_deg = 0.0, alpha_deg = [34.43] }, { theta_deg = 30.0, alpha_deg = [58.34] },
//!             { theta_deg = 60.0, alpha_deg = [81.04] }, { theta_deg = 90.0, alpha_deg = [100.01] } ]
//! "#;
//! let file = parse_calibration_file(text)?;
//! assert_eq!(file.joints[0].hand.map(|n| n.to_string()).as_deref(), Some("index.pip"));
//! assert_eq!(file.joints[0].problem.postures.len(), 4);
//!
//! let e = parse_calibration_file(&text.replace("index.pip", "Index.PIP")).unwrap_err();
//! assert!(e.to_string().starts_with("joint[0] (Index.PIP): name \"Index.PIP\" is not a joint of the hand"));
//! # Ok::<(), exoglove_calib::CalibError>(())
//! ```

mod calibrate;
mod report;
mod request;

pub use calibrate::{FileRun, Stopwatch, Untimed, calibrate_file};
pub use report::{
    CertificateReport, FileReport, FingerReport, GaReport, JointReport, MarginsReport,
    PostureReport, PriorReport, WarningReport,
};
pub use request::{BadRequest, FileRequest, MethodName};

use crate::error::CalibError;
use crate::finger::{chain_bounds, dip_posture};
use crate::problem::{Bounds, HParam, JointProblem, Posture, Relation};
use crate::report::JointCalibration;
use exoglove_core::{Angle, Finger, JointName, PhalanxRule};
use serde::Deserialize;

/// The longest length a finger linkage of the glove can have, mm: `l1`,
/// a ruler value, a bound on h1..h4, a chain's margin, a phalanx base. A
/// finger is about 100 mm long; 500 mm leaves room for any rig, and a value
/// beyond it is a typing or a unit mistake.
pub const MAX_LENGTH_MM: f64 = 500.0;

/// The most a block posture may extend a joint, degrees (a negative flexion:
/// hyperextension). No finger joint extends further than about 45 deg.
pub const MIN_FLEXION_DEG: f64 = -90.0;

/// The most a block posture may flex a joint, degrees. No finger joint
/// flexes further than about 120 deg.
pub const MAX_FLEXION_DEG: f64 = 150.0;

/// A calibration file, decoded and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationFile {
    /// The joints, in file order (the order they are calibrated in: a chain
    /// names an earlier joint).
    pub joints: Vec<FileJoint>,
    /// The phalanx rule of the `[phalanx]` table ([`PhalanxRule::PAPER`]
    /// for what it does not give).
    pub phalanx: PhalanxRule,
}

impl CalibrationFile {
    /// The phalanx lengths of the fingers whose joints are all in the file
    /// (thumb: PIP and DIP; others: MP, PIP, DIP), from `calibrated` (one
    /// calibration per file joint, in file order), in the order the file
    /// first names each finger.
    pub fn complete_fingers(
        &self,
        calibrated: &[JointCalibration],
    ) -> Result<Vec<(Finger, crate::finger::Phalanges)>, CalibError> {
        let hand: Vec<_> = self
            .joints
            .iter()
            .zip(calibrated)
            .filter_map(|(j, c)| Some((j.hand?, c)))
            .collect();
        let mut by_finger = crate::finger::hand_phalanges(hand.iter().copied(), &self.phalanx)?;
        let mut out = Vec::new();
        for (name, _) in &hand {
            if let Some(ph) = by_finger.remove(&name.finger)
                && (name.finger == Finger::Thumb || ph.mp.is_some())
            {
                out.push((name.finger, ph));
            }
        }
        Ok(out)
    }
}

/// One `[[joint]]` table, ready for the engine.
#[derive(Debug, Clone, PartialEq)]
pub struct FileJoint {
    /// The problem, with the bounds as written (before chaining).
    pub problem: JointProblem,
    /// The joint of the hand its name names; `None` for a label.
    pub hand: Option<JointName>,
    /// Bounds to narrow once the joints they come from are calibrated.
    pub chain: Vec<Chain>,
}

/// A chained bound: narrow this joint's `to` to the range of `param` in an
/// earlier joint's calibration, widened by `margin_mm` (the paper's
/// `h1(MP) ~ h3(PIP)` and `h3(DIP) ~ h1(PIP)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain {
    /// Index of the source joint in the file, always below this joint's.
    pub from_index: usize,
    /// The source joint's parameter whose range is used.
    pub param: HParam,
    /// This joint's parameter whose bounds are narrowed.
    pub to: HParam,
    /// Widening of the range on both sides, mm (checked when applied).
    pub margin_mm: f64,
}

impl FileJoint {
    /// The problem to solve: [`FileJoint::problem`] with every chained bound
    /// applied ([`chain_bounds`]), given the calibrations of the joints
    /// before this one, in file order (`earlier[i]` of joint `i`).
    ///
    /// Errors when a chain's source is not among `earlier`, when its margin
    /// is invalid, or when a narrowed bound is empty.
    pub fn chained_problem(
        &self,
        earlier: &[JointCalibration],
    ) -> Result<JointProblem, CalibError> {
        self.chained_problem_from(|i| earlier.get(i))
    }

    /// [`FileJoint::chained_problem`] with the earlier calibrations looked
    /// up by file index (`None` where one is not available), so that joints
    /// can be calibrated as soon as the joints they chain from are, not only
    /// in file order. The indices asked are those of [`FileJoint::chain`].
    pub fn chained_problem_from<'a>(
        &self,
        earlier: impl Fn(usize) -> Option<&'a JointCalibration>,
    ) -> Result<JointProblem, CalibError> {
        let mut problem = self.problem.clone();
        for (k, c) in self.chain.iter().enumerate() {
            let Some(from) = earlier(c.from_index) else {
                return Err(CalibError::BadChain {
                    joint: problem.name.clone(),
                    index: k,
                    from: format!("joint[{}]", c.from_index),
                    reason: "not calibrated before this joint",
                });
            };
            problem.bounds = chain_bounds(
                &problem.name,
                problem.bounds,
                from,
                c.param,
                c.to,
                c.margin_mm,
            )?;
        }
        Ok(problem)
    }
}

/// The whole file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDto {
    #[serde(default)]
    phalanx: Option<PhalanxDto>,
    /// Decoded one by one, so that an error names the joint.
    #[serde(default)]
    joint: Vec<toml::Value>,
}

/// The whole file decoded in one pass: the fast path, taken when the file is
/// valid (decoding through [`FileDto`] costs about twice as much on a file of
/// a thousand joints). Any error is reported through [`FileDto`], so that it
/// names the joint.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TypedFileDto {
    #[serde(default)]
    phalanx: Option<PhalanxDto>,
    #[serde(default)]
    joint: Vec<JointDto>,
}

/// `[phalanx]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhalanxDto {
    base_mm: Option<f64>,
    dip_to_pip_ratio: Option<f64>,
}

/// One `[[joint]]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointDto {
    name: String,
    l1_mm: f64,
    #[serde(default)]
    relations: Vec<String>,
    nominal_mm: Option<[f64; 4]>,
    bounds_mm: BoundsDto,
    posture: Vec<PostureDto>,
    #[serde(default)]
    chain: Vec<ChainDto>,
}

/// `bounds_mm = { h1 = [lo, hi], ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsDto {
    h1: [f64; 2],
    h2: [f64; 2],
    h3: [f64; 2],
    h4: [f64; 2],
}

/// One posture.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PostureDto {
    theta_deg: Option<f64>,
    pip_theta_deg: Option<f64>,
    alpha_deg: Vec<f64>,
}

/// `chain = [ { from, param, to, margin_mm } ]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChainDto {
    from: String,
    param: String,
    to: String,
    #[serde(default)]
    margin_mm: f64,
}

/// Messages are printed on one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The 1-based line of byte offset `at` of `text` (as `str::lines` counts the
/// lines before it; never slices inside a character).
fn line_of(text: &str, at: usize) -> usize {
    let before = &text.as_bytes()[..at.min(text.len())];
    let newlines = before.iter().filter(|&&b| b == b'\n').count();
    let partial = before.last().is_some_and(|&b| b != b'\n');
    (newlines + usize::from(partial)).max(1)
}

/// Whether `name` claims to be a joint of the hand: its part before the
/// first dot (or all of it) is a finger, in any case.
fn claims_a_finger(name: &str) -> bool {
    let head = name.split('.').next().unwrap_or(name);
    Finger::ALL
        .iter()
        .any(|f| head.eq_ignore_ascii_case(f.as_str()))
}

/// Decodes and checks the text of a calibration file (see the module
/// documentation for the format and what is checked). With the `parallel`
/// feature the joint tables of a large file are decoded on the current rayon
/// pool; the result, and the error of an invalid file, are the same.
pub fn parse_calibration_file(text: &str) -> Result<CalibrationFile, CalibError> {
    let fast = decode_table_by_table(text).or_else(|| {
        toml::from_str::<TypedFileDto>(text)
            .ok()
            .map(|f| (f.phalanx, f.joint))
    });
    let (phalanx, dtos) = match fast {
        Some(decoded) => decoded,
        None => decode_joint_by_joint(text)?,
    };
    let phalanx = phalanx_rule(phalanx)?;
    if dtos.is_empty() {
        return Err(CalibError::NoJoints);
    }
    let mut joints: Vec<FileJoint> = Vec::with_capacity(dtos.len());
    let mut names = std::collections::HashSet::with_capacity(dtos.len());
    for (index, dto) in dtos.into_iter().enumerate() {
        let hand = JointName::parse(&dto.name);
        if hand.is_none() && claims_a_finger(&dto.name) {
            return Err(CalibError::BadJointName {
                index,
                name: dto.name,
            });
        }
        if !names.insert(dto.name.clone()) {
            return Err(CalibError::DuplicateJoint {
                index,
                name: dto.name,
            });
        }
        let joint = convert(dto, hand, &joints)?;
        joints.push(joint);
    }
    Ok(CalibrationFile { joints, phalanx })
}

/// What comes before the first `[[joint]]` line: `joint` must not be
/// there at all (a `joint = [...]` array there makes the whole file invalid).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeadDto {
    #[serde(default)]
    phalanx: Option<PhalanxDto>,
    joint: Option<serde::de::IgnoredAny>,
}

/// The fast path of [`parse_calibration_file`]: the text cut before every
/// line that is exactly `[[joint]]`, each piece decoded on its own. A valid
/// file decodes to the same joints as in one piece, and several times faster:
/// the one-piece decoder holds the tokens of the whole file at once, and the
/// fresh memory that takes cost more than the decoding. `None` when a piece
/// does not decode, or the pieces are not a valid file together (the caller
/// then decodes the whole text, which also reports the error): a cut inside
/// a multi-line string leaves an unterminated string, and `[phalanx]` given
/// twice is a duplicate.
fn decode_table_by_table(text: &str) -> Option<(Option<PhalanxDto>, Vec<JointDto>)> {
    let mut cuts = Vec::new();
    let mut at = 0;
    for line in text.split_inclusive('\n') {
        if line.trim_end() == "[[joint]]" {
            cuts.push(at);
        }
        at += line.len();
    }
    let first = *cuts.first()?;
    cuts.push(text.len());
    let head: HeadDto = toml::from_str(&text[..first]).ok()?;
    if head.joint.is_some() {
        return None;
    }
    let pieces: Vec<&str> = cuts.windows(2).map(|w| &text[w[0]..w[1]]).collect();
    let decode = |piece: &&str| toml::from_str::<TypedFileDto>(piece).ok();
    // In file order either way: only who decodes a piece changes.
    #[cfg(feature = "parallel")]
    let decoded: Vec<TypedFileDto> = {
        use rayon::prelude::*;
        pieces
            .par_iter()
            .with_min_len(MIN_PIECES_PER_THREAD)
            .map(decode)
            .collect::<Option<_>>()?
    };
    #[cfg(not(feature = "parallel"))]
    let decoded: Vec<TypedFileDto> = pieces.iter().map(decode).collect::<Option<_>>()?;
    let mut phalanx = head.phalanx;
    let mut joints = Vec::with_capacity(decoded.len());
    for part in decoded {
        if let Some(p) = part.phalanx {
            if phalanx.is_some() {
                return None;
            }
            phalanx = Some(p);
        }
        joints.extend(part.joint);
    }
    Some((phalanx, joints))
}

/// With the `parallel` feature, runs shorter than this are decoded by one
/// thread: a joint takes about 20 us to decode, so a shorter run gains less
/// than a millisecond.
#[cfg(feature = "parallel")]
const MIN_PIECES_PER_THREAD: usize = 100;

/// The slow path of [`parse_calibration_file`]: the file as TOML values,
/// then each joint table on its own, so that an error names the joint (its
/// index, and its name where it has one).
fn decode_joint_by_joint(text: &str) -> Result<(Option<PhalanxDto>, Vec<JointDto>), CalibError> {
    let file: FileDto = toml::from_str(text).map_err(|e| CalibError::FileSyntax {
        line: e.span().map(|s| line_of(text, s.start)),
        message: one_line(e.message()),
    })?;
    let mut dtos = Vec::with_capacity(file.joint.len());
    for (index, value) in file.joint.into_iter().enumerate() {
        let name = value
            .get("name")
            .and_then(|v| v.as_str())
            .map(str::to_owned);
        let dto: JointDto =
            value
                .try_into()
                .map_err(|e: toml::de::Error| CalibError::BadJointTable {
                    index,
                    name,
                    message: one_line(e.message()),
                })?;
        dtos.push(dto);
    }
    Ok((file.phalanx, dtos))
}

fn phalanx_rule(dto: Option<PhalanxDto>) -> Result<PhalanxRule, CalibError> {
    let mut rule = PhalanxRule::PAPER;
    let Some(p) = dto else {
        return Ok(rule);
    };
    if let Some(b) = p.base_mm {
        if !(b.is_finite() && b >= 0.0) {
            return Err(CalibError::InvalidPhalanxRule {
                field: "base_mm",
                value: b,
                requirement: "finite and >= 0",
            });
        }
        if b > MAX_LENGTH_MM {
            return Err(CalibError::InvalidPhalanxRule {
                field: "base_mm",
                value: b,
                requirement: "at most 500 mm (a length a finger can have)",
            });
        }
        rule.base_mm = b;
    }
    if let Some(r) = p.dip_to_pip_ratio {
        if !(r.is_finite() && r > 0.0) {
            return Err(CalibError::InvalidPhalanxRule {
                field: "dip_to_pip_ratio",
                value: r,
                requirement: "finite and > 0",
            });
        }
        rule.dip_to_pip_ratio = r;
    }
    Ok(rule)
}

fn parse_param(joint: &str, field: String, text: &str) -> Result<HParam, CalibError> {
    HParam::parse(text).ok_or_else(|| CalibError::BadParam {
        joint: joint.to_owned(),
        field,
        text: text.to_owned(),
    })
}

/// Which side of a range may be reached.
#[derive(Clone, Copy)]
enum Low {
    /// The lowest value is allowed.
    Closed,
    /// Only values above it.
    Open,
}

/// Refuses a finite `value` of `field` outside `lo..=hi` (above `lo` when
/// `low` is open); a NaN or infinite one is left to the checks that name it
/// so.
fn in_range(
    joint: &str,
    field: impl FnOnce() -> String,
    value: f64,
    (lo, low, hi): (f64, Low, f64),
    requirement: &'static str,
) -> Result<(), CalibError> {
    let above = match low {
        Low::Closed => value >= lo,
        Low::Open => value > lo,
    };
    if !value.is_finite() || (above && value <= hi) {
        return Ok(());
    }
    Err(CalibError::InvalidValue {
        joint: joint.to_owned(),
        field: field(),
        value,
        requirement: requirement.to_owned(),
    })
}

/// A length a linkage part can have: (0, 500] mm.
const LENGTH: (f64, Low, f64) = (0.0, Low::Open, MAX_LENGTH_MM);
const LENGTH_SAYS: &str = "must be > 0 and at most 500 mm (a length a finger linkage can have)";
/// A bound or a margin: [0, 500] mm.
const BOUND: (f64, Low, f64) = (0.0, Low::Closed, MAX_LENGTH_MM);
const BOUND_SAYS: &str = "must be 0 to 500 mm (a length a finger linkage can have)";
/// A joint's flexion on the block: [-90, 150] deg.
const FLEXION: (f64, Low, f64) = (MIN_FLEXION_DEG, Low::Closed, MAX_FLEXION_DEG);
const FLEXION_SAYS: &str = "must be -90 to 150 deg (a flexion a finger joint can have)";

/// Checks that every number of a joint table is physically plausible (see
/// the module documentation).
fn check_ranges(dto: &JointDto) -> Result<(), CalibError> {
    let j = dto.name.as_str();
    in_range(j, || "l1_mm".into(), dto.l1_mm, LENGTH, LENGTH_SAYS)?;
    let b = &dto.bounds_mm;
    for (p, pair) in ["h1", "h2", "h3", "h4"]
        .iter()
        .zip([b.h1, b.h2, b.h3, b.h4])
    {
        for (end, v) in pair.iter().enumerate() {
            in_range(j, || format!("bounds_mm.{p}[{end}]"), *v, BOUND, BOUND_SAYS)?;
        }
    }
    for (k, v) in dto.nominal_mm.iter().flatten().enumerate() {
        in_range(j, || format!("nominal_mm[{k}]"), *v, LENGTH, LENGTH_SAYS)?;
    }
    for (i, p) in dto.posture.iter().enumerate() {
        if let Some(t) = p.theta_deg {
            in_range(
                j,
                || format!("posture[{i}].theta_deg"),
                t,
                FLEXION,
                FLEXION_SAYS,
            )?;
        }
        if let Some(t) = p.pip_theta_deg {
            let field = || format!("posture[{i}].pip_theta_deg");
            in_range(j, field, t, FLEXION, FLEXION_SAYS)?;
        }
    }
    for (k, c) in dto.chain.iter().enumerate() {
        let field = || format!("chain[{k}].margin_mm");
        in_range(j, field, c.margin_mm, BOUND, BOUND_SAYS)?;
    }
    Ok(())
}

fn convert(
    dto: JointDto,
    hand: Option<JointName>,
    earlier: &[FileJoint],
) -> Result<FileJoint, CalibError> {
    check_ranges(&dto)?;
    let j = dto.name.as_str();
    let mut relations = Vec::with_capacity(dto.relations.len());
    for (index, text) in dto.relations.iter().enumerate() {
        let r = Relation::parse(text).map_err(|reason| CalibError::BadRelation {
            joint: j.to_owned(),
            index,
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
                    return Err(CalibError::PipBlockAngle {
                        joint: j.to_owned(),
                        posture: k,
                        value_deg: t,
                    });
                }
                dip_posture(Angle::from_deg(t), alphas)
            }
            _ => {
                return Err(CalibError::PostureAngle {
                    joint: j.to_owned(),
                    posture: k,
                });
            }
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
            });
        };
        chain.push(Chain {
            from_index,
            param: parse_param(j, format!("chain[{k}].param"), &c.param)?,
            to: parse_param(j, format!("chain[{k}].to"), &c.to)?,
            margin_mm: c.margin_mm,
        });
    }
    Ok(FileJoint {
        problem: JointProblem {
            name: dto.name,
            l1_mm: dto.l1_mm,
            postures,
            bounds,
            relations,
            nominal_mm: dto.nominal_mm,
        },
        hand,
        chain,
    })
}

#[cfg(test)]
mod tests;
