//! Error against run time (DESIGN.md §4): a converged reference (the path tracer, or an EXR a
//! user gives), then sweeps of the two-pass method (rays x optical resolution x bins) and of
//! the path tracer (spp), each point timed; written as `converge.csv`, `converge.md` and a
//! log-log plot of relative RMSE against seconds (`converge.png`, `converge.svg`).
//!
//! rmse = sqrt(mean (image - reference)^2), rel_rmse = rmse / mean(reference),
//! max_abs = max |image - reference|, over all pixels.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use plotters::prelude::*;

use crate::accel::MeshIndex;
use crate::error::{Error, Result};
use crate::io::FieldMesh;
use crate::io::write_atomically;
use crate::pass::twopass::{self, Progress};
use crate::scene::{Scene, SceneSpec};
use crate::surface::Surfaces;

/// One timed render and its error.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConvergePoint {
    pub method: &'static str,
    pub rays: u64,
    pub optical: [usize; 3],
    pub bins: [usize; 2],
    pub spp: u32,
    pub seconds: f64,
    pub rmse: f64,
    pub rel_rmse: f64,
    pub max_abs: f64,
}

/// What to sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub rays: Vec<u64>,
    /// Optical cells along every axis; empty: the scene's.
    pub optical: Vec<usize>,
    /// Direction bins; empty: the scene's.
    pub bins: Vec<[usize; 2]>,
    pub spp: Vec<u32>,
}

/// (rmse, rel_rmse, max_abs) of an image against a reference of the same size.
pub fn error_metrics(image: &[f32], reference: &[f32]) -> (f64, f64, f64) {
    let n = image.len().max(1) as f64;
    let mean = reference.iter().map(|&r| f64::from(r)).sum::<f64>() / n;
    let mut sum = 0.0;
    let mut max_abs: f64 = 0.0;
    for (&a, &b) in image.iter().zip(reference) {
        let d = f64::from(a) - f64::from(b);
        sum += d * d;
        max_abs = max_abs.max(d.abs());
    }
    let rmse = (sum / n).sqrt();
    (
        rmse,
        if mean > 0.0 {
            rmse / mean
        } else {
            f64::INFINITY
        },
        max_abs,
    )
}

/// Reads the first channel of an EXR image as a reference.
pub fn read_reference(path: &Path, width: usize, height: usize) -> Result<Vec<f32>> {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| {
            (
                resolution.width(),
                vec![0f32; resolution.width() * resolution.height()],
            )
        },
        |(w, pixels), position, (r, _g, _b, _a): (f32, f32, f32, f32)| {
            pixels[position.y() * *w + position.x()] = r
        },
    )
    .map_err(|e| Error::parse(path, crate::Place::File, e.to_string()))?;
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

/// Renders every point of the sweep and measures it against `reference`.
pub fn sweep(
    loaded: &FieldMesh,
    index: &MeshIndex,
    spec: &SceneSpec,
    surfaces: Option<&Surfaces>,
    sweep: &Sweep,
    reference: &[f32],
    progress: &dyn Progress,
) -> Result<Vec<ConvergePoint>> {
    let bounds = surfaces.map(Surfaces::bounds);
    let base = Scene::resolve(spec.clone(), loaded, bounds)?;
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
    let mut points = Vec::new();
    for &cells in &optical {
        for &b in &bins {
            for &rays in &sweep.rays {
                let spec = SceneSpec {
                    method: Some("twopass".into()),
                    rays: Some(rays),
                    optical: Some(cells),
                    bins: Some(b),
                    ..spec.clone()
                };
                let scene = Scene::resolve(spec, loaded, bounds)?;
                let start = Instant::now();
                let result = twopass::run(loaded, index, &scene, None, surfaces, progress);
                let seconds = start.elapsed().as_secs_f64();
                let (rmse, rel_rmse, max_abs) = error_metrics(&result.image.pixels, reference);
                points.push(ConvergePoint {
                    method: "twopass",
                    rays,
                    optical: cells,
                    bins: b,
                    spp: scene.render.spp,
                    seconds,
                    rmse,
                    rel_rmse,
                    max_abs,
                });
            }
        }
    }
    for &spp in &sweep.spp {
        let spec = SceneSpec {
            method: Some("pathtrace".into()),
            spp: Some(spp),
            ..spec.clone()
        };
        let scene = Scene::resolve(spec, loaded, bounds)?;
        let start = Instant::now();
        let result = twopass::run_pathtrace(loaded, index, &scene, surfaces, progress);
        let seconds = start.elapsed().as_secs_f64();
        let (rmse, rel_rmse, max_abs) = error_metrics(&result.image.pixels, reference);
        points.push(ConvergePoint {
            method: "pathtrace",
            rays: 0,
            optical: [0; 3],
            bins: [0; 2],
            spp,
            seconds,
            rmse,
            rel_rmse,
            max_abs,
        });
    }
    Ok(points)
}

