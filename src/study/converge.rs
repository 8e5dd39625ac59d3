//! Error against run time (DESIGN.md §4): a converged reference (the path tracer, or an EXR a
//! user gives), then sweeps of the two-pass method (rays x optical resolution x bins) and of
//! the path tracer (spp), each point timed; written as `converge.csv`, `converge.md` and a
//! log-log plot of relative RMSE against seconds (`converge.png`, `converge.svg`).
//!
//! rmse = sqrt(mean (image - reference)^2 - var(reference)), rel_rmse = rmse / mean(reference),
//! max_abs = max |image - reference|, over all pixels. The reference's own noise var(reference)
//! is known when it is the mean of two independent renders (see [`Reference`]); subtracting it
//! makes the error the image's own, so errors well below the reference's noise can be measured.
//! For every setting family, the seconds to reach 10 %, 3 % and 1 % (see [`reach`]).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use plotters::prelude::*;

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::image::Image;
use crate::image::display::Display;
use crate::image::metrics::{self, ImageError, mean_squared_difference};
use crate::io::image::{write_image, write_png};
use crate::io::write_atomically;
use crate::pass::share::{Part, Together};
use crate::pass::tally::Estimator;
use crate::renderer::{Field, Progress, Renderer};
use crate::scene::{Method, Scene, SceneSpec};
use crate::surface::Surfaces;

/// One timed render and its error.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConvergePoint {
    pub method: &'static str,
    /// Pass 1's estimator ("" for the path tracer).
    pub estimator: &'static str,
    pub rays: u64,
    pub optical: [usize; 3],
    pub bins: [usize; 2],
    pub spp: u32,
    pub seconds: f64,
    pub rmse: f64,
    pub rel_rmse: f64,
    pub max_abs: f64,
    /// mean(image) / mean(reference): where the error is a bias, its sign and size.
    pub mean_ratio: f64,
    /// The error split into noise and bias (two-pass points of a sweep with `split_noise`).
    pub split: Option<NoiseSplit>,
}

/// A setting's relative error split into its noise and its bias, from two renders x and y
/// that differ only in their seed:
///   noise^2 = mean (x - y)^2 / 2,   bias^2 = max(0, (e_x^2 + e_y^2) / 2 - noise^2),
/// each e^2 the render's squared error against the reference (its noise subtracted), all
/// relative to the reference's mean. The bias is what no number of photons removes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NoiseSplit {
    pub noise: f64,
    pub bias: f64,
}

impl NoiseSplit {
    pub fn of(x: &[f32], y: &[f32], reference: &Reference) -> NoiseSplit {
        let mean = reference.mean();
        let noise2 = mean_squared_difference(x, y) / 2.0;
        let ex = reference.error(x).rmse;
        let ey = reference.error(y).rmse;
        let bias2 = (0.5 * (ex * ex + ey * ey) - noise2).max(0.0);
        NoiseSplit {
            noise: noise2.sqrt() / mean,
            bias: bias2.sqrt() / mean,
        }
    }
}

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub rays: Vec<u64>,
    /// Pass 1's estimators; empty: the scene's.
    pub estimators: Vec<Estimator>,
    /// Optical cells along every axis; empty: the scene's.
    pub optical: Vec<usize>,
    /// Direction bins; empty: the scene's.
    pub bins: Vec<[usize; 2]>,
    pub spp: Vec<u32>,
    /// Render every two-pass point a second time with the next seed, to split its error into
    /// noise and bias ([`NoiseSplit`]).
    pub split_noise: bool,
}

/// A converged reference image and the variance of its own noise.
///
/// From two independent renders a and b of the same scene, the reference is r = (a + b) / 2
/// and its noise variance, averaged over pixels, is mean (a - b)^2 / 4 (for independent,
/// identically distributed a and b, E (a - b)^2 = 2 var a and var r = var a / 2). An image x
/// rendered independently of both has E (x - r)^2 = E (x - truth)^2 + var r, so
/// [`Reference::error`] subtracts var r. A single image has an unknown noise, taken as 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    pub pixels: Vec<f32>,
    /// Mean over pixels of the variance of the reference's noise (0: unknown).
    pub noise_variance: f64,
}

