//! Scattered samples (points with values, no cells) turned into a tetrahedral field whose
//! value is linear in each tet, and zero outside the samples' hull (no tet there).
//!
//! - Equal points are merged first; the merged node carries the mean of their values.
//! - [`Arrangement::Volume`]: the 3D Delaunay tetrahedralisation of the points
//!   ([`delaunay`]); the field is the piecewise linear interpolant of the samples.
//! - [`Arrangement::Layers`]: points on a few horizontal planes (stations, soundings,
//!   borehole logs) are triangulated per layer in 2D ([`layers`]), each layer's value is
//!   interpolated onto one common triangulation, and the layers are stacked into prisms.
//! - [`Arrangement::Slab`]: points on one plane become a slab of a given thickness.

pub mod delaunay;
pub mod layers;
pub mod order;

use std::time::Instant;

use glam::DVec3;

use crate::geometry::{Bounds, orient3d};

/// How samples become cells.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Arrangement {
    /// Layers if the points lie on a few horizontal planes, a slab if on one plane, else
    /// the 3D Delaunay tetrahedralisation.
    #[default]
    Auto,
    /// 3D Delaunay tetrahedralisation.
    Volume,
    /// Per-layer 2D triangulations stacked into prisms.
    Layers,
    /// One plane of points extruded into a slab.
    Slab,
}

/// How a layer's value is carried onto the common triangulation.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Natural-neighbour (Sibson) coordinates: C1 away from the samples, exact for linear
    /// fields.
    #[default]
    Natural,
    /// Barycentric in the layer's Delaunay triangle: C0, exact for linear fields.
    Barycentric,
}

/// Choices for [`build`].
#[derive(Debug, Clone, Copy, Default)]
pub struct ScatterOptions {
    pub arrangement: Arrangement,
    pub interpolation: Interpolation,
    /// Thickness of a slab; default 1/20 of the samples' largest extent.
    pub slab_thickness: Option<f64>,
}

/// Why samples give no field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScatterError {
    #[error("{0}")]
    Delaunay(#[from] delaunay::DelaunayError),
    #[error("{0}")]
    Layers(String),
    #[error("{count} samples but {values} values")]
    Mismatch { count: usize, values: usize },
}

/// What [`build`] did.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ScatterReport {
    pub samples: usize,
    /// Samples merged into an equal earlier one.
    pub duplicates: usize,
    pub arrangement: Arrangement,
    /// Horizontal layers (Layers), or 0.
    pub layers: usize,
    /// Thickness of the slab (Slab), or 0.
    pub slab_thickness: f64,
    pub nodes: usize,
    pub tets: usize,
    /// Volume covered by the tets: the convex hull for Volume.
    pub hull_volume: f64,
    /// Layers: nodes of the common triangulation on all layers.
    pub layer_nodes: usize,
    /// Layers: of those, nodes outside their layer's hull (no value there).
    pub undefined_layer_nodes: usize,
    /// Why this arrangement (asked for, or what auto found).
    pub reason: String,
    pub seconds: f64,
}

impl std::fmt::Display for ScatterReport {
    /// How the samples became the mesh, in four lines.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "samples: {} points, {} duplicates merged (their values averaged)",
            self.samples, self.duplicates
        )?;
        writeln!(f, "  arranged as {:?}: {}", self.arrangement, self.reason)?;
        match self.arrangement {
            Arrangement::Layers => writeln!(
                f,
                "  {} horizontal layers, each triangulated and interpolated onto a common triangulation ({} of its nodes outside a layer's hull: prisms there left out)",
                self.layers, self.undefined_layer_nodes
            )?,
            Arrangement::Slab => writeln!(
                f,
                "  one plane: a slab {:.6e} thick (--slab-thickness)",
                self.slab_thickness
            )?,
            _ => writeln!(
                f,
                "  3D Delaunay tetrahedralisation; linear in each tet, 0 outside the hull"
            )?,
        }
        write!(
            f,
            "  {} nodes, {} tets, volume {:.6e}, built in {:.3} s",
            self.nodes, self.tets, self.hull_volume, self.seconds
        )
    }
}

/// A tetrahedral field built from samples.
#[derive(Debug, Clone)]
pub struct ScatterField {
    pub nodes: Vec<DVec3>,
    /// Positive tets.
    pub tets: Vec<[u32; 4]>,
    pub values: Vec<f64>,
    pub report: ScatterReport,
}

/// Distinct points with the mean value of the samples at each.
struct Merged {
    points: Vec<DVec3>,
    values: Vec<f64>,
    duplicates: usize,
}

/// Merges equal points (exactly equal coordinates), averaging their values.
fn merge_duplicates(points: &[DVec3], values: &[f64]) -> Merged {
    let key = |p: DVec3| p.to_array().map(f64::to_bits);
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.sort_unstable_by_key(|&i| key(points[i as usize]));
    let mut merged = Merged {
        points: Vec::with_capacity(points.len()),
        values: Vec::with_capacity(points.len()),
        duplicates: 0,
    };
    let mut i = 0;
    while i < order.len() {
        let p = points[order[i] as usize];
        let mut j = i;
        let mut sum = 0.0;
        while j < order.len() && points[order[j] as usize] == p {
            sum += values[order[j] as usize];
            j += 1;
        }
        merged.points.push(p);
        merged.values.push(sum / (j - i) as f64);
        merged.duplicates += j - i - 1;
        i = j;
    }
    merged
}

