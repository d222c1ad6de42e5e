//! Whether the swing foot can reach a pose from the stance foot, and whether the step
//! fits its double support.

use scenario::FootholdKind;

use crate::foothold_expectation::{double_support_ok, Expectation};
use crate::parameters::PlannerParameters;
use crate::types::{FootPose, Side};

/// The reach limit a step breaks, with the step's value and the limit, formatted only
/// when shown: the search checks millions of candidates and needs only the verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReachError {
    TooLong { dx: f64, limit: f64 },
    TooFarBack { back: f64, limit: f64 },
    TooWide { width: f64, limit: f64 },
    TooNarrow { width: f64, limit: f64 },
    TurnTooLarge { dyaw: f64, limit: f64 },
    ToeInTooLarge { toe_in: f64, limit: f64 },
    TooHigh { dz: f64, limit: f64 },
}

impl std::fmt::Display for ReachError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            ReachError::TooLong { dx, limit } => {
                write!(f, "{dx:.2} m forward exceeds max_step_length {limit:.2} m")
            }
            ReachError::TooFarBack { back, limit } => {
                write!(f, "{back:.2} m back exceeds max_step_back {limit:.2} m")
            }
            ReachError::TooWide { width, limit } => {
                write!(f, "step width {width:.2} m exceeds max_step_width {limit:.2} m")
            }
            ReachError::TooNarrow { width, limit } => write!(
                f,
                "step width {width:.2} m is below min_step_width {limit:.2} m (feet would cross or collide)"
            ),
            ReachError::TurnTooLarge { dyaw, limit } => {
                write!(f, "turn of {dyaw:.2} rad exceeds max_step_yaw {limit:.2} rad")
            }
            ReachError::ToeInTooLarge { toe_in, limit } => write!(
                f,
                "toe-in of {toe_in:.2} rad exceeds max_step_toe_in {limit:.2} rad"
            ),
            ReachError::TooHigh { dz, limit } => {
                write!(f, "height change {dz:.2} m exceeds max_step_height {limit:.2} m")
            }
        }
    }
}

/// Checks the step of `side` to `to` while the other foot stands at
/// `stance`; gives the limit it breaks when it is out of reach.
pub fn check_reach(
    stance: &FootPose,
    side: Side,
    to: &FootPose,
    p: &PlannerParameters,
) -> Result<(), ReachError> {
    let (dx, dy, dyaw) = stance.relative(to);
    let width = side.sign() * dy;
    let toe_in = -side.sign() * dyaw;
    let dz = to.z - stance.z;
    let eps = 1e-9;
    if dx > p.max_step_length + eps {
        Err(ReachError::TooLong {
            dx,
            limit: p.max_step_length,
        })
    } else if -dx > p.max_step_back + eps {
        Err(ReachError::TooFarBack {
            back: -dx,
            limit: p.max_step_back,
        })
    } else if width > p.max_step_width + eps {
        Err(ReachError::TooWide {
            width,
            limit: p.max_step_width,
        })
    } else if width < p.min_step_width - eps {
        Err(ReachError::TooNarrow {
            width,
            limit: p.min_step_width,
        })
    } else if dyaw.abs() > p.max_step_yaw + eps {
        Err(ReachError::TurnTooLarge {
            dyaw,
            limit: p.max_step_yaw,
        })
    } else if toe_in > p.max_step_toe_in + eps {
        Err(ReachError::ToeInTooLarge {
            toe_in,
            limit: p.max_step_toe_in,
        })
    } else if dz.abs() > p.max_step_height + eps {
        Err(ReachError::TooHigh {
            dz,
            limit: p.max_step_height,
        })
    } else {
        Ok(())
    }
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
            let err = inward(p.max_step_toe_in + 0.01).unwrap_err().to_string();
            assert!(err.contains("max_step_toe_in"), "{side:?}: {err}");
            // turning out as far as max_step_yaw is fine
            assert!(inward(-(p.max_step_yaw - 0.01)).is_ok(), "{side:?}");
            assert!(inward(-(p.max_step_yaw + 0.01)).is_err(), "{side:?}");
        }
    }
}
