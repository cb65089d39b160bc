//! The `scope` command-line tool: a thin layer over the `scope` library.
//!
//! Every subcommand lives in its own module under `cli/`; this file only parses and dispatches,
//! and turns any error into one line on stderr with a non-zero exit code.

use clap::{Parser, Subcommand};

mod cli;

/// Evolve robot controllers on frequency-compressed inputs (the SCOPE study).
#[derive(Parser)]
#[command(name = "scope", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compress a numeric CSV matrix with the orthonormal 2D DCT-II and keep a low-frequency block.
    Dct(cli::dct::Args),
    /// Run one controller on the simulated hexapod and print a JSON summary.
    Simulate(cli::simulate::Args),
    /// Evolve one controller with the steady-state GA (resumable).
    Evolve(cli::evolve::Args),
    /// Show the resolved configuration of a preset or file.
    #[command(subcommand)]
    Config(cli::config::Command),
    /// Run many seeds per method, J at a time, resumable.
    Compare(cli::compare::Args),
    /// Statistics, plots and a markdown report for a tree of runs.
    Report(cli::report::Args),
    /// Statistical tests on users' own data.
    #[command(subcommand)]
    Stats(cli::stats::Command),
    /// Write a self-contained HTML page that replays a gait in 3D.
    Replay(cli::replay::Args),
    /// Pictures of the compression: a pose history, its DCT magnitudes, the energy ratio.
    DctView(cli::dct_view::Args),
    /// Write (and optionally submit) a Slurm job array for many runs.
    Slurm(cli::slurm::Args),
    /// Runs finished / running / not started / failed in a run tree.
    Status(cli::status::Args),
    /// Compare a physics setting with a fine reference step (and the authors' generation 0).
    PhysicsCheck(cli::physics_check::Args),
    /// Experiments with any number of arms: run, write Slurm arrays, show the resolved arms.
    #[command(subcommand)]
    Experiment(cli::experiment::Command),
    /// Every evaluation of a run tree as one tidy table (Parquet or CSV).
    Export(cli::export::Args),
    /// Turn other tools' run logs into run folders that `scope report` reads.
    #[command(subcommand)]
    Import(cli::import::Command),
    /// Test evolved gaits on a suite of conditions (pushes, damage, terrain); tables and a report.
    Evaluate(cli::evaluate::Args),
    /// Minimise a standard test function (sphere, ellipsoid, …) with an optimiser; JSON out.
    Optimize(cli::optimize::Args),
    /// Recover from damage by Intelligent Trial and Error over a gait map (MAP-Elites run).
    Adapt(cli::adapt::Args),
}

fn main() {
    // A closed pipe ends the process quietly, as it does `cat` or `seq`: Rust's runtime ignores
    // SIGPIPE, so a write to a pipe whose reader has gone (`scope … | head -c 300`) fails and
    // `println!` panics ("failed printing to stdout: Broken pipe") with a backtrace. The
    // default disposition lets the kernel end the process at that write instead (exit status
    // 141 in a shell), on any stream and any thread. The CLI writes to no pipe or socket of its
    // own, so nothing else is affected; a run killed so resumes from its last checkpoint, as
    // after any other kill.
    // SAFETY: at the start of `main`, before any thread exists; SIG_DFL is a valid disposition.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Dct(a) => cli::dct::run(a),
        Command::Simulate(a) => cli::simulate::run(a),
        Command::Evolve(a) => cli::evolve::run(a),
        Command::Config(c) => cli::config::run(c),
        Command::Compare(a) => cli::compare::run(a),
        Command::Report(a) => cli::report::run(a),
        Command::Stats(c) => cli::stats::run(c),
        Command::Replay(a) => cli::replay::run(a),
        Command::DctView(a) => cli::dct_view::run(a),
        Command::Slurm(a) => cli::slurm::run(a),
        Command::Status(a) => cli::status::run(a),
        Command::PhysicsCheck(a) => cli::physics_check::run(a),
        Command::Experiment(c) => cli::experiment::run(c),
        Command::Export(a) => cli::export::run(a),
        Command::Import(c) => cli::import::run(c),
        Command::Optimize(a) => cli::optimize::run(a),
        Command::Evaluate(a) => cli::evaluate::run(a),
        Command::Adapt(a) => cli::adapt::run(a),
    };
    if let Err(err) = result {
        // One line: the whole context chain, each cause once.
        eprintln!("error: {}", cli::one_line(&err));
        std::process::exit(cli::exit_code(&err));
    }
}
