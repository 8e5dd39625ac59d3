//! The render command: one image, or the frames of an orbit, a camera path or a time
//! series, from the library's renderer; what it did, printed.

use std::path::PathBuf;
use std::time::Instant;

use meshhaze::Result;
use meshhaze::image::display::DisplayStats;
use meshhaze::io::check_output;
use meshhaze::io::frames::{DEFAULT_FPS, FrameWriter};
use meshhaze::pass::energize::chunk_count;
use meshhaze::pass::share::{Part, Together};
use meshhaze::renderer::series::{self, Step};
use meshhaze::renderer::{Field, Labelled, Renderer};
use meshhaze::report::{FrameReport, RankReport, RunReport};
use meshhaze::scene::{Method, Scene, SceneSpec};

use super::args::{RenderArgs, usage};
use super::progress::Bars;
use super::ranks::Ranks;
use meshhaze::renderer::load_surfaces;

use super::{field_path, load_field, note, scene_spec};

/// Where the image goes without `-o`: the field's (or the series' first file's) stem with
/// `.png`, in the current folder.
fn default_output(spec: &SceneSpec) -> Result<PathBuf> {
    let field = match &spec.series {
        Some(pattern) => meshhaze::io::series::files(pattern)?.remove(0),
        None => field_path(spec)?,
    };
    let stem = field
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    Ok(PathBuf::from(format!("{stem}.png")))
}

