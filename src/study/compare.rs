//! Mesh versus voxel grid: the scene rendered from the mesh and from grid versions of its
//! field (resampled at N points per axis through point location, [`crate::field::resample`]),
//! with the same scene, seed and settings; each grid image measured against the mesh image:
//!   rmse = sqrt(mean (grid - mesh)^2), rel_rmse = rmse / mean(mesh),
//!   psnr = 20 log10(max(mesh) / rmse) dB.
//! A second render of the mesh with another seed measures the Monte-Carlo noise the same way,
//! so that differences at that level are not taken for the grid's. Written as `compare.md`,
//! `compare.csv`, a signed difference image per grid (grid - mesh, blue below, red above,
//! symmetric scale bar) and a side-by-side sheet.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use plotters::prelude::*;

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::field::resample::resample;
use crate::image::Image;
use crate::image::display::{Display, to_srgb8};
use crate::image::metrics::image_error;
use crate::io::image::write_png;
use crate::io::{GridFile, LoadTimes, write_atomically};
use crate::renderer::{Field, IndexedMesh, Progress, Rendered, Renderer};
use crate::scene::Scene;
use crate::surface::Surfaces;

/// One render of the comparison.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CompareRow {
    /// "mesh", or the grid's points per axis.
    pub field: String,
    /// Memory of the field as rendered (mesh, adjacency and BVHs; or the grid's values).
    pub field_bytes: usize,
    pub resample_seconds: f64,
    pub pass1_seconds: f64,
    /// Shadow rays from the nodes (or grid samples) to the suns and lamps.
    pub shadows_seconds: f64,
    pub pass2_seconds: f64,
    pub rmse: f64,
    pub rel_rmse: f64,
    pub psnr: f64,
}

pub struct Comparison {
    pub mesh: Image,
    /// The mesh first, then the mesh with another seed (when pass 1 runs), then each grid.
    pub rows: Vec<CompareRow>,
    pub grids: Vec<(usize, Image)>,
    /// How the sheet shows the renders (the scene's display).
    pub display: Display,
}

/// Renders the mesh and a grid of n^3 points for each n in `sizes`, all with `scene` (its
/// grid interpolation for the grids).
pub fn compare(
    mesh: &Arc<IndexedMesh>,
    scene: &Scene,
    surfaces: Option<&Arc<Surfaces>>,
    sizes: &[usize],
    progress: &dyn Progress,
) -> Result<Comparison> {
    let render = |field: Field, scene: &Scene| -> Result<Rendered> {
        let mut renderer = Renderer::new(field, surfaces.cloned(), scene.clone())?;
        renderer.illuminate(progress)?;
        renderer.render(&renderer.default_view(), progress)
    };
    let (loaded, index) = (&mesh.loaded, &mesh.index);
    let first = render(Field::Mesh(Arc::clone(mesh)), scene)?;
    let mut rows = vec![CompareRow {
        field: "mesh".into(),
        field_bytes: loaded.mesh.memory_bytes()
            + index.memory_bytes()
            + loaded.field.memory_bytes(),
        resample_seconds: 0.0,
        pass1_seconds: first.report.timings.pass1,
        shadows_seconds: first.report.timings.node_shadows,
        pass2_seconds: first.report.timings.pass2,
        rmse: 0.0,
        rel_rmse: 0.0,
        psnr: f64::INFINITY,
    }];
    // The same mesh with other random numbers: the Monte-Carlo noise that every grid row
    // carries too (differences at this level are not the grid's).
    if scene.rays > 0 {
        let reseeded = scene.reseeded(1);
        let again = render(Field::Mesh(Arc::clone(mesh)), &reseeded)?;
        let e = image_error(&again.image.pixels, &first.image.pixels, 0.0);
        rows.push(CompareRow {
            field: "mesh, seed + 1 (noise)".into(),
            rmse: e.rmse,
            rel_rmse: e.rel_rmse,
            psnr: e.psnr,
            ..rows[0].clone()
        });
    }
    let mut grids = Vec::new();
    for &n in sizes {
        let start = Instant::now();
        progress.start(&format!("resample {n}^3"), (n * n * n) as u64);
        let grid = resample(
            &loaded.mesh,
            &loaded.field,
            index,
            loaded.mesh.bounds(),
            [n; 3],
            &|k| progress.advance(k),
        )?;
        progress.finish();
        let resample_seconds = start.elapsed().as_secs_f64();
        let field_bytes = grid.memory_bytes();
        let file = GridFile {
            path: loaded.path.clone(),
            grid,
            arrays: Vec::new(),
            times: LoadTimes::default(),
        };
        let result = render(Field::grid(file), scene)?;
        let e = image_error(&result.image.pixels, &first.image.pixels, 0.0);
        rows.push(CompareRow {
            field: format!("{n}x{n}x{n}"),
            field_bytes,
            resample_seconds,
            pass1_seconds: result.report.timings.pass1,
            shadows_seconds: result.report.timings.node_shadows,
            pass2_seconds: result.report.timings.pass2,
            rmse: e.rmse,
            rel_rmse: e.rel_rmse,
            psnr: e.psnr,
        });
        grids.push((n, result.image));
    }
    Ok(Comparison {
        display: scene.display,
        mesh: first.image,
        rows,
        grids,
    })
}

