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

use cli::args::{Cli, Command, RenderArgs, usage};
use cli::progress::Bars;
use cli::{fields, load_inputs, note, studies};
use meshhaze::io::check_output;
use meshhaze::renderer::Renderer;
use meshhaze::scene::{Method, Scene};
use meshhaze::{Error, ErrorClass, Result};

fn render(args: &RenderArgs) -> Result<()> {
    let start = std::time::Instant::now();
    if args.output.is_none() && !args.print_scene {
        return Err(usage(
            "no output: give -o IMAGE.png or IMAGE.exr (or --print-scene)",
        ));
    }
    if let Some(output) = &args.output {
        check_output(output, &["png", "exr"], "the image")?;
    }
    for (path, what) in [
        (&args.report, "the report"),
        (&args.save_illumination, "the illumination"),
    ] {
        if let Some(path) = path {
            check_output(path, &[], what)?;
        }
    }
    let inputs = load_inputs(args)?;
    let bounds = inputs.surfaces.as_ref().map(|s| s.bounds());
    let scene = Scene::resolve(inputs.spec, &inputs.field, bounds)?;
    if args.print_scene {
        print!("{}", scene.spec.to_toml());
    }
    let Some(output) = &args.output else {
        return Ok(());
    };
    let method = scene.method;
    if method == Method::PathTrace
        && (args.illumination.is_some() || args.save_illumination.is_some())
    {
        return Err(usage(
            "--method pathtrace has no pass 1: it neither reads nor writes illumination",
        ));
    }
    let bars = Bars::new(args.quiet);
    let mut renderer = Renderer::new(inputs.field, inputs.surfaces, scene)?;
    let view = renderer.default_view();
    view.validate()?;
    let (ev, mut report) = if method == Method::PathTrace {
        let mut traced = renderer.path_trace(&view, &bars)?;
        (traced.write(output)?, traced.report)
    } else {
        match &args.illumination {
            Some(path) => renderer.use_illumination(path)?,
            None => renderer.illuminate(&bars),
        }
        if let Some(path) = &args.save_illumination {
            match renderer.pass1_skipped() {
                Some(why) => note(format!(
                    "warning: {} not written: this scene ran no pass 1 ({why})",
                    path.display()
                )),
                None => renderer.save_illumination(path)?,
            }
        }
        let mut rendered = renderer.render(&view, &bars)?;
        (rendered.write(output)?, rendered.report)
    };
    if !args.quiet {
        let e = &report.energy;
        if let Some(pass1) = &report.pass1 {
            note(format!(
                "pass 1: {} photons, {} interceptions in {:.2} s; energy (W): emitted {:.6e}, absorbed {:.6e}, escaped {:.6e}",
                pass1.photons,
                pass1.interceptions,
                pass1.seconds,
                e.emitted,
                e.absorbed_medium,
                e.escaped
            ));
        }
        note(format!(
            "pass 2: {} camera rays in {:.2} s",
            report.pass2.camera_rays, report.pass2.seconds
        ));
    }
    match ev {
        Some(ev) => note(format!(
            "wrote {} (exposure {ev:+.2} EV{})",
            output.display(),
            if view.exposure.is_none() {
                ", automatic"
            } else {
                ""
            }
        )),
        None => note(format!("wrote {} (linear radiance)", output.display())),
    }
    if let Some(path) = &args.report {
        // The whole run, from reading the flags to the image written.
        report.timings.total = start.elapsed().as_secs_f64();
        report.memory.peak_resident = meshhaze::report::peak_memory_bytes();
        report.write(path)?;
    }
    Ok(())
}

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
        None => render(&cli.render),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("meshhaze: error: {error}");
            ExitCode::from(exit_code(&error))
        }
    }
}
