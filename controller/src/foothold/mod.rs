//! Foothold exploration and detection (paper §III; DESIGN §4, steps 1-8).

pub mod contact_points;
pub mod cop_grid;
pub mod crop;
pub mod estimator;
pub mod explore;
pub mod foot_drop;
pub mod landing;
pub mod line_fit;
pub mod line_from_rocking;
pub mod line_of_rotation;
pub mod line_shift;
pub mod line_span;
pub mod line_watch;
pub mod post_fit;
pub mod rotation_geometric;
pub mod rotation_velocity;

pub use estimator::{
    ExplorationPhase, FootMeasurement, FootholdEstimator, FootholdEstimatorSettings,
    FootholdUpdate, RotationDetectors,
};

/// The sole rectangle the foothold tests explore on (Atlas's contact box).
#[cfg(test)]
pub(crate) fn test_sole() -> crate::polygon::ConvexPolygon {
    use nalgebra::Vector2;
    crate::polygon::ConvexPolygon::hull(&[
        Vector2::new(-0.0905, 0.0669),
        Vector2::new(-0.0905, -0.0669),
        Vector2::new(0.1725, 0.0669),
        Vector2::new(0.1725, -0.0669),
    ])
}

/// An axis-aligned square of half side `half` centred on (`cx`, `cy`): a post in the
/// tests.
#[cfg(test)]
pub(crate) fn test_square(cx: f64, cy: f64, half: f64) -> crate::polygon::ConvexPolygon {
    use nalgebra::Vector2;
    crate::polygon::ConvexPolygon::hull(&[
        Vector2::new(cx - half, cy - half),
        Vector2::new(cx + half, cy - half),
        Vector2::new(cx + half, cy + half),
        Vector2::new(cx - half, cy + half),
    ])
}
