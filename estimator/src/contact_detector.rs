//! Foot contact state (Schmitt trigger on the normal force) and the CoP in the sole frame.

/// A 6-axis wrench the ground exerts on a foot, in the sole frame [N, N m].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Wrench {
    pub force: [f64; 3],
    pub torque: [f64; 3],
}

impl Wrench {
    pub fn is_finite(&self) -> bool {
        self.force
            .iter()
            .chain(self.torque.iter())
            .all(|v| v.is_finite())
    }
}

/// Hysteresis on F_z so that a foot near the threshold does not chatter.
#[derive(Debug, Clone, Copy)]
pub struct SchmittTrigger {
    pub on_n: f64,
    pub off_n: f64,
    pub state: bool,
}

impl SchmittTrigger {
    pub fn new(on_n: f64, off_n: f64) -> Self {
        Self {
            on_n,
            off_n,
            state: false,
        }
    }

    /// Feed one sample of F_z; returns the new contact state.
    pub fn update(&mut self, fz_n: f64) -> bool {
        if self.state {
            if fz_n < self.off_n {
                self.state = false;
            }
        } else if fz_n > self.on_n {
            self.state = true;
        }
        self.state
    }
}

/// The CoP in the sole plane from a wrench expressed at the sole origin.
///
/// With the force applied at `(x, y, 0)`: `tau_x = y f_z`, `tau_y = -x f_z`,
/// so `x = -tau_y / f_z`, `y = tau_x / f_z`. Returns `None` when F_z is too
/// small for the ratio to mean anything.
pub fn cop_sole(w: &Wrench, min_fz_n: f64) -> Option<[f64; 2]> {
    let fz = w.force[2];
    if fz > min_fz_n && fz.is_finite() {
        let cop = [-w.torque[1] / fz, w.torque[0] / fz];
        if cop[0].is_finite() && cop[1].is_finite() {
            return Some(cop);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cop_of_a_point_force_is_the_point() {
        // Force (fx, fy, fz) at p = (0.05, -0.02, 0): tau = p x f.
        let p = [0.05, -0.02, 0.0];
        let f = [3.0, -4.0, 700.0];
        let tau = [
            p[1] * f[2] - p[2] * f[1],
            p[2] * f[0] - p[0] * f[2],
            p[0] * f[1] - p[1] * f[0],
        ];
        let cop = cop_sole(
            &Wrench {
                force: f,
                torque: tau,
            },
            1.0,
        )
        .unwrap();
        assert!((cop[0] - p[0]).abs() < 1e-12 && (cop[1] - p[1]).abs() < 1e-12);
        assert!(cop_sole(
            &Wrench {
                force: [0.0, 0.0, 0.5],
                torque: tau
            },
            1.0
        )
        .is_none());
    }

    #[test]
    fn schmitt_trigger_has_hysteresis() {
        let mut s = SchmittTrigger::new(80.0, 40.0);
        let seq = [0.0, 60.0, 81.0, 60.0, 41.0, 39.0, 60.0, 100.0];
        let want = [false, false, true, true, true, false, false, true];
        for (fz, w) in seq.iter().zip(want) {
            assert_eq!(s.update(*fz), w, "fz {fz}");
        }
        // NaN never changes the state.
        assert!(s.update(f64::NAN));
    }
}
