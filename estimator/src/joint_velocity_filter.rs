//! Joint velocity from noisy encoders: a per-joint steady-state Kalman filter on
//! (q, q̇) with a white-noise-acceleration model, fusing the encoder position and
//! velocity. Its gain is designed once for the nominal period, so a tick is two
//! multiply-adds per joint, and its delay stays at a few milliseconds.

/// The steady-state gain, shared by all joints, and the per-joint state.
#[derive(Debug, Clone)]
pub struct JointVelocityFilter<const N: usize> {
    /// Kalman gain rows: `[[k_qq, k_qv], [k_vq, k_vv]]` mapping the innovations
    /// (q, q̇) onto the state (q, q̇).
    gain: [[f64; 2]; 2],
    /// The gain designed for positions alone, used when the velocity channel is bad.
    gain_position_only: [[f64; 2]; 2],
    pub q: [f64; N],
    pub qd: [f64; N],
}

impl<const N: usize> JointVelocityFilter<N> {
    /// Design the filter for period `dt`, encoder noises `sigma_q`, `sigma_qd`
    /// and acceleration noise density `sigma_a` (by iterating the discrete Riccati
    /// equation to its fixed point).
    pub fn new(dt: f64, sigma_q: f64, sigma_qd: f64, sigma_a: f64) -> Self {
        Self {
            gain: steady_state_gain(dt, sigma_q, sigma_qd, sigma_a),
            gain_position_only: steady_state_gain(dt, sigma_q, 1e6, sigma_a),
            q: [0.0; N],
            qd: [0.0; N],
        }
    }
}

/// Fixed point of the discrete Riccati equation for the (q, q̇) model, H = I.
fn steady_state_gain(dt: f64, sigma_q: f64, sigma_qd: f64, sigma_a: f64) -> [[f64; 2]; 2] {
    // Discretised white-noise acceleration: Q = q_c [[dt^3/3, dt^2/2],[dt^2/2, dt]].
    let qc = sigma_a * sigma_a;
    let qm = [
        [qc * dt.powi(3) / 3.0, qc * dt * dt / 2.0],
        [qc * dt * dt / 2.0, qc * dt],
    ];
    let r = [sigma_q * sigma_q, sigma_qd * sigma_qd];
    let mut p = [[r[0], 0.0], [0.0, r[1]]];
    let mut k = [[0.0; 2]; 2];
    for _ in 0..10_000 {
        // Predict: P = F P F^T + Q, F = [[1, dt], [0, 1]].
        let pp = [
            [
                p[0][0] + dt * (p[1][0] + p[0][1]) + dt * dt * p[1][1] + qm[0][0],
                p[0][1] + dt * p[1][1] + qm[0][1],
            ],
            [p[1][0] + dt * p[1][1] + qm[1][0], p[1][1] + qm[1][1]],
        ];
        // Update with H = I, R = diag(r): K = P (P + R)^-1.
        let s = [[pp[0][0] + r[0], pp[0][1]], [pp[1][0], pp[1][1] + r[1]]];
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        let si = [
            [s[1][1] / det, -s[0][1] / det],
            [-s[1][0] / det, s[0][0] / det],
        ];
        let kn = [
            [
                pp[0][0] * si[0][0] + pp[0][1] * si[1][0],
                pp[0][0] * si[0][1] + pp[0][1] * si[1][1],
            ],
            [
                pp[1][0] * si[0][0] + pp[1][1] * si[1][0],
                pp[1][0] * si[0][1] + pp[1][1] * si[1][1],
            ],
        ];
        // P = (I - K) P_pred
        let pn = [
            [
                (1.0 - kn[0][0]) * pp[0][0] - kn[0][1] * pp[1][0],
                (1.0 - kn[0][0]) * pp[0][1] - kn[0][1] * pp[1][1],
            ],
            [
                -kn[1][0] * pp[0][0] + (1.0 - kn[1][1]) * pp[1][0],
                -kn[1][0] * pp[0][1] + (1.0 - kn[1][1]) * pp[1][1],
            ],
        ];
        let change = (0..2)
            .flat_map(|i| (0..2).map(move |j| (i, j)))
            .map(|(i, j)| (kn[i][j] - k[i][j]).abs())
            .fold(0.0, f64::max);
        k = kn;
        p = pn;
        if change < 1e-14 {
            break;
        }
    }
    k
}

impl<const N: usize> JointVelocityFilter<N> {
    /// Start from a measurement (no history).
    pub fn reset(&mut self, q: &[f64; N], qd: &[f64; N]) {
        self.q = *q;
        self.qd = *qd;
    }

