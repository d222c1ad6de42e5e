//! Test support: an independent Atlas leg chain (joint origins and axes from
//! the URDF, DESIGN §3 sole offset), a seeded noise source, and a synthetic
//! robot that produces ATLAS_STATE-like messages with known truth.
#![allow(dead_code)]

use estimator::{ImuSample, LegKinematics, SoleKinematics, Wrench, NUM_JOINTS};
use nalgebra::{Isometry3, Matrix6, Translation3, UnitQuaternion, Vector3};

pub use model::atlas::JOINT_NAMES;

/// The six leg joint rates that move the sole by `twist` (linear then angular, pelvis
/// axes, relative to the pelvis).
pub fn leg_rates_for(
    sole: &SoleKinematics,
    twist: &nalgebra::Vector6<f64>,
) -> nalgebra::Vector6<f64> {
    sole.jacobian_pelvis
        .lu()
        .solve(twist)
        .expect("leg not singular")
}

pub fn joint_names() -> [String; NUM_JOINTS] {
    JOINT_NAMES.map(String::from)
}

pub const SOLE_Z_IN_FOOT: f64 = -0.074119;

/// Atlas leg chain: per joint (origin in parent, axis), hip to ankle; all
/// URDF origins have rpy = 0. Left leg; the right mirrors y.
const LEFT_LEG: [([f64; 3], [f64; 3]); 6] = [
    ([0.0, 0.089, 0.0], [0.0, 0.0, 1.0]),      // hpz
    ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),        // hpx
    ([0.05, 0.0225, -0.066], [0.0, 1.0, 0.0]), // hpy
    ([-0.05, 0.0, -0.374], [0.0, 1.0, 0.0]),   // kny
    ([0.0, 0.0, -0.422], [0.0, 1.0, 0.0]),     // aky
    ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),        // akx
];

/// Leg FK written directly from the URDF numbers, independent of `model`.
pub struct LegChain;

impl LegChain {
    fn chain(side: usize, q: &[f64; 6]) -> SoleKinematics {
        let mut t = Isometry3::identity();
        let mut axes = [Vector3::zeros(); 6];
        let mut origins = [Vector3::zeros(); 6];
        for (j, (o, a)) in LEFT_LEG.iter().enumerate() {
            let mut o = Vector3::from(*o);
            if side == 1 {
                o.y = -o.y;
            }
            let axis = nalgebra::Unit::new_normalize(Vector3::from(*a));
            t *= Translation3::from(o);
            axes[j] = t.rotation * axis.into_inner();
            origins[j] = t.translation.vector;
            t *= UnitQuaternion::from_axis_angle(&axis, q[j]);
        }
        t *= Translation3::new(0.0, 0.0, SOLE_Z_IN_FOOT);
        let p = t.translation.vector;
        let mut jac = Matrix6::zeros();
        for j in 0..6 {
            let lin = axes[j].cross(&(p - origins[j]));
            jac.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, j).copy_from(&axes[j]);
        }
        SoleKinematics {
            pelvis_t_sole: t,
            jacobian_pelvis: jac,
        }
    }

    pub fn sole(side: usize, q: &[f64; NUM_JOINTS]) -> SoleKinematics {
        let base = 18 + 6 * side;
        let mut ql = [0.0; 6];
        ql.copy_from_slice(&q[base..base + 6]);
        Self::chain(side, &ql)
    }
}

impl LegKinematics for LegChain {
    fn leg_joints(&self) -> [[usize; 6]; 2] {
        [[18, 19, 20, 21, 22, 23], [24, 25, 26, 27, 28, 29]]
    }
    fn soles(&mut self, q: &[f64; NUM_JOINTS], out: &mut [SoleKinematics; 2]) {
        out[0] = Self::sole(0, q);
        out[1] = Self::sole(1, q);
    }
}

/// Seeded Gaussian noise (xorshift64* + Box-Muller), so tests are repeatable.
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn gauss(&mut self, sigma: f64) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        sigma * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Sensor noise of the synthetic robot (1 sigma).
#[derive(Clone, Copy)]
pub struct SensorNoise {
    pub q_rad: f64,
    pub qd_rad_s: f64,
    pub gyro_rad_s: f64,
    pub accel_m_s2: f64,
    pub orientation_rad: f64,
    pub force_n: f64,
}

