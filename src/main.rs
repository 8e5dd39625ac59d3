//! The meshhaze command line: parse the flags into a typed configuration, call the library,
//! print. Rendering (`meshhaze FIELD [SURFACE...] -o out.png`) keeps the top level; other
//! jobs are subcommands (`src/cli/`).
//!
//! Built with `--features mpi` and started by `mpirun -np N`, a render runs on N ranks
//! (`cli::ranks`); errors then end every rank.
//!
//! Exit codes: 0 success; 2 a usage error (flags or values that do not fit, clap's own
//! included); 3 bad input (a file that is malformed or holds what meshhaze does not handle);
//! 4 an I/O failure (a file that cannot be read or written). 101 is a panic, a bug.

mod cli;

use std::process::ExitCode;

use clap::Parser;

use cli::args::{Cli, Command};
use cli::ranks::Ranks;
use cli::{fields, merge, render, studies, view};
use meshhaze::{Error, ErrorClass};

/// The exit code of a failure (see the module doc).
fn exit_code(error: &Error) -> u8 {
    match error.class() {
        ErrorClass::Usage => 2,
        ErrorClass::BadInput => 3,
        ErrorClass::Io => 4,
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let ranks = Ranks::start();
    if !ranks.is_root() {
        cli::silence_notes();
    }
    let result = match (&cli.command, ranks.size()) {
        (None, _) => render::render(&cli.render, &ranks),
        (Some(command), n) if n == 1 || matches!(command, Command::Converge(_)) => {
            run_command(command, &ranks)
        }
        (Some(_), n) => Err(Error::Usage(format!(
            "{n} MPI ranks: only a render and `converge` share their work; run other commands once"
        ))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) if ranks.size() > 1 => {
            // Every rank ends: one that failed alone must not leave the others waiting.
            // Rank 0 speaks first; another rank's message comes after a pause, where rank 0
            // (failing the same way, as ranks of one input do) has not ended them all.
            if !ranks.is_root() {
                std::thread::sleep(std::time::Duration::from_secs(1));
            }
            eprintln!(
                "meshhaze: error (rank {} of {}): {error}",
                ranks.rank(),
                ranks.size()
            );
            ranks.abort(exit_code(&error))
        }
        Err(error) => {
            eprintln!("meshhaze: error: {error}");
            ExitCode::from(exit_code(&error))
        }
    }
}

/// A subcommand (`converge` shared among the ranks, the others on one process).
fn run_command(command: &Command, ranks: &Ranks) -> meshhaze::Result<()> {
    match command {
        Command::Info(args) => fields::info(args),
        Command::Converge(args) => studies::converge(args, ranks),
        Command::Resample(args) => fields::resample(args),
        Command::Tetrahedralize(args) => fields::tetrahedralize(args),
        Command::Compare(args) => studies::compare(args),
        Command::View(args) => view::view(args),
        Command::Merge(args) => merge::merge(args),
    }
}
