//! The estimator's pure core: one ATLAS_STATE-like input in, one robot state
//! and one status out. No sockets, no allocation per tick.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::base_kalman::BaseKalman;
use crate::contact_detector::{cop_sole, SchmittTrigger, Wrench};
use crate::joint_velocity_filter::JointVelocityFilter;
use crate::kinematics::{LegKinematics, SoleKinematics, NUM_JOINTS};
use crate::leg_odometry::{FootInput, FootMeasurement, LegOdometry};
use crate::orientation_filter::{ImuSample, OrientationFilter};
use crate::settings::EstimatorSettings;

/// Input faults, the bits of `foothold.estimator_status_t.faults`.
pub mod faults {
    use lcmtypes::foothold::estimator_status_t as S;
    pub const MISSING_SENSOR: i32 = S::FAULT_MISSING_SENSOR;
    pub const NONFINITE: i32 = S::FAULT_NONFINITE;
    pub const TIME_BACKWARDS: i32 = S::FAULT_TIME_BACKWARDS;
    pub const REINITIALISED: i32 = S::FAULT_REINITIALISED;
    pub const GAP: i32 = S::FAULT_GAP;
}

/// One sensor message, borrowed (so decoding an LCM message costs no copy).
#[derive(Debug, Clone, Copy)]
pub struct SensorsIn<'a, S: AsRef<str> = String> {
    /// Sim time [us].
    pub utime: i64,
    /// Names of the joints in the arrays below; empty means URDF order.
    pub joint_name: &'a [S],
    pub joint_position: &'a [f64],
    pub joint_velocity: &'a [f64],
    pub joint_effort: &'a [f64],
    /// `[LEFT, RIGHT]`, ground on foot, in the sole frame.
    pub foot_wrench_sole: [Wrench; 2],
    pub imu: ImuSample,
}

/// The estimated robot state (DESIGN §3): pelvis link frame in world, twist in
/// world axes, joints in URDF order.
#[derive(Debug, Clone)]
pub struct RobotStateEstimate {
    pub utime: i64,
    pub pelvis_position_world: Vector3<f64>,
    pub pelvis_orientation_world: UnitQuaternion<f64>,
    pub pelvis_linear_velocity_world: Vector3<f64>,
    pub pelvis_angular_velocity_world: Vector3<f64>,
    pub joint_position: [f64; NUM_JOINTS],
    pub joint_velocity: [f64; NUM_JOINTS],
    pub joint_effort: [f64; NUM_JOINTS],
    pub foot_wrench_sole: [Wrench; 2],
    /// Whether the state has ever been initialised (false: outputs are placeholders).
    pub valid: bool,
}

impl Default for RobotStateEstimate {
    fn default() -> Self {
        Self {
            utime: 0,
            pelvis_position_world: Vector3::zeros(),
            pelvis_orientation_world: UnitQuaternion::identity(),
            pelvis_linear_velocity_world: Vector3::zeros(),
            pelvis_angular_velocity_world: Vector3::zeros(),
            joint_position: [0.0; NUM_JOINTS],
            joint_velocity: [0.0; NUM_JOINTS],
            joint_effort: [0.0; NUM_JOINTS],
            foot_wrench_sole: [Wrench::default(); 2],
            valid: false,
        }
    }
}

/// Contacts, CoPs, faults and counters (ESTIMATOR_STATUS).
#[derive(Debug, Clone, Default)]
pub struct EstimatorStatus {
    pub utime: i64,
    pub in_contact: [bool; 2],
    pub fz: [f64; 2],
    /// Sole frame [m]; the last valid CoP is held while F_z is too small.
    pub cop_sole: [[f64; 2]; 2],
    /// Bit set of [`faults`] seen on this message.
    pub faults: i32,
    pub messages: i64,
    pub rejected: i64,
    pub reinitialisations: i64,
    /// Filled by the I/O layer, which owns the clock.
    pub process_us: f64,
    /// The orientation filter's estimate of the gyro's bias, pelvis axes [rad/s].
    pub gyro_bias_pelvis: [f64; 3],
}

/// The joint-name layout last seen, so names are compared, not re-mapped, per tick.
#[derive(Debug, Clone)]
struct JointLayout {
    /// `index[i]` = position in the message of URDF joint `i`.
    index: [usize; NUM_JOINTS],
}

/// Per-tick workspace, allocated once.
#[derive(Debug, Clone)]
struct Workspace {
    q: [f64; NUM_JOINTS],
    qd: [f64; NUM_JOINTS],
    tau: [f64; NUM_JOINTS],
    soles: [SoleKinematics; 2],
}

