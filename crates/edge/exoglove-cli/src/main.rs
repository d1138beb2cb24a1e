//! `exoglove`: the command-line tool. Arguments are parsed into plain
//! structs first (clap), then each subcommand builds the real objects.
//! This is the edge: degrees are parsed and printed here, and only here.

/// `eprintln!` that never panics: a closed stderr (`exoglove ... 2>&1 |
/// head`) silences the rest of the messages instead of ending the command
/// with a panic. It shadows the standard macro in every module below.
macro_rules! eprintln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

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
    /// Shell completions for bash, zsh, fish, elvish or PowerShell, on stdout.
    Completions(CompletionsArgs),
    /// The manual page (roff), on stdout: `exoglove man > exoglove.1`.
    Man,
}

/// Arguments of `exoglove completions`.
#[derive(Debug, clap::Args)]
struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    shell: clap_complete::Shell,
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
        Command::Completions(args) => completions(args.shell),
        Command::Man => man(),
    };
    exit::report(result)
}

/// The completions of `shell` on stdout.
fn completions(shell: clap_complete::Shell) -> anyhow::Result<()> {
    use clap::CommandFactory;
    let mut out = Vec::new();
    clap_complete::generate(shell, &mut Cli::command(), "exoglove", &mut out);
    out::bytes(&out)
}

/// The manual page on stdout.
fn man() -> anyhow::Result<()> {
    use clap::CommandFactory;
    let mut page = Vec::new();
    clap_mangen::Man::new(Cli::command()).render(&mut page)?;
    out::bytes(&page)
}