pub fn render(args: &RenderArgs, ranks: &Ranks) -> Result<()> {
    let start = Instant::now();
    let (mut spec, first_look) = scene_spec(args)?;
    // A part of pass 1 writes an image only where -o asks for one.
    let output = match (&args.output, args.print_scene || args.part.is_some()) {
        (Some(path), _) => Some(path.clone()),
        (None, true) => None,
        (None, false) => Some(default_output(&spec)?),
    };
    if args.part.is_some() {
        if args.save_illumination.is_none() {
            return Err(usage(
                "--part K/N: name its part file with --save-illumination (`meshhaze merge` adds the parts)",
            ));
        }
        if args.illumination.is_some() {
            return Err(usage(
                "--part K/N runs a part of pass 1; --illumination reads one instead",
            ));
        }
        if ranks.size() > 1 {
            return Err(usage(format!(
                "--part K/N under mpirun: the {} ranks already share pass 1; run one part per job, or one job on all ranks",
                ranks.size()
            )));
        }
    }
    if let Some(output) = &output {
        check_output(output, &["png", "exr", "apng"], "the image")?;
        if spec.fps.is_some() && meshhaze::io::extension_of(output).as_deref() != Some("apng") {
            return Err(usage(
                "--fps: only an animated PNG (-o NAME.apng) has a frame rate",
            ));
        }
    }
    for (path, extensions, what) in [
        (&args.report, &[][..], "the report"),
        (&args.save_illumination, &[][..], "the illumination"),
        (&args.save_camera, &["pvcc"][..], "the camera file"),
    ] {
        if let Some(path) = path {
            check_output(path, extensions, what)?;
        }
    }
    let steps = series::steps(&spec)?;
    if steps.is_some() && (args.illumination.is_some() || args.save_illumination.is_some()) {
        return Err(usage(
            "a series runs pass 1 for every step: it neither reads nor writes one illumination",
        ));
    }
    // Only rank 0 shows progress.
    let bars = Bars::new(args.quiet || !ranks.is_root());
    let array = spec.array_spec()?;
    if let Some(steps) = &steps
        && spec.range.is_none()
    {
        // One density window over the whole series.
        let [lo, hi] = series::window(steps, &array, &bars)?;
        note(format!(
            "series: {} steps, one window [{lo}, {hi}] over all of them",
            steps.len()
        ));
        spec.range = Some([lo, hi]);
        spec.log
            .get_or_insert(meshhaze::scene::first_look_is_log([lo, hi]));
    }
    let surfaces = load_surfaces(&spec)?;
    let bounds = surfaces.as_ref().map(|s| s.bounds());
    let (field, load_seconds) = match &steps {
        Some(steps) => load_step(&steps[0], &array, None)?,
        None => {
            let t = Instant::now();
            (load_field(&spec)?, t.elapsed().as_secs_f64())
        }
    };
    if let Some(steps) = &steps {
        spec.field = Some(steps[0].path.clone());
    }
    if first_look {
        spec.fill_first_look(&field);
    }
    let scene = Scene::resolve(spec, &field, bounds)?;
    if args.print_scene && ranks.is_root() {
        print!("{}", scene.spec.to_toml());
    }
    if let Some(path) = args.save_camera.as_ref().filter(|_| ranks.is_root()) {
        meshhaze::io::pvcc::write(path, &scene.camera)?;
        note(format!("wrote {}", path.display()));
    }
    let method = scene.method;
    if method == Method::PathTrace
        && (args.illumination.is_some() || args.save_illumination.is_some())
    {
        return Err(usage(
            "--method pathtrace has no pass 1: it neither reads nor writes illumination",
        ));
    }
    if let Some(part) = args.part {
        let chunks = chunk_count(scene.rays);
        if part.count > chunks {
            return Err(usage(format!(
                "--part {}/{}: pass 1's {} photons run as {chunks} chunks, so at most {chunks} parts",
                part.index + 1,
                part.count,
                scene.rays
            )));
        }
    }
    let Some(output) = &output else {
        if let Some(part) = args.part {
            return run_part(args, Renderer::new(field, surfaces, scene)?, part);
        }
        return Ok(());
    };
    let step_count = steps.as_ref().map_or(1, Vec::len);
    let frame_count = step_count * scene.cameras.len();
    if frame_count > meshhaze::scene::MAX_FRAMES {
        return Err(usage(format!(
            "{frame_count} frames ({step_count} steps x {} cameras): at most {}",
            scene.cameras.len(),
            meshhaze::scene::MAX_FRAMES
        )));
    }
    let animated = meshhaze::io::extension_of(output).as_deref() == Some("apng");
    let fps = scene.spec.fps.unwrap_or(DEFAULT_FPS);
    let size = (scene.camera.width, scene.camera.height);
    let mut renderer = Renderer::new(field, surfaces.clone(), scene)?;
    let first_view = renderer.default_view();
    first_view.validate()?;
    // Rank 0 writes the frames.
    let mut writer = ranks
        .is_root()
        .then(|| {
            FrameWriter::new(
                output,
                frame_count,
                size,
                first_view.display,
                renderer.legend(&first_view),
                fps,
            )
        })
        .transpose()?;
    let mut own = RankReport {
        rank: ranks.rank(),
        ..RankReport::default()
    };
    let mut first_report: Option<RunReport> = None;
    let mut first_image = None;
    let mut frames = Vec::new();
    let mut step_index = 0;
    let mut load_seconds = load_seconds;
    let mut mesh_reused = false;
    loop {
        let step = steps.as_ref().map(|s| &s[step_index]);
        let label = |frame: usize| match step {
            Some(step) => format!(
                "step {} ({} of {step_count}), frame {}/{frame_count}",
                step.index,
                step_index + 1,
                frame + 1
            ),
            None if frame_count > 1 => format!("frame {}/{frame_count}", frame + 1),
            None => String::new(),
        };
        let t = Instant::now();
        if method == Method::TwoPass {
            let progress = Labelled {
                inner: &bars,
                label: label(frames.len()),
            };
            match (&args.illumination, args.part) {
                (Some(path), _) => renderer.use_illumination(path)?,
                (None, Some(part)) => renderer.illuminate_part(part, &progress)?,
                (None, None) if ranks.size() > 1 => {
                    renderer.illuminate_together(ranks, &progress)?
                }
                (None, None) => renderer.illuminate(&progress)?,
            }
            if let Some(r) = renderer.illumination_run_report() {
                own.pass1_seconds += r.timings.pass1;
                own.node_shadows_seconds += r.timings.node_shadows;
            }
            if let Some(path) = args.save_illumination.as_ref().filter(|_| ranks.is_root()) {
                match renderer.pass1_skipped() {
                    Some(why) if args.part.is_some() => {
                        return Err(usage(format!(
                            "{} not written: this scene runs no pass 1 ({why})",
                            path.display()
                        )));
                    }
                    Some(why) => note(format!(
                        "warning: {} not written: this scene ran no pass 1 ({why})",
                        path.display()
                    )),
                    None => renderer.save_illumination(path)?,
                }
            }
        }
        let mut illumination_seconds = t.elapsed().as_secs_f64();
        for view in renderer.views() {
            let progress = Labelled {
                inner: &bars,
                label: label(frames.len()),
            };
            let (mut image, report) = if method == Method::PathTrace {
                let traced = renderer.path_trace_rows(&view, ranks.part(), &progress)?;
                (traced.image, traced.report)
            } else {
                let rendered = renderer.render_rows(&view, ranks.part(), &progress)?;
                (rendered.image, rendered.report)
            };
            own.pass2_seconds += report.pass2.seconds;
            ranks.add_images(&mut image);
            let index = frames.len();
            frames.push(FrameReport {
                index,
                file: if animated {
                    output.clone()
                } else {
                    meshhaze::io::frames::frame_path(output, index, frame_count)
                },
                step: step.map(|s| s.index),
                time: step.and_then(|s| s.time),
                camera: view.camera,
                illumination_seconds,
                load_seconds,
                mesh_reused,
                pass2_seconds: report.pass2.seconds,
                camera_rays: report.pass2.camera_rays,
            });
            (illumination_seconds, load_seconds) = (0.0, 0.0);
            if first_report.is_none() {
                print_passes(&report, args.quiet);
                first_report = Some(report);
                first_image = args.report.is_some().then(|| image.clone());
            }
            if let Some(writer) = writer.as_mut() {
                writer.push(image)?;
            }
        }
        step_index += 1;
        let Some(next) = steps.as_ref().and_then(|s| s.get(step_index)) else {
            break;
        };
        // The next step: the first step's scene (window, coefficients, camera, optical
        // grid), its own file and values.
        let mut spec = renderer.scene().spec.clone();
        spec.field = Some(next.path.clone());
        let previous = renderer.field().clone();
        let (field, seconds) = load_step(next, &array, Some(&previous))?;
        mesh_reused = field.shares_mesh_with(&previous);
        load_seconds = seconds;
        drop(previous);
        let scene = Scene::resolve(spec, &field, bounds)?;
        renderer = Renderer::new(field, surfaces.clone(), scene)?;
    }
    own.peak_resident = meshhaze::report::peak_memory_bytes();
    let rank_reports = ranks.gather(own);
    let Some(writer) = writer else {
        return Ok(());
    };
    let (ev, files) = writer.finish()?;
    match (ev, files.as_slice()) {
        (Some(ev), [file]) => note(format!(
            "wrote {} (exposure {ev:+.2} EV{})",
            file.display(),
            automatic(&first_view)
        )),
        (None, [file]) => note(format!("wrote {} (linear radiance)", file.display())),
        (_, files) => note(format!(
            "wrote {} frames, {} to {}{}",
            files.len(),
            files[0].display(),
            files[files.len() - 1].display(),
            ev.map_or_else(
                || " (linear radiance)".to_string(),
                |ev| format!(" (one exposure {ev:+.2} EV{})", automatic(&first_view))
            )
        )),
    }
    if let Some(path) = &args.report {
        let mut report = first_report.expect("a render makes at least one frame");
        report.exposure_ev = ev;
        report.display = ev
            .zip(first_image.as_ref())
            .map(|(ev, image)| DisplayStats::of(image, &first_view.display, ev));
        if frame_count > 1 {
            report.frames = frames;
        }
        report.ranks = rank_reports;
        // The whole run, from reading the flags to the last image written.
        report.timings.total = start.elapsed().as_secs_f64();
        report.memory.peak_resident = meshhaze::report::peak_memory_bytes();
        report.write(path)?;
    }
    Ok(())
}

