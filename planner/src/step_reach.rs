//! Whether the swing foot can reach a pose from the stance foot, and whether the step
//! fits its double support.

use scenario::FootholdKind;

use crate::foothold_expectation::{double_support_ok, Expectation};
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
    let toe_in = -side.sign() * dyaw;
    if toe_in > p.max_step_toe_in + 1e-9 {
        return Err(format!(
            "toe-in of {toe_in:.2} rad exceeds max_step_toe_in {:.2} rad",
            p.max_step_toe_in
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

/// Why a step does not fit its double support.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Misfit {
    /// Out of the leg's reach, or too long for a poor stance or a line.
    Reach,
    /// The two footholds together are too small to regain balance on.
    Support,
}

/// The step of `side` from `lifted` (expecting `lifted_exp`) to `to` (expecting
/// `to_exp`) while the other foot stands at `stance` (expecting `stance_exp`): in reach,
/// short enough when a line or point is involved, and with a double support large enough.
#[allow(clippy::too_many_arguments)]
pub fn step_fits(
    stance: &FootPose,
    stance_exp: &Expectation,
    lifted: &FootPose,
    lifted_exp: &Expectation,
    side: Side,
    to: &FootPose,
    to_exp: &Expectation,
    p: &PlannerParameters,
) -> Result<(), Misfit> {
    check_reach(stance, side, to, p).map_err(|_| Misfit::Reach)?;
    let poor = |k| matches!(k, FootholdKind::Line | FootholdKind::Point);
    let line = |k| k == FootholdKind::Line;
    let (k_stance, k_new) = (stance_exp.region.kind, to_exp.region.kind);
    if (poor(k_stance) || poor(k_new)) && stance.relative(to).0 > p.max_poor_step_length + 1e-9
        || (line(k_stance) || line(k_new) || line(lifted_exp.region.kind))
            && lifted.distance_xy(to) > p.max_line_swing_length + 1e-9
    {
        return Err(Misfit::Reach);
    }
    double_support_ok(&stance_exp.polygon_world, &to_exp.polygon_world, p)
        .map_err(|_| Misfit::Support)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A foot may turn out by `max_step_yaw` but in only by `max_step_toe_in`, on
    /// either side: toe-in is what runs the hips' yaw into their inward limits.
    #[test]
    fn toe_in_has_its_own_smaller_limit() {
        let p = PlannerParameters::default();
        assert!(p.max_step_toe_in < p.max_step_yaw);
        let stance_right = FootPose::new(0.0, -0.125, 0.0, 0.1);
        let stance_left = FootPose::new(0.0, 0.125, 0.0, 0.1);
        let turned = |stance: &FootPose, side: Side, toe_in: f64| {
            // the left foot turns in clockwise, the right counter-clockwise
            let yaw = stance.yaw - side.sign() * toe_in;
            let at = stance.offset(0.2, side.sign() * 0.25, 0.0);
            FootPose { yaw, ..at }
        };
        for (stance, side) in [(stance_right, Side::Left), (stance_left, Side::Right)] {
            let inward = |a: f64| check_reach(&stance, side, &turned(&stance, side, a), &p);
            assert!(inward(p.max_step_toe_in - 0.01).is_ok(), "{side:?}");
            let err = inward(p.max_step_toe_in + 0.01).unwrap_err();
            assert!(err.contains("max_step_toe_in"), "{side:?}: {err}");
            // turning out as far as max_step_yaw is fine
            assert!(inward(-(p.max_step_yaw - 0.01)).is_ok(), "{side:?}");
            assert!(inward(-(p.max_step_yaw + 0.01)).is_err(), "{side:?}");
        }
    }
}