    /// One predict + update with period `dt`. `qd_meas = None` uses positions only
    /// (velocity channel missing), with the velocity part of the gain scaled down.
    pub fn update(&mut self, dt: f64, q_meas: &[f64; N], qd_meas: Option<&[f64; N]>) {
        let [[kqq, kqv], [kvq, kvv]] = self.gain;
        for i in 0..N {
            let q_pred = self.q[i] + dt * self.qd[i];
            let qd_pred = self.qd[i];
            let eq = q_meas[i] - q_pred;
            match qd_meas {
                Some(qd) => {
                    let ev = qd[i] - qd_pred;
                    self.q[i] = q_pred + kqq * eq + kqv * ev;
                    self.qd[i] = qd_pred + kvq * eq + kvv * ev;
                }
                None => {
                    let [[aq, _], [av, _]] = self.gain_position_only;
                    self.q[i] = q_pred + aq * eq;
                    self.qd[i] = qd_pred + av * eq;
                }
            }
        }
    }

    pub fn gain(&self) -> [[f64; 2]; 2] {
        self.gain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_matches_a_scalar_riccati_limit() {
        // With only velocity informative (sigma_q huge) the velocity part is a
        // scalar random-walk KF: P- = P + q dt, K = P-/(P- + r).
        let dt = 1e-3;
        let (sq, sv, sa) = (1e6, 0.02, 300.0);
        let f = JointVelocityFilter::<1>::new(dt, sq, sv, sa);
        let (qv, r) = (sa * sa * dt, sv * sv);
        // Fixed point of P = (P + qv) r / (P + qv + r): P- solves P-^2 - qv P- - qv r = 0.
        let pm = 0.5 * (qv + (qv * qv + 4.0 * qv * r).sqrt());
        let k = pm / (pm + r);
        assert!(
            (f.gain()[1][1] - k).abs() < 1e-6,
            "{} vs {k}",
            f.gain()[1][1]
        );
    }

    #[test]
    fn tracks_a_ramp_without_steady_lag() {
        let dt = 1e-3;
        let mut f = JointVelocityFilter::<1>::new(dt, 2e-4, 0.02, 300.0);
        f.reset(&[0.0], &[0.0]);
        for k in 1..2000 {
            let t = k as f64 * dt;
            f.update(dt, &[0.7 * t], Some(&[0.7]));
        }
        assert!((f.qd[0] - 0.7).abs() < 1e-9);
        assert!((f.q[0] - 0.7 * 1999.0 * dt).abs() < 1e-9);
    }

    /// The delay and the noise reduction with the default settings: the
    /// velocity lags a constant acceleration by a few milliseconds, and white
    /// encoder noise is reduced.
    #[test]
    fn default_design_has_small_delay_and_less_noise() {
        let d = crate::EstimatorSettings::default();
        let dt = d.nominal_dt_s;
        let mk = || {
            JointVelocityFilter::<1>::new(
                dt,
                d.joint_position_noise_rad,
                d.joint_velocity_noise_rad_s,
                d.joint_acceleration_noise,
            )
        };
        // Constant acceleration, no noise: the steady velocity lag / a is the delay.
        let a = 10.0;
        let mut f = mk();
        for k in 1..5000 {
            let t = k as f64 * dt;
            f.update(dt, &[0.5 * a * t * t], Some(&[a * t]));
        }
        let t = 4999.0 * dt;
        let delay_s = (a * t - f.qd[0]) / a;
        // White noise on both channels, zero truth: output rms / input rms.
        let mut f = mk();
        let mut seed = 0x1234_5678_9abc_def1u64;
        let mut gauss = || {
            let mut u = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (u1, u2) = (u(), u());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        };
        let (mut s_in, mut s_out) = (0.0, 0.0);
        let n = 200_000;
        for _ in 0..n {
            let zq = gauss() * d.joint_position_noise_rad;
            let zv = gauss() * d.joint_velocity_noise_rad_s;
            f.update(dt, &[zq], Some(&[zv]));
            s_in += zv * zv;
            s_out += f.qd[0] * f.qd[0];
        }
        let ratio = (s_out / s_in).sqrt();
        eprintln!(
            "joint velocity filter: delay {:.2} ms, noise ratio {ratio:.2}",
            delay_s * 1e3
        );
        assert!(delay_s > 0.0 && delay_s < 3e-3, "delay {delay_s} s");
        assert!(ratio < 0.9, "noise ratio {ratio}");
    }
}
