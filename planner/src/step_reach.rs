//! Whether the swing foot can reach a pose from the stance foot.

use crate::parameters::PlannerParameters;
use crate::types::{FootPose, Side};

/// Checks the step of `side` to `to` while the other foot stands at
/// `stance`; gives the reason when it is out of reach.
pub fn check_reach(
    stance: &FootPose,
    side: Side,
    to: &FootPose,
    p: &PlannerParameters,
) -> Result<(), String> {
    let (dx, dy, dyaw) = stance.relative(to);
    let width = side.sign() * dy;
    if dx > p.max_step_length + 1e-9 {
        return Err(format!(
            "{dx:.2} m forward exceeds max_step_length {:.2} m",
            p.max_step_length
        ));
    }
    if -dx > p.max_step_back + 1e-9 {
        return Err(format!(
            "{:.2} m back exceeds max_step_back {:.2} m",
            -dx, p.max_step_back
        ));
    }
    if width > p.max_step_width + 1e-9 {
        return Err(format!(
            "step width {width:.2} m exceeds max_step_width {:.2} m",
            p.max_step_width
        ));
    }
    if width < p.min_step_width - 1e-9 {
        return Err(format!(
            "step width {width:.2} m is below min_step_width {:.2} m (feet would cross or collide)",
            p.min_step_width
        ));
    }
    if dyaw.abs() > p.max_step_yaw + 1e-9 {
        return Err(format!(
            "turn of {dyaw:.2} rad exceeds max_step_yaw {:.2} rad",
            p.max_step_yaw
        ));
    }
    let dz = to.z - stance.z;
    if dz.abs() > p.max_step_height + 1e-9 {
        return Err(format!(
            "height change {dz:.2} m exceeds max_step_height {:.2} m",
            p.max_step_height
        ));
    }
    Ok(())
}
