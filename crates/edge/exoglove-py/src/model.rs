//! `JointModel`: `exoglove_core::JointModel` with numpy-vectorised
//! functions of angles in degrees.

use crate::value_error;
use exoglove_core::{Angle, Constraint, Geometry, ModelError};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn, ndarray::ArrayD};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt};
use rayon::prelude::*;

/// The four-bar measurement model of one finger joint (Eqs 1-6 of the paper).
#[pyclass(module = "exoglove._native", frozen)]
pub struct JointModel {
    inner: exoglove_core::JointModel,
    geometry: Geometry,
}

/// One element function: degrees in, a value out, or the model's error.
type ElementFn = fn(&exoglove_core::JointModel, f64) -> Result<f64, ModelError>;

/// A whole chunk at once (input, output); false when an element is invalid.
type ChunkFn = fn(&exoglove_core::JointModel, &[f64], &mut [f64]) -> bool;

fn theta_of(m: &exoglove_core::JointModel, alpha_deg: f64) -> Result<f64, ModelError> {
    Ok(m.theta(Angle::from_deg(alpha_deg))?.deg())
}

fn alpha_of(m: &exoglove_core::JointModel, theta_deg: f64) -> Result<f64, ModelError> {
    Ok(m.alpha(Angle::from_deg(theta_deg))?.deg())
}

fn k_of(m: &exoglove_core::JointModel, theta_deg: f64) -> Result<f64, ModelError> {
    m.sensitivity_k(Angle::from_deg(theta_deg))
}

fn torque_of(m: &exoglove_core::JointModel, theta_deg: f64) -> Result<f64, ModelError> {
    let alpha = m.alpha(Angle::from_deg(theta_deg))?;
    m.torque_nmm(alpha, 1.0)
}

impl JointModel {
    /// Applies `f` to a Python number (giving a float) or to anything numpy
    /// turns into a float array (giving an array of the same shape). The
    /// first element in error raises `ValueError` naming it (`joint[i]`).
    /// `fast`, if given, computes whole chunks of an array instead of `f`.
    fn map<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        f: ElementFn,
        fast: Option<ChunkFn>,
    ) -> PyResult<Py<PyAny>> {
        if x.is_instance_of::<PyFloat>() || x.is_instance_of::<PyInt>() {
            let v: f64 = x.extract()?;
            let out = f(&self.inner, v).map_err(value_error)?;
            return Ok(PyFloat::new(py, out).into_any().unbind());
        }
        let arr: PyArrayLikeDyn<'py, f64, AllowTypeChange> = x.extract()?;
        let view = arr.as_array();
        let shape = view.shape().to_vec();
        let model = &self.inner;
        // A C-contiguous array is read in place; any other layout is copied once.
        let out = match view.as_slice() {
            Some(input) => py.detach(|| map_par(model, input, f, fast))?,
            None => {
                let input: Vec<f64> = view.iter().copied().collect();
                py.detach(|| map_par(model, &input, f, fast))?
            }
        };
        let array = ArrayD::from_shape_vec(shape, out).map_err(value_error)?;
        Ok(array.into_pyarray(py).into_any().unbind())
    }
}

/// Arrays from this length are split across threads (rayon).
const PARALLEL_FROM: usize = 1 << 15;
/// Elements per parallel task.
const CHUNK: usize = 1 << 13;

/// `f` over `input`, in parallel for long inputs; on an error, the serial
/// pass names the first element in error (as [`map_slice`]).
fn map_par(
    m: &exoglove_core::JointModel,
    input: &[f64],
    f: ElementFn,
    fast: Option<ChunkFn>,
) -> PyResult<Vec<f64>> {
    let mut out = vec![0.0; input.len()];
    let chunk = |o: &mut [f64], i: &[f64]| -> bool {
        if let Some(fast) = fast {
            return fast(m, i, o);
        }
        for (o, &x) in o.iter_mut().zip(i) {
            match f(m, x) {
                Ok(v) => *o = v,
                Err(_) => return false,
            }
        }
        true
    };
    let all_ok = if input.len() < PARALLEL_FROM {
        input
            .chunks(CHUNK)
            .zip(out.chunks_mut(CHUNK))
            .all(|(i, o)| chunk(o, i))
    } else {
        out.par_chunks_mut(CHUNK)
            .zip(input.par_chunks(CHUNK))
            .all(|(o, i)| chunk(o, i))
    };
    if all_ok {
        Ok(out)
    } else {
        map_slice(m, input, f)
    }
}

/// theta (degrees) of a chunk of alphas (degrees) through
/// `JointModel::theta_batch`; false when an alpha is invalid.
fn theta_chunk(m: &exoglove_core::JointModel, alpha_deg: &[f64], theta_deg: &mut [f64]) -> bool {
    let alphas: Vec<Angle> = alpha_deg.iter().map(|&a| Angle::from_deg(a)).collect();
    let mut thetas = vec![Angle::from_rad(0.0); alphas.len()];
    if m.theta_batch(&alphas, &mut thetas).is_err() {
        return false;
    }
    for (o, t) in theta_deg.iter_mut().zip(&thetas) {
        *o = t.deg();
    }
    true
}