/// Writes compare.md, compare.csv, difference_N.png per grid and sheet.png into `dir`;
/// `command` is quoted in compare.md, whose text is returned.
pub fn write_outputs(dir: &Path, comparison: &Comparison, command: &str) -> Result<String> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut csv = String::from(
        "field,field_bytes,resample_seconds,pass1_seconds,shadows_seconds,pass2_seconds,rmse,rel_rmse,psnr_db\n",
    );
    let mut md = format!(
        "`{command}`\n\n| field | memory | resample s | pass 1 s | shadows s | pass 2 s | RMSE | rel. RMSE | PSNR (dB) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in &comparison.rows {
        let _ = writeln!(
            csv,
            "{},{},{:.6},{:.6},{:.6},{:.6},{:.6e},{:.6e},{:.3}",
            r.field,
            r.field_bytes,
            r.resample_seconds,
            r.pass1_seconds,
            r.shadows_seconds,
            r.pass2_seconds,
            r.rmse,
            r.rel_rmse,
            r.psnr
        );
        let psnr = if r.psnr.is_finite() {
            format!("{:.2}", r.psnr)
        } else {
            "(reference)".into()
        };
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3e} | {:.2} % | {psnr} |",
            r.field,
            crate::report::format_bytes(r.field_bytes as u64),
            r.resample_seconds,
            r.pass1_seconds,
            r.shadows_seconds,
            r.pass2_seconds,
            r.rmse,
            100.0 * r.rel_rmse
        );
    }
    write_atomically(&dir.join("compare.csv"), |out| {
        out.write_all(csv.as_bytes())
    })?;
    write_atomically(&dir.join("compare.md"), |out| out.write_all(md.as_bytes()))?;
    let (w, h) = (comparison.mesh.width, comparison.mesh.height);
    let ev = comparison.display.ev(&[&comparison.mesh]);
    let scale = comparison
        .grids
        .iter()
        .map(|(_, g)| difference_scale(g, &comparison.mesh))
        .fold(0.0, f64::max);
    for (n, grid) in &comparison.grids {
        let bar = 90;
        let mut rgb = vec![255u8; (w + bar) * h * 3];
        paint_difference(&mut rgb, w + bar, (0, 0), grid, &comparison.mesh, scale);
        paint_scale_bar(&mut rgb, w + bar, (w + 10, 10), h.saturating_sub(20), scale)?;
        write_png(&dir.join(format!("difference_{n}.png")), &rgb, w + bar, h)?;
    }
    // The sheet: renders on top (mesh, then grids), differences below, captions over each.
    let columns = comparison.grids.len() + 1;
    let caption = 24;
    let (sheet_w, sheet_h) = (columns * w, 2 * (h + caption));
    let mut rgb = vec![255u8; sheet_w * sheet_h * 3];
    let mut captions = vec![((0, 0), "mesh".to_string())];
    paint_render(
        &mut rgb,
        sheet_w,
        (0, caption),
        &comparison.mesh,
        &comparison.display,
        ev,
    );
    for (c, (n, grid)) in comparison.grids.iter().enumerate() {
        let x = (c + 1) * w;
        paint_render(
            &mut rgb,
            sheet_w,
            (x, caption),
            grid,
            &comparison.display,
            ev,
        );
        paint_difference(
            &mut rgb,
            sheet_w,
            (x, 2 * caption + h),
            grid,
            &comparison.mesh,
            scale,
        );
        let row = &comparison.rows[comparison.rows.len() - comparison.grids.len() + c];
        captions.push(((x, 0), format!("grid {n}^3")));
        captions.push((
            (x, caption + h),
            format!("grid - mesh: {:.2} % rel. RMSE", 100.0 * row.rel_rmse),
        ));
    }
    paint_scale_bar(
        &mut rgb,
        sheet_w,
        (10, 2 * caption + h + 10),
        h.saturating_sub(20),
        scale,
    )?;
    {
        let area = BitMapBackend::with_buffer(&mut rgb, (sheet_w as u32, sheet_h as u32))
            .into_drawing_area();
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, super::FONT);
        for ((x, y), text) in &captions {
            area.draw_text(
                text,
                &("sans-serif", 16).into_font().color(&BLACK),
                (*x as i32 + 6, *y as i32 + 4),
            )
            .map_err(|e| Error::io(dir, std::io::Error::other(e.to_string())))?;
        }
        area.present()
            .map_err(|e| Error::io(dir, std::io::Error::other(e.to_string())))?;
    }
    write_png(&dir.join("sheet.png"), &rgb, sheet_w, sheet_h)?;
    Ok(md)
}