impl Reference {
    pub fn single(pixels: Vec<f32>) -> Reference {
        Reference {
            pixels,
            noise_variance: 0.0,
        }
    }

    /// The mean of two independent renders of equal effort, with their noise variance.
    pub fn from_halves(a: &[f32], b: &[f32]) -> Reference {
        Reference {
            pixels: a.iter().zip(b).map(|(&x, &y)| 0.5 * (x + y)).collect(),
            noise_variance: mean_squared_difference(a, b) / 4.0,
        }
    }

    /// The mean of the reference's pixels (what relative errors are relative to).
    pub fn mean(&self) -> f64 {
        metrics::mean(&self.pixels)
    }

    /// The error of an image against this reference, its noise subtracted
    /// ([`metrics::image_error`]).
    pub fn error(&self, image: &[f32]) -> ImageError {
        metrics::image_error(image, &self.pixels, self.noise_variance)
    }

    /// The reference's own noise as a relative RMSE.
    pub fn relative_noise(&self) -> f64 {
        let mean = self.mean();
        if mean > 0.0 {
            self.noise_variance.sqrt() / mean
        } else {
            0.0
        }
    }
}

/// Reads an EXR image's R, G, B as a reference (pixels as [`crate::image::Image`] holds them).
pub fn read_reference(path: &Path, width: usize, height: usize) -> Result<Vec<f32>> {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (
                resolution.width(),
                vec![0f32; 3 * resolution.width() * resolution.height()],
            )
        },
        |(w, pixels), position, (r, g, b, _a): (f32, f32, f32, f32)| {
            let at = 3 * (position.y() * *w + position.x());
            pixels[at..at + 3].copy_from_slice(&[r, g, b]);
        },
    )
    .map_err(|e| match e {
        exr::error::Error::Io(e) => Error::io(path, e),
        other => Error::parse(path, crate::Place::File, other.to_string()),
    })?;
    let size = image.layer_data.size;
    if (size.width(), size.height()) != (width, height) {
        return Err(Error::Usage(format!(
            "{}: the reference is {}x{} but the scene renders {width}x{height}",
            path.display(),
            size.width(),
            size.height()
        )));
    }
    Ok(image.layer_data.channel_data.pixels.1)
}

/// A path-traced reference: two independent halves (seeds s ^ 0x5eed and s ^ 0x5eee) of
/// `spp` paths per pixel each, written as reference_a.exr and reference_b.exr, and their mean
/// as reference.exr, into `dir`.
pub struct PathTracedReference {
    pub reference: Reference,
    pub spp: u32,
    /// Each half's seconds.
    pub seconds: [f64; 2],
}

impl PathTracedReference {
    /// Shared among processes `together` where there are (each its rows, the first one
    /// writing).
    pub fn render(
        field: &Field,
        surfaces: Option<&Arc<Surfaces>>,
        spec: &SceneSpec,
        spp: u32,
        dir: &Path,
        progress: &dyn Progress,
        together: Option<&dyn Together>,
    ) -> Result<PathTracedReference> {
        let bounds = surfaces.map(|s| s.bounds());
        let base = Scene::resolve(spec.clone(), field, bounds)?;
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let mut halves = Vec::new();
        let mut seconds = [0.0; 2];
        for (half, name) in ["reference_a.exr", "reference_b.exr"].iter().enumerate() {
            let scene = Scene::resolve(
                SceneSpec {
                    method: Some(Method::PathTrace),
                    spp: Some(spp),
                    seed: Some(base.seed ^ (0x5eed + half as u64)),
                    ..spec.clone()
                },
                field,
                bounds,
            )?;
            let renderer = Renderer::new(field.clone(), surfaces.cloned(), scene)?;
            let (image, pass2_seconds) = path_traced(&renderer, together, progress)?;
            if writes(together) {
                write_image(&dir.join(name), &image, &Display::default(), None)?;
            }
            seconds[half] = pass2_seconds;
            halves.push(image);
        }
        let reference = Reference::from_halves(&halves[0].pixels, &halves[1].pixels);
        let mean = Image {
            pixels: reference.pixels.clone(),
            ..halves[0].clone()
        };
        if writes(together) {
            write_image(&dir.join("reference.exr"), &mean, &Display::default(), None)?;
        }
        Ok(PathTracedReference {
            reference,
            spp,
            seconds,
        })
    }
}

