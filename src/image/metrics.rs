//! The error of an image against a reference of the same size, the one definition that the
//! convergence study and the mesh-versus-grid comparison share:
//!   rmse     = sqrt(max(0, mean (image - reference)^2 - noise_variance)),
//!   rel_rmse = rmse / mean(reference),
//!   max_abs  = max |image - reference|,
//!   psnr     = 20 log10(max(reference) / rmse) dB,
//! over all pixels, summed in pixel order. `noise_variance` is the reference's own noise
//! (known when it is the mean of two independent renders), 0 when unknown.
//!
//! A black reference (mean 0) has no relative error: rel_rmse is 0 if the image is black too
//! (rmse 0) and infinite otherwise. psnr is infinite where rmse is 0 or the reference's peak
//! is not above 0.

/// An image's error against a reference.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ImageError {
    pub rmse: f64,
    pub rel_rmse: f64,
    pub max_abs: f64,
    pub psnr: f64,
}

/// The error of `image` against `reference` (equal lengths), `noise_variance` of the
/// reference's noise subtracted from the mean squared difference.
pub fn image_error(image: &[f32], reference: &[f32], noise_variance: f64) -> ImageError {
    assert_eq!(image.len(), reference.len(), "images of one size");
    let n = reference.len().max(1) as f64;
    let mean = mean(reference);
    let peak = reference.iter().copied().fold(0f32, f32::max);
    let mut sum = 0.0;
    let mut max_abs: f64 = 0.0;
    for (&a, &b) in image.iter().zip(reference) {
        let d = f64::from(a) - f64::from(b);
        sum += d * d;
        max_abs = max_abs.max(d.abs());
    }
    let rmse = (sum / n - noise_variance).max(0.0).sqrt();
    let rel_rmse = if mean > 0.0 {
        rmse / mean
    } else if rmse == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let psnr = if rmse > 0.0 && peak > 0.0 {
        20.0 * (f64::from(peak) / rmse).log10()
    } else {
        f64::INFINITY
    };
    ImageError {
        rmse,
        rel_rmse,
        max_abs,
        psnr,
    }
}

/// The mean of an image's pixels (0 for none).
pub fn mean(pixels: &[f32]) -> f64 {
    pixels.iter().map(|&v| f64::from(v)).sum::<f64>() / pixels.len().max(1) as f64
}

/// mean (a - b)^2 over the pixels of two images of the same size.
pub fn mean_squared_difference(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len(), "images of one size");
    a.iter()
        .zip(b)
        .map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2))
        .sum::<f64>()
        / a.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_of_a_known_difference() {
        // Reference mean 2, peak 3; differences (1, -1, 0, 2): mse 6 / 4 = 1.5.
        let reference = [1.0, 3.0, 2.0, 2.0];
        let image = [2.0, 2.0, 2.0, 4.0];
        let e = image_error(&image, &reference, 0.0);
        assert!((e.rmse - 1.5f64.sqrt()).abs() < 1e-15);
        assert!((e.rel_rmse - 1.5f64.sqrt() / 2.0).abs() < 1e-15);
        assert_eq!(e.max_abs, 2.0);
        assert!((e.psnr - 20.0 * (3.0 / 1.5f64.sqrt()).log10()).abs() < 1e-12);
        // The reference's noise is subtracted, never below 0.
        let less = image_error(&image, &reference, 0.5);
        assert!((less.rmse - 1.0).abs() < 1e-15);
        assert_eq!(image_error(&image, &reference, 10.0).rmse, 0.0);
    }

    #[test]
    fn a_black_reference_has_a_stated_relative_error() {
        let black = [0.0f32; 4];
        let same = image_error(&black, &black, 0.0);
        assert_eq!(
            (same.rmse, same.rel_rmse, same.psnr),
            (0.0, 0.0, f64::INFINITY)
        );
        let lit = image_error(&[0.0, 1.0, 0.0, 0.0], &black, 0.0);
        assert_eq!(lit.rmse, 0.5);
        assert_eq!(lit.rel_rmse, f64::INFINITY);
        assert_eq!(lit.psnr, f64::INFINITY, "no peak to compare with");
    }

    #[test]
    fn squared_differences_average_over_pixels() {
        assert_eq!(mean_squared_difference(&[1.0, 2.0], &[1.0, 4.0]), 2.0);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert_eq!(mean(&[]), 0.0);
    }
}
