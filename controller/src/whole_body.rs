//! From the robot state and this tick's desireds to joint torques: the model pass, the
//! motion tasks (swing/support feet, pelvis and chest orientation, arm and neck
//! posture), one QP solve and inverse dynamics (paper §II; DESIGN §4).
//!
//! The model and every workspace are set up once in `new`; a tick allocates nothing.

// Per-foot loops index several parallel [left, right] arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::balance::leg_stretch::LegGeometry;
use crate::robot_state::RobotState;
use crate::walking::{Side, SwingSample};
use crate::wbc::inverse_dynamics::ContactForce;
use crate::wbc::{
    inverse_dynamics, AnkleTorqueLimit, FootContact, JointLimits, MomentumWeight, MotionTask,
    TaskKind, WbcError, WbcInput, WbcSettings, WbcSolution, WholeBodyQp,
};
use model::atlas::{self, JOINT_NAMES, NUM_JOINTS};
use model::frames::ReferenceFrame;
use model::nalgebra::Matrix6xX;
use model::{Data, Model};
use nalgebra::{
    DMatrix, DVector, Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3,
    Vector6,
};
use serde::{Deserialize, Serialize};

/// PD gains of the motion tasks and the joint-level feedback.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WholeBodyGains {
    pub swing_kp_linear: f64,
    pub swing_kd_linear: f64,
    /// The swing foot's height has its own, stiffer gains: with the horizontal ones it
    /// sagged centimetres below its trajectory on 0.8 m swings and scuffed the ground
    /// short of its foothold (raising the height's QP weight instead upset turning).
    pub swing_kp_vertical: f64,
    pub swing_kd_vertical: f64,
    pub swing_kp_angular: f64,
    pub swing_kd_angular: f64,
    /// Damping of a support foot's residual motion [1/s].
    pub support_kd: f64,
    /// On a line or point stance, the pelvis's and the chest's roll and pitch weights are
    /// scaled by these: the upper body then supplies the angular momentum the CoP cannot,
    /// instead of the swing leg (which trailed its trajectory and caught the next block).
    pub poor_stance_pelvis_weight_scale: f64,
    pub poor_stance_chest_weight_scale: f64,
    /// The pelvis's scale instead while a foot in contact stands on a point. At 0.1 the
    /// pelvis tipped 28° back and sideways in every swing off a post (the swing leg's
    /// angular momentum, with no ankle moment to take it), which pulled the stance knee
    /// to its 0 rad limit; the next swing then left with that knee locked (`point`, the
    /// (c) test's falls). The chest, at its scale, still turns for the upper body.
    pub point_stance_pelvis_weight_scale: f64,
    /// Foot flat (DESIGN §4 step 7): orientation PD of a support foot on a line or
    /// point, which is a hinge the contact forces cannot hold.
    pub foot_flat_kp: f64,
    pub foot_flat_kd: f64,
    /// QP weight of a foot-flat foot's angular rows (the support foot weight elsewhere).
    pub foot_flat_weight: f64,
    pub pelvis_kp: f64,
    pub pelvis_kd: f64,
    pub chest_kp: f64,
    pub chest_kd: f64,
    pub posture_kp: f64,
    pub posture_kd: f64,
    /// CoM height: ḣ_z = m (kp (z_d − z) − kd ż).
    pub height_kp: f64,
    pub height_kd: f64,
    /// Velocity feedback on integrated desired accelerations [N m s/rad] (paper ref [12]):
    /// legs and back, arms, neck and the ankles.
    pub velocity_feedback_legs: f64,
    pub velocity_feedback_ankles: f64,
    pub velocity_feedback_arms: f64,
    /// Per-tick leak of the integrated desired velocity towards the measured one.
    pub velocity_integration_leak: f64,
}

impl Default for WholeBodyGains {
    fn default() -> Self {
        Self {
            swing_kp_linear: 150.0,
            swing_kd_linear: 25.0,
            swing_kp_vertical: 600.0,
            swing_kd_vertical: 49.0,
            swing_kp_angular: 100.0,
            swing_kd_angular: 20.0,
            support_kd: 10.0,
            poor_stance_pelvis_weight_scale: 0.1,
            poor_stance_chest_weight_scale: 0.1,
            point_stance_pelvis_weight_scale: 1.0,
            foot_flat_kp: 200.0,
            foot_flat_kd: 28.0,
            foot_flat_weight: 50.0,
            pelvis_kp: 100.0,
            pelvis_kd: 20.0,
            chest_kp: 100.0,
            chest_kd: 20.0,
            posture_kp: 50.0,
            posture_kd: 14.0,
            height_kp: 40.0,
            height_kd: 12.0,
            velocity_feedback_legs: 10.0,
            velocity_feedback_ankles: 2.0,
            velocity_feedback_arms: 2.0,
            velocity_integration_leak: 0.02,
        }
    }
}

/// Nominal joint posture for the arms and neck (arms down beside the body).
pub fn nominal_posture() -> [f64; NUM_JOINTS] {
    let mut q = [0.0; NUM_JOINTS];
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        q[j] = match *name {
            "l_arm_shx" => -1.3,
            "r_arm_shx" => 1.3,
            "l_arm_elx" => 0.5,
            "r_arm_elx" => -0.5,
            "l_arm_ely" | "r_arm_ely" => 1.8,
            "l_leg_hpy" | "r_leg_hpy" => -0.4,
            "l_leg_kny" | "r_leg_kny" => 0.8,
            "l_leg_aky" | "r_leg_aky" => -0.4,
            _ => 0.0,
        };
    }
    q
}

fn is_posture_joint(name: &str) -> bool {
    name.contains("_arm_") || name == "neck_ry"
}