/// Whether this process writes the study's files: the first of those `together`, or the
/// only one.
pub fn writes(together: Option<&dyn Together>) -> bool {
    together.is_none_or(|t| t.part().index == 0)
}

/// The image processes `together` (or this one alone) render: each its rows, added.
fn added(mut image: Image, together: Option<&dyn Together>) -> Image {
    if let Some(together) = together {
        for plane in [&mut image.pixels, &mut image.haze, &mut image.see_through] {
            together.add_floats(plane);
        }
    }
    image
}

/// The default view path-traced by processes `together` (or this one alone), and this
/// process's seconds.
fn path_traced(
    renderer: &Renderer,
    together: Option<&dyn Together>,
    progress: &dyn Progress,
) -> Result<(Image, f64)> {
    let rows = together.map_or(Part::WHOLE, |t| t.part());
    let traced = renderer.path_trace_rows(&renderer.default_view(), rows, progress)?;
    Ok((added(traced.image, together), traced.report.pass2.seconds))
}

/// Renders every point of the sweep and measures it against `reference`; shared among
/// processes `together` where there are (pass 1 and pass 2 of every point, each process
/// then holding every image), the seconds this process's.
pub fn sweep(
    field: &Field,
    surfaces: Option<&Arc<Surfaces>>,
    spec: &SceneSpec,
    sweep: &Sweep,
    reference: &Reference,
    progress: &dyn Progress,
    together: Option<&dyn Together>,
) -> Result<Vec<ConvergePoint>> {
    let bounds = surfaces.map(|s| s.bounds());
    let base = Scene::resolve(spec.clone(), field, bounds)?;
    let optical: Vec<[usize; 3]> = if sweep.optical.is_empty() {
        vec![base.grid.dims]
    } else {
        sweep.optical.iter().map(|&n| [n; 3]).collect()
    };
    let bins: Vec<[usize; 2]> = if sweep.bins.is_empty() {
        vec![[base.bins.n_theta, base.bins.n_phi]]
    } else {
        sweep.bins.clone()
    };
    let estimators = if sweep.estimators.is_empty() {
        vec![base.estimator]
    } else {
        sweep.estimators.clone()
    };
    let mut settings = Vec::new();
    for &estimator in &estimators {
        for &cells in &optical {
            for &b in &bins {
                settings.extend(sweep.rays.iter().map(|&rays| (estimator, cells, b, rays)));
            }
        }
    }
    // One two-pass render from the start: the medium prepared, pass 1, pass 2.
    let two_pass = |scene: Scene| -> Result<Image> {
        let mut renderer = Renderer::new(field.clone(), surfaces.cloned(), scene)?;
        match together {
            Some(together) => renderer.illuminate_together(together, progress)?,
            None => renderer.illuminate(progress)?,
        }
        let rows = together.map_or(Part::WHOLE, |t| t.part());
        let rendered = renderer.render_rows(&renderer.default_view(), rows, progress)?;
        Ok(added(rendered.image, together))
    };
    let mut points = Vec::new();
    for (estimator, cells, b, rays) in settings {
        let spec = SceneSpec {
            method: Some(Method::TwoPass),
            rays: Some(rays),
            estimator: Some(estimator),
            optical: Some(cells),
            bins: Some(b),
            ..spec.clone()
        };
        let scene = Scene::resolve(spec, field, bounds)?;
        let spp = scene.render.spp;
        let start = Instant::now();
        let image = two_pass(scene.clone())?;
        let seconds = start.elapsed().as_secs_f64();
        let e = reference.error(&image.pixels);
        let split = if sweep.split_noise {
            let second = two_pass(scene.reseeded(1))?;
            Some(NoiseSplit::of(&image.pixels, &second.pixels, reference))
        } else {
            None
        };
        points.push(ConvergePoint {
            method: "twopass",
            estimator: estimator.name(),
            rays,
            optical: cells,
            bins: b,
            spp,
            seconds,
            rmse: e.rmse,
            rel_rmse: e.rel_rmse,
            max_abs: e.max_abs,
            mean_ratio: metrics::mean(&image.pixels) / reference.mean(),
            split,
        });
    }
    for &spp in &sweep.spp {
        let spec = SceneSpec {
            method: Some(Method::PathTrace),
            spp: Some(spp),
            ..spec.clone()
        };
        let scene = Scene::resolve(spec, field, bounds)?;
        let start = Instant::now();
        let renderer = Renderer::new(field.clone(), surfaces.cloned(), scene)?;
        let (image, _) = path_traced(&renderer, together, progress)?;
        let seconds = start.elapsed().as_secs_f64();
        let e = reference.error(&image.pixels);
        points.push(ConvergePoint {
            method: "pathtrace",
            estimator: "",
            rays: 0,
            optical: [0; 3],
            bins: [0; 2],
            spp,
            seconds,
            rmse: e.rmse,
            rel_rmse: e.rel_rmse,
            max_abs: e.max_abs,
            mean_ratio: metrics::mean(&image.pixels) / reference.mean(),
            split: None,
        });
    }
    Ok(points)
}

