//! Joint acceleration bounds that keep the joints inside their position and velocity
//! limits, recomputed every tick from q and q̇ (paper §II; DESIGN §4):
//!   q̇_min = clamp((q_min − q)/dt, −q̇_lim, q̇_lim),  q̈_min = clamp((q̇_min − q̇)/dt, −q̈_lim, 0)
//! and symmetrically for the maximum. The clamps keep q̈_min ≤ 0 ≤ q̈_max, so v̇ = 0 is
//! always feasible.

/// Writes the bounds of one joint.
pub fn joint_vdot_bounds(
    q: f64,
    qd: f64,
    q_min: f64,
    q_max: f64,
    qd_limit: f64,
    qdd_limit: f64,
    dt: f64,
) -> (f64, f64) {
    let qd_min = ((q_min - q) / dt).clamp(-qd_limit, qd_limit);
    let qd_max = ((q_max - q) / dt).clamp(-qd_limit, qd_limit);
    let qdd_min = ((qd_min - qd) / dt).clamp(-qdd_limit, 0.0);
    let qdd_max = ((qd_max - qd) / dt).clamp(0.0, qdd_limit);
    (qdd_min, qdd_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_from_limits_the_bounds_are_the_acceleration_limit() {
        assert_eq!(
            joint_vdot_bounds(0.0, 0.0, -1.0, 1.0, 5.0, 200.0, 1e-3),
            (-200.0, 200.0)
        );
    }

    #[test]
    fn at_the_lower_limit_moving_down_only_deceleration_is_allowed() {
        // q at q_min, moving down at 0.05 rad/s: q̇_min = 0, so q̈ ≥ 0.05/dt clamps to 0,
        // and one tick of q̈ = q̈_min brings q̇ to q̇_min.
        let (lo, hi) = joint_vdot_bounds(-1.0, -0.05, -1.0, 1.0, 5.0, 200.0, 1e-3);
        assert_eq!(lo, 0.0);
        assert_eq!(hi, 200.0);
        // 1 mrad from the limit at -0.9 rad/s: q̇ must reach -1 rad/s within a tick, but a
        // deceleration is never demanded (q̈_min ≤ 0), only an acceleration cap.
        let (lo, _) = joint_vdot_bounds(-0.999, -0.9, -1.0, 1.0, 5.0, 200.0, 1e-3);
        assert!((lo + 100.0).abs() < 1e-9, "{lo}");
        let (lo, _) = joint_vdot_bounds(-0.9999, -0.2, -1.0, 1.0, 5.0, 200.0, 1e-3);
        assert_eq!(lo, 0.0);
    }

    #[test]
    fn bounds_always_contain_zero() {
        for &q in &[-2.0, -1.0, -0.5, 0.0, 0.999, 1.0, 3.0] {
            for &qd in &[-10.0, -0.1, 0.0, 0.1, 10.0] {
                let (lo, hi) = joint_vdot_bounds(q, qd, -1.0, 1.0, 5.0, 200.0, 1e-3);
                assert!(lo <= 0.0 && 0.0 <= hi, "q {q} qd {qd}: [{lo}, {hi}]");
            }
        }
    }
}