/// What the robot's kinematics are this tick, for the walking and balance layers.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    pub com: Vector3<f64>,
    pub com_velocity: Vector3<f64>,
    pub mass: f64,
    pub sole_pose: [Isometry3<f64>; 2],
    /// Sole frame origin velocity and angular velocity, world axes.
    pub sole_linear_velocity: [Vector3<f64>; 2],
    pub sole_angular_velocity: [Vector3<f64>; 2],
    pub pelvis_rotation: UnitQuaternion<f64>,
    /// Each leg's hip-pitch and ankle-pitch joints, world frame (`balance::leg_stretch`).
    pub hip: [Vector3<f64>; 2],
    pub ankle: [Vector3<f64>; 2],
}

/// This tick's desireds from walking, balance and foothold estimation.
#[derive(Clone, Copy, Debug)]
pub struct WholeBodyDesired {
    pub in_contact: [bool; 2],
    /// The 4 contact points of each foot (sole frame).
    pub contact_points_sole: [[Vector2<f64>; 4]; 2],
    pub cop_desired_sole: [Option<Vector2<f64>>; 2],
    /// Orientation a support foot is held at (foot flat), when its foothold cannot hold it;
    /// any such foot also lets the torso roll and pitch more.
    pub foot_flat: [Option<UnitQuaternion<f64>>; 2],
    /// A foot in contact stands on a point: the pelvis keeps more of its roll and pitch
    /// weight (`WholeBodyGains::point_stance_pelvis_weight_scale`).
    pub on_point: bool,
    pub swing: Option<(Side, SwingSample)>,
    /// The swing lands on a point or a line, where a centimetre decides the foothold:
    /// while lunging its weight goes up with the momentum weight, so the lunge does not
    /// drag it off its landing spot (it pulled a foot 3 cm back off a post; on
    /// `random-lines` 6 of 95 landings were over 1 cm beside their line, 4 of 110 with
    /// it raised). Elsewhere the swing keeps its normal weight, free to help the lunge:
    /// raised for every swing, a square-up swing on flat ground landed 5.7° off its yaw.
    pub swing_lands_on_hinge: bool,
    /// Desired linear momentum rate, x and y from the CMP law [N]; z from the height law.
    pub momentum_rate_xy: Vector2<f64>,
    pub momentum_weight: MomentumWeight,
    pub com_height: f64,
    /// Heading of the pelvis and chest [rad].
    pub yaw: f64,
    /// What each support foot's contact moments about its ankle may reach, [pitch (aky),
    /// roll (akx)] [N m]; `None` leaves them to the effort clamp.
    pub ankle_torque_limits: [Option<[f64; 2]>; 2],
}

#[derive(Clone, Debug)]
pub struct WholeBodyOutput {
    /// Joint torques within the effort limits.
    pub tau_joints: [f64; NUM_JOINTS],
    /// The inverse-dynamics torques before the effort limits (what saturated asked for).
    pub tau_requested: [f64; NUM_JOINTS],
    pub vdot_joints: [f64; NUM_JOINTS],
    /// Integrated desired joint velocity for the velocity feedback.
    pub qd_desired: [f64; NUM_JOINTS],
    pub velocity_gain: [f64; NUM_JOINTS],
    /// CoP per foot the QP chose (sole frame).
    pub cop_qp_sole: [Option<Vector2<f64>>; 2],
    pub normal_force_qp: [f64; 2],
    /// The CMP the QP's forces realise: the point where the resultant force line
    /// crosses the ground plane at the CoP height (world x, y).
    pub cmp_qp: Vector2<f64>,
    /// The swing foot's linear acceleration the QP chose (world), against what its
    /// task asked for: how much of the swing the balance objectives took.
    pub swing_acceleration: Option<(Vector3<f64>, Vector3<f64>)>,
    /// The pelvis's angular acceleration the QP chose, pelvis frame [rad/s²].
    pub pelvis_angular_acceleration: Vector3<f64>,
    pub qp_iterations: u32,
    pub qp_solve_us: f64,
    /// The reduced solve path failed and the full problem solved this tick.
    pub qp_full_problem: bool,
    /// |floating-base rows of τ|: ≈ 0 when forces and v̇ are consistent.
    pub base_residual: f64,
    /// Joints whose inverse-dynamics torque exceeded the effort limit this tick (bit j).
    pub saturated: u32,
}

pub struct WholeBodyController {
    pub gains: WholeBodyGains,
    model: Model,
    data: Data,
    qp: WholeBodyQp,
    input: WbcInput,
    sole_frames: [usize; 2],
    /// The ankle joints' centre (the foot body's origin) in each sole frame.
    ankle_in_sole: [Vector3<f64>; 2],
    pelvis_frame: usize,
    /// The bodies of each leg's hip-pitch and ankle-pitch joints.
    hip_body: [usize; 2],
    ankle_body: [usize; 2],
    legs: [LegGeometry; 2],
    chest_frame: usize,
    jac: [Matrix6xX<f64>; 4],
    jac_dyn: [DMatrix<f64>; 2],
    jdot_v: [Vector6<f64>; 4],
    tau: DVector<f64>,
    effort_limit: [f64; NUM_JOINTS],
    posture: [f64; NUM_JOINTS],
    posture_mask: [bool; NUM_JOINTS],
    qd_integrated: [f64; NUM_JOINTS],
    velocity_gain: [f64; NUM_JOINTS],
    kinematics: Option<Kinematics>,
    output: WholeBodyOutput,
}

const TASK_FOOT: [usize; 2] = [0, 1];
const TASK_PELVIS: usize = 2;
const TASK_CHEST: usize = 3;

fn frame(model: &Model, name: &str) -> Result<usize, WbcError> {
    model.frame_id(name).ok_or(WbcError::InvalidInput(
        "the model lacks a frame the controller needs",
    ))
}