impl SensorNoise {
    pub fn none() -> Self {
        Self {
            q_rad: 0.0,
            qd_rad_s: 0.0,
            gyro_rad_s: 0.0,
            accel_m_s2: 0.0,
            orientation_rad: 0.0,
            force_n: 0.0,
        }
    }
    pub fn typical() -> Self {
        Self {
            q_rad: 1e-4,
            qd_rad_s: 0.02,
            gyro_rad_s: 0.005,
            accel_m_s2: 0.05,
            orientation_rad: 0.002,
            force_n: 5.0,
        }
    }
}

/// The true state at one instant.
#[derive(Clone, Debug)]
pub struct Truth {
    pub utime: i64,
    pub p_world: Vector3<f64>,
    pub v_world: Vector3<f64>,
    pub world_r_pelvis: UnitQuaternion<f64>,
    pub omega_world: Vector3<f64>,
    pub q: [f64; NUM_JOINTS],
    pub qd: [f64; NUM_JOINTS],
}

/// An owned ATLAS_STATE-like message.
#[derive(Clone, Debug)]
pub struct Message {
    pub utime: i64,
    pub names: Vec<String>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub tau: Vec<f64>,
    pub wrench: [Wrench; 2],
    pub imu: ImuSample,
}

impl Message {
    pub fn view(&self) -> estimator::SensorsIn<'_> {
        estimator::SensorsIn {
            utime: self.utime,
            joint_name: &self.names,
            joint_position: &self.q,
            joint_velocity: &self.qd,
            joint_effort: &self.tau,
            foot_wrench_sole: self.wrench,
            imu: self.imu,
        }
    }
}

/// The nominal standing posture, soles flat: hpy -0.5, kny 1.0, aky -0.5
/// (bent enough that the sway never straightens a knee).
pub fn standing_q() -> [f64; NUM_JOINTS] {
    let mut q = [0.0; NUM_JOINTS];
    for base in [18, 24] {
        q[base + 2] = -0.5;
        q[base + 3] = 1.0;
        q[base + 4] = -0.5;
    }
    q
}

/// A double-support sway: both feet fixed flat on z = 0 at y = ±0.12, the
/// pelvis swaying sideways and bobbing, with a small roll/yaw wobble. The leg
/// joints are found by inverse kinematics (Newton on the chain), so the feet
/// stay exactly anchored: a kinematic trajectory with known truth.
pub struct SwayRobot {
    pub amplitude_y_m: f64,
    pub amplitude_z_m: f64,
    pub period_s: f64,
    pub wobble_rad: f64,
    pub feet_world: [Isometry3<f64>; 2],
    q_guess: [f64; NUM_JOINTS],
    pub pelvis_height_m: f64,
}

impl SwayRobot {
    pub fn new() -> Self {
        let q = standing_q();
        let sole = LegChain::sole(0, &q);
        let height = -sole.pelvis_t_sole.translation.z;
        let feet_world = [0, 1].map(|side| {
            let s = LegChain::sole(side, &q);
            Isometry3::translation(
                s.pelvis_t_sole.translation.x,
                s.pelvis_t_sole.translation.y,
                0.0,
            )
        });
        Self {
            amplitude_y_m: 0.05,
            amplitude_z_m: 0.02,
            period_s: 2.0,
            wobble_rad: 0.03,
            feet_world,
            q_guess: q,
            pelvis_height_m: height,
        }
    }

    /// The pelvis pose at time t.
    fn pelvis(&self, t: f64) -> Isometry3<f64> {
        let w = 2.0 * std::f64::consts::PI / self.period_s;
        let p = Vector3::new(
            0.01 * (0.5 * w * t).sin(),
            self.amplitude_y_m * (w * t).sin(),
            self.pelvis_height_m + self.amplitude_z_m * (2.0 * w * t).sin(),
        );
        let r = UnitQuaternion::from_euler_angles(
            self.wobble_rad * (w * t).sin(),
            0.5 * self.wobble_rad * (1.3 * w * t).cos(),
            self.wobble_rad * (0.7 * w * t).sin(),
        );
        Isometry3::from_parts(p.into(), r)
    }

