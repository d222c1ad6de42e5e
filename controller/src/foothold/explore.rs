//! The foothold exploration path (paper §III; DESIGN §4 step 1): after touchdown the
//! desired CoP visits each corner of the current foothold, moving there over
//! `move_time` and holding for `hold_time`, both shortened alike when a round of the
//! corners would take longer than `max_round_time`. Exploration ends once no crop has
//! happened for `quiet_rounds` full rounds of the corners.

use super::line_of_rotation::LineOfRotation;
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
    /// Longest round of the corners [s]: a line's 2 corners take 1 s at the DESIGN
    /// timing, a full sole's 4 took 2 s against the goal of 1.5 s a foothold.
    pub max_round_time: f64,
}

impl Default for ExplorationSettings {
    fn default() -> Self {
        Self {
            move_time: 0.3,
            hold_time: 0.2,
            start_delay: 0.05,
            quiet_rounds: 1.0,
            max_round_time: 1.4,
        }
    }
}

impl ExplorationSettings {
    /// (move time, move + hold) per corner of a foothold with `corners` corners.
    fn corner_timing(&self, corners: usize) -> (f64, f64) {
        let period = self.move_time + self.hold_time;
        let round = period * corners as f64;
        let scale = if round > self.max_round_time {
            self.max_round_time / round
        } else {
            1.0
        };
        (self.move_time * scale, period * scale)
    }
}

/// Corners within this of the farthest from a cut count as as far [m].
const CORNERS_AS_FAR: f64 = 0.01;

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

    /// The foothold was cut at `cut` at `time`: go round the new one from the CoP now,
    /// first to the corner farthest from the cut. The corners beside it lie on the line
    /// the CoP is on, and rocking back across the cut is what tells a line
    /// (`lines-unknown`: the heel corner on the cut first gave the second crop 0.65 s
    /// late, and 1.65 s of exploration). Corners about as far from the cut (a line
    /// foothold moved onto it) go by their distance from the CoP: the far end of a line
    /// is where it may stop short.
    pub fn restart(
        &mut self,
        time: f64,
        cop: Vector2<f64>,
        foothold: &ConvexPolygon,
        cut: &LineOfRotation,
    ) {
        let corners = foothold.vertices();
        let away = |v: &Vector2<f64>| cut.side(v).abs();
        let farthest = corners.iter().map(away).fold(0.0, f64::max);
        self.corner = (0..corners.len())
            .filter(|&i| away(&corners[i]) >= farthest - CORNERS_AS_FAR)
            .max_by(|&a, &b| {
                (corners[a] - cop)
                    .norm()
                    .total_cmp(&(corners[b] - cop).norm())
            })
            .unwrap_or(0);
        self.from = cop;
        self.segment_start = time;
        self.last_change = time;
    }

    /// The desired CoP (sole frame) at `time`, or None before the start and once finished.
    pub fn desired_cop(&mut self, time: f64, foothold: &ConvexPolygon) -> Option<Vector2<f64>> {
        let s = self.settings;
        let corners = foothold.vertices();
        if self.finished || corners.is_empty() || time < self.touchdown_time + s.start_delay {
            return None;
        }
        let (move_time, period) = s.corner_timing(corners.len());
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
        let a = ((time - self.segment_start) / move_time).min(1.0);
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

    fn line() -> ConvexPolygon {
        ConvexPolygon::hull(&[Vector2::new(-0.09, 0.0), Vector2::new(0.13, 0.0)])
    }

    /// One round of `f`'s corners with `settings`: nothing before the start delay, each
    /// corner reached at the end of its `move_time` and held until the next `period`,
    /// and the end after one quiet round.
    fn assert_one_round(
        settings: ExplorationSettings,
        f: &ConvexPolygon,
        move_time: f64,
        period: f64,
    ) {
        let mut e = Exploration::new(settings, 0.0, f);
        let start = settings.start_delay;
        assert!(e.desired_cop(0.01, f).is_none());
        for k in 0..2 {
            let t = start + k as f64 * period + move_time + 1e-6;
            let c = e.desired_cop(t, f).unwrap();
            assert!(
                (c - f.vertices()[k]).norm() < 1e-9,
                "corner {k} at {t}: {c:?}"
            );
            let held = e
                .desired_cop(start + (k + 1) as f64 * period - 1e-6, f)
                .unwrap();
            assert!((held - f.vertices()[k]).norm() < 1e-9, "corner {k} held");
        }
        let round = period * f.vertices().len() as f64;
        assert!(e.desired_cop(start + round - 0.01, f).is_some());
        assert!(e.desired_cop(start + round + 0.01, f).is_none());
        assert!(e.is_finished());
    }

    #[test]
    fn visits_both_ends_of_a_line_with_the_design_timing_then_stops() {
        assert_one_round(ExplorationSettings::default(), &line(), 0.3, 0.5);
    }

    #[test]
    fn a_round_of_four_corners_is_shortened_to_the_longest_round() {
        // 4 x 0.5 s is over 1.4 s: each corner gets 0.35 s, 0.21 s of it moving
        assert_one_round(ExplorationSettings::default(), &square(), 0.21, 0.35);
    }

    /// Cut along y = 0.02 keeping its +y side, the square's first corner after the cut
    /// is one of the two at y = 0.1, 8 cm from the cut (not the first vertex, on it),
    /// and a whole round follows.
    #[test]
    fn after_a_cut_the_far_side_comes_first() {
        let s = ExplorationSettings::default();
        let cut = LineOfRotation {
            point: Vector2::new(0.05, 0.02),
            direction: Vector2::new(1.0, 0.0),
        };
        let kept = square().clip_left_of(&cut.point, &cut.direction);
        assert!((kept.area() - 0.1 * 0.08).abs() < 1e-12);
        assert!((kept.vertices()[0].y - 0.02).abs() < 1e-12);
        let mut e = Exploration::new(s, 0.0, &kept);
        e.restart(0.5, cut.point, &kept, &cut);
        let (move_time, period) = s.corner_timing(kept.len());
        let first = e.desired_cop(0.5 + move_time + 1e-6, &kept).unwrap();
        assert!((first.y - 0.1).abs() < 1e-9, "first corner {first:?}");
        let round = period * kept.len() as f64;
        assert!(e.desired_cop(0.5 + round - 0.01, &kept).is_some());
        assert!(e.desired_cop(0.5 + round + 0.01, &kept).is_none());
    }

    /// A line foothold moved onto a rotation line: both ends lie within 2 mm of it (the
    /// heel a little farther), and the end far from the CoP (the toe) comes first.
    #[test]
    fn after_a_line_moves_its_far_end_from_the_cop_comes_first() {
        let s = ExplorationSettings::default();
        let f = line();
        let cut = LineOfRotation {
            point: Vector2::new(0.10, 0.0),
            direction: Vector2::new(1.0, 0.01),
        };
        let mut e = Exploration::new(s, 0.0, &f);
        e.restart(0.5, Vector2::new(-0.03, 0.0), &f, &cut);
        let (move_time, _) = s.corner_timing(f.len());
        let first = e.desired_cop(0.5 + move_time + 1e-6, &f).unwrap();
        assert!(
            (first - Vector2::new(0.13, 0.0)).norm() < 1e-9,
            "first {first:?}"
        );
    }

    #[test]
    fn visits_every_corner_with_the_design_timing_then_stops() {
        let s = ExplorationSettings {
            max_round_time: 2.0,
            ..ExplorationSettings::default()
        };
        assert_one_round(s, &square(), 0.3, 0.5);
    }
}
