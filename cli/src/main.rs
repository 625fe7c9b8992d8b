//! `shearcell`: run the paper's shear-cell scenarios and the peer benchmark scene.

mod accuracy;
mod bench;
mod cputime;
mod output;
mod peer;
mod reproduce;

mod checkpoint;
mod run;

use clap::{Parser, Subcommand};
use shearcell_cli::{continuum_cmd, fit, pool};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "shearcell",
    version,
    about = "Granular simple shear: DEM of spheres and rounded polyhedra (Langston, Ai & Yu 2013)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one of the paper's shear-cell scenarios: series.csv, figure.svg and VTK files.
    Run(run::RunArgs),
    /// Run the shear5000 benchmark scene of ../shared/peers/SCENE.md and report throughput.
    PeerScene(peer::PeerArgs),
    /// Redraw figure.svg and figure_full.svg of a run directory from its series.csv.
    Figure(output::FigureArgs),
    /// Cost per particle-step of loaded cells, variants side by side (mix vs spheres,
    /// features a scene does not use).
    Bench(bench::BenchArgs),
    /// Run time against error: sweep time step, stiffness, skin, output interval (and the
    /// contact manifold of polyhedra) against a reference run, over several seeds.
    Accuracy(accuracy::AccuracyArgs),
    /// Run the paper's 2D continuum model (Figs. 9–10), optionally from a DEM run's state at
    /// shear start: continuum.csv, profile.csv, params.txt, figure.svg.
    Continuum(Box<continuum_cmd::ContinuumArgs>),
    /// Fit friction, n_str, χz and damping of the continuum model to a DEM series by least
    /// squares: fit.txt, fit.csv, continuum.csv, figure.svg.
    Fit(Box<fit::FitArgs>),
    /// The paper at its own scale: the four DEM scenarios, the continuum of Figs. 9–10 and
    /// its fits to the mix runs, and report.md side by side with the paper (resumable).
    Reproduce(reproduce::ReproduceArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version are not errors.
            let code = if e.use_stderr() { 2 } else { 0 };
            if e.use_stderr() {
                // One clear line: clap's first line names the problem.
                let text = e.render().to_string();
                let first = text
                    .lines()
                    .find(|l| !l.trim().is_empty())
                    .unwrap_or("bad arguments");
                eprintln!("shearcell: {}", first.trim_start_matches("error: "));
            } else {
                let _ = e.print();
            }
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::PeerScene(args) => peer::run(&args),
        Command::Figure(args) => output::figure_command(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Accuracy(args) => accuracy::run(&args),
        Command::Continuum(args) => continuum_cmd::run(&args),
        Command::Fit(args) => fit::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("shearcell: error: {message}");
            ExitCode::from(1)
        }
    }
}