/// `f` over `input`, stopping at the first error (renamed `joint[i]`).
fn map_slice(m: &exoglove_core::JointModel, input: &[f64], f: ElementFn) -> PyResult<Vec<f64>> {
    let mut out = Vec::with_capacity(input.len());
    for (i, &x) in input.iter().enumerate() {
        match f(m, x) {
            Ok(v) => out.push(v),
            Err(e) => {
                let msg = e.to_string();
                let name = m.name();
                // The element's index after the joint's name, as the core's
                // batch functions report it.
                let msg = match msg.strip_prefix(name) {
                    Some(rest) => format!("{name}[{i}]{rest}"),
                    None => format!("[{i}] {msg}"),
                };
                return Err(value_error(msg));
            }
        }
    }
    Ok(out)
}

#[pymethods]
impl JointModel {
    /// Builds the model of a joint from the paper's parameters.
    #[new]
    #[pyo3(signature = (l1_mm, h_mm, name = "joint", require_constraints = true))]
    fn new(l1_mm: f64, h_mm: Vec<f64>, name: &str, require_constraints: bool) -> PyResult<Self> {
        let h: [f64; 4] = h_mm.as_slice().try_into().map_err(|_| {
            value_error(format!(
                "h_mm needs exactly four values h1,h2,h3,h4, got {}",
                h_mm.len()
            ))
        })?;
        let geometry = Geometry::new(l1_mm, h);
        let inner = exoglove_core::JointModel::new(name, &geometry).map_err(value_error)?;
        if require_constraints {
            geometry.constraints().require(name).map_err(value_error)?;
        }
        Ok(JointModel { inner, geometry })
    }

    /// The joint's name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// Link length l1, mm.
    #[getter]
    fn l1_mm(&self) -> f64 {
        self.geometry.l1_mm
    }

    /// h1..h4, mm.
    #[getter]
    fn h_mm(&self) -> [f64; 4] {
        self.geometry.h_mm
    }

    /// r1 = |O1A|, mm.
    #[getter]
    fn r1_mm(&self) -> f64 {
        self.inner.identifiable().r1_mm
    }

    /// r2 = |O1C|, mm.
    #[getter]
    fn r2_mm(&self) -> f64 {
        self.inner.identifiable().r2_mm
    }

    /// phi = beta2 + beta3, degrees.
    #[getter]
    fn phi_deg(&self) -> f64 {
        self.inner.identifiable().phi.deg()
    }

    /// The reachable link angles (alpha_min, alpha_max), degrees.
    #[getter]
    fn alpha_range_deg(&self) -> (f64, f64) {
        let (a, b) = self.inner.alpha_range();
        (a.deg(), b.deg())
    }

    /// The reachable flexion angles (theta_min, theta_max), degrees.
    #[getter]
    fn theta_range_deg(&self) -> (f64, f64) {
        let (a, b) = self.inner.theta_range();
        (a.deg(), b.deg())
    }

    /// Flexion theta (degrees) at link angle alpha (degrees), Eqs 1-4.
    fn theta_deg<'py>(
        &self,
        py: Python<'py>,
        alpha_deg: &Bound<'py, PyAny>,
    ) -> PyResult<Py<PyAny>> {
        // The core's batch loop (no Result per element): the hot path.
        self.map(py, alpha_deg, theta_of, Some(theta_chunk))
    }

    /// Link angle alpha (degrees) at flexion theta (degrees).
    fn alpha_deg<'py>(
        &self,
        py: Python<'py>,
        theta_deg: &Bound<'py, PyAny>,
    ) -> PyResult<Py<PyAny>> {
        self.map(py, theta_deg, alpha_of, None)
    }

    /// Sensitivity k = |d alpha / d theta| at flexion theta (degrees), Eq 6.
    fn k<'py>(&self, py: Python<'py>, theta_deg: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        self.map(py, theta_deg, k_of, None)
    }

    /// Joint torque per newton of muscle force at flexion theta (degrees), N mm (Eq 5).
    fn torque_per_newton_nmm<'py>(
        &self,
        py: Python<'py>,
        theta_deg: &Bound<'py, PyAny>,
    ) -> PyResult<Py<PyAny>> {
        self.map(py, theta_deg, torque_of, None)
    }

    /// The design constraints Eqs 7-10: per constraint its formula, margin
    /// (mm, positive when satisfied) and whether it holds.
    fn constraints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let report = self.geometry.constraints();
        let out = PyDict::new(py);
        for c in Constraint::ALL {
            let entry = PyDict::new(py);
            entry.set_item("formula", c.formula())?;
            entry.set_item("margin_mm", report.margin_mm(c))?;
            entry.set_item("holds", report.holds(c))?;
            out.set_item(c.id(), entry)?;
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "JointModel(l1_mm={}, h_mm={:?}, name={:?})",
            self.geometry.l1_mm,
            self.geometry.h_mm,
            self.inner.name()
        )
    }
}
