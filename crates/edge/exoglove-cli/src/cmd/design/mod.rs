//! `exoglove design`: the structure-parameter analysis of the paper.
//!
//! * `design sweep`: k(theta) and torque per unit force (theta) over a
//!   flexion range for a family of geometries (the Fig 4/5/6 presets, lists
//!   on the command line, or a TOML file), as CSV + SVG + PNG, with the
//!   ranges where Eqs 7-10 fail marked, and the trend with the parameter.
//! * `design optimize`: the Pareto front of (min k, min torque per newton,
//!   size) over ranges of l1, h1..h4, subject to Eqs 7-10 over the whole
//!   flexion range, as a table (or JSON), CSV, SVG and PNG.
//!
//! In layers: [`args`] parses and builds the family or the search; the
//! analysis and its reports are `exoglove-design`'s, rendered here as JSON
//! or text ([`sweep`], [`optimize`]) and as files ([`files`]).

mod args;
mod files;
mod optimize;
mod sweep;

use anyhow::Result;
use clap::{Args, Subcommand};

pub use args::{OptimizeArgs, SweepArgs};

/// Arguments of `exoglove design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: DesignCommand,
}

/// The `design` subcommands.
#[derive(Debug, Subcommand)]
pub enum DesignCommand {
    /// k(theta) and torque per unit force over the flexion range for a family
    /// of linkages (a paper figure, lists, or a file): CSV, SVG and PNG.
    Sweep(SweepArgs),
    /// Pareto front of (min k, min torque per newton, size) over ranges of
    /// l1, h1..h4, subject to Eqs 7-10 over the whole flexion range.
    Optimize(OptimizeArgs),
}

/// Runs `exoglove design`.
pub fn run(args: &DesignArgs) -> Result<()> {
    match &args.command {
        DesignCommand::Sweep(a) => sweep::run(a),
        DesignCommand::Optimize(a) => optimize::run(a),
    }
}