/// The setting family a point belongs to (one curve of the plot).
fn family(p: &ConvergePoint) -> String {
    match p.method {
        "twopass" => format!(
            "twopass, {}, optical {}x{}x{}, bins {}x{}",
            p.estimator, p.optical[0], p.optical[1], p.optical[2], p.bins[0], p.bins[1]
        ),
        _ => "pathtrace".to_string(),
    }
}

/// How a setting family reaches a target relative RMSE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reach {
    /// Reached: the seconds, interpolated in log-log between the points around the target.
    Reached(f64),
    /// Not reached, but the last points still fall as fast as noise (error ~ t^-s, s >= 0.35):
    /// the seconds by 1/sqrt(t) from the last point, t_last (e_last / target)^2, a lower
    /// bound if a bias floor lies below the last point.
    Extrapolated(f64),
    /// Not reached and no longer falling like noise: the lowest error measured (a floor).
    Floor(f64),
    /// Not reached, and the bias measured at the family's longest point is at or above the
    /// target: no time reaches it.
    Bias(f64),
}

/// Slope below which a family counts as noise-limited (error ~ t^-0.5 in pure noise).
const NOISE_SLOPE: f64 = -0.35;

/// When `family` ((seconds, rel_rmse), any order) reaches `target`. Where it is not reached
/// and the longest point's error was split into noise and bias (`last_split`), the bias
/// decides: at or above the target, [`Reach::Bias`]; below it, the time at which the noise,
/// falling as 1/sqrt(t), leaves room for it: t_last noise^2 / (target^2 - bias^2).
pub fn reach(family: &[(f64, f64)], target: f64, last_split: Option<NoiseSplit>) -> Reach {
    let mut points: Vec<(f64, f64)> = family
        .iter()
        .copied()
        .filter(|(t, e)| t.is_finite() && *t > 0.0 && e.is_finite())
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(hit) = points.iter().position(|&(_, e)| e <= target) else {
        if let (Some(split), Some(&(t_last, _))) = (last_split, points.last()) {
            return if split.bias >= target {
                Reach::Bias(split.bias)
            } else {
                Reach::Extrapolated(
                    t_last * split.noise.powi(2) / (target.powi(2) - split.bias.powi(2)),
                )
            };
        }
        let lowest = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        return match points.as_slice() {
            [.., (t0, e0), (t1, e1)]
                if *e0 > 0.0 && (e1 / e0).ln() / (t1 / t0).ln() <= NOISE_SLOPE =>
            {
                Reach::Extrapolated(t1 * (e1 / target).powi(2))
            }
            _ => Reach::Floor(lowest),
        };
    };
    if hit == 0 || points[hit].1 <= 0.0 {
        return Reach::Reached(points[hit].0);
    }
    let ((t0, e0), (t1, e1)) = (points[hit - 1], points[hit]);
    let f = (target / e0).ln() / (e1 / e0).ln();
    Reach::Reached(t0 * (t1 / t0).powf(f))
}