/// `--part K/N` without an image: part K of pass 1, saved as a part file (and its report).
fn run_part(args: &RenderArgs, mut renderer: Renderer, part: Part) -> Result<()> {
    renderer.illuminate_part(part, &Bars::new(args.quiet))?;
    let path = args
        .save_illumination
        .as_ref()
        .expect("--part is refused without --save-illumination");
    if let Some(why) = renderer.pass1_skipped() {
        return Err(usage(format!(
            "{} not written: this scene runs no pass 1 ({why})",
            path.display()
        )));
    }
    renderer.save_illumination(path)?;
    let report = renderer
        .illumination_run_report()
        .expect("illuminated just now");
    if let Some(pass1) = &report.pass1 {
        note(format!(
            "pass 1, part {} of {}: {} photons, {} interceptions, {} tet crossings in {:.2} s",
            part.index + 1,
            part.count,
            pass1.photons,
            pass1.interceptions,
            pass1.tet_crossings,
            pass1.seconds
        ));
    }
    note(format!(
        "wrote {} (a part file for `meshhaze merge`)",
        path.display()
    ));
    if let Some(report_path) = &args.report {
        report.write(report_path)?;
    }
    Ok(())
}

fn automatic(view: &meshhaze::renderer::View) -> &'static str {
    if view.display.exposure.is_none() {
        ", automatic"
    } else {
        ""
    }
}

/// Loads a series step (sharing `previous`'s mesh where it can), printing what loading
/// decided; with the seconds it took.
fn load_step(
    step: &Step,
    array: &meshhaze::io::ArraySpec,
    previous: Option<&Field>,
) -> Result<(Field, f64)> {
    let t = Instant::now();
    let (field, report) = step.load(array, previous)?;
    note(report);
    Ok((field, t.elapsed().as_secs_f64()))
}

/// The first frame's passes, as figures.
fn print_passes(report: &RunReport, quiet: bool) {
    if quiet {
        return;
    }
    let e = &report.energy;
    if let Some(pass1) = &report.pass1 {
        note(format!(
            "pass 1: {} photons, {} interceptions, {} tet crossings in {:.2} s; energy (W): emitted {:.6e}, absorbed {:.6e}, escaped {:.6e}",
            pass1.photons,
            pass1.interceptions,
            pass1.tet_crossings,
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