impl WholeBodyController {
    pub fn new(gains: WholeBodyGains, settings: WbcSettings) -> Result<Self, WbcError> {
        let model = atlas::model()
            .map_err(|_| WbcError::InvalidInput("the embedded Atlas model does not load"))?;
        let nv = model.nv;
        let limits = atlas::joint_limits(&model);
        if limits.len() != NUM_JOINTS {
            return Err(WbcError::InvalidInput(
                "the Atlas model lacks some of the 30 joints",
            ));
        }
        let qp_limits = JointLimits {
            q_min: DVector::from_iterator(NUM_JOINTS, limits.iter().map(|l| l.lower)),
            q_max: DVector::from_iterator(NUM_JOINTS, limits.iter().map(|l| l.upper)),
            qd_max: DVector::from_iterator(NUM_JOINTS, limits.iter().map(|l| l.velocity)),
        };
        let mut effort_limit = [0.0; NUM_JOINTS];
        let mut velocity_gain = [0.0; NUM_JOINTS];
        let mut posture_mask = [false; NUM_JOINTS];
        for (j, name) in JOINT_NAMES.iter().enumerate() {
            effort_limit[j] = limits[j].effort;
            posture_mask[j] = is_posture_joint(name);
            velocity_gain[j] = if name.contains("_ak") {
                gains.velocity_feedback_ankles
            } else if name.contains("_leg_") || name.starts_with("back") {
                gains.velocity_feedback_legs
            } else if name.ends_with("wry2") {
                0.0
            } else {
                gains.velocity_feedback_arms
            };
        }
        let mut input = WbcInput::new(nv);
        input.tasks = vec![
            MotionTask::new(TaskKind::SupportFoot, 6, nv, &settings),
            MotionTask::new(TaskKind::SupportFoot, 6, nv, &settings),
            MotionTask::new(TaskKind::PelvisOrientation, 3, nv, &settings),
            MotionTask::new(TaskKind::ChestOrientation, 3, nv, &settings),
        ];
        let sole_frames = [
            frame(&model, atlas::Side::Left.sole_frame())?,
            frame(&model, atlas::Side::Right.sole_frame())?,
        ];
        let ankle_in_sole = sole_frames.map(|f| model.frames[f].placement.inverse().trans);
        let pelvis_frame = frame(&model, "pelvis")?;
        let missing_leg =
            || WbcError::InvalidInput("the model lacks a leg joint the controller needs");
        let body = |name: &str| model.body_of_joint(name).ok_or_else(missing_leg);
        let hip_body = [body("l_leg_hpy")?, body("r_leg_hpy")?];
        let ankle_body = [body("l_leg_aky")?, body("r_leg_aky")?];
        let leg = |knee: &str, ankle: &str| {
            LegGeometry::from_model(&model, knee, ankle).ok_or_else(missing_leg)
        };
        let legs = [
            leg("l_leg_kny", "l_leg_aky")?,
            leg("r_leg_kny", "r_leg_aky")?,
        ];
        let chest_frame = frame(&model, "utorso")?;
        let data = Data::new(&model);
        let qp = WholeBodyQp::new(settings, qp_limits, nv)?;
        Ok(Self {
            gains,
            qp,
            input,
            sole_frames,
            ankle_in_sole,
            pelvis_frame,
            hip_body,
            ankle_body,
            legs,
            chest_frame,
            jac: std::array::from_fn(|_| Matrix6xX::zeros(nv)),
            jac_dyn: std::array::from_fn(|_| DMatrix::zeros(6, nv)),
            jdot_v: [Vector6::zeros(); 4],
            tau: DVector::zeros(nv),
            effort_limit,
            posture: nominal_posture(),
            posture_mask,
            qd_integrated: [0.0; NUM_JOINTS],
            velocity_gain,
            kinematics: None,
            output: WholeBodyOutput {
                tau_joints: [0.0; NUM_JOINTS],
                tau_requested: [0.0; NUM_JOINTS],
                vdot_joints: [0.0; NUM_JOINTS],
                qd_desired: [0.0; NUM_JOINTS],
                velocity_gain,
                cop_qp_sole: [None; 2],
                normal_force_qp: [0.0; 2],
                cmp_qp: Vector2::zeros(),
                swing_acceleration: None,
                pelvis_angular_acceleration: Vector3::zeros(),
                qp_iterations: 0,
                qp_solve_us: 0.0,
                qp_full_problem: false,
                base_residual: 0.0,
                saturated: 0,
            },
            data,
            model,
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The ankle joints' centre in `side`'s sole frame [m].
    pub fn ankle_in_sole(&self, side: usize) -> Vector3<f64> {
        self.ankle_in_sole[side]
    }

    /// The shorter leg's hip-to-ankle length with its knee at `q` [m].
    pub fn leg_length_at_knee(&self, q: f64) -> f64 {
        self.legs
            .iter()
            .map(|l| l.length_at_knee(q))
            .fold(f64::INFINITY, f64::min)
    }

    pub fn effort_limits(&self) -> &[f64; NUM_JOINTS] {
        &self.effort_limit
    }

    pub fn wbc_settings(&self) -> &WbcSettings {
        self.qp.settings()
    }

    /// Reset the integrated desired velocities to the measured ones (after a safe mode).
    pub fn reset_integrators(&mut self, state: &RobotState) {
        for j in 0..NUM_JOINTS {
            self.qd_integrated[j] = state.v[6 + j];
        }
    }

    /// The model pass for this state: everything the QP and the walking layers need.
    pub fn update_kinematics(&mut self, state: &RobotState) -> Result<Kinematics, WbcError> {
        let (model, data) = (&self.model, &mut self.data);
        model::compute_all_terms(model, data, &state.q, &state.v)
            .map_err(|_| WbcError::InvalidInput("model pass failed"))?;
        model::update_frame_placements(model, data);
        let frames = [
            self.sole_frames[0],
            self.sole_frames[1],
            self.pelvis_frame,
            self.chest_frame,
        ];
        for (k, &f) in frames.iter().enumerate() {
            model::frame_jacobian(
                model,
                data,
                f,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jac[k],
            )
            .map_err(|_| WbcError::InvalidInput("frame Jacobian failed"))?;
            let a = model::frame_jdot_v(model, data, f, ReferenceFrame::LocalWorldAligned)
                .map_err(|_| WbcError::InvalidInput("frame bias acceleration failed"))?;
            self.jdot_v[k] = a.to_vector();
        }
        let mut sole_pose = [Isometry3::identity(); 2];
        let mut lin = [Vector3::zeros(); 2];
        let mut ang = [Vector3::zeros(); 2];
        for s in 0..2 {
            let m = data.o_m_f[self.sole_frames[s]];
            sole_pose[s] = Isometry3::from_parts(
                Translation3::from(m.trans),
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m.rot)),
            );
            let v = &self.jac[s] * &state.v;
            lin[s] = Vector3::new(v[0], v[1], v[2]);
            ang[s] = Vector3::new(v[3], v[4], v[5]);
        }
        let pelvis = data.o_m_f[self.pelvis_frame];
        let k = Kinematics {
            com: data.com,
            com_velocity: data.vcom,
            mass: self.model.total_mass(),
            sole_pose,
            sole_linear_velocity: lin,
            sole_angular_velocity: ang,
            pelvis_rotation: UnitQuaternion::from_rotation_matrix(
                &Rotation3::from_matrix_unchecked(pelvis.rot),
            ),
            hip: self.hip_body.map(|b| data.o_m_i[b].trans),
            ankle: self.ankle_body.map(|b| data.o_m_i[b].trans),
        };
        self.kinematics = Some(k);
        Ok(k)
    }

    /// The pelvis (`jac` 2) or chest (`jac` 3) held upright at heading `yaw`, its roll and
    /// pitch weights scaled by `roll_pitch_scale`.
    fn orientation_task(
        &mut self,
        task: usize,
        jac: usize,
        yaw: f64,
        roll_pitch_scale: f64,
        state: &RobotState,
    ) {
        let g = &self.gains;
        let (frame, kp, kd) = if jac == 2 {
            (self.pelvis_frame, g.pelvis_kp, g.pelvis_kd)
        } else {
            (self.chest_frame, g.chest_kp, g.chest_kd)
        };
        let r = self.data.o_m_f[frame].rot;
        let r_d = Rotation3::from_euler_angles(0.0, 0.0, yaw);
        let error = rotation_error(&r_d, &Rotation3::from_matrix_unchecked(r));
        let w = self.jac[jac].fixed_rows::<3>(3) * &state.v;
        let settings = self.qp.settings();
        let nominal = if jac == 2 {
            settings.pelvis_orientation_weight
        } else {
            settings.chest_orientation_weight
        };
        let t = &mut self.input.tasks[task];
        t.active = true;
        for row in 0..3 {
            t.weight[row] = if row < 2 {
                nominal[row] * roll_pitch_scale
            } else {
                nominal[row]
            };
        }
        for row in 0..3 {
            for c in 0..self.model.nv {
                t.jacobian[(row, c)] = self.jac[jac][(3 + row, c)];
            }
            t.desired[row] = kp * error[row] - kd * w[row] - self.jdot_v[jac][3 + row];
        }
    }

    fn foot_task(&mut self, side: usize, desired: &WholeBodyDesired, state: &RobotState) {
        let settings = self.qp.settings();
        let g = &self.gains;
        let v = &self.jac[side] * &state.v;
        let task = &mut self.input.tasks[TASK_FOOT[side]];
        task.jacobian.copy_from(&self.jac[side]);
        task.active = true;
        let swing = desired.swing.filter(|(s, _)| s.index() == side);
        match swing {
            Some((_, sample)) => {
                if task.kind != TaskKind::SwingFoot {
                    task.kind = TaskKind::SwingFoot;
                    task.reset_weight(settings);
                }
                let linear_weight = match desired.momentum_weight {
                    MomentumWeight::High if desired.swing_lands_on_hinge => {
                        settings.swing_foot_linear_weight_high
                    }
                    _ => settings.swing_foot_linear_weight,
                };
                for r in 0..3 {
                    task.weight[r] = linear_weight;
                }
                let m = self.data.o_m_f[self.sole_frames[side]];
                let pos_err = sample.position - m.trans;
                let rot_err = rotation_error(
                    &sample.orientation.to_rotation_matrix(),
                    &Rotation3::from_matrix_unchecked(m.rot),
                );
                for r in 0..3 {
                    let (kp, kd) = if r == 2 {
                        (g.swing_kp_vertical, g.swing_kd_vertical)
                    } else {
                        (g.swing_kp_linear, g.swing_kd_linear)
                    };
                    task.desired[r] =
                        sample.acceleration[r] + kp * pos_err[r] + kd * (sample.velocity[r] - v[r])
                            - self.jdot_v[side][r];
                    task.desired[3 + r] = sample.angular_acceleration[r]
                        + g.swing_kp_angular * rot_err[r]
                        + g.swing_kd_angular * (sample.angular_velocity[r] - v[3 + r])
                        - self.jdot_v[side][3 + r];
                }
            }
            None => {
                if task.kind != TaskKind::SupportFoot {
                    task.kind = TaskKind::SupportFoot;
                    task.reset_weight(settings);
                }
                // A support foot holds still: zero acceleration, damping any slip.
                for r in 0..6 {
                    task.desired[r] = -g.support_kd * v[r] - self.jdot_v[side][r];
                }
                // On a line or a point it would roll: hold it flat.
                let flat_weight = match desired.foot_flat[side] {
                    Some(_) => g.foot_flat_weight,
                    None => settings.support_foot_weight,
                };
                for r in 3..6 {
                    task.weight[r] = flat_weight;
                }
                if let Some(flat) = desired.foot_flat[side] {
                    let m = self.data.o_m_f[self.sole_frames[side]];
                    let err = rotation_error(
                        &flat.to_rotation_matrix(),
                        &Rotation3::from_matrix_unchecked(m.rot),
                    );
                    for r in 0..3 {
                        task.desired[3 + r] = g.foot_flat_kp * err[r]
                            - g.foot_flat_kd * v[3 + r]
                            - self.jdot_v[side][3 + r];
                    }
                }
                task.active = desired.in_contact[side];
            }
        }
    }

    /// Solve this tick's QP and turn it into joint torques. Needs `update_kinematics` first.
    pub fn solve(
        &mut self,
        state: &RobotState,
        desired: &WholeBodyDesired,
    ) -> Result<&WholeBodyOutput, WbcError> {
        let kin = self
            .kinematics
            .ok_or(WbcError::InvalidInput("solve before update_kinematics"))?;
        let g_acc = 9.81;
        let m = kin.mass;
        // Centroidal quantities.
        self.input.centroidal_matrix.copy_from(&self.data.ag);
        self.input.centroidal_bias = self.data.dag_v;
        self.input.com_world = kin.com;
        let hz = m
            * (self.gains.height_kp * (desired.com_height - kin.com.z)
                - self.gains.height_kd * kin.com_velocity.z);
        self.input.momentum_rate_linear_desired =
            Vector3::new(desired.momentum_rate_xy.x, desired.momentum_rate_xy.y, hz);
        self.input.momentum_weight = desired.momentum_weight;
        self.input.gravity_wrench = Vector6::new(0.0, 0.0, -m * g_acc, 0.0, 0.0, 0.0);
        self.input.external_wrench = Vector6::zeros();
        // Motion tasks.
        for side in 0..2 {
            self.foot_task(side, desired, state);
        }
        let g = &self.gains;
        let (pelvis_scale, chest_scale) = if desired.foot_flat.iter().all(Option::is_none) {
            (1.0, 1.0)
        } else if desired.on_point {
            (
                g.point_stance_pelvis_weight_scale,
                g.poor_stance_chest_weight_scale,
            )
        } else {
            (
                g.poor_stance_pelvis_weight_scale,
                g.poor_stance_chest_weight_scale,
            )
        };
        self.orientation_task(TASK_PELVIS, 2, desired.yaw, pelvis_scale, state);
        self.orientation_task(TASK_CHEST, 3, desired.yaw, chest_scale, state);
        // Posture of the arms and neck.
        let w_posture = self.qp.settings().posture_weight;
        for j in 0..NUM_JOINTS {
            let i = 6 + j;
            if self.posture_mask[j] {
                self.input.posture_weight[i] = w_posture;
                self.input.posture_desired[i] = self.gains.posture_kp
                    * (self.posture[j] - state.q[7 + j])
                    - self.gains.posture_kd * state.v[i];
            } else {
                self.input.posture_weight[i] = 0.0;
                self.input.posture_desired[i] = 0.0;
            }
        }
        for j in 0..6 {
            self.input.posture_weight[j] = 0.0;
        }
        // Contacts.
        for side in 0..2 {
            let pose = &kin.sole_pose[side];
            let foot = &mut self.input.feet[side];
            *foot = FootContact {
                in_contact: desired.in_contact[side],
                sole_position_world: pose.translation.vector,
                sole_rotation_world: *pose.rotation.to_rotation_matrix().matrix(),
                num_points: 4,
                cop_desired_sole: desired.cop_desired_sole[side]
                    .filter(|_| desired.in_contact[side]),
                ankle_torque_limit: desired.ankle_torque_limits[side].map(|[pitch, roll]| {
                    AnkleTorqueLimit {
                        ankle_world: (pose * Point3::from(self.ankle_in_sole[side])).coords,
                        roll,
                        pitch,
                    }
                }),
                ..FootContact::default()
            };
            for (p, c) in desired.contact_points_sole[side].iter().enumerate() {
                foot.points_world[p] = (pose * Point3::new(c.x, c.y, 0.0)).coords;
            }
        }
        for j in 0..NUM_JOINTS {
            self.input.q_joints[j] = state.q[7 + j];
            self.input.qd_joints[j] = state.v[6 + j];
        }
        let dt = self.qp.settings().dt;
        let sol: &WbcSolution = self.qp.solve(&self.input)?;
        // Inverse dynamics with the sole wrenches [force; torque about the sole origin].
        let mut wrench = [[0.0; 6]; 2];
        for side in 0..2 {
            let w = &sol.feet[side];
            wrench[side] = [
                w.force_world.x,
                w.force_world.y,
                w.force_world.z,
                w.torque_world.x,
                w.torque_world.y,
                w.torque_world.z,
            ];
            self.jac_dyn[side].copy_from(&self.jac[side]);
        }
        let contacts = [
            ContactForce {
                jacobian: &self.jac_dyn[0],
                force: &wrench[0],
            },
            ContactForce {
                jacobian: &self.jac_dyn[1],
                force: &wrench[1],
            },
        ];
        inverse_dynamics(
            &self.data.mass_matrix,
            &self.data.nle,
            &sol.qp.vdot,
            &contacts,
            &mut self.tau,
        )?;
        let out = &mut self.output;
        out.base_residual = self.tau.rows(0, 6).norm();
        out.pelvis_angular_acceleration = sol.qp.vdot.fixed_rows::<3>(3).into_owned();
        let leak = self.gains.velocity_integration_leak;
        out.saturated = 0;
        for j in 0..NUM_JOINTS {
            let t = self.tau[6 + j];
            if t.abs() > self.effort_limit[j] {
                out.saturated |= 1 << j;
            }
            if !t.is_finite() {
                return Err(WbcError::InvalidInput(
                    "inverse dynamics gave a non-finite torque",
                ));
            }
            out.tau_requested[j] = t;
            out.tau_joints[j] = t.clamp(-self.effort_limit[j], self.effort_limit[j]);
            out.vdot_joints[j] = sol.qp.vdot[6 + j];
            let qd = state.v[6 + j];
            self.qd_integrated[j] += sol.qp.vdot[6 + j] * dt;
            self.qd_integrated[j] += leak * (qd - self.qd_integrated[j]);
            out.qd_desired[j] = self.qd_integrated[j];
        }
        out.velocity_gain = self.velocity_gain;
        for side in 0..2 {
            out.cop_qp_sole[side] = sol.feet[side].cop_sole;
            out.normal_force_qp[side] = sol.feet[side].normal_force;
        }
        // CMP of the QP's ground reaction: where the force line through the CoM meets the
        // ground (the load-weighted sole height).
        let mut force = Vector3::zeros();
        let mut z_ground = 0.0;
        let mut fz_sum = 0.0;
        for side in 0..2 {
            let w = &sol.feet[side];
            let p = kin.sole_pose[side].translation.vector;
            force += w.force_world;
            z_ground += p.z * w.normal_force.max(0.0);
            fz_sum += w.normal_force.max(0.0);
        }
        if fz_sum > 1.0 && force.z.abs() > 1.0 {
            z_ground /= fz_sum;
            // The line of action through the CoM (CMP definition): x_cmp = x_com − F_xy (z_com − z)/F_z.
            let h = kin.com.z - z_ground;
            out.cmp_qp = Vector2::new(
                kin.com.x - force.x * h / force.z,
                kin.com.y - force.y * h / force.z,
            );
        }
        out.swing_acceleration = desired.swing.map(|(side, _)| {
            let (jac, task) = (
                &self.jac[side.index()],
                &self.input.tasks[TASK_FOOT[side.index()]],
            );
            let chosen = Vector3::from_fn(|r, _| {
                jac.row(r).tr_dot(&sol.qp.vdot) + self.jdot_v[side.index()][r]
            });
            let asked = Vector3::from_fn(|r, _| task.desired[r] + self.jdot_v[side.index()][r]);
            (chosen, asked)
        });
        out.qp_iterations = sol.qp.iterations;
        out.qp_solve_us = sol.qp.total_time_s * 1e6;
        out.qp_full_problem = sol.qp.full_problem_fallback;
        Ok(&self.output)
    }
}

/// The rotation taking `actual` to `desired`, as a world-axis rotation vector. Through a
/// quaternion: `Rotation3::scaled_axis` takes acos of the trace, which is NaN when
/// rounding puts the trace of a near-identity rotation past 3.
fn rotation_error(desired: &Rotation3<f64>, actual: &Rotation3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(&(desired * actual.transpose())).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polygon::ConvexPolygon;
    use crate::robot_state::FootForce;

    fn joint(name: &str) -> usize {
        JOINT_NAMES.iter().position(|x| *x == name).expect("joint")
    }

    /// Atlas standing level, knees a little bent, its pelvis 0.93 m up.
    fn standing_state() -> RobotState {
        let mut state = RobotState::new();
        state.q[2] = 0.93;
        state.q[6] = 1.0;
        for side in ["l", "r"] {
            for (j, v) in [("hpy", -0.15), ("kny", 0.3), ("aky", -0.15)] {
                state.q[7 + joint(&format!("{side}_leg_{j}"))] = v;
            }
        }
        state
    }

    /// The four corners of a whole sole (sole frame).
    fn full_sole() -> [Vector2<f64>; 4] {
        [[0.13, 0.06], [-0.09, 0.06], [-0.09, -0.06], [0.13, -0.06]]
            .map(|[x, y]| Vector2::new(x, y))
    }

    /// A sole's orientation levelled, its yaw kept (the foot-flat target).
    fn level_at(sole: &Isometry3<f64>) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(0.0, 0.0, sole.rotation.euler_angles().2)
    }