impl std::fmt::Display for Reach {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reach::Reached(t) => write!(f, "{t:.3} s"),
            Reach::Extrapolated(t) => write!(f, "about {t:.0} s (extrapolated)"),
            Reach::Floor(e) => write!(f, "floor {:.2} %", 100.0 * e),
            Reach::Bias(e) => write!(f, "never: bias {:.2} %", 100.0 * e),
        }
    }
}

/// Targets of the reach table.
pub const TARGETS: [f64; 3] = [0.10, 0.03, 0.01];

/// Writes converge.csv, converge.md, converge.png and converge.svg into `dir`, each
/// atomically; the text of converge.md.
pub fn write_outputs(
    dir: &Path,
    points: &[ConvergePoint],
    reference: &Reference,
) -> Result<String> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut csv = String::from(
        "method,estimator,rays,optical,bins,spp,seconds,rmse,rel_rmse,max_abs,rel_noise,rel_bias,mean_ratio\n",
    );
    let mut md = if reference.noise_variance > 0.0 {
        format!(
            "Reference noise: {:.2} % relative RMSE (two independent halves), subtracted from every error below.\n\n",
            100.0 * reference.relative_noise()
        )
    } else {
        "Reference noise: unknown (one image), not subtracted.\n\n".to_string()
    };
    md.push_str("| setting family | 10 % | 3 % | 1 % |\n|---|---:|---:|---:|\n");
    let mut families: Vec<String> = points.iter().map(family).collect();
    families.sort();
    families.dedup();
    for name in &families {
        let members: Vec<&ConvergePoint> = points.iter().filter(|p| &family(p) == name).collect();
        let curve: Vec<(f64, f64)> = members.iter().map(|p| (p.seconds, p.rel_rmse)).collect();
        let last_split = members
            .iter()
            .max_by(|a, b| a.seconds.total_cmp(&b.seconds))
            .and_then(|p| p.split);
        let [a, b, c] = TARGETS.map(|target| reach(&curve, target, last_split));
        let _ = writeln!(md, "| {name} | {a} | {b} | {c} |");
    }
    md.push_str(
        "\n| method | estimator | rays | optical | bins | spp | seconds | rmse | rel. rmse | max abs | rel. noise | rel. bias | mean / ref. |\n|---|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for p in points {
        let optical = format!("{}x{}x{}", p.optical[0], p.optical[1], p.optical[2]);
        let bins = format!("{}x{}", p.bins[0], p.bins[1]);
        let (noise_csv, bias_csv, noise_md, bias_md) = match p.split {
            Some(split) => (
                format!("{:.6e}", split.noise),
                format!("{:.6e}", split.bias),
                format!("{:.2} %", 100.0 * split.noise),
                format!("{:.2} %", 100.0 * split.bias),
            ),
            None => Default::default(),
        };
        let ConvergePoint {
            method,
            estimator,
            rays,
            spp,
            seconds,
            rmse,
            rel_rmse,
            max_abs,
            mean_ratio,
            ..
        } = p;
        let _ = writeln!(
            csv,
            "{method},{estimator},{rays},{optical},{bins},{spp},{seconds:.6},{rmse:.6e},{rel_rmse:.6e},{max_abs:.6e},{noise_csv},{bias_csv},{mean_ratio:.6}",
        );
        let percent = 100.0 * rel_rmse;
        let _ = writeln!(
            md,
            "| {method} | {estimator} | {rays} | {optical} | {bins} | {spp} | {seconds:.2} | {rmse:.3e} | {percent:.2} % | {max_abs:.3e} | {noise_md} | {bias_md} | {mean_ratio:.4} |",
        );
    }
    write_atomically(&dir.join("converge.csv"), |out| {
        out.write_all(csv.as_bytes())
    })?;
    write_atomically(&dir.join("converge.md"), |out| out.write_all(md.as_bytes()))?;
    let svg_path = dir.join("converge.svg");
    let mut svg = String::new();
    plot(
        SVGBackend::with_string(&mut svg, PLOT_SIZE).into_drawing_area(),
        points,
    )
    .map_err(|e| Error::io(&svg_path, std::io::Error::other(e)))?;
    write_atomically(&svg_path, |out| out.write_all(svg.as_bytes()))?;
    let png_path = dir.join("converge.png");
    let (w, h) = (PLOT_SIZE.0 as usize, PLOT_SIZE.1 as usize);
    let mut rgb = vec![0u8; w * h * 3];
    plot(
        BitMapBackend::with_buffer(&mut rgb, PLOT_SIZE).into_drawing_area(),
        points,
    )
    .map_err(|e| Error::io(&png_path, std::io::Error::other(e)))?;
    write_png(&png_path, &rgb, w, h)?;
    Ok(md)
}

