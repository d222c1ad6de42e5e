//! Moving a line foothold that is walked on unexplored onto the measured CoP. On a line
//! contact the CoP can be nowhere but on the line, so a CoP that stays beside the
//! expected line says where the real one is (paper §III's map error, found without
//! exploring). Only the offset across the line moves: a short CoP history along it says
//! little about its direction.

use crate::polygon::ConvexPolygon;
use nalgebra::Vector2;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineWatchSettings {
    /// The newest CoP samples the offset is taken over (1 kHz ticks).
    pub window: usize,
    /// The line moves when the CoPs' mean is at least this far across it [m] ...
    pub min_offset: f64,
    /// ... and they lie within this RMS of their mean across it [m] (the sim's force
    /// sensor noise spreads a CoP on a line about 1 mm).
    pub max_spread: f64,
}

impl Default for LineWatchSettings {
    fn default() -> Self {
        Self {
            window: 30,
            min_offset: 0.004,
            max_spread: 0.002,
        }
    }
}

/// The shift (sole frame, across the line) that puts `line`, a foothold of two vertices,
/// through the mean of `cops`; `None` when they are too few, too near it or disagree.
pub fn shift_to_cops(
    settings: &LineWatchSettings,
    line: &ConvexPolygon,
    cops: &[Vector2<f64>],
) -> Option<Vector2<f64>> {
    let v = line.vertices();
    if v.len() != 2 || cops.len() < settings.window.max(1) {
        return None;
    }
    let along = (v[1] - v[0]).try_normalize(1e-9)?;
    let normal = Vector2::new(-along.y, along.x);
    let recent = &cops[cops.len() - settings.window.max(1)..];
    let n = recent.len() as f64;
    let across = |p: &Vector2<f64>| (p - v[0]).dot(&normal);
    let mean = recent.iter().map(across).sum::<f64>() / n;
    let spread = (recent
        .iter()
        .map(|p| (across(p) - mean).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    (mean.abs() >= settings.min_offset && spread <= settings.max_spread).then(|| normal * mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_along_x() -> ConvexPolygon {
        ConvexPolygon::hull(&[Vector2::new(-0.09, 0.0), Vector2::new(0.137, 0.0)])
    }

    /// CoPs along x, `y` across, with a deterministic ±`noise` zig-zag.
    fn cops(y: f64, noise: f64, n: usize) -> Vec<Vector2<f64>> {
        (0..n)
            .map(|i| {
                let s = if i % 2 == 0 { noise } else { -noise };
                Vector2::new(-0.05 + 0.002 * i as f64, y + s)
            })
            .collect()
    }

    #[test]
    fn cops_beside_the_line_move_it_onto_them() {
        let s = LineWatchSettings::default();
        let shift = shift_to_cops(&s, &line_along_x(), &cops(-0.0125, 0.001, 40)).unwrap();
        assert!(
            (shift - Vector2::new(0.0, -0.0125)).norm() < 1e-9,
            "{shift}"
        );
    }

    #[test]
    fn cops_on_the_line_or_scattered_or_too_few_leave_it() {
        let s = LineWatchSettings::default();
        let line = line_along_x();
        assert_eq!(shift_to_cops(&s, &line, &cops(0.002, 0.001, 40)), None);
        assert_eq!(shift_to_cops(&s, &line, &cops(-0.0125, 0.01, 40)), None);
        assert_eq!(shift_to_cops(&s, &line, &cops(-0.0125, 0.001, 10)), None);
    }

    /// Only the newest `window` samples count: the line follows where the CoP is now.
    #[test]
    fn only_the_newest_cops_count() {
        let s = LineWatchSettings::default();
        let mut c = cops(0.03, 0.0, 100);
        c.extend(cops(-0.01, 0.0005, 30));
        let shift = shift_to_cops(&s, &line_along_x(), &c).unwrap();
        assert!((shift.y + 0.01).abs() < 1e-9, "{shift}");
    }

    /// A yawed line moves along its own normal.
    #[test]
    fn a_yawed_line_moves_across_itself() {
        let s = LineWatchSettings::default();
        let (c, sn) = (0.3_f64.cos(), 0.3_f64.sin());
        let line = ConvexPolygon::hull(&[
            Vector2::new(-0.09 * c, -0.09 * sn),
            Vector2::new(0.13 * c, 0.13 * sn),
        ]);
        let normal = Vector2::new(-sn, c);
        let pts: Vec<_> = (0..30)
            .map(|i| Vector2::new(c, sn) * (0.003 * i as f64 - 0.04) + normal * 0.008)
            .collect();
        let shift = shift_to_cops(&s, &line, &pts).unwrap();
        assert!((shift - normal * 0.008).norm() < 1e-9, "{shift}");
    }
}
