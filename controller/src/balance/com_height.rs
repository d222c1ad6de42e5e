//! The CoM height set-point: the height the robot stood at when the controller took it
//! (less `com_height_drop`), but never higher above the lowest foot in contact than it
//! stood above its feet less `com_height_reserve`, so a stance leg is not stretched
//! straight. It follows changes with a first-order lag, so a foot leaving or reaching
//! higher ground does not jump it.

/// The set-point and what it was set from.
#[derive(Clone, Copy, Debug)]
pub struct ComHeight {
    /// The standing height, lowered [m, world z].
    standing: f64,
    /// How high the CoM stood above the feet [m].
    above_feet: f64,
    /// The mean sole height it stood on [m, world z].
    feet_z: f64,
    set_point: f64,
}

impl ComHeight {
    /// From the CoM height and the mean sole height when the controller takes the robot.
    pub fn new(com_z: f64, feet_z: f64, drop: f64) -> Self {
        let standing = com_z - drop;
        Self {
            standing,
            above_feet: com_z - feet_z,
            feet_z,
            set_point: standing,
        }
    }

    /// Advance by `dt` with the lowest sole in contact (none: keep the last cap).
    pub fn update(
        &mut self,
        dt: f64,
        lowest_support_z: Option<f64>,
        reserve: f64,
        time_constant: f64,
    ) -> f64 {
        let Some(z) = lowest_support_z else {
            return self.set_point;
        };
        let target = self.standing.min(z + self.above_feet - reserve);
        let alpha = (dt / time_constant.max(dt)).min(1.0);
        self.set_point += (target - self.set_point) * alpha;
        self.set_point
    }

    pub fn feet_z(&self) -> f64 {
        self.feet_z
    }

    pub fn set_point(&self) -> f64 {
        self.set_point
    }
}

/// Whether a walk steps up: a planned sole more than `step_up` above the feet the robot
/// stood on.
pub fn steps_up(
    stood_z: f64,
    planned_soles_z: impl IntoIterator<Item = f64>,
    step_up: f64,
) -> bool {
    planned_soles_z.into_iter().any(|z| z - stood_z > step_up)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settle(h: &mut ComHeight, z: Option<f64>, reserve: f64) -> f64 {
        for _ in 0..3000 {
            h.update(1e-3, z, reserve, 0.2);
        }
        h.set_point()
    }

    #[test]
    fn on_the_ground_it_stood_on_the_com_keeps_the_reserve() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        assert!((settle(&mut h, Some(0.0), 0.04) - 1.13).abs() < 1e-6);
    }

    #[test]
    fn on_higher_ground_it_returns_to_the_standing_height_and_no_higher() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        settle(&mut h, Some(0.0), 0.04);
        // both feet on stones 8 cm up: the standing height is below the cap
        assert!((settle(&mut h, Some(0.08), 0.04) - 1.17).abs() < 1e-6);
        // one foot back down: the cap again
        assert!((settle(&mut h, Some(0.0), 0.04) - 1.13).abs() < 1e-6);
    }

    #[test]
    fn the_set_point_lags_and_holds_without_contact() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        let first = h.update(1e-3, Some(0.0), 0.04, 0.2);
        // one tick of a 0.2 s lag moves 1/200 of the 4 cm
        assert!((first - (1.17 - 0.04 / 200.0)).abs() < 1e-9);
        let held = h.update(1e-3, None, 0.04, 0.2);
        assert_eq!(held, first);
    }

    #[test]
    fn a_walk_onto_stones_steps_up_and_a_flat_or_downhill_one_does_not() {
        assert!(steps_up(0.0, [0.0, 0.079, 0.06], 0.03));
        assert!(!steps_up(0.0, [0.0, 0.02, -0.3], 0.03));
        assert!(!steps_up(0.0, [], 0.03));
    }

    #[test]
    fn the_drop_lowers_the_standing_height() {
        let mut h = ComHeight::new(1.17, 0.0, 0.02);
        assert!((settle(&mut h, Some(0.1), 0.04) - 1.15).abs() < 1e-6);
    }
}