    /// The 4 contact points of a line along the sole's x axis, `y` to its left.
    fn line_along_the_sole(y: f64) -> [Vector2<f64>; 4] {
        crate::foothold::contact_points::contact_points(&ConvexPolygon::hull(&[
            Vector2::new(-0.09, y),
            Vector2::new(0.13, y),
        ]))
    }

    /// Atlas standing level with its left sole rolled `roll` rad at the ankle, on a line
    /// along the sole's x axis; the QP's roll acceleration of that ankle, with the foot
    /// flat objective on or off.
    fn left_ankle_roll_acceleration(roll: f64, foot_flat: bool) -> f64 {
        let mut state = standing_state();
        state.q[7 + joint("l_leg_akx")] = roll;
        state.feet = [FootForce {
            fz: 900.0,
            cop_sole: Some(Vector2::zeros()),
        }; 2];
        let mut wb =
            WholeBodyController::new(WholeBodyGains::default(), WbcSettings::default()).unwrap();
        let kin = wb.update_kinematics(&state).unwrap();
        let line = line_along_the_sole(0.0);
        let sole = full_sole();
        let level = level_at(&kin.sole_pose[0]);
        let desired = WholeBodyDesired {
            in_contact: [true, true],
            contact_points_sole: [line, sole],
            cop_desired_sole: [None; 2],
            foot_flat: [foot_flat.then_some(level), None],
            on_point: false,
            swing: None,
            swing_lands_on_hinge: false,
            momentum_rate_xy: Vector2::zeros(),
            momentum_weight: MomentumWeight::Normal,
            com_height: kin.com.z,
            yaw: 0.0,
            ankle_torque_limits: [None; 2],
        };
        wb.solve(&state, &desired).unwrap().vdot_joints[joint("l_leg_akx")]
    }