/// The plot's size in pixels.
const PLOT_SIZE: (u32, u32) = (800, 560);

fn plot<B: DrawingBackend>(
    area: DrawingArea<B, plotters::coord::Shift>,
    points: &[ConvergePoint],
) -> std::result::Result<(), String>
where
    B::ErrorType: 'static,
{
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, super::FONT);
    let finite: Vec<&ConvergePoint> = points
        .iter()
        .filter(|p| p.rel_rmse.is_finite() && p.rel_rmse > 0.0 && p.seconds > 0.0)
        .collect();
    let (x0, x1) = finite.iter().fold((f64::INFINITY, 0f64), |(a, b), p| {
        (a.min(p.seconds), b.max(p.seconds))
    });
    let (y0, y1) = finite.iter().fold((f64::INFINITY, 0f64), |(a, b), p| {
        (a.min(p.rel_rmse), b.max(p.rel_rmse))
    });
    let (x0, x1, y0, y1) = if finite.is_empty() {
        (0.1, 1.0, 0.01, 1.0)
    } else {
        (x0 / 1.5, x1 * 1.5, y0 / 1.5, y1 * 1.5)
    };
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&area)
        .caption("relative RMSE against run time", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("seconds")
        .y_desc("relative RMSE")
        .y_label_formatter(&|y| format!("{:.1} %", 100.0 * y))
        .draw()
        .map_err(|e| e.to_string())?;
    let mut families: Vec<String> = finite.iter().map(|p| family(p)).collect();
    families.dedup();
    families.sort();
    families.dedup();
    for (k, name) in families.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let mut series: Vec<(f64, f64)> = finite
            .iter()
            .filter(|p| &family(p) == name)
            .map(|p| (p.seconds, p.rel_rmse))
            .collect();
        series.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(series.clone(), color.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(
                series
                    .into_iter()
                    .map(|p| Circle::new(p, 4, color.filled())),
            )
            .map_err(|e| e.to_string())?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    area.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_of_a_known_difference() {
        let reference = Reference::single(vec![1.0f32, 1.0, 1.0, 1.0]);
        let image = [1.0f32, 1.0, 1.0, 3.0];
        let ImageError {
            rmse,
            rel_rmse: rel,
            max_abs: max,
            ..
        } = reference.error(&image);
        assert!(
            (rmse - 1.0).abs() < 1e-12 && (rel - 1.0).abs() < 1e-12 && (max - 2.0).abs() < 1e-12
        );
    }

    #[test]
    fn the_reference_noise_is_measured_from_two_halves_and_subtracted() {
        // Truth 1 everywhere; the halves carry noise +-0.2, so var(a) = 0.04 and the mean
        // r = (a + b) / 2 has var 0.02 where the halves disagree.
        let a = [1.2f32, 0.8, 1.2, 0.8];
        let b = [0.8f32, 1.2, 1.2, 0.8];
        let reference = Reference::from_halves(&a, &b);
        assert_eq!(reference.pixels, vec![1.0, 1.0, 1.2, 0.8]);
        assert!((reference.noise_variance - 0.02).abs() < 1e-7);
        // An image equal to the truth differs from r by var 0.02 on average: its error is 0.
        let rmse = reference.error(&[1.0; 4]).rmse;
        assert!(rmse < 1e-3, "{rmse}");
        // An image off by 0.3 everywhere: mean (x - r)^2 = 0.09 + 0.02, minus 0.02.
        let rmse = reference.error(&[1.3; 4]).rmse;
        assert!((rmse - 0.3).abs() < 1e-3, "{rmse}");
    }

    #[test]
    fn reach_interpolates_extrapolates_noise_and_reports_floors() {
        // Pure noise, e = 0.2 / sqrt(t): 10 % at t = 4, 1 % at t = 400.
        let noise: Vec<(f64, f64)> = [1.0, 2.0, 8.0, 32.0]
            .iter()
            .map(|&t: &f64| (t, 0.2 / t.sqrt()))
            .collect();
        let Reach::Reached(t10) = reach(&noise, 0.10, None) else {
            panic!("10 % is reached")
        };
        assert!((t10 - 4.0).abs() < 1e-9, "{t10}");
        let Reach::Extrapolated(t1) = reach(&noise, 0.01, None) else {
            panic!("1 % is extrapolated")
        };
        assert!((t1 - 400.0).abs() < 1e-6, "{t1}");
        // A bias floor at 5 %: not falling any more.
        let floor = [(1.0, 0.2), (4.0, 0.06), (16.0, 0.051), (64.0, 0.05)];
        assert_eq!(reach(&floor, 0.03, None), Reach::Floor(0.05));
        // Reached at the first point.
        assert_eq!(reach(&floor, 0.5, None), Reach::Reached(1.0));
        // With the last point split: a bias of 4 % and a noise of 3 % (5 % in all at t = 64).
        let split = NoiseSplit {
            noise: 0.03,
            bias: 0.04,
        };
        assert_eq!(reach(&floor, 0.03, Some(split)), Reach::Bias(0.04));
        let Reach::Extrapolated(t) = reach(&floor, 0.045, Some(split)) else {
            panic!("4.5 % is above the bias")
        };
        // noise^2 = 0.045^2 - 0.04^2 = 4.25e-4 at t = 64 * 9e-4 / 4.25e-4.
        assert!((t - 64.0 * 9e-4 / 4.25e-4).abs() < 1e-9, "{t}");
    }

    /// Two renders off the truth by a bias of 0.1 and a noise of +-0.2 (independent between
    /// them): the split gives back 0.2 and 0.1, relative to the reference's mean of 1.
    #[test]
    fn an_error_splits_into_noise_and_bias() {
        let reference = Reference::single(vec![1.0f32; 4]);
        let x = [1.3f32, 0.9, 1.3, 0.9];
        let y = [1.3f32, 1.3, 0.9, 0.9];
        let split = NoiseSplit::of(&x, &y, &reference);
        assert!((split.noise - 0.2).abs() < 1e-6, "{split:?}");
        assert!((split.bias - 0.1).abs() < 1e-6, "{split:?}");
    }
}
