//! Swing and transfer times, and swing height, of one step.

use scenario::TerrainGeometry;

use crate::parameters::PlannerParameters;
use crate::types::FootPose;

/// Swing time from the quality of the stance foothold (0..1): the nominal
/// swing on a full stance, faster on a poor one, because a short swing keeps
/// the ICP from leaving a small stance foothold the wrong way (paper Fig. 5).
pub fn swing_time(stance_quality: f64, p: &PlannerParameters) -> f64 {
    let q = stance_quality.clamp(0.0, 1.0);
    p.fast_swing_time + (p.swing_time - p.fast_swing_time) * q
}

/// Transfer time: nominal.
pub fn transfer_time(p: &PlannerParameters) -> f64 {
    p.transfer_time
}

/// Swing apex height above the higher end: the nominal height, raised to
/// clear the highest terrain along the straight path between the two soles.
pub fn swing_height(
    terrain: &TerrainGeometry,
    from: &FootPose,
    to: &FootPose,
    p: &PlannerParameters,
) -> f64 {
    let top = from.z.max(to.z);
    let mut highest = top;
    let n = 16;
    for k in 1..n {
        let t = k as f64 / n as f64;
        let x = from.x + t * (to.x - from.x);
        let y = from.y + t * (to.y - from.y);
        if let Some((z, _)) = terrain.height_at(x, y) {
            highest = highest.max(z);
        }
    }
    p.swing_height + (highest - top)
}
