//! The foothold exploration path (paper §III; DESIGN §4 step 1): after touchdown the
//! desired CoP visits each corner of the current foothold, moving there over
//! `move_time` and holding for `hold_time`. Exploration ends once no crop has happened
//! for `quiet_rounds` full rounds of the corners.

use crate::polygon::ConvexPolygon;
use nalgebra::Vector2;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExplorationSettings {
    pub move_time: f64,
    pub hold_time: f64,
    /// Delay after touchdown before detection and exploration start [s].
    pub start_delay: f64,
    /// Quiet rounds of the corners without a crop that end exploration. DESIGN §4 (IHMC)
    /// has 2; one round explores a line in 1 s (the goal is 1.5 s per foothold),
    /// and the walk spends half as long in the explore hold.
    pub quiet_rounds: f64,
}

impl Default for ExplorationSettings {
    fn default() -> Self {
        Self {
            move_time: 0.3,
            hold_time: 0.2,
            start_delay: 0.05,
            quiet_rounds: 1.0,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Exploration {
    pub settings: ExplorationSettings,
    touchdown_time: f64,
    /// Start of the move to the current corner.
    segment_start: f64,
    from: Vector2<f64>,
    corner: usize,
    last_change: f64,
    finished: bool,
}

impl Exploration {
    pub fn new(
        settings: ExplorationSettings,
        touchdown_time: f64,
        foothold: &ConvexPolygon,
    ) -> Self {
        let start = touchdown_time + settings.start_delay;
        Self {
            settings,
            touchdown_time,
            segment_start: start,
            from: foothold.centroid(),
            corner: 0,
            last_change: start,
            finished: false,
        }
    }

    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Seconds since touchdown.
    pub fn elapsed(&self, time: f64) -> f64 {
        time - self.touchdown_time
    }

    /// The foothold changed at `time`: start the corners of the new one from the CoP now.
    pub fn restart(&mut self, time: f64, cop_desired: Vector2<f64>) {
        self.from = cop_desired;
        self.segment_start = time;
        self.corner = 0;
        self.last_change = time;
    }

    /// The desired CoP (sole frame) at `time`, or None before the start and once finished.
    pub fn desired_cop(&mut self, time: f64, foothold: &ConvexPolygon) -> Option<Vector2<f64>> {
        let s = self.settings;
        let corners = foothold.vertices();
        if self.finished || corners.is_empty() || time < self.touchdown_time + s.start_delay {
            return None;
        }
        let period = s.move_time + s.hold_time;
        if time - self.last_change >= s.quiet_rounds * period * corners.len() as f64 {
            self.finished = true;
            return None;
        }
        while time - self.segment_start >= period {
            self.from = corners[self.corner % corners.len()];
            self.corner += 1;
            self.segment_start += period;
        }
        let target = corners[self.corner % corners.len()];
        let a = ((time - self.segment_start) / s.move_time).min(1.0);
        // smooth start and stop of each move
        let a = a * a * (3.0 - 2.0 * a);
        Some(self.from + (target - self.from) * a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ConvexPolygon {
        ConvexPolygon::hull(&[
            Vector2::new(0.0, 0.0),
            Vector2::new(0.1, 0.0),
            Vector2::new(0.1, 0.1),
            Vector2::new(0.0, 0.1),
        ])
    }

    #[test]
    fn visits_every_corner_with_the_design_timing_then_stops() {
        let f = square();
        let mut e = Exploration::new(ExplorationSettings::default(), 0.0, &f);
        assert!(e.desired_cop(0.01, &f).is_none());
        // end of the first hold: at corner 0
        let c0 = e.desired_cop(0.05 + 0.49, &f).unwrap();
        assert!((c0 - f.vertices()[0]).norm() < 1e-12);
        let c1 = e.desired_cop(0.05 + 0.5 + 0.35, &f).unwrap();
        assert!((c1 - f.vertices()[1]).norm() < 1e-12);
        // one quiet round of 4 corners x 0.5 s ends it
        assert!(e.desired_cop(0.05 + 1.99, &f).is_some());
        assert!(e.desired_cop(0.05 + 2.01, &f).is_none());
        assert!(e.is_finished());
    }
}