/// The estimator: settings, the model (as [`LegKinematics`]), the filters.
pub struct Estimator<K: LegKinematics> {
    settings: EstimatorSettings,
    kinematics: K,
    joint_names: [String; NUM_JOINTS],
    leg_joints: [[usize; 6]; 2],
    layout: JointLayout,
    orientation: OrientationFilter,
    joints: JointVelocityFilter<NUM_JOINTS>,
    base: BaseKalman,
    odometry: LegOdometry,
    contact: [SchmittTrigger; 2],
    ws: Workspace,
    last_utime: Option<i64>,
    initialised: bool,
    out: RobotStateEstimate,
    status: EstimatorStatus,
}

impl<K: LegKinematics> Estimator<K> {
    /// `joint_names` are the URDF-order names ATLAS_STATE should carry.
    pub fn new(
        settings: EstimatorSettings,
        kinematics: K,
        joint_names: [String; NUM_JOINTS],
    ) -> Result<Self, crate::settings::SettingsError> {
        settings.validate()?;
        let s = &settings;
        let [w, x, y, z] = s.imu_in_pelvis_wxyz;
        let pelvis_r_imu = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        let leg_joints = kinematics.leg_joints();
        let mut index = [0; NUM_JOINTS];
        for (i, v) in index.iter_mut().enumerate() {
            *v = i;
        }
        Ok(Self {
            orientation: OrientationFilter::new(pelvis_r_imu, s.orientation_correction_rate_hz)
                .with_bias_rate(s.gyro_bias_rate_hz2),
            joints: JointVelocityFilter::new(
                s.nominal_dt_s,
                s.joint_position_noise_rad,
                s.joint_velocity_noise_rad_s,
                s.joint_acceleration_noise,
            ),
            base: BaseKalman::new(s.accel_noise, s.accel_bias_walk, s.gravity_m_s2),
            odometry: LegOdometry::new(s.anchor_max_foot_rate_rad_s)
                .with_lay_ticks((s.anchor_lay_s / s.nominal_dt_s).round() as u32),
            contact: [SchmittTrigger::new(s.contact_on_n, s.contact_off_n); 2],
            ws: Workspace {
                q: [0.0; NUM_JOINTS],
                qd: [0.0; NUM_JOINTS],
                tau: [0.0; NUM_JOINTS],
                soles: [SoleKinematics::default(); 2],
            },
            settings,
            kinematics,
            joint_names,
            leg_joints,
            layout: JointLayout { index },
            last_utime: None,
            initialised: false,
            out: RobotStateEstimate::default(),
            status: EstimatorStatus::default(),
        })
    }

    pub fn settings(&self) -> &EstimatorSettings {
        &self.settings
    }

    pub fn joint_names(&self) -> &[String; NUM_JOINTS] {
        &self.joint_names
    }

    /// The accelerometer bias the filter has learnt, pelvis axes [m/s^2].
    pub fn accel_bias_pelvis(&self) -> Vector3<f64> {
        self.base.accel_bias_pelvis()
    }

    /// Map the message's joint names onto the URDF order. Returns false if a
    /// joint is missing or the names do not match the array lengths.
    fn update_layout<S: AsRef<str>>(&mut self, names: &[S], len: usize) -> bool {
        if names.is_empty() {
            if len != NUM_JOINTS {
                return false;
            }
            for (i, v) in self.layout.index.iter_mut().enumerate() {
                *v = i;
            }
            return true;
        }
        if names.len() != len {
            return false;
        }
        // Fast path: the layout seen last time still matches.
        let same = self
            .layout
            .index
            .iter()
            .zip(self.joint_names.iter())
            .all(|(&k, want)| names.get(k).is_some_and(|n| n.as_ref() == want));
        if same {
            return true;
        }
        for (i, want) in self.joint_names.iter().enumerate() {
            match names.iter().position(|n| n.as_ref() == want) {
                Some(k) => self.layout.index[i] = k,
                None => return false,
            }
        }
        true
    }

    /// Gather the joints into URDF order; returns (positions ok, velocities ok).
    fn read_joints<S: AsRef<str>>(
        &mut self,
        s: &SensorsIn<'_, S>,
        faults: &mut i32,
    ) -> (bool, bool) {
        let n = s.joint_position.len();
        if !self.update_layout(s.joint_name, n) || n == 0 {
            *faults |= faults::MISSING_SENSOR;
            return (false, false);
        }
        let mut q_ok = true;
        for (i, &k) in self.layout.index.iter().enumerate() {
            let v = s.joint_position[k];
            q_ok &= v.is_finite();
            self.ws.q[i] = v;
        }
        let mut qd_ok = s.joint_velocity.len() == n;
        if qd_ok {
            for (i, &k) in self.layout.index.iter().enumerate() {
                let v = s.joint_velocity[k];
                qd_ok &= v.is_finite();
                self.ws.qd[i] = v;
            }
        }
        if s.joint_effort.len() == n {
            for (i, &k) in self.layout.index.iter().enumerate() {
                let v = s.joint_effort[k];
                if v.is_finite() {
                    self.ws.tau[i] = v;
                } else {
                    *faults |= faults::NONFINITE;
                }
            }
        } else {
            *faults |= faults::MISSING_SENSOR;
        }
        if s.joint_velocity.len() != n {
            *faults |= faults::MISSING_SENSOR;
        } else if !qd_ok {
            *faults |= faults::NONFINITE;
        }
        if !q_ok {
            *faults |= faults::NONFINITE;
        }
        (q_ok, qd_ok)
    }

