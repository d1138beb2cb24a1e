//! Errors of the calibration engine. Every variant names the joint and the
//! field (as it is spelled in the calibration file, e.g. `posture[2].alpha_deg`),
//! so that a message says *what* is wrong and *where*.

use exoglove_core::{Finger, ModelError};

/// How a message names the `index`-th `[[joint]]` table of a calibration
/// file: `joint[2] (index.dip)`, or `joint[2]` when it has no name.
fn joint_label(index: usize, name: Option<&str>) -> String {
    match name {
        Some(n) => format!("joint[{index}] ({n})"),
        None => format!("joint[{index}]"),
    }
}

/// `line N: ` when the line is known.
fn line_prefix(line: Option<usize>) -> String {
    line.map_or_else(String::new, |l| format!("line {l}: "))
}

/// An error of the calibration engine.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibError {
    /// A value is NaN, infinite, or outside what it may be.
    #[error("{joint}: {field} = {value} is invalid: {requirement}")]
    InvalidValue {
        /// Joint name.
        joint: String,
        /// Field, e.g. `l1_mm`, `bounds_mm.h2`, `posture[1].alpha_deg[3]`.
        field: String,
        /// The offending value (degrees for angles, mm for lengths).
        value: f64,
        /// What it must be.
        requirement: String,
    },
    /// Too few postures for the method.
    #[error("{joint}: {field}: {method} needs at least {needed} postures, got {got}")]
    TooFewPostures {
        /// Joint name.
        joint: String,
        /// Field (`posture`).
        field: &'static str,
        /// Method name.
        method: &'static str,
        /// How many it needs.
        needed: usize,
        /// How many there are.
        got: usize,
    },
    /// Two postures share a block angle.
    #[error(
        "{joint}: posture[{first}] and posture[{second}] have the same block angle theta = {theta_deg} deg"
    )]
    DuplicateBlockAngle {
        /// Joint name.
        joint: String,
        /// Index of the first posture.
        first: usize,
        /// Index of the second posture.
        second: usize,
        /// The shared angle, degrees.
        theta_deg: f64,
    },
    /// A posture has no alpha sample.
    #[error("{joint}: posture[{posture}].alpha_deg has no sample")]
    NoSamples {
        /// Joint name.
        joint: String,
        /// Index of the posture.
        posture: usize,
    },
    /// The alpha samples of a posture spread too much: the finger moved on the block.
    #[error(
        "{joint}: posture[{posture}].alpha_deg: samples spread {spread_deg:.3} deg (limit {limit_deg:.3} deg) after outlier rejection: the finger moved during the posture; record it again"
    )]
    FingerMoved {
        /// Joint name.
        joint: String,
        /// Index of the posture.
        posture: usize,
        /// Spread (max - min) of the samples kept, degrees.
        spread_deg: f64,
        /// The limit, degrees.
        limit_deg: f64,
    },
    /// An alpha that no linkage inside the bounds can produce.
    #[error(
        "{joint}: posture[{posture}].alpha_deg = {alpha_deg:.4} deg is outside the linkage's reach: |AC| = {ac_mm:.4} mm, but linkages inside bounds_mm reach only [{min_mm:.4}, {max_mm:.4}] mm"
    )]
    AlphaOutOfReach {
        /// Joint name.
        joint: String,
        /// Index of the posture.
        posture: usize,
        /// The combined alpha, degrees.
        alpha_deg: f64,
        /// `|AC| = 2 l1 sin(alpha/2)`, mm.
        ac_mm: f64,
        /// Smallest reachable |AC| over the bounds, mm.
        min_mm: f64,
        /// Largest reachable |AC| over the bounds, mm.
        max_mm: f64,
    },
    /// No h satisfies the bounds, relations and Eqs 7-10 together.
    #[error(
        "{joint}: {field}: no h1..h4 satisfies the bounds, relations and Eqs 7-10 together ({detail})"
    )]
    Infeasible {
        /// Joint name.
        joint: String,
        /// Field most likely at fault (`bounds_mm`, `relations`).
        field: &'static str,
        /// What was found.
        detail: String,
    },
    /// A relation names something other than h1..h4, or relates a parameter to itself.
    #[error("{joint}: relations[{index}] = {text:?}: {reason}")]
    BadRelation {
        /// Joint name.
        joint: String,
        /// Index in the list.
        index: usize,
        /// The relation as written.
        text: String,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A method needs an input the joint does not give.
    #[error("{joint}: {field} is required by {method}: {reason}")]
    MissingInput {
        /// Joint name.
        joint: String,
        /// Field.
        field: &'static str,
        /// Method name.
        method: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// The method ran but its result breaks a bound, relation or one of Eqs 7-10;
    /// such a result is never returned.
    #[error("{joint}: {method} gives h = {h_mm:?} mm, which violates {violated}")]
    ResultViolates {
        /// Joint name.
        joint: String,
        /// Method name.
        method: &'static str,
        /// The h it found, mm.
        h_mm: [f64; 4],
        /// What it violates.
        violated: String,
    },
    /// A chained bound refers to a joint not calibrated before this one.
    #[error("{joint}: chain[{index}].from = {from:?}: {reason}")]
    BadChain {
        /// Joint name.
        joint: String,
        /// Index in the chain list.
        index: usize,
        /// The joint it names.
        from: String,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A chained bound or a relation names something other than h1..h4.
    #[error("{joint}: {field} = {text:?} names no parameter (h1, h2, h3 or h4)")]
    BadParam {
        /// Joint name.
        joint: String,
        /// Field, e.g. `chain[0].param`.
        field: String,
        /// The text as written.
        text: String,
    },
    /// The calibration file is not TOML, or its top level is not the file's
    /// (`[phalanx]` and `[[joint]]` only).
    #[error("{}{message}", line_prefix(*line))]
    FileSyntax {
        /// The line (1-based) the TOML parser points at, when it does.
        line: Option<usize>,
        /// The parser's message, on one line.
        message: String,
    },
    /// The calibration file has no joint.
    #[error("calibration file: no [[joint]] table")]
    NoJoints,
    /// A value of the file's `[phalanx]` table is out of its domain.
    #[error("phalanx.{field} = {value} must be {requirement}")]
    InvalidPhalanxRule {
        /// `base_mm` or `dip_to_pip_ratio`.
        field: &'static str,
        /// The value as read.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// A `[[joint]]` table does not have a joint's shape: a key missing or
    /// unknown, a value of the wrong type (the message names the key).
    #[error("{}: {message}", joint_label(*index, name.as_deref()))]
    BadJointTable {
        /// Index of the table in the file.
        index: usize,
        /// Its `name`, when it has one.
        name: Option<String>,
        /// The TOML decoder's message, on one line.
        message: String,
    },
    /// A joint name that starts with a finger but is not `finger.joint` in
    /// lower case (`Index.PIP`, `index.mcp`, `index`).
    #[error(
        "{}: name {name:?} is not a joint of the hand: write it finger.joint in lower case (finger thumb, index, middle, ring or little; joint mp, pip or dip), e.g. \"index.pip\"",
        joint_label(*index, Some(name))
    )]
    BadJointName {
        /// Index of the table in the file.
        index: usize,
        /// The name as written.
        name: String,
    },
    /// Two joints of a file share a name.
    #[error("{}: name {name:?} is used by an earlier joint", joint_label(*index, Some(name)))]
    DuplicateJoint {
        /// Index of the second table with the name.
        index: usize,
        /// The name.
        name: String,
    },
    /// A posture gives neither or both of `theta_deg` and `pip_theta_deg`.
    #[error("{joint}: posture[{posture}] needs exactly one of theta_deg or pip_theta_deg")]
    PostureAngle {
        /// Joint name.
        joint: String,
        /// Index of the posture.
        posture: usize,
    },
    /// A DIP posture's PIP block angle is NaN or infinite.
    #[error("{joint}: posture[{posture}].pip_theta_deg = {value_deg} is not a finite angle")]
    PipBlockAngle {
        /// Joint name.
        joint: String,
        /// Index of the posture.
        posture: usize,
        /// The angle as read, degrees.
        value_deg: f64,
    },
    /// The phalanx lengths of a finger are not finite and positive.
    #[error("{finger} phalanges: {source}")]
    InvalidPhalanges {
        /// The finger.
        finger: Finger,
        /// Which phalanx, by which rule.
        source: ModelError,
    },
    /// An error of the measurement model.
    #[error(transparent)]
    Model(#[from] ModelError),
}