/// The 99.5th percentile of |grid - mesh| (a few outliers do not wash out the map).
fn difference_scale(grid: &Image, mesh: &Image) -> f64 {
    let mut d: Vec<f64> = grid
        .pixels
        .iter()
        .zip(&mesh.pixels)
        .map(|(&a, &b)| (f64::from(a) - f64::from(b)).abs())
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let k = ((d.len() as f64 * 0.995) as usize).min(d.len() - 1);
    let (_, &mut high, _) = d.select_nth_unstable_by(k, f64::total_cmp);
    high
}

/// Blue (negative) - white - red (positive), for t in [-1, 1].
fn diverging(t: f64) -> [u8; 3] {
    let t = t.clamp(-1.0, 1.0);
    let end = if t < 0.0 {
        [0.23, 0.30, 0.75]
    } else {
        [0.70, 0.02, 0.15]
    };
    let a = t.abs();
    end.map(|c| (255.0 * ((1.0 - a) + a * c)).round() as u8)
}

fn put(rgb: &mut [u8], stride: usize, x: usize, y: usize, c: [u8; 3]) {
    let i = 3 * (y * stride + x);
    rgb[i..i + 3].copy_from_slice(&c);
}

fn paint_render(
    rgb: &mut [u8],
    stride: usize,
    (x0, y0): (usize, usize),
    image: &Image,
    display: &Display,
    ev: f64,
) {
    let shown = to_srgb8(image, display, ev);
    for y in 0..image.height {
        for x in 0..image.width {
            let at = 3 * (y * image.width + x);
            put(
                rgb,
                stride,
                x0 + x,
                y0 + y,
                [shown[at], shown[at + 1], shown[at + 2]],
            );
        }
    }
}

fn paint_difference(
    rgb: &mut [u8],
    stride: usize,
    (x0, y0): (usize, usize),
    grid: &Image,
    mesh: &Image,
    scale: f64,
) {
    for y in 0..mesh.height {
        for x in 0..mesh.width {
            let (g, m) = (grid.pixel(x, y), mesh.pixel(x, y));
            // The difference of the pixels' means over the channels (their luminance would
            // hide a channel that differs).
            let mean = |c: [f32; 3]| c.iter().map(|&v| f64::from(v)).sum::<f64>() / 3.0;
            let d = mean(g) - mean(m);
            let t = if scale > 0.0 { d / scale } else { 0.0 };
            put(rgb, stride, x0 + x, y0 + y, diverging(t));
        }
    }
}

/// A vertical bar from +scale (top) to -scale, 16 px wide, labelled.
fn paint_scale_bar(
    rgb: &mut [u8],
    stride: usize,
    (x0, y0): (usize, usize),
    height: usize,
    scale: f64,
) -> Result<()> {
    let height = height.max(2);
    for y in 0..height {
        let t = 1.0 - 2.0 * y as f64 / (height - 1) as f64;
        for x in 0..16 {
            put(rgb, stride, x0 + x, y0 + y, diverging(t));
        }
    }
    let rows = rgb.len() / (3 * stride);
    let area = BitMapBackend::with_buffer(rgb, (stride as u32, rows as u32)).into_drawing_area();
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, super::FONT);
    let style = ("sans-serif", 12).into_font().color(&BLACK);
    for (text, y) in [
        (format!("+{scale:.2e}"), y0),
        ("0".to_string(), y0 + height / 2),
        (format!("-{scale:.2e}"), y0 + height - 12),
    ] {
        area.draw_text(&text, &style, (x0 as i32 + 20, y as i32))
            .map_err(|e| Error::io(Path::new("scale bar"), std::io::Error::other(e.to_string())))?;
    }
    area.present()
        .map_err(|e| Error::io(Path::new("scale bar"), std::io::Error::other(e.to_string())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_difference_colours_run_from_white_to_red() {
        assert_eq!(diverging(0.0), [255; 3]);
        assert_eq!(diverging(1.0), [179, 5, 38]);
    }
}