    /// DESIGN §4 step 7: a support foot rolled on a line is turned back level by the foot
    /// flat objective; without it the support task only damps the roll's velocity.
    #[test]
    fn foot_flat_turns_a_rolled_support_foot_back_level() {
        let roll = 0.1;
        let with = left_ankle_roll_acceleration(roll, true);
        let without = left_ankle_roll_acceleration(roll, false);
        eprintln!(
            "ankle roll acceleration: {with:.2} rad/s^2 with foot flat, {without:.2} without"
        );
        // kp 200 on 0.1 rad asks for about -20 rad/s^2
        assert!(with < -10.0, "foot flat gave {with} rad/s^2");
        assert!(
            without.abs() < 0.2 * with.abs(),
            "without foot flat: {without} rad/s^2"
        );
    }

    /// Atlas in single support on its right foot, standing on a line along the sole 5 cm
    /// to the left of the ankle, asked for a sideways momentum rate; the right ankle
    /// roll and pitch torques that inverse dynamics (RNEA with the QP's forces) asks for.
    fn right_ankle_torques_on_a_line_beside_the_ankle(limits: Option<[f64; 2]>) -> [f64; 2] {
        let mut state = standing_state();
        state.q[7 + joint("l_leg_hpy")] = -0.35;
        state.q[7 + joint("l_leg_kny")] = 0.7;
        state.q[7 + joint("l_leg_aky")] = -0.35;
        state.feet = [
            FootForce {
                fz: 0.0,
                cop_sole: None,
            },
            FootForce {
                fz: 1500.0,
                cop_sole: Some(Vector2::new(0.0, 0.05)),
            },
        ];
        let mut wb =
            WholeBodyController::new(WholeBodyGains::default(), WbcSettings::default()).unwrap();
        let kin = wb.update_kinematics(&state).unwrap();
        let line = line_along_the_sole(0.05);
        let desired = WholeBodyDesired {
            in_contact: [false, true],
            contact_points_sole: [line, line],
            cop_desired_sole: [None; 2],
            foot_flat: [None, Some(kin.sole_pose[1].rotation)],
            on_point: false,
            swing: None,
            swing_lands_on_hinge: false,
            momentum_rate_xy: Vector2::new(0.0, 150.0),
            momentum_weight: MomentumWeight::High,
            com_height: kin.com.z,
            yaw: 0.0,
            ankle_torque_limits: [None, limits],
        };
        let out = wb.solve(&state, &desired).unwrap();
        [
            out.tau_requested[joint("r_leg_aky")],
            out.tau_requested[joint("r_leg_akx")],
        ]
    }

