//! How far a foot has turned down on one side of a line of rotation (the foot-drop
//! check before a crop, as in IHMC's partial-foothold cropper): a foot tipping off an
//! edge keeps turning, one settling onto its foothold turns a degree or two and stops.

use nalgebra::{UnitQuaternion, Vector2, Vector3};

/// The sole's orientation (world) when this measurement began, and now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoleTurn {
    pub since: UnitQuaternion<f64>,
    pub now: UnitQuaternion<f64>,
}

impl SoleTurn {
    /// How far the sole point `reach` from the line of rotation towards `towards` (a
    /// sole-plane direction) has dropped since `since` [m]; negative when it rose.
    pub fn drop_towards(&self, towards: &Vector2<f64>, reach: f64) -> f64 {
        let n = towards.norm();
        if n < 1e-12 {
            return 0.0;
        }
        let v = Vector3::new(towards.x, towards.y, 0.0) * (reach / n);
        (self.since * v).z - (self.now * v).z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rolled 0.1 rad about x (right-handed), the sole's +y side rises and its -y side
    /// drops by `reach` · sin 0.1; along the axis nothing moves.
    #[test]
    fn a_roll_drops_one_side_and_lifts_the_other() {
        let turn = SoleTurn {
            since: UnitQuaternion::identity(),
            now: UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0),
        };
        let d = 0.15 * 0.1f64.sin();
        assert!((turn.drop_towards(&Vector2::new(0.0, -1.0), 0.15) - d).abs() < 1e-12);
        assert!((turn.drop_towards(&Vector2::new(0.0, 1.0), 0.15) + d).abs() < 1e-12);
        assert!(turn.drop_towards(&Vector2::new(1.0, 0.0), 0.15).abs() < 1e-12);
    }

    /// Only the turn since the reference counts, not the tilt the foot started with.
    #[test]
    fn a_foot_that_landed_tilted_has_not_dropped() {
        let tilted = UnitQuaternion::from_euler_angles(0.0, 0.2, 0.3);
        let turn = SoleTurn {
            since: tilted,
            now: tilted,
        };
        for towards in [Vector2::new(1.0, 0.0), Vector2::new(0.0, -1.0)] {
            assert!(turn.drop_towards(&towards, 0.15).abs() < 1e-12);
        }
    }
}
