//! The meshhaze command line: parse the flags into a typed configuration, call the library,
//! print. Rendering (`meshhaze FIELD [SURFACE...] -o out.png`) keeps the top level; other
//! jobs are subcommands (`src/cli/`).
//!
//! Exit codes: 0 success; 2 a usage error (flags or values that do not fit, clap's own
//! included); 3 bad input (a file that is malformed or holds what meshhaze does not handle);
//! 4 an I/O failure (a file that cannot be read or written). 101 is a panic, a bug.

mod cli;

use std::process::ExitCode;

use clap::Parser;

use cli::args::{Cli, Command};
use cli::{fields, render, studies, view};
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
    let result = match &cli.command {
        Some(Command::Info(args)) => fields::info(args),
        Some(Command::Converge(args)) => studies::converge(args),
        Some(Command::Resample(args)) => fields::resample(args),
        Some(Command::Tetrahedralize(args)) => fields::tetrahedralize(args),
        Some(Command::Compare(args)) => studies::compare(args),
        Some(Command::View(args)) => view::view(args),
        None => render::render(&cli.render),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("meshhaze: error: {error}");
            ExitCode::from(exit_code(&error))
        }
    }
}