/// The distinct z values of `points`, ascending, if the points lie on few of them: at least
/// 2 levels, at least 3 points on every level and 4 on average.
fn horizontal_levels(points: &[DVec3]) -> Option<Vec<f64>> {
    let mut z: Vec<f64> = points.iter().map(|p| p.z).collect();
    z.sort_unstable_by(f64::total_cmp);
    let mut levels: Vec<(f64, usize)> = Vec::new();
    for v in z {
        match levels.last_mut() {
            Some((level, count)) if *level == v => *count += 1,
            _ => levels.push((v, 1)),
        }
    }
    let layered =
        levels.len() >= 2 && levels.len() * 4 <= points.len() && levels.iter().all(|l| l.1 >= 3);
    layered.then(|| levels.into_iter().map(|l| l.0).collect())
}

/// Builds the tetrahedral field of samples `points` with `values`.
pub fn build(
    points: &[DVec3],
    values: &[f64],
    options: &ScatterOptions,
) -> Result<ScatterField, ScatterError> {
    let start = Instant::now();
    if points.len() != values.len() {
        return Err(ScatterError::Mismatch {
            count: points.len(),
            values: values.len(),
        });
    }
    if let Some(index) = points.iter().position(|p| !p.is_finite()) {
        return Err(delaunay::DelaunayError::NonFinite {
            index,
            point: points[index],
        }
        .into());
    }
    // -0.0 + 0.0 = +0.0: equal points compare equal bit for bit from here on.
    let points: Vec<DVec3> = points.iter().map(|&p| p + DVec3::ZERO).collect();
    let merged = merge_duplicates(&points, values);
    let mut report = ScatterReport {
        samples: points.len(),
        duplicates: merged.duplicates,
        ..ScatterReport::default()
    };
    let extent = Bounds::from_points(&merged.points).diagonal().max_element();
    let planar = layers::coplanar(&merged.points);
    let levels = horizontal_levels(&merged.points);
    let slab = || {
        let thickness = options.slab_thickness.unwrap_or(extent / 20.0);
        layers::slab(&merged.points, &merged.values, thickness).map(|f| (f, thickness))
    };
    let stack = |levels: &[f64]| {
        layers::stack(
            &merged.points,
            &merged.values,
            levels,
            options.interpolation,
        )
    };
    let volume = || -> Result<ScatterField, ScatterError> {
        if layers::collinear(&merged.points) {
            let n = merged.points.len();
            return Err(if n < 3 {
                delaunay::DelaunayError::TooFewPoints(n)
            } else {
                delaunay::DelaunayError::Collinear(n)
            }
            .into());
        }
        if planar {
            return Err(ScatterError::Layers(format!(
                "the {} distinct points lie in one plane (within {:e} of their extent): 3D Delaunay would give flat tets; use a slab",
                merged.points.len(),
                layers::PLANAR_TOLERANCE
            )));
        }
        let dt = delaunay::tetrahedralize(&merged.points)?;
        Ok(ScatterField {
            nodes: merged.points.clone(),
            tets: dt.tets,
            values: merged.values.clone(),
            report: ScatterReport::default(),
        })
    };
    let no_layers = || {
        ScatterError::Layers(
            "the samples do not lie on horizontal layers (2 or more z values, each shared by 3 or more points, 4 or more on average)"
                .to_string(),
        )
    };
    let (arrangement, reason, mut field) = match options.arrangement {
        Arrangement::Slab => {
            let (field, thickness) = slab()?;
            report.slab_thickness = thickness;
            (Arrangement::Slab, "asked for".to_string(), field)
        }
        Arrangement::Layers => {
            let levels = levels.ok_or_else(no_layers)?;
            report.layers = levels.len();
            (
                Arrangement::Layers,
                "asked for".to_string(),
                stack(&levels)?,
            )
        }
        Arrangement::Volume => (Arrangement::Volume, "asked for".to_string(), volume()?),
        Arrangement::Auto if planar => {
            let (field, thickness) = slab()?;
            report.slab_thickness = thickness;
            let reason = "the points lie in one plane".to_string();
            (Arrangement::Slab, reason, field)
        }
        Arrangement::Auto => match levels.map(|levels| (levels.len(), stack(&levels))) {
            // Layers whose hulls differ much leave much undefined: a volume serves better.
            Some((count, Ok(field)))
                if !field.tets.is_empty()
                    && 4 * field.report.undefined_layer_nodes <= field.report.layer_nodes =>
            {
                report.layers = count;
                let reason = format!("the points lie on {count} horizontal levels");
                (Arrangement::Layers, reason, field)
            }
            Some((count, Ok(field))) => {
                let reason = format!(
                    "the points lie on {count} horizontal levels, but {} of the {} layer nodes fall outside their layer's hull",
                    field.report.undefined_layer_nodes, field.report.layer_nodes
                );
                (Arrangement::Volume, reason, volume()?)
            }
            Some((count, Err(e))) => {
                let reason = format!("the points lie on {count} horizontal levels, but {e}");
                (Arrangement::Volume, reason, volume()?)
            }
            None => (
                Arrangement::Volume,
                "the points are neither on one plane nor on horizontal levels".to_string(),
                volume()?,
            ),
        },
    };
    if field.tets.is_empty() {
        return Err(ScatterError::Layers(format!(
            "the {} samples give no cells ({arrangement:?}: {reason})",
            points.len()
        )));
    }
    report.arrangement = arrangement;
    report.reason = reason;
    report.layer_nodes = field.report.layer_nodes;
    report.undefined_layer_nodes = field.report.undefined_layer_nodes;
    report.nodes = field.nodes.len();
    report.tets = field.tets.len();
    report.hull_volume = field
        .tets
        .iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|i| field.nodes[i as usize]);
            orient3d(a, b, c, d) / 6.0
        })
        .sum();
    report.seconds = start.elapsed().as_secs_f64();
    field.report = report;
    Ok(field)
}