    /// Process one sensor message.
    pub fn step<S: AsRef<str>>(
        &mut self,
        s: &SensorsIn<'_, S>,
    ) -> (&RobotStateEstimate, &EstimatorStatus) {
        let mut faults = 0;
        let mut reinit = !self.initialised;

        // Time.
        let dt = match self.last_utime {
            None => 0.0,
            Some(last) if s.utime < last => {
                faults |= faults::TIME_BACKWARDS;
                reinit = true;
                0.0
            }
            Some(last) => {
                let dt = (s.utime - last) as f64 * 1e-6;
                if dt > self.settings.max_gap_s {
                    faults |= faults::GAP;
                }
                if dt > self.settings.reinit_gap_s {
                    reinit = true;
                }
                dt
            }
        };
        self.last_utime = Some(s.utime);

        // Sensors.
        let (q_ok, qd_ok) = self.read_joints(s, &mut faults);
        let imu = self.orientation.to_pelvis(&s.imu);
        if imu.world_r_pelvis.is_none()
            || imu.angular_velocity_pelvis.is_none()
            || imu.specific_force_pelvis.is_none()
        {
            let all_zero = s.imu.orientation_wxyz.iter().all(|&c| c == 0.0);
            faults |= if all_zero {
                faults::MISSING_SENSOR
            } else {
                faults::NONFINITE
            };
        }

        // Contacts and CoPs; a non-finite wrench holds the previous contact state.
        for side in 0..2 {
            let w = &s.foot_wrench_sole[side];
            if w.is_finite() {
                let fz = w.force[2];
                self.status.fz[side] = fz;
                self.status.in_contact[side] = self.contact[side].update(fz);
                if let Some(cop) = cop_sole(w, 0.5 * self.settings.contact_off_n) {
                    self.status.cop_sole[side] = cop;
                }
                self.out.foot_wrench_sole[side] = *w;
            } else {
                faults |= faults::NONFINITE;
            }
        }

        let usable = q_ok && imu.world_r_pelvis.is_some();
        if reinit {
            if usable {
                self.initialise(
                    imu.world_r_pelvis.unwrap_or_default(),
                    imu.angular_velocity_pelvis,
                    qd_ok,
                );
                faults |= faults::REINITIALISED;
            } else {
                // Nothing to initialise from; publish the placeholder, flagged.
                self.initialised = false;
            }
        } else {
            self.track(dt, q_ok, qd_ok, &imu);
        }

        let bad = faults & (faults::MISSING_SENSOR | faults::NONFINITE) != 0;
        self.status.messages += 1;
        self.status.gyro_bias_pelvis = self.orientation.gyro_bias_pelvis.into();
        if bad {
            self.status.rejected += 1;
        }
        self.status.faults = faults;
        self.status.utime = s.utime;
        self.out.utime = s.utime;
        self.out.joint_effort = self.ws.tau;
        self.out.valid = self.initialised;
        (&self.out, &self.status)
    }

    /// (Re-)initialise from the IMU orientation and the kinematics, with the
    /// lowest sole in contact (or the lowest sole) on the ground z = 0.
    fn initialise(
        &mut self,
        world_r_pelvis: UnitQuaternion<f64>,
        omega_pelvis: Option<Vector3<f64>>,
        qd_ok: bool,
    ) {
        self.orientation.reset(world_r_pelvis);
        let qd0 = if qd_ok { self.ws.qd } else { [0.0; NUM_JOINTS] };
        self.joints.reset(&self.ws.q, &qd0);
        self.kinematics.soles(&self.ws.q, &mut self.ws.soles);
        let r = world_r_pelvis.to_rotation_matrix();
        let sole_z = |side: usize| (r * self.ws.soles[side].pelvis_t_sole.translation.vector).z;
        let any_contact = self.status.in_contact.iter().any(|&c| c);
        let mut lowest = f64::INFINITY;
        for side in 0..2 {
            if self.status.in_contact[side] || !any_contact {
                lowest = lowest.min(sole_z(side));
            }
        }
        let [x0, y0] = self.settings.initial_pelvis_xy_m;
        let p0 = Vector3::new(x0, y0, -lowest);
        self.base
            .reset(p0, 1e-3, 0.05, self.settings.accel_bias_initial_sigma);
        self.odometry.release_all();
        // Start moving if the legs say so: one odometry velocity update.
        let omega_world = omega_pelvis.map(|w| world_r_pelvis * w);
        if let (true, Some(omega_world)) = (qd_ok, omega_world) {
            self.odometry_updates(&r.into_inner(), &omega_world);
        }
        self.initialised = true;
        self.status.reinitialisations += 1;
        self.fill_output(world_r_pelvis, omega_world.unwrap_or_default());
    }

