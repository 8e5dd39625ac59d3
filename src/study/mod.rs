//! Studies made of many renders: the error of the two-pass method and of the path tracer
//! against run time ([`converge`]), and a mesh field against voxel-grid versions of it
//! ([`compare`]). Each drives [`crate::renderer::Renderer`] and writes its tables and plots.

pub mod compare;
pub mod converge;

/// The font of plots and image captions (DejaVu Sans, embedded).
use crate::legend::FONT;
