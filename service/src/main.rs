//! The `ricochet` command-line tool: one binary for single runs, material fits, the sweep
//! server, remote workers and diagnosis. Each subcommand lives in its own module under `cli/`.
use clap::{Parser, Subcommand};

mod cli;

#[derive(Debug, Parser)]
#[command(
    name = "ricochet",
    version,
    about = "Elastomeric spheres skipping on water: CEL simulation at scale"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a sweep file on the embedded queue and print its results and phase map.
    Sweep(cli::sweep::SweepArgs),
    /// Serve the REST API and HTML pages, with in-process workers.
    Serve(cli::serve::ServeArgs),
    /// Run cases from a queue as a separate worker process.
    Worker(cli::worker::WorkerArgs),
    /// Submit a sweep file to a server.
    Submit(cli::submit::SubmitArgs),
    /// Show the sweeps and their progress.
    Status(cli::status::StatusArgs),
    /// Material models: fit neo-Hookean, Ogden or Prony parameters to test data.
    Material(cli::material::MaterialArgs),
    /// Run one impact (CEL or reduced-order) from a scenario file and/or flags.
    Run(cli::run::RunArgs),
    /// The reduced-order model: calibrate its closure against CEL results.
    Rom(cli::rom::RomArgs),
    /// Follow one ball through every skip of a throw (reduced-order model).
    Throw(cli::throw::ThrowArgs),
    /// Compare the model with measured impacts: residuals, the missing effect, the gain.
    Diagnose(cli::diagnose::DiagnoseArgs),
    /// Write synthetic measured impacts (a hidden effect or none, camera-like noise) for `diagnose`.
    DiagnoseSynth(cli::diagnose_synth::DiagnoseSynthArgs),
    /// Run a reference check (slamming, floating, dam break) with other parameters; print tables.
    Probe(cli::probe::ProbeArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Sweep(args) => cli::sweep::run(args),
        Command::Serve(args) => cli::serve::run(args),
        Command::Worker(args) => cli::worker::run(args),
        Command::Submit(args) => cli::submit::run(args),
        Command::Status(args) => cli::status::run(args),
        Command::Material(args) => cli::material::run(args),
        Command::Diagnose(args) => cli::diagnose::run(args),
        Command::DiagnoseSynth(args) => cli::diagnose_synth::run(args),
        Command::Run(args) => cli::run::run(args),
        Command::Rom(args) => cli::rom::run(args),
        Command::Throw(args) => cli::throw::run(args),
        Command::Probe(args) => cli::probe::run(args),
    }
}