    /// One nominal tick.
    fn track(
        &mut self,
        dt: f64,
        q_ok: bool,
        qd_ok: bool,
        imu: &crate::orientation_filter::ImuInPelvis,
    ) {
        let dt_filter = dt.min(self.settings.max_gap_s);
        let world_r_pelvis =
            self.orientation
                .update(dt_filter, imu.world_r_pelvis, imu.angular_velocity_pelvis);
        let r = world_r_pelvis.to_rotation_matrix().into_inner();
        let omega_pelvis = imu
            .angular_velocity_pelvis
            .unwrap_or_else(|| world_r_pelvis.inverse() * self.out.pelvis_angular_velocity_world);
        let omega_world = world_r_pelvis * omega_pelvis;

        if q_ok {
            self.joints
                .update(dt_filter, &self.ws.q, qd_ok.then_some(&self.ws.qd));
        } else {
            // Coast the joints: hold the last estimate.
            self.ws.q = self.joints.q;
        }

        self.base
            .predict(dt, &r, imu.specific_force_pelvis.as_ref());

        if q_ok {
            self.kinematics.soles(&self.joints.q, &mut self.ws.soles);
            self.odometry_updates(&r, &omega_world);
        } else {
            self.odometry.release_all();
        }
        self.fill_output(world_r_pelvis, omega_world);
    }

    /// Leg odometry from each foot in contact, fused into the base filter
    /// (the soles in `ws` must be current).
    ///
    /// A foot that only brushes the ground (a swing foot scuffing, a trailing foot
    /// unloading) can pass the contact trigger while it slides; its "foot at rest"
    /// velocity is then wrong by the sliding speed. So each foot's velocity noise
    /// grows as its share of the load falls, and when two feet disagree by more
    /// than `odometry_slip_m_s` the lighter one is dropped for the tick.
    fn odometry_updates(&mut self, r: &nalgebra::Matrix3<f64>, omega_world: &Vector3<f64>) {
        let mut measured: [Option<FootMeasurement>; 2] = [None; 2];
        for (side, slot) in measured.iter_mut().enumerate() {
            if !self.status.in_contact[side] {
                self.odometry.release(side);
                continue;
            }
            let mut qd_leg = [0.0; 6];
            for (j, &k) in self.leg_joints[side].iter().enumerate() {
                qd_leg[j] = self.joints.qd[k];
            }
            let foot = FootInput {
                sole: &self.ws.soles[side],
                qd_leg: &qd_leg,
                cop_sole: self.status.cop_sole[side],
            };
            let p_est = self.base.position();
            *slot = Some(self.odometry.measure(side, &foot, r, omega_world, &p_est));
        }
        let load = self.status.fz.map(|f| f.max(0.0));
        let total = load[0] + load[1];
        if let [Some(a), Some(b)] = measured {
            let disagreement = (a.pelvis_velocity_world - b.pelvis_velocity_world).norm();
            if disagreement > self.settings.odometry_slip_m_s {
                let lighter = if load[0] < load[1] { 0 } else { 1 };
                measured[lighter] = None;
                self.odometry.release(lighter);
            }
        }
        for (side, m) in measured.iter().enumerate() {
            let Some(m) = m else { continue };
            let share = if total > 0.0 { load[side] / total } else { 0.5 };
            let sigma = self.settings.odometry_velocity_noise_m_s / share.max(0.05).sqrt();
            self.base.update_velocity(&m.pelvis_velocity_world, sigma);
            if let Some(p) = m.pelvis_position_world {
                self.base
                    .update_position(&p, self.settings.odometry_position_noise_m);
            }
        }
    }

    fn fill_output(&mut self, world_r_pelvis: UnitQuaternion<f64>, omega_world: Vector3<f64>) {
        self.out.pelvis_position_world = self.base.position();
        self.out.pelvis_linear_velocity_world = self.base.velocity();
        self.out.pelvis_orientation_world = world_r_pelvis;
        self.out.pelvis_angular_velocity_world = omega_world;
        self.out.joint_position = self.joints.q;
        self.out.joint_velocity = self.joints.qd;
    }
}