    /// The QP's ankle rows: with the weight on a line 5 cm beside the ankle, the ankle
    /// roll asked for is about F_z · 5 cm, over its 45 N m, unless the QP bounds the
    /// contact moments about the ankle; then what inverse dynamics asks of the joint
    /// (computed apart, from the whole model) stays within the bound but for the foot's
    /// own inertia.
    #[test]
    fn the_qp_keeps_the_ankle_torques_within_their_limits() {
        let limits = [0.85 * 92.0, 0.85 * 45.0];
        let free = right_ankle_torques_on_a_line_beside_the_ankle(None);
        let bounded = right_ankle_torques_on_a_line_beside_the_ankle(Some(limits));
        eprintln!("ankle [pitch, roll] torques: free {free:.1?}, bounded {bounded:.1?} N m");
        assert!(free[1].abs() > 45.0, "the free roll {:.1} N m", free[1]);
        for (t, l) in bounded.iter().zip(limits) {
            assert!(t.abs() <= l + 1.0, "{t:.1} N m against a limit of {l:.1}");
        }
    }

    /// Atlas standing on its right foot with `fz` on it, the left lifted 5 cm.
    fn right_single_support(fz: f64) -> RobotState {
        let mut state = standing_state();
        state.q[7 + joint("l_leg_hpy")] = -0.35;
        state.q[7 + joint("l_leg_kny")] = 0.7;
        state.q[7 + joint("l_leg_aky")] = -0.35;
        state.feet[1] = FootForce {
            fz,
            cop_sole: Some(Vector2::zeros()),
        };
        state
    }

