//! `exoglove model`: theta from alpha, alpha from theta, or a table.

use anyhow::{Result, bail};
use clap::Args;
use exoglove_core::{Angle, Geometry, JointModel};
use serde::Serialize;

use crate::out;

/// Arguments of `exoglove model`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["alpha_deg", "theta_deg", "table"])))]
pub struct ModelArgs {
    /// Link length l1, mm.
    #[arg(
        long = "l1-mm",
        alias = "l1",
        value_name = "MM",
        allow_negative_numbers = true
    )]
    pub l1_mm: f64,
    /// h1,h2,h3,h4 in mm, comma-separated.
    #[arg(
        long = "h-mm",
        alias = "h",
        value_name = "H1,H2,H3,H4",
        value_delimiter = ',',
        allow_negative_numbers = true,
        required = true
    )]
    pub h_mm: Vec<f64>,
    /// Link angle alpha in degrees: print theta.
    #[arg(
        long = "alpha-deg",
        alias = "alpha",
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    pub alpha_deg: Option<f64>,
    /// Flexion angle theta in degrees: print alpha.
    #[arg(
        long = "theta-deg",
        alias = "theta",
        value_name = "DEG",
        allow_negative_numbers = true
    )]
    pub theta_deg: Option<f64>,
    /// Print theta, alpha, k and unit-force torque from 0 to 90 degrees.
    #[arg(long)]
    pub table: bool,
    /// Table step in degrees.
    #[arg(
        long = "step-deg",
        alias = "step",
        value_name = "DEG",
        default_value_t = 5.0
    )]
    pub step_deg: f64,
    /// Joint name used in messages and output.
    #[arg(long, default_value = "joint")]
    pub name: String,
    /// Machine-readable output (unit-suffixed keys).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct Row {
    theta_deg: f64,
    alpha_deg: f64,
    k: f64,
    torque_per_newton_nmm: f64,
}

#[derive(Debug, Serialize)]
struct Summary {
    joint: String,
    l1_mm: f64,
    h_mm: [f64; 4],
    r1_mm: f64,
    r2_mm: f64,
    phi_deg: f64,
    alpha_min_deg: f64,
    alpha_max_deg: f64,
}

/// Runs `exoglove model`.
pub fn run(args: &ModelArgs) -> Result<()> {
    let h: [f64; 4] = args.h_mm.as_slice().try_into().map_err(|_| {
        anyhow::anyhow!(
            "--h-mm needs exactly four values h1,h2,h3,h4, got {}",
            args.h_mm.len()
        )
    })?;
    let geometry = Geometry::new(args.l1_mm, h);
    let joint = JointModel::new(args.name.clone(), &geometry)?;
    geometry.constraints().require(&args.name)?;

    if let Some(alpha_deg) = args.alpha_deg {
        let row = row_at_alpha(&joint, Angle::from_deg(alpha_deg))?;
        emit_one(args.json, &row, || {
            format!("theta = {:.4} deg", row.theta_deg)
        })
    } else if let Some(theta_deg) = args.theta_deg {
        let alpha = joint.alpha(Angle::from_deg(theta_deg))?;
        let row = row_at_alpha(&joint, alpha)?;
        emit_one(args.json, &row, || {
            format!("alpha = {:.4} deg", row.alpha_deg)
        })
    } else {
        if !(args.step_deg.is_finite() && args.step_deg > 0.0) {
            bail!(
                "--step-deg must be a positive number of degrees, got {}",
                args.step_deg
            );
        }
        let mut rows = Vec::new();
        let mut t = 0.0;
        while t <= 90.0 + 1e-9 {
            let alpha = joint.alpha(Angle::from_deg(t))?;
            rows.push(row_at_alpha(&joint, alpha)?);
            t += args.step_deg;
        }
        let id = joint.identifiable();
        let (amin, amax) = joint.alpha_range();
        let summary = Summary {
            joint: args.name.clone(),
            l1_mm: args.l1_mm,
            h_mm: h,
            r1_mm: id.r1_mm,
            r2_mm: id.r2_mm,
            phi_deg: id.phi.deg(),
            alpha_min_deg: amin.deg(),
            alpha_max_deg: amax.deg(),
        };
        if args.json {
            #[derive(Serialize)]
            struct Out<'a> {
                #[serde(flatten)]
                summary: &'a Summary,
                rows: &'a [Row],
            }
            out::json(&Out {
                summary: &summary,
                rows: &rows,
            })?;
        } else {
            let mut text = format!(
                "{}: l1 = {} mm, h = {:?} mm; r1 = {:.4} mm, r2 = {:.4} mm, phi = {:.4} deg; alpha reach {:.3}..{:.3} deg",
                summary.joint,
                summary.l1_mm,
                summary.h_mm,
                summary.r1_mm,
                summary.r2_mm,
                summary.phi_deg,
                summary.alpha_min_deg,
                summary.alpha_max_deg
            );
            text += &format!(
                "\n{:>10} {:>10} {:>8} {:>22}",
                "theta_deg", "alpha_deg", "k", "torque_per_newton_nmm"
            );
            for r in &rows {
                text += &format!(
                    "\n{:>10.3} {:>10.4} {:>8.4} {:>22.4}",
                    r.theta_deg, r.alpha_deg, r.k, r.torque_per_newton_nmm
                );
            }
            out::line(&text)?;
        }
        Ok(())
    }
}

fn row_at_alpha(joint: &JointModel, alpha: Angle) -> Result<Row> {
    let theta = joint.theta(alpha)?;
    Ok(Row {
        theta_deg: theta.deg(),
        alpha_deg: alpha.deg(),
        k: joint.sensitivity_k(theta)?,
        torque_per_newton_nmm: joint.torque_nmm(alpha, 1.0)?,
    })
}

fn emit_one(json: bool, row: &Row, human: impl FnOnce() -> String) -> Result<()> {
    if json {
        out::json(row)
    } else {
        out::line(&human())
    }
}
