//! Fitting a line to the CoP history (paper §III, Fig. 4): when the terrain says the
//! foothold is a line, the measured CoPs lie on it. A weighted total-least-squares fit
//! (principal axis of the weighted covariance) trusts newer samples more, and, unlike a
//! y-on-x regression, works for lines along any direction of the foot.

use nalgebra::{Matrix2, Vector2};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    pub point: Vector2<f64>,
    pub direction: Vector2<f64>,
    /// RMS distance of the samples from the line [m].
    pub rms_residual: f64,
    /// Extent of the samples along the line [m].
    pub length: f64,
}

/// Weighted TLS fit of `samples` (oldest first); sample k of n has weight
/// `decay^(n-1-k)`, so the newest weighs 1. Needs two distinct points.
pub fn fit_line(samples: &[Vector2<f64>], decay: f64) -> Option<LineFit> {
    let n = samples.len();
    if n < 2 {
        return None;
    }
    let decay = decay.clamp(1e-6, 1.0);
    let mut w_sum = 0.0;
    let mut mean = Vector2::zeros();
    let mut w = 1.0;
    for p in samples.iter().rev() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return None;
        }
        mean += p * w;
        w_sum += w;
        w *= decay;
    }
    mean /= w_sum;
    let mut cov = Matrix2::zeros();
    let mut w = 1.0;
    for p in samples.iter().rev() {
        let d = p - mean;
        cov += d * d.transpose() * w;
        w *= decay;
    }
    cov /= w_sum;
    let eig = cov.symmetric_eigen();
    let (major, minor) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    if eig.eigenvalues[major] < 1e-12 {
        return None;
    }
    let direction = eig.eigenvectors.column(major).into_owned().normalize();
    let (lo, hi) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let s = (p - mean).dot(&direction);
            (lo.min(s), hi.max(s))
        });
    Some(LineFit {
        point: mean,
        direction,
        rms_residual: eig.eigenvalues[minor].max(0.0).sqrt(),
        length: hi - lo,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CoPs along a line across the foot (along y): y-on-x regression would fail here.
    #[test]
    fn recovers_a_line_along_the_foot_y_axis() {
        let samples: Vec<_> = (0..50)
            .map(|k| {
                let s = k as f64 / 49.0 - 0.5;
                let noise = if k % 2 == 0 { 1e-4 } else { -1e-4 };
                Vector2::new(0.03 + noise, 0.12 * s)
            })
            .collect();
        let fit = fit_line(&samples, 0.99).unwrap();
        assert!(fit.direction.x.abs() < 1e-2);
        assert!((fit.point.x - 0.03).abs() < 1e-3);
        assert!(fit.rms_residual < 2e-4);
    }

    #[test]
    fn newer_samples_win() {
        // old samples on y = 0.02, newer ones on y = 0
        let mut s: Vec<_> = (0..100)
            .map(|k| Vector2::new(k as f64 * 1e-3, 0.02))
            .collect();
        s.extend((0..100).map(|k| Vector2::new(k as f64 * 1e-3, 0.0)));
        let fit = fit_line(&s, 0.95).unwrap();
        assert!(fit.point.y.abs() < 1e-3, "{:?}", fit.point);
        assert!(fit_line(&s[..1], 0.9).is_none());
    }
}