    /// A swing target `ahead` m in front of the sole at `from`, at rest there.
    fn swing_target_ahead(from: &Isometry3<f64>, ahead: f64) -> SwingSample {
        SwingSample {
            position: from.translation.vector + Vector3::new(ahead, 0.0, 0.0),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            orientation: from.rotation,
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }

    /// The desired of a right-foot single support on `stance` (sole frame), the left
    /// swinging to `target`, with nothing else asked for; tests change what they vary.
    fn right_stance_desired(
        kin: &Kinematics,
        stance: [Vector2<f64>; 4],
        target: SwingSample,
    ) -> WholeBodyDesired {
        WholeBodyDesired {
            in_contact: [false, true],
            contact_points_sole: [full_sole(), stance],
            cop_desired_sole: [None; 2],
            foot_flat: [None, None],
            on_point: false,
            swing: Some((Side::Left, target)),
            swing_lands_on_hinge: true,
            momentum_rate_xy: Vector2::zeros(),
            momentum_weight: MomentumWeight::Normal,
            com_height: kin.com.z,
            yaw: 0.0,
            ankle_torque_limits: [None; 2],
        }
    }

    /// Atlas in single support on its right foot, the left swinging towards a spot 3 cm
    /// ahead of it, while lunging asks for a hard backward momentum rate; returns how far
    /// the QP's swing-foot acceleration falls short of the task's, forward [m/s²].
    fn swing_shortfall_while_lunging(settings: WbcSettings) -> f64 {
        let state = right_single_support(1500.0);
        let mut wb = WholeBodyController::new(WholeBodyGains::default(), settings).unwrap();
        let kin = wb.update_kinematics(&state).unwrap();
        let target = swing_target_ahead(&kin.sole_pose[0], 0.03);
        let desired = WholeBodyDesired {
            momentum_rate_xy: Vector2::new(-400.0, 0.0),
            momentum_weight: MomentumWeight::High,
            ..right_stance_desired(&kin, full_sole(), target)
        };
        let out = wb.solve(&state, &desired).unwrap();
        let (chosen, asked) = out.swing_acceleration.expect("a swing foot");
        eprintln!(
            "swing foot x acceleration: asked {:.2}, chosen {:.2} m/s^2",
            asked.x, chosen.x
        );
        asked.x - chosen.x
    }

    /// Atlas in single support on a 2 x 2 cm post under its right sole (held flat), the
    /// left foot swinging hard towards a spot 20 cm ahead; returns the roll and pitch
    /// acceleration the QP gives the pelvis [rad/s²].
    fn pelvis_tilt_acceleration_on_a_post(on_point: bool) -> f64 {
        let state = right_single_support(1800.0);
        let mut wb =
            WholeBodyController::new(WholeBodyGains::default(), WbcSettings::default()).unwrap();
        let kin = wb.update_kinematics(&state).unwrap();
        let post = crate::foothold::contact_points::contact_points(&crate::foothold::test_square(
            0.0, 0.0, 0.01,
        ));
        let target = swing_target_ahead(&kin.sole_pose[0], 0.2);
        let desired = WholeBodyDesired {
            contact_points_sole: [post, post],
            foot_flat: [None, Some(kin.sole_pose[1].rotation)],
            on_point,
            ..right_stance_desired(&kin, post, target)
        };
        let out = wb.solve(&state, &desired).unwrap();
        out.pelvis_angular_acceleration.xy().norm()
    }

    /// A post takes no moment, so the swing leg's angular momentum comes back from the
    /// body: with the pelvis's weight kept on a point stance the pelvis takes less of it
    /// (at a tenth it tipped 40° in every swing off a post and locked the stance knee).
    #[test]
    fn on_a_post_the_pelvis_tips_less_than_on_a_line_stance_weight() {
        let kept = pelvis_tilt_acceleration_on_a_post(true);
        let scaled = pelvis_tilt_acceleration_on_a_post(false);
        eprintln!("pelvis roll and pitch acceleration {kept:.1} rad/s^2 kept, {scaled:.1} scaled");
        assert!(scaled > 1.0, "the swing barely tips the pelvis: {scaled}");
        assert!(kept < 0.5 * scaled, "kept {kept}, scaled {scaled}");
    }

    /// Single support on a line along the right sole, with a hard sideways momentum rate
    /// asked for: the QP's CoP across the line [m]. A ridge carries no moment about
    /// itself, so the QP must not find one either.
    fn cop_across_a_line_stance_pushed_sideways() -> f64 {
        let state = right_single_support(1700.0);
        let mut wb =
            WholeBodyController::new(WholeBodyGains::default(), WbcSettings::default()).unwrap();
        let kin = wb.update_kinematics(&state).unwrap();
        let target = swing_target_ahead(&kin.sole_pose[0], 0.0);
        let desired = WholeBodyDesired {
            foot_flat: [None, Some(level_at(&kin.sole_pose[1]))],
            momentum_rate_xy: Vector2::new(0.0, 400.0),
            momentum_weight: MomentumWeight::High,
            ..right_stance_desired(&kin, line_along_the_sole(0.0), target)
        };
        let out = wb.solve(&state, &desired).unwrap();
        out.cop_qp_sole[1].expect("a CoP on the stance foot").y
    }

    #[test]
    fn a_line_stance_takes_no_moment_about_its_line() {
        let across = cop_across_a_line_stance_pushed_sideways();
        eprintln!("QP CoP {:.2} mm across the line", across * 1e3);
        assert!(
            across.abs() <= 0.5e-3,
            "{:.2} mm across the line",
            across * 1e3
        );
    }

    /// Lunging raises the swing foot's weight with the momentum weight, so the lunge
    /// comes from the upper body rather than from dragging the swing foot off its spot.
    #[test]
    fn lunging_does_not_drag_the_swing_foot_off_its_landing_spot() {
        let raised = swing_shortfall_while_lunging(WbcSettings::default());
        let unraised = swing_shortfall_while_lunging(WbcSettings {
            swing_foot_linear_weight_high: WbcSettings::default().swing_foot_linear_weight,
            ..WbcSettings::default()
        });
        eprintln!("shortfall {raised:.2} m/s^2 raised, {unraised:.2} unraised");
        assert!(
            unraised > 0.5,
            "the lunge took only {unraised} m/s^2 of the swing"
        );
        assert!(
            raised.abs() < 0.3 * unraised,
            "raised: {raised}, unraised: {unraised}"
        );
    }

    /// A rounding-level non-orthonormal near-identity rotation (trace just past 3) must
    /// give a small finite error, not NaN.
    #[test]
    fn rotation_error_of_a_rounded_near_identity_is_finite() {
        let m = nalgebra::Matrix3::new(
            1.0 + 4e-16,
            -1e-9,
            0.0,
            1e-9,
            1.0 + 4e-16,
            0.0,
            0.0,
            0.0,
            1.0,
        );
        let actual = Rotation3::from_matrix_unchecked(m);
        let e = rotation_error(&Rotation3::identity(), &actual);
        assert!(e.iter().all(|v| v.is_finite()), "{e:?}");
        assert!((e - Vector3::new(0.0, 0.0, -1e-9)).norm() < 1e-12, "{e:?}");
        // What the old path gave: acos of a trace past 3.
        let old = (Rotation3::identity() * actual.transpose()).scaled_axis();
        eprintln!("Rotation3::scaled_axis on it: {old:?}");
    }
}
