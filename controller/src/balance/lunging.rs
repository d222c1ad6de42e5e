//! When to lunge (paper §IV-C; DESIGN §4). The ICP must stay in a safe area: the
//! support plus the next foothold, shrunk by a margin. Once it leaves (or, on a line or
//! a point stance, once a push puts it far from its reference), the linear
//! momentum weight goes high and the desired CMP may leave the support by a bounded
//! distance; the QP then makes the difference between CMP and CoP with upper-body
//! angular momentum. Lunging ends when the ICP has been back inside the safe area for
//! `recovery_time`; the chest objective then brings the torso upright again.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::polygon::{ConvexPolygon, MAX_VERTICES};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LungingSettings {
    /// Off: the CMP stays in the support and the momentum weight stays normal.
    pub enabled: bool,
    /// Safe-area shrink in single support [m] (IHMC 0.02).
    pub single_support_shrink: f64,
    /// Safe-area shrink in double support [m] (IHMC 0.01).
    pub double_support_shrink: f64,
    /// How long the ICP must be back inside before lunging ends [s].
    pub recovery_time: f64,
    /// In single support on a line or a point the robot lunges only when pushed: when
    /// the ICP is this far from its reference [m], inside the safe area or not, and
    /// until that lunge ends. Lunging there in the normal course of a step walked
    /// `lines` end to end in 7 of 18 runs, not lunging 8 of 12; a walk's ICP error there
    /// stays below 3.4 cm 99 % of the time. After a 150 N, 0.1 s lateral push there, 10
    /// of 12 runs walked on (20 of 20 with `hinge_landing_pause`), 1 of 4 with lunging off.
    pub hinge_push_icp_error: f64,
    /// No lunging for this long after a foot lands on a line or a point [s]. Landing,
    /// the foot carries little F_z, so the ankle-feasible support is the other foot's
    /// and the ICP seems outside it: lunging then put the desired CMP up to 4 cm beyond
    /// the new line, the foot took the whole weight in one tick and rolled onto the
    /// block's face, its ankle roll at its limit. At 0.15 `lines` walked end to end in
    /// 15 of 16 runs (4 of 8 in each of three sets at 0), `random-lines` 4 of 8 (118
    /// steps over seeds 1 to 8, against 88 and 103), `point` 5 of 8 (4 and 5).
    pub hinge_landing_pause: f64,
}

impl Default for LungingSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            single_support_shrink: 0.02,
            double_support_shrink: 0.01,
            recovery_time: 0.1,
            hinge_push_icp_error: 0.04,
            hinge_landing_pause: 0.15,
        }
    }
}

/// The lunging switch with its hysteresis.
#[derive(Clone, Copy, Debug, Default)]
pub struct Lunging {
    pub settings: LungingSettings,
    active: bool,
    inside_since: Option<f64>,
    /// Number of times lunging began.
    pub entries: u64,
}

impl Lunging {
    pub fn new(settings: LungingSettings) -> Self {
        Self {
            settings,
            ..Self::default()
        }
    }

    pub fn is_active(&self) -> bool {
        self.active
    }

    /// The safe area: the hull of `support` and `next_foothold` (both world x, y),
    /// shrunk by the single- or double-support margin.
    pub fn safe_area(
        &self,
        support: &ConvexPolygon,
        next_foothold: &ConvexPolygon,
        single_support: bool,
    ) -> ConvexPolygon {
        let mut pts = [Vector2::zeros(); MAX_VERTICES];
        let mut n = 0;
        for p in support.vertices().iter().chain(next_foothold.vertices()) {
            if n < pts.len() {
                pts[n] = *p;
                n += 1;
            }
        }
        let shrink = if single_support {
            self.settings.single_support_shrink
        } else {
            self.settings.double_support_shrink
        };
        ConvexPolygon::hull(&pts[..n]).shrunk(shrink)
    }

    /// Advances the switch with this tick's ICP; returns whether to lunge. `pushed`
    /// counts as outside the safe area wherever the ICP is.
    pub fn update(
        &mut self,
        time: f64,
        icp: &Vector2<f64>,
        safe_area: &ConvexPolygon,
        pushed: bool,
    ) -> bool {
        let inside = !self.settings.enabled
            || !pushed && (safe_area.is_empty() || safe_area.signed_distance(icp) <= 0.0);
        if !self.active {
            if !inside {
                self.active = true;
                self.entries += 1;
                self.inside_since = None;
            }
            return self.active;
        }
        if inside {
            let since = *self.inside_since.get_or_insert(time);
            if time - since >= self.settings.recovery_time {
                self.active = false;
                self.inside_since = None;
            }
        } else {
            self.inside_since = None;
        }
        self.active
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(cx: f64, half: f64) -> ConvexPolygon {
        ConvexPolygon::hull(&[
            Vector2::new(cx - half, -half),
            Vector2::new(cx + half, -half),
            Vector2::new(cx + half, half),
            Vector2::new(cx - half, half),
        ])
    }

    #[test]
    fn the_safe_area_spans_the_next_foothold_and_is_shrunk_by_the_phase_margin() {
        let l = Lunging::default();
        let support = square(0.0, 0.1);
        let next = square(0.5, 0.1);
        let ss = l.safe_area(&support, &next, true);
        let ds = l.safe_area(&support, &ConvexPolygon::default(), false);
        // Between the two feet, and 2 cm in from the far edge of the next foothold.
        assert!(ss.contains(&Vector2::new(0.3, 0.0)));
        assert!(ss.signed_distance(&Vector2::new(0.58, 0.0)).abs() < 1e-9);
        assert!(!ss.contains(&Vector2::new(0.59, 0.0)));
        // Double support alone: 1 cm in from the support edge.
        assert!((ds.signed_distance(&Vector2::new(0.09, 0.0))).abs() < 1e-9);
    }

    #[test]
    fn lunging_starts_when_the_icp_leaves_and_ends_after_the_recovery_time_inside() {
        let mut l = Lunging::default();
        let area = square(0.0, 0.1);
        let inside = Vector2::new(0.0, 0.0);
        let outside = Vector2::new(0.15, 0.0);
        assert!(!l.update(0.0, &inside, &area, false));
        assert!(l.update(0.001, &outside, &area, false));
        assert_eq!(l.entries, 1);
        // Back inside, but not yet for recovery_time.
        assert!(l.update(0.002, &inside, &area, false));
        assert!(l.update(0.05, &inside, &area, false));
        // Out again: the recovery clock restarts.
        assert!(l.update(0.06, &outside, &area, false));
        assert!(l.update(0.07, &inside, &area, false));
        assert!(l.update(0.169, &inside, &area, false));
        assert!(!l.update(0.171, &inside, &area, false));
        assert_eq!(l.entries, 1);
    }

    /// Pushed (on a line stance) it lunges with the ICP inside the safe area, and ends
    /// the same way once the push is over; switched off, it never lunges.
    #[test]
    fn a_push_starts_lunging_inside_the_safe_area_unless_switched_off() {
        let mut l = Lunging::default();
        let area = square(0.0, 0.1);
        let inside = Vector2::new(0.0, 0.0);
        assert!(!l.update(0.0, &inside, &area, false));
        assert!(l.update(0.001, &inside, &area, true));
        assert!(l.update(0.05, &inside, &area, false));
        assert!(!l.update(0.2, &inside, &area, false));
        let mut off = Lunging::new(LungingSettings {
            enabled: false,
            ..LungingSettings::default()
        });
        assert!(!off.update(0.0, &inside, &area, true));
        assert!(!off.update(0.001, &Vector2::new(0.15, 0.0), &area, true));
    }
}