    /// Solve the legs' IK so each sole sits at its world pose.
    fn solve_legs(&mut self, pelvis: &Isometry3<f64>) -> [f64; NUM_JOINTS] {
        let mut q = self.q_guess;
        for side in 0..2 {
            let target = pelvis.inverse() * self.feet_world[side];
            let base = 18 + 6 * side;
            for _ in 0..20 {
                let s = LegChain::sole(side, &q);
                let dp = target.translation.vector - s.pelvis_t_sole.translation.vector;
                let dr = (target.rotation * s.pelvis_t_sole.rotation.inverse()).scaled_axis();
                let mut err = nalgebra::Vector6::zeros();
                err.fixed_rows_mut::<3>(0).copy_from(&dp);
                err.fixed_rows_mut::<3>(3).copy_from(&dr);
                if err.norm() < 1e-13 {
                    break;
                }
                let dq = leg_rates_for(&s, &err);
                for j in 0..6 {
                    q[base + j] += dq[j];
                }
            }
        }
        self.q_guess = q;
        q
    }

    /// The true state at `t`, velocities by central differences of the IK.
    pub fn truth(&mut self, utime: i64) -> Truth {
        let t = utime as f64 * 1e-6;
        let h = 1e-5;
        let pm = self.pelvis(t - h);
        let pp = self.pelvis(t + h);
        let p0 = self.pelvis(t);
        let qm = self.solve_legs(&pm);
        let qp = self.solve_legs(&pp);
        let q = self.solve_legs(&p0);
        let mut qd = [0.0; NUM_JOINTS];
        for i in 0..NUM_JOINTS {
            qd[i] = (qp[i] - qm[i]) / (2.0 * h);
        }
        let v_world = (pp.translation.vector - pm.translation.vector) / (2.0 * h);
        let omega_world = (pp.rotation * pm.rotation.inverse()).scaled_axis() / (2.0 * h);
        Truth {
            utime,
            p_world: p0.translation.vector,
            v_world,
            world_r_pelvis: p0.rotation,
            omega_world,
            q,
            qd,
        }
    }

    /// Pelvis acceleration in world at `t` by differences.
    pub fn accel_world(&self, t: f64) -> Vector3<f64> {
        let h = 1e-4;
        (self.pelvis(t + h).translation.vector - 2.0 * self.pelvis(t).translation.vector
            + self.pelvis(t - h).translation.vector)
            / (h * h)
    }
}

/// Turn the truth into a noisy sensor message. Both feet carry half the weight,
/// with the CoP at the sole origin (the ankle torque is zero).
pub fn sense(
    truth: &Truth,
    accel_world: Vector3<f64>,
    noise: &SensorNoise,
    rng: &mut Noise,
    weight_n: [f64; 2],
) -> Message {
    let q = truth.q.iter().map(|v| v + rng.gauss(noise.q_rad)).collect();
    let qd = truth
        .qd
        .iter()
        .map(|v| v + rng.gauss(noise.qd_rad_s))
        .collect();
    let r = truth.world_r_pelvis;
    let omega_pelvis = r.inverse() * truth.omega_world;
    let f_pelvis = r.inverse() * (accel_world + Vector3::new(0.0, 0.0, 9.81));
    let dq = UnitQuaternion::from_scaled_axis(Vector3::new(
        rng.gauss(noise.orientation_rad),
        rng.gauss(noise.orientation_rad),
        rng.gauss(noise.orientation_rad),
    ));
    let qm = (r * dq).into_inner();
    let g = |v: f64, s: f64, rng: &mut Noise| v + rng.gauss(s);
    let wrench = [0, 1].map(|side| Wrench {
        force: [
            g(0.0, noise.force_n, rng),
            g(0.0, noise.force_n, rng),
            g(weight_n[side], noise.force_n, rng),
        ],
        torque: [
            g(0.0, 0.1 * noise.force_n, rng),
            g(0.0, 0.1 * noise.force_n, rng),
            0.0,
        ],
    });
    Message {
        utime: truth.utime,
        names: joint_names().to_vec(),
        q,
        qd,
        tau: vec![0.0; NUM_JOINTS],
        wrench,
        imu: ImuSample {
            orientation_wxyz: [qm.w, qm.i, qm.j, qm.k],
            angular_velocity_imu: [
                omega_pelvis.x + rng.gauss(noise.gyro_rad_s),
                omega_pelvis.y + rng.gauss(noise.gyro_rad_s),
                omega_pelvis.z + rng.gauss(noise.gyro_rad_s),
            ],
            linear_acceleration_imu: [
                f_pelvis.x + rng.gauss(noise.accel_m_s2),
                f_pelvis.y + rng.gauss(noise.accel_m_s2),
                f_pelvis.z + rng.gauss(noise.accel_m_s2),
            ],
        },
    }
}
