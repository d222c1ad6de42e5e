//! The CoM height set-point: the height the robot stood at when the controller took it
//! (less `com_height_drop`). On a walk that steps up from there, until a foot first
//! stands on the higher ground, it is also never higher above the lowest foot in contact
//! than the robot stood above its feet less `com_height_reserve`, so a stance leg on the
//! low ground is not stretched straight, and never above the support legs' cap
//! (`balance::leg_stretch`). It follows changes with a first-order lag, slower going up
//! than down, so a foot leaving or reaching higher ground does not jump it.

/// The walking settings it uses (`WalkingSettings::com_height_*`).
#[derive(Clone, Copy, Debug)]
pub struct ComHeightSettings {
    pub reserve: f64,
    pub step_up: f64,
    pub time_constant: f64,
    pub rise_time_constant: f64,
}

/// The set-point and what it was set from.
#[derive(Clone, Copy, Debug)]
pub struct ComHeight {
    /// The standing height, lowered [m, world z].
    standing: f64,
    /// How high the CoM stood above the feet [m].
    above_feet: f64,
    /// The mean sole height it stood on [m, world z].
    feet_z: f64,
    /// A foot has stood on the higher ground: the reserve is over.
    stepped_up: bool,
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
            stepped_up: false,
            set_point: standing,
        }
    }

    /// Advance by `dt` with the lowest and highest soles in contact (none: keep the last
    /// set-point), the heights of the walk's planned soles and the support legs' cap
    /// (`balance::leg_stretch`).
    pub fn update(
        &mut self,
        dt: f64,
        support_z: Option<(f64, f64)>,
        planned_soles_z: impl IntoIterator<Item = f64>,
        leg_cap: Option<f64>,
        settings: &ComHeightSettings,
    ) -> f64 {
        let Some((lowest, highest)) = support_z else {
            return self.set_point;
        };
        if highest - self.feet_z > settings.step_up {
            self.stepped_up = true;
        }
        let reserve =
            if !self.stepped_up && steps_up(self.feet_z, planned_soles_z, settings.step_up) {
                settings.reserve
            } else {
                0.0
            };
        let target = self
            .standing
            .min(lowest + self.above_feet - reserve)
            .min(leg_cap.unwrap_or(f64::INFINITY));
        // Up slower than down: rising straight after a long step pulled a barely loaded
        // leg straight on a post.
        let time_constant = if target > self.set_point {
            settings.rise_time_constant
        } else {
            settings.time_constant
        };
        let alpha = (dt / time_constant.max(dt)).min(1.0);
        self.set_point += (target - self.set_point) * alpha;
        self.set_point
    }

    /// The standing height, lowered by the drop [m, world z].
    pub fn standing(&self) -> f64 {
        self.standing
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

    const SETTINGS: ComHeightSettings = ComHeightSettings {
        reserve: 0.04,
        step_up: 0.03,
        time_constant: 0.2,
        rise_time_constant: 0.2,
    };
    /// A walk from the ground onto stones 8 cm up.
    const ONTO_STONES: [f64; 3] = [0.0, 0.08, 0.08];

    fn settle(h: &mut ComHeight, support: (f64, f64), plan: &[f64]) -> f64 {
        for _ in 0..3000 {
            h.update(1e-3, Some(support), plan.iter().copied(), None, &SETTINGS);
        }
        h.set_point()
    }

    #[test]
    fn before_a_step_up_the_com_keeps_the_reserve() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        assert!((settle(&mut h, (0.0, 0.0), &ONTO_STONES) - 1.13).abs() < 1e-6);
    }

    #[test]
    fn on_flat_ground_it_stays_at_the_standing_height() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        assert!((settle(&mut h, (0.0, 0.0), &[0.0, 0.01, 0.0]) - 1.17).abs() < 1e-6);
    }

    #[test]
    fn once_a_foot_stands_higher_the_reserve_is_over() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        settle(&mut h, (0.0, 0.0), &ONTO_STONES);
        // one foot on a stone, the other still low: back to the standing height
        assert!((settle(&mut h, (0.0, 0.08), &ONTO_STONES) - 1.17).abs() < 1e-6);
        // and it stays there with both feet low again
        assert!((settle(&mut h, (0.0, 0.0), &ONTO_STONES) - 1.17).abs() < 1e-6);
    }

    #[test]
    fn the_set_point_lags_and_holds_without_contact() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        let first = h.update(1e-3, Some((0.0, 0.0)), ONTO_STONES, None, &SETTINGS);
        // one tick of a 0.2 s lag moves 1/200 of the 4 cm
        assert!((first - (1.17 - 0.04 / 200.0)).abs() < 1e-9);
        let held = h.update(1e-3, None, ONTO_STONES, None, &SETTINGS);
        assert_eq!(held, first);
    }

    #[test]
    fn a_stretched_leg_lowers_it_through_the_same_lag() {
        let mut h = ComHeight::new(1.17, 0.0, 0.0);
        let first = h.update(1e-3, Some((0.0, 0.0)), [0.0], Some(1.15), &SETTINGS);
        assert!((first - (1.17 - 0.02 / 200.0)).abs() < 1e-9);
        for _ in 0..3000 {
            h.update(1e-3, Some((0.0, 0.0)), [0.0], Some(1.15), &SETTINGS);
        }
        assert!((h.set_point() - 1.15).abs() < 1e-6);
        // a cap above the standing height changes nothing
        for _ in 0..3000 {
            h.update(1e-3, Some((0.0, 0.0)), [0.0], Some(1.30), &SETTINGS);
        }
        assert!((h.set_point() - 1.17).abs() < 1e-6);
    }

    #[test]
    fn the_drop_lowers_the_standing_height() {
        let mut h = ComHeight::new(1.17, 0.0, 0.02);
        assert!((settle(&mut h, (0.1, 0.1), &ONTO_STONES) - 1.15).abs() < 1e-6);
    }

    #[test]
    fn a_walk_onto_stones_steps_up_and_a_flat_or_downhill_one_does_not() {
        assert!(steps_up(0.0, ONTO_STONES, 0.03));
        assert!(!steps_up(0.0, [0.0, 0.02, -0.3], 0.03));
        assert!(!steps_up(0.0, [], 0.03));
    }
}
