//! `exoglove`: the command-line tool. Arguments are parsed into plain
//! structs first (clap), then each subcommand builds the real objects.
//! This is the edge: degrees are parsed and printed here, and only here.

mod accuracy;
mod cmd;
mod console;
mod exit;
mod out;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Software for exoskeleton force-feedback data gloves: measurement model,
/// calibration, live glove, force feedback and design analysis.
#[derive(Debug, Parser)]
#[command(
    name = "exoglove",
    version,
    about,
    long_about = None,
    arg_required_else_help = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate the four-bar measurement model of one joint (theta, alpha, k, torque).
    Model(cmd::model::ModelArgs),
    /// Design analysis: k and torque sweeps (the paper's Figs 4-6) and a Pareto search over l1, h1..h4.
    Design(cmd::design::DesignArgs),
    /// Four-posture calibration of the joints in a TOML file (optimal, the paper's GA, two-posture, map), or guided on a live glove.
    Calibrate(cmd::calibrate::CalibrateArgs),
    /// The simulated glove on a pseudo-terminal or UDP port (no hardware needed).
    Sim(cmd::sim::SimArgs),
    /// The live pipeline: device -> theta for every joint -> dashboard, OSC, UDP, CSV.
    Run(cmd::run::RunArgs),
    /// Simulated glove, calibration, and the live dashboard: one command, no hardware.
    Demo(cmd::demo::DemoArgs),
    /// Vent every muscle and release every brake of a glove now.
    Stop(cmd::stop::StopArgs),
    /// Play a CSV recording back through the publishers at the recorded pace.
    Replay(cmd::replay::ReplayArgs),
    /// The calibration profiles on this machine: users, their wearings, the latest joint by joint.
    Profiles(cmd::profiles::ProfilesArgs),
    /// Monte Carlo of calibration protocols (full-range theta error per method) and posture advice.
    Evaluate(cmd::evaluate::EvaluateArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return exit::clap_error(&e),
    };
    let result = match cli.command {
        Command::Model(args) => cmd::model::run(&args),
        Command::Design(args) => cmd::design::run(&args),
        Command::Sim(args) => cmd::sim::run(&args),
        Command::Run(args) => cmd::run::run(&args),
        Command::Demo(args) => cmd::demo::run(&args),
        Command::Stop(args) => cmd::stop::run(&args),
        Command::Replay(args) => cmd::replay::run(&args),
        Command::Profiles(args) => cmd::profiles::run(&args),
        Command::Evaluate(args) => cmd::evaluate::run(&args),
        Command::Calibrate(args) => cmd::calibrate::run(&args),
    };
    exit::report(result)
}
