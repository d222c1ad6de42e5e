//! CMP-based ICP (DCM) planning, after Englsberger et al. 2014.
//!
//! The desired CMP is a chain of straight segments through the upcoming footholds
//! (constant on a stance foot in single support, moving between feet in transfer).
//! For a segment cmp(t) = c0 + (c1 - c0) t / T on [0, T], the ICP dynamics
//! ξ̇ = ω0 (ξ - cmp) have the exact solution
//!     ξ(t) = cmp(t) + d + e^{ω0 (t - T)} (ξ(T) - c1 - d),   d = (c1 - c0) / (ω0 T),
//! so the reference is found by recursing backwards from the last segment, whose
//! end ICP is its end CMP (the robot comes to rest over its final support).

use nalgebra::Vector2;

/// One straight piece of the desired CMP path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CmpSegment {
    pub start: Vector2<f64>,
    pub end: Vector2<f64>,
    /// [s], > 0
    pub duration: f64,
}

/// The desired ICP, its velocity and the desired CMP at one instant (world x, y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IcpReference {
    pub icp: Vector2<f64>,
    pub icp_velocity: Vector2<f64>,
    pub cmp: Vector2<f64>,
}

/// Fixed capacity so replanning every tick never allocates.
pub const MAX_SEGMENTS: usize = 64;

/// The planned CMP segments with the ICP at each segment's end.
#[derive(Clone, Debug)]
pub struct IcpPlan {
    omega0: f64,
    segments: [CmpSegment; MAX_SEGMENTS],
    icp_end: [Vector2<f64>; MAX_SEGMENTS],
    len: usize,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IcpPlanError {
    #[error("no CMP segments to plan through")]
    Empty,
    #[error("{0} CMP segments exceed the capacity of {MAX_SEGMENTS}")]
    TooMany(usize),
    #[error("segment {0} has a non-positive or non-finite duration")]
    BadDuration(usize),
    #[error("segment {0} has a non-finite point")]
    NonFinite(usize),
    #[error("omega0 must be positive and finite")]
    BadOmega,
}

impl IcpPlan {
    /// Plan through `segments`, ending at rest on the last segment's end CMP.
    pub fn new(omega0: f64, segments: &[CmpSegment]) -> Result<Self, IcpPlanError> {
        if !(omega0.is_finite() && omega0 > 0.0) {
            return Err(IcpPlanError::BadOmega);
        }
        if segments.is_empty() {
            return Err(IcpPlanError::Empty);
        }
        if segments.len() > MAX_SEGMENTS {
            return Err(IcpPlanError::TooMany(segments.len()));
        }
        let zero = CmpSegment {
            start: Vector2::zeros(),
            end: Vector2::zeros(),
            duration: 1.0,
        };
        let mut plan = Self {
            omega0,
            segments: [zero; MAX_SEGMENTS],
            icp_end: [Vector2::zeros(); MAX_SEGMENTS],
            len: segments.len(),
        };
        for (i, s) in segments.iter().enumerate() {
            if !(s.duration.is_finite() && s.duration > 0.0) {
                return Err(IcpPlanError::BadDuration(i));
            }
            if !(s.start.iter().chain(s.end.iter()).all(|v| v.is_finite())) {
                return Err(IcpPlanError::NonFinite(i));
            }
            plan.segments[i] = *s;
        }
        // Backward recursion: the last segment ends at rest on its end CMP.
        let mut next_start_icp = segments[segments.len() - 1].end;
        for i in (0..segments.len()).rev() {
            plan.icp_end[i] = next_start_icp;
            next_start_icp = plan.icp_at_segment(i, 0.0);
        }
        Ok(plan)
    }

    pub fn omega0(&self) -> f64 {
        self.omega0
    }

    pub fn segments(&self) -> &[CmpSegment] {
        &self.segments[..self.len]
    }

    /// Total planned duration [s].
    pub fn duration(&self) -> f64 {
        self.segments().iter().map(|s| s.duration).sum()
    }

    /// The ICP at the start of the plan (where the robot's ICP should be now).
    pub fn initial_icp(&self) -> Vector2<f64> {
        self.icp_at_segment(0, 0.0)
    }

    /// The ICP planned for the end of segment `i`.
    pub fn icp_at_end_of(&self, i: usize) -> Option<Vector2<f64>> {
        (i < self.len).then(|| self.icp_end[i])
    }

