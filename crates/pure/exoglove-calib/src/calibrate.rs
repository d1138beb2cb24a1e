//! [`calibrate_joint`]: the entry point that ties the methods together.

use crate::error::CalibError;
use crate::method;
use crate::problem::{JointProblem, Method, Options};
use crate::report::JointCalibration;

/// Calibrates one joint.
///
/// * [`Method::Optimal`]: the global optimum of the objective inside bounds,
///   relations and Eqs 7-10, with a [`Certificate`](crate::Certificate).
/// * [`Method::Ga`]: the paper's genetic algorithm (reproducible from its seed).
/// * [`Method::TwoPosture`]: the earlier baseline.
/// * [`Method::Map`]: least squares with the ruler values as a prior.
///
/// Errors name the joint and the field at fault. A result that breaks a
/// bound, relation or Eq 7-10 is never returned.
pub fn calibrate_joint(
    problem: &JointProblem,
    method: &Method,
    options: &Options,
) -> Result<JointCalibration, CalibError> {
    let p = problem.prepare(options)?;
    match method {
        Method::Optimal => method::optimal(&p, options),
        Method::Ga(o) => method::ga(&p, options, o),
        Method::TwoPosture => method::two_posture(&p, options),
        Method::Map(m) => method::map(&p, m, options),
    }
}