/// The setting family a point belongs to (one curve of the plot).
fn family(p: &ConvergePoint) -> String {
    match p.method {
        "twopass" => format!(
            "twopass, optical {}x{}x{}, bins {}x{}",
            p.optical[0], p.optical[1], p.optical[2], p.bins[0], p.bins[1]
        ),
        _ => "pathtrace".to_string(),
    }
}

/// Writes converge.csv, converge.md, converge.png and converge.svg into `dir`.
pub fn write_outputs(dir: &Path, points: &[ConvergePoint]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut csv = String::from("method,rays,optical,bins,spp,seconds,rmse,rel_rmse,max_abs\n");
    let mut md = String::from(
        "| method | rays | optical | bins | spp | seconds | rmse | rel. rmse | max abs |\n|---|---:|---|---|---:|---:|---:|---:|---:|\n",
    );
    for p in points {
        let optical = format!("{}x{}x{}", p.optical[0], p.optical[1], p.optical[2]);
        let bins = format!("{}x{}", p.bins[0], p.bins[1]);
        let _ = writeln!(
            csv,
            "{},{},{optical},{bins},{},{:.6},{:.6e},{:.6e},{:.6e}",
            p.method, p.rays, p.spp, p.seconds, p.rmse, p.rel_rmse, p.max_abs
        );
        let _ = writeln!(
            md,
            "| {} | {} | {optical} | {bins} | {} | {:.2} | {:.3e} | {:.2} % | {:.3e} |",
            p.method,
            p.rays,
            p.spp,
            p.seconds,
            p.rmse,
            100.0 * p.rel_rmse,
            p.max_abs
        );
    }
    write_atomically(&dir.join("converge.csv"), |out| {
        out.write_all(csv.as_bytes())
    })?;
    write_atomically(&dir.join("converge.md"), |out| out.write_all(md.as_bytes()))?;
    let svg = dir.join("converge.svg");
    plot(
        SVGBackend::new(&svg, (800, 560)).into_drawing_area(),
        points,
    )
    .map_err(|e| Error::io(&svg, std::io::Error::other(e)))?;
    let png = dir.join("converge.png");
    plot(
        BitMapBackend::new(&png, (800, 560)).into_drawing_area(),
        points,
    )
    .map_err(|e| Error::io(&png, std::io::Error::other(e)))?;
    Ok(())
}

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn plot<B: DrawingBackend>(
    area: DrawingArea<B, plotters::coord::Shift>,
    points: &[ConvergePoint],
) -> std::result::Result<(), String>
where
    B::ErrorType: 'static,
{
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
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
        let reference = [1.0f32, 1.0, 1.0, 1.0];
        let image = [1.0f32, 1.0, 1.0, 3.0];
        let (rmse, rel, max) = error_metrics(&image, &reference);
        assert!(
            (rmse - 1.0).abs() < 1e-12 && (rel - 1.0).abs() < 1e-12 && (max - 2.0).abs() < 1e-12
        );
    }
}