    fn icp_at_segment(&self, i: usize, t: f64) -> Vector2<f64> {
        let s = &self.segments[i];
        let d = (s.end - s.start) / (self.omega0 * s.duration);
        let cmp = s.start + (s.end - s.start) * (t / s.duration);
        cmp + d + (self.icp_end[i] - s.end - d) * (self.omega0 * (t - s.duration)).exp()
    }

    /// The reference at time `t` [s] from the plan start; clamped to [0, duration].
    pub fn evaluate(&self, t: f64) -> IcpReference {
        let mut t = t.max(0.0);
        for i in 0..self.len {
            let s = &self.segments[i];
            if t <= s.duration || i + 1 == self.len {
                let t = t.min(s.duration);
                let icp = self.icp_at_segment(i, t);
                let cmp = s.start + (s.end - s.start) * (t / s.duration);
                return IcpReference {
                    icp,
                    icp_velocity: (icp - cmp) * self.omega0,
                    cmp,
                };
            }
            t -= s.duration;
        }
        unreachable!("the plan has at least one segment")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    fn steps() -> Vec<CmpSegment> {
        vec![
            CmpSegment {
                start: v(0.0, 0.0),
                end: v(0.0, 0.1),
                duration: 0.25,
            },
            CmpSegment {
                start: v(0.0, 0.1),
                end: v(0.0, 0.1),
                duration: 0.6,
            },
            CmpSegment {
                start: v(0.0, 0.1),
                end: v(0.3, -0.1),
                duration: 0.25,
            },
            CmpSegment {
                start: v(0.3, -0.1),
                end: v(0.3, -0.1),
                duration: 0.6,
            },
            CmpSegment {
                start: v(0.3, -0.1),
                end: v(0.3, 0.0),
                duration: 0.5,
            },
        ]
    }

    /// Integrating ξ̇ = ω0 (ξ - cmp) forward from the planned start must reproduce the
    /// planned reference everywhere and end at rest on the final CMP.
    #[test]
    fn forward_integration_follows_the_plan() {
        let omega0 = 3.0;
        let plan = IcpPlan::new(omega0, &steps()).unwrap();
        let dt = 1e-5;
        let mut xi = plan.initial_icp();
        let mut t = 0.0;
        let mut worst: f64 = 0.0;
        while t < plan.duration() - 1e-9 {
            // midpoint (RK2) step of the ICP dynamics under the planned CMP
            let r0 = plan.evaluate(t);
            let mid = xi + (xi - r0.cmp) * (omega0 * dt / 2.0);
            let rm = plan.evaluate(t + dt / 2.0);
            xi += (mid - rm.cmp) * (omega0 * dt);
            t += dt;
            worst = worst.max((xi - plan.evaluate(t).icp).norm());
        }
        assert!(worst < 1e-5, "forward ICP left the plan by {worst} m");
        assert!((xi - v(0.3, 0.0)).norm() < 1e-5);
    }

    #[test]
    fn reference_is_continuous_across_segments() {
        let plan = IcpPlan::new(3.0, &steps()).unwrap();
        let mut t = 0.0;
        for s in plan.segments() {
            t += s.duration;
            let a = plan.evaluate(t - 1e-9).icp;
            let b = plan.evaluate(t + 1e-9).icp;
            assert!((a - b).norm() < 1e-7);
        }
    }

    #[test]
    fn icp_velocity_is_the_lipm_relation() {
        let plan = IcpPlan::new(3.0, &steps()).unwrap();
        let h = 1e-6;
        for k in 1..20 {
            let t = k as f64 * 0.1;
            let r = plan.evaluate(t);
            let fd = (plan.evaluate(t + h).icp - plan.evaluate(t - h).icp) / (2.0 * h);
            assert!((fd - r.icp_velocity).norm() < 1e-4, "t={t}");
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(IcpPlan::new(3.0, &[]).unwrap_err(), IcpPlanError::Empty);
        assert_eq!(
            IcpPlan::new(-1.0, &steps()).unwrap_err(),
            IcpPlanError::BadOmega
        );
        let mut s = steps();
        s[2].duration = 0.0;
        assert_eq!(
            IcpPlan::new(3.0, &s).unwrap_err(),
            IcpPlanError::BadDuration(2)
        );
        s[2].duration = 0.2;
        s[1].end.x = f64::NAN;
        assert_eq!(
            IcpPlan::new(3.0, &s).unwrap_err(),
            IcpPlanError::NonFinite(1)
        );
    }
}
