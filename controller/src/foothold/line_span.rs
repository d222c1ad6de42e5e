//! How far a line foothold reaches along its line: the sole's chord, cut to what the
//! evidence spans along it (the foothold's ends so far, the CoPs), with an end that comes
//! near the sole's own taken out to it.

use crate::polygon::ConvexPolygon;
use nalgebra::Vector2;

/// The chord of `sole` along the line through `point` along `direction`, clipped to the
/// span of `points` projected onto it; a clipped end within `to_sole_end` of the chord's
/// own end goes out to it. Empty when `points` is.
pub fn line_spanning<'a>(
    sole: &ConvexPolygon,
    point: &Vector2<f64>,
    direction: &Vector2<f64>,
    points: impl IntoIterator<Item = &'a Vector2<f64>>,
    to_sole_end: f64,
) -> ConvexPolygon {
    let Some(d) = direction.try_normalize(1e-12) else {
        return ConvexPolygon::default();
    };
    let along = |p: &Vector2<f64>| (p - point).dot(&d);
    let (mut lo, mut hi) = points
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(along(p)), hi.max(along(p)))
        });
    if lo > hi {
        return ConvexPolygon::default();
    }
    let chord = sole.chord(point, &d);
    for p in chord.vertices() {
        let s = along(p);
        if s < lo && s > lo - to_sole_end {
            lo = s;
        }
        if s > hi && s < hi + to_sole_end {
            hi = s;
        }
    }
    chord.clipped_along(point, &d, lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::super::test_sole as sole;

    fn x_extent(p: &ConvexPolygon) -> (f64, f64) {
        let x: Vec<f64> = p.vertices().iter().map(|v| v.x).collect();
        (x[0].min(x[1]), x[0].max(x[1]))
    }

    /// A line along x at y = 1 cm, over points from the heel to the ankle and from near
    /// the toe: the first keeps its end at the ankle, the second goes out to both ends.
    #[test]
    fn keeps_the_span_of_its_points_and_reaches_a_near_sole_end() {
        let point = Vector2::new(0.0, 0.01);
        let x = Vector2::new(1.0, 0.0);
        let heel_to_ankle = [Vector2::new(-0.0905, 0.0), Vector2::new(0.002, 0.03)];
        let l = line_spanning(&sole(), &point, &x, &heel_to_ankle, 0.04);
        let (lo, hi) = x_extent(&l);
        assert!(
            (lo + 0.0905).abs() < 1e-9 && (hi - 0.002).abs() < 1e-9,
            "{lo} {hi}"
        );
        assert!(l.vertices().iter().all(|v| (v.y - 0.01).abs() < 1e-9));
        let near_toe = [Vector2::new(-0.06, 0.0), Vector2::new(0.14, 0.0)];
        let (lo, hi) = x_extent(&line_spanning(&sole(), &point, &x, &near_toe, 0.04));
        assert!(
            (lo + 0.0905).abs() < 1e-9 && (hi - 0.1725).abs() < 1e-9,
            "{lo} {hi}"
        );
        assert!(line_spanning(&sole(), &point, &x, &[], 0.04).is_empty());
    }
}
