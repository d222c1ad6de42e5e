//! Pelvis position and velocity in world: a 9-state Kalman filter (position,
//! velocity, accelerometer bias in pelvis axes) propagated with the IMU's
//! specific force and corrected by leg odometry, as pronto and IHMC do.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

pub type State9 = SVector<f64, 9>;
pub type Cov9 = SMatrix<f64, 9, 9>;

const P: usize = 0;
const V: usize = 3;
const B: usize = 6;

/// The filter's noise model and state.
#[derive(Debug, Clone)]
pub struct BaseKalman {
    /// Accelerometer white-noise density [m/s^2/sqrt(Hz)].
    pub accel_noise: f64,
    /// Accelerometer bias random walk [m/s^3/sqrt(Hz)].
    pub bias_walk: f64,
    /// Gravity in world [m/s^2].
    pub gravity_world: Vector3<f64>,
    /// `[p_world; v_world; b_pelvis]`.
    pub x: State9,
    pub cov: Cov9,
}

impl BaseKalman {
    pub fn new(accel_noise: f64, bias_walk: f64, gravity_m_s2: f64) -> Self {
        Self {
            accel_noise,
            bias_walk,
            gravity_world: Vector3::new(0.0, 0.0, -gravity_m_s2),
            x: State9::zeros(),
            cov: Cov9::identity(),
        }
    }

    /// Start at a known position, at rest, with the given uncertainties.
    pub fn reset(&mut self, p_world: Vector3<f64>, sigma_p: f64, sigma_v: f64, sigma_b: f64) {
        self.x = State9::zeros();
        self.x.fixed_rows_mut::<3>(P).copy_from(&p_world);
        self.cov = Cov9::zeros();
        for i in 0..3 {
            self.cov[(P + i, P + i)] = sigma_p * sigma_p;
            self.cov[(V + i, V + i)] = sigma_v * sigma_v;
            self.cov[(B + i, B + i)] = sigma_b * sigma_b;
        }
    }

    pub fn position(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(P).into_owned()
    }
    pub fn velocity(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(V).into_owned()
    }
    pub fn accel_bias_pelvis(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(B).into_owned()
    }

    /// Propagate by `dt` with `world_R_pelvis` and the specific force in pelvis
    /// axes. Without an accelerometer the filter coasts at constant velocity
    /// with ten times the process noise.
    pub fn predict(
        &mut self,
        dt: f64,
        world_r_pelvis: &Matrix3<f64>,
        specific_force_pelvis: Option<&Vector3<f64>>,
    ) {
        if dt <= 0.0 {
            return;
        }
        let (a_world, sigma_a) = match specific_force_pelvis {
            Some(f) => (
                world_r_pelvis * (f - self.accel_bias_pelvis()) + self.gravity_world,
                self.accel_noise,
            ),
            None => (Vector3::zeros(), 10.0 * self.accel_noise),
        };
        let v = self.velocity();
        let p = self.position() + v * dt + a_world * (0.5 * dt * dt);
        self.x.fixed_rows_mut::<3>(P).copy_from(&p);
        self.x.fixed_rows_mut::<3>(V).copy_from(&(v + a_world * dt));

        let mut f = Cov9::identity();
        let i3 = Matrix3::identity();
        f.fixed_view_mut::<3, 3>(P, V).copy_from(&(i3 * dt));
        if specific_force_pelvis.is_some() {
            f.fixed_view_mut::<3, 3>(P, B)
                .copy_from(&(world_r_pelvis * (-0.5 * dt * dt)));
            f.fixed_view_mut::<3, 3>(V, B)
                .copy_from(&(world_r_pelvis * -dt));
        }
        let mut cov = f * self.cov * f.transpose();
        let qa = sigma_a * sigma_a;
        let qb = self.bias_walk * self.bias_walk * dt;
        for i in 0..3 {
            cov[(P + i, P + i)] += qa * dt * dt * dt / 3.0;
            cov[(P + i, V + i)] += qa * dt * dt / 2.0;
            cov[(V + i, P + i)] += qa * dt * dt / 2.0;
            cov[(V + i, V + i)] += qa * dt;
            cov[(B + i, B + i)] += qb;
        }
        self.cov = cov;
    }

    /// Correct with a direct measurement of the position (`block = 0`) or the
    /// velocity (`block = 3`) with isotropic noise `sigma`. Returns false (and
    /// changes nothing) if the innovation covariance is not invertible.
    fn update_block(&mut self, block: usize, z: &Vector3<f64>, sigma: f64) -> bool {
        let innovation = z - self.x.fixed_rows::<3>(block);
        let s = self.cov.fixed_view::<3, 3>(block, block) + Matrix3::identity() * (sigma * sigma);
        let Some(s_inv) = s.try_inverse() else {
            return false;
        };
        let pht = self.cov.fixed_columns::<3>(block).into_owned(); // 9x3 = P H^T
        let k = pht * s_inv;
        self.x += k * innovation;
        self.cov -= k * pht.transpose();
        // Keep the covariance symmetric against round-off.
        self.cov = (self.cov + self.cov.transpose()) * 0.5;
        true
    }

    pub fn update_position(&mut self, p_world: &Vector3<f64>, sigma: f64) -> bool {
        self.update_block(P, p_world, sigma)
    }

    pub fn update_velocity(&mut self, v_world: &Vector3<f64>, sigma: f64) -> bool {
        self.update_block(V, v_world, sigma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_fall_integrates_exactly() {
        let mut kf = BaseKalman::new(0.3, 0.0, 9.81);
        kf.reset(Vector3::new(0.0, 0.0, 1.0), 0.01, 0.01, 1e-9);
        // Falling IMU reads zero specific force.
        for _ in 0..1000 {
            kf.predict(1e-3, &Matrix3::identity(), Some(&Vector3::zeros()));
        }
        assert!((kf.velocity().z + 9.81).abs() < 1e-9);
        assert!((kf.position().z - (1.0 - 0.5 * 9.81)).abs() < 1e-9);
    }

    #[test]
    fn velocity_updates_learn_an_accelerometer_bias() {
        // Robot at rest; the accelerometer reads 0.05 m/s^2 too much along x.
        let mut kf = BaseKalman::new(0.3, 1e-3, 9.81);
        kf.reset(Vector3::zeros(), 0.01, 0.01, 0.1);
        let f = Vector3::new(0.05, 0.0, 9.81);
        for _ in 0..60_000 {
            kf.predict(1e-3, &Matrix3::identity(), Some(&f));
            kf.update_velocity(&Vector3::zeros(), 0.03);
            kf.update_position(&Vector3::zeros(), 0.005);
        }
        // The bias is learnt slowly (time constant tens of seconds: the position
        // anchor absorbs most of it); by 60 s it is mostly learnt.
        assert!(
            (kf.accel_bias_pelvis().x - 0.05).abs() < 0.01,
            "{}",
            kf.accel_bias_pelvis()
        );
        assert!(kf.velocity().norm() < 1e-4);
    }
}
