//! The QP formulation of paper §II with DESIGN §4's choices, assembled into a `WbcQp`.
//!
//! Decision variables: v̇ (nv) and ρ, 4 basis magnitudes for each of up to 4 contact
//! points of each of the 2 feet (32). A point out of contact keeps its ρ slots: their
//! columns are zero and ρ_min is 0, so the optimum puts them exactly at 0 (and they are
//! set to 0 after the solve). The point set of a foot can change every tick.
//!
//! Constraints:
//! - centroidal dynamics A v̇ + Ȧv = W_g + Q ρ + ΣW_ext as an **equality**. IHMC made it
//!   an objective weighted 150; the equality is exact, keeps v̇ and ρ uncoupled in the
//!   Hessian (which the reduced solve path relies on), and costs 6 rows;
//! - ρ ≥ ρ_min for points in contact (optionally ρ ≤ ρ_max);
//! - the ankle torque limits of a foot that has them: the moment of its contact forces
//!   about its ankle, about the sole's x (roll) and y (pitch) axes, within ± the limit.
//!   The foot's own inertia is neglected (the caller may leave a margin). Without these
//!   rows a line contact beside the ankle, or a sideways force through the ankle's
//!   height above the sole, asked the ankle roll for more than it has;
//! - v̇ bounds from the joint limits (`vdot_bounds`), ±vdot_max on the floating base.
//!
//! Costs, each (J v̇ − p)ᵀ C (J v̇ − p) as in the paper, so the QP is ½xᵀHx + gᵀx with
//! H = 2 Σ JᵀCJ, g = −2 Σ JᵀCp:
//! - linear momentum rate only (angular momentum free): rows 0..3 of A against
//!   ḣ_d − (Ȧv)_lin;
//! - motion tasks (swing/support foot, pelvis/chest orientation, any other) and the
//!   joint-space posture;
//! - the CoP objective per foot, x_cop = (1/F_z) S Q_f ρ_f with the previous tick's F_z,
//!   skipped below `cop_min_normal_force` and with no area test, so it stays active on a
//!   line foothold;
//! - ρ regularisation, v̇ regularisation and a v̇ rate (jerk) term.

use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::contact_basis::{friction_basis_world, BASIS_PER_POINT};
use super::error::{check_finite, WbcError};
use super::qp::WbcQp;
use super::settings::WbcSettings;
use super::solution::QpSolution;
use super::vdot_bounds::joint_vdot_bounds;
use super::QpSolver;

pub const FOOT_COUNT: usize = 2;
pub const MAX_POINTS_PER_FOOT: usize = 4;
pub const RHO_PER_POINT: usize = BASIS_PER_POINT;
pub const RHO_PER_FOOT: usize = MAX_POINTS_PER_FOOT * RHO_PER_POINT;
const NRHO: usize = FOOT_COUNT * RHO_PER_FOOT;
/// Rows of the centroidal dynamics: [linear; angular].
const N_EQ: usize = 6;
/// Rows of the CoP objectives (x, y per foot).
const N_LOWRANK: usize = 2 * FOOT_COUNT;
/// Rows of the ankle torque limits: ± roll and ± pitch per foot.
const ANKLE_ROWS_PER_FOOT: usize = 4;
const FLOATING_BASE_DOF: usize = 6;

/// What a motion task controls; sets its default weights from `WbcSettings`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// SE(3), rows [linear (3); angular (3)].
    SwingFoot,
    /// SE(3), rows [linear; angular].
    SupportFoot,
    /// SO(3), angular rows.
    PelvisOrientation,
    /// SO(3), angular rows.
    ChestOrientation,
    /// Weights set by the caller.
    Other,
}

/// One motion objective (J v̇ − p)ᵀ C (J v̇ − p). Its matrices are allocated once;
/// the caller rewrites `jacobian`, `desired` and, to override, `weight` every tick.
#[derive(Debug, Clone)]
pub struct MotionTask {
    pub kind: TaskKind,
    pub active: bool,
    /// J, rows × nv.
    pub jacobian: DMatrix<f64>,
    /// p = desired task acceleration − J̇v.
    pub desired: DVector<f64>,
    /// diag(C), initialised from the settings for `kind`.
    pub weight: DVector<f64>,
}

impl MotionTask {
    pub fn new(kind: TaskKind, rows: usize, nv: usize, settings: &WbcSettings) -> Self {
        let mut task = Self {
            kind,
            active: true,
            jacobian: DMatrix::zeros(rows, nv),
            desired: DVector::zeros(rows),
            weight: DVector::zeros(rows),
        };
        task.reset_weight(settings);
        task
    }

    /// Restores the default weight of this task's kind.
    pub fn reset_weight(&mut self, settings: &WbcSettings) {
        let rows = self.weight.len();
        for r in 0..rows {
            self.weight[r] = match self.kind {
                TaskKind::SwingFoot if rows == 6 && r < 3 => settings.swing_foot_linear_weight,
                TaskKind::SwingFoot => settings.swing_foot_angular_weight,
                TaskKind::SupportFoot => settings.support_foot_weight,
                TaskKind::PelvisOrientation => settings.pelvis_orientation_weight[r % 3],
                TaskKind::ChestOrientation => settings.chest_orientation_weight[r % 3],
                TaskKind::Other => self.weight[r],
            };
        }
    }
}

/// One foot's contact this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootContact {
    pub in_contact: bool,
    /// Origin of the sole (contact) frame in world.
    pub sole_position_world: Vector3<f64>,
    /// world_R_sole; its z axis is the contact normal.
    pub sole_rotation_world: Matrix3<f64>,
    /// Contact points (the foothold's corners) in world; the first `num_points` are used.
    pub points_world: [Vector3<f64>; MAX_POINTS_PER_FOOT],
    pub num_points: usize,
    /// Desired CoP in the sole frame (x forward, y left); `None` disables the CoP objective.
    pub cop_desired_sole: Option<Vector2<f64>>,
    /// Overrides `WbcSettings::cop_weight` this tick.
    pub cop_weight: Option<[f64; 2]>,
    /// F_z for the CoP objective; `None` uses the normal force this foot got last tick.
    pub fz_previous: Option<f64>,
    /// What this foot's ankle can hold; `None` leaves its contact moments free.
    pub ankle_torque_limit: Option<AnkleTorqueLimit>,
}

/// The torques the ankle of a foot in contact can hold against its contact forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnkleTorqueLimit {
    /// The ankle joints' centre, world.
    pub ankle_world: Vector3<f64>,
    /// Limit of the moment about the sole's x axis (the ankle roll) [N m].
    pub roll: f64,
    /// Limit of the moment about the sole's y axis (the ankle pitch) [N m].
    pub pitch: f64,
}

impl Default for FootContact {
    fn default() -> Self {
        Self {
            in_contact: false,
            sole_position_world: Vector3::zeros(),
            sole_rotation_world: Matrix3::identity(),
            points_world: [Vector3::zeros(); MAX_POINTS_PER_FOOT],
            num_points: 0,
            cop_desired_sole: None,
            cop_weight: None,
            fz_previous: None,
            ankle_torque_limit: None,
        }
    }
}

/// Linear momentum weight in use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MomentumWeight {
    #[default]
    Normal,
    /// `momentum_weight_high`, while recovering.
    High,
    Custom([f64; 3]),
}

/// Joint limits of the model (not of the floating base), set up once.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub q_min: DVector<f64>,
    pub q_max: DVector<f64>,
    /// Velocity limit |q̇| ≤ qd_max.
    pub qd_max: DVector<f64>,
}

/// The per-tick input. Allocated once by `WbcInput::new`; the caller overwrites the fields.
/// Wrenches are [force; torque], torques about the CoM, world axes (Pinocchio's centroidal
/// convention).
#[derive(Debug, Clone)]
pub struct WbcInput {
    /// A, 6 × nv, rows [linear; angular] about the CoM in world axes.
    pub centroidal_matrix: DMatrix<f64>,
    /// Ȧv.
    pub centroidal_bias: Vector6<f64>,
    pub com_world: Vector3<f64>,
    /// ḣ_d, the desired linear momentum rate (N).
    pub momentum_rate_linear_desired: Vector3<f64>,
    pub momentum_weight: MomentumWeight,
    /// W_g = [m g; 0].
    pub gravity_wrench: Vector6<f64>,
    /// Σ W_ext about the CoM.
    pub external_wrench: Vector6<f64>,
    pub tasks: Vec<MotionTask>,
    /// Joint-space posture: desired v̇ per coordinate and its weight (0 = not controlled).
    pub posture_desired: DVector<f64>,
    pub posture_weight: DVector<f64>,
    pub feet: [FootContact; FOOT_COUNT],
    /// Joint positions and velocities (nv − 6), for the v̇ bounds.
    pub q_joints: DVector<f64>,
    pub qd_joints: DVector<f64>,
}

impl WbcInput {
    pub fn new(nv: usize) -> Self {
        let nj = nv.saturating_sub(FLOATING_BASE_DOF);
        Self {
            centroidal_matrix: DMatrix::zeros(N_EQ, nv),
            centroidal_bias: Vector6::zeros(),
            com_world: Vector3::zeros(),
            momentum_rate_linear_desired: Vector3::zeros(),
            momentum_weight: MomentumWeight::Normal,
            gravity_wrench: Vector6::zeros(),
            external_wrench: Vector6::zeros(),
            tasks: Vec::new(),
            posture_desired: DVector::zeros(nv),
            posture_weight: DVector::zeros(nv),
            feet: [FootContact::default(); FOOT_COUNT],
            q_joints: DVector::zeros(nj),
            qd_joints: DVector::zeros(nj),
        }
    }
}

/// The resulting contact state of one foot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootWrench {
    /// Force of each contact point on the robot, world.
    pub point_forces_world: [Vector3<f64>; MAX_POINTS_PER_FOOT],
    pub force_world: Vector3<f64>,
    /// Torque about the sole frame origin, world axes.
    pub torque_world: Vector3<f64>,
    /// Force along the contact normal (N).
    pub normal_force: f64,
    /// CoP in the sole frame, when the normal force is above `cop_min_normal_force`.
    pub cop_sole: Option<Vector2<f64>>,
    sole_position_world: Vector3<f64>,
}

impl FootWrench {
    /// The torque of this foot's wrench about another point (world axes), e.g. the ankle
    /// frame origin for a Jacobian expressed there.
    pub fn torque_about(&self, point_world: &Vector3<f64>) -> Vector3<f64> {
        self.torque_world + (self.sole_position_world - point_world).cross(&self.force_world)
    }
}

/// The result of one tick.
#[derive(Debug, Clone)]
pub struct WbcSolution {
    /// v̇, ρ, objective, status, timing.
    pub qp: QpSolution,
    pub feet: [FootWrench; FOOT_COUNT],
}

/// The whole-body QP: settings and workspaces, then one `solve` per tick.
pub struct WholeBodyQp {
    settings: WbcSettings,
    limits: JointLimits,
    nv: usize,
    qp: WbcQp,
    solver: QpSolver,
    solution: WbcSolution,
    vdot_previous: DVector<f64>,
    fz_previous: [f64; FOOT_COUNT],
    /// ρ columns, world: the basis vector of each slot and its contact point.
    basis_world: [Vector3<f64>; NRHO],
    point_world: [Vector3<f64>; NRHO],
    slot_active: [bool; NRHO],
}

impl WholeBodyQp {
    pub fn new(settings: WbcSettings, limits: JointLimits, nv: usize) -> Result<Self, WbcError> {
        if nv < FLOATING_BASE_DOF {
            return Err(WbcError::InvalidInput(
                "nv must include the 6 floating-base DoF",
            ));
        }
        let nj = nv - FLOATING_BASE_DOF;
        for (what, len) in [
            ("joint limits q_min", limits.q_min.len()),
            ("joint limits q_max", limits.q_max.len()),
            ("joint limits qd_max", limits.qd_max.len()),
        ] {
            if len != nj {
                return Err(WbcError::Dimension {
                    what,
                    expected: nj,
                    got: len,
                });
            }
        }
        check_finite(
            "joint limits",
            limits.q_min.iter().chain(limits.q_max.iter()),
        )?;
        check_finite("joint velocity limits", limits.qd_max.iter())?;
        if !(settings.dt > 0.0 && settings.mu > 0.0 && settings.rho_weight > 0.0) {
            return Err(WbcError::InvalidInput(
                "dt, mu and rho_weight must be positive",
            ));
        }
        let solver = QpSolver::new(&settings.solver);
        Ok(Self {
            solver,
            limits,
            nv,
            qp: WbcQp::zeros(nv, NRHO, N_LOWRANK, N_EQ)
                .with_rho_inequalities(ANKLE_ROWS_PER_FOOT * FOOT_COUNT),
            solution: WbcSolution {
                qp: QpSolution::zeros(nv, NRHO),
                feet: [FootWrench::default(); FOOT_COUNT],
            },
            vdot_previous: DVector::zeros(nv),
            fz_previous: [0.0; FOOT_COUNT],
            basis_world: [Vector3::zeros(); NRHO],
            point_world: [Vector3::zeros(); NRHO],
            slot_active: [false; NRHO],
            settings,
        })
    }

    pub fn settings(&self) -> &WbcSettings {
        &self.settings
    }

    /// Replaces the settings; a change of solve path starts a new solver.
    pub fn set_settings(&mut self, settings: WbcSettings) {
        if settings.solver != self.settings.solver {
            self.solver = QpSolver::new(&settings.solver);
        }
        self.settings = settings;
    }

    /// The QP of the last `build`/`solve`.
    pub fn qp(&self) -> &WbcQp {
        &self.qp
    }

    /// Index of the ρ slot of basis vector `k` of point `point` of foot `foot`.
    pub fn rho_index(foot: usize, point: usize, k: usize) -> usize {
        foot * RHO_PER_FOOT + point * RHO_PER_POINT + k
    }

    /// Builds and solves this tick's QP. On failure nothing of the previous tick's state
    /// is overwritten and the error says why; a result is always solved and finite.
    pub fn solve(&mut self, input: &WbcInput) -> Result<&WbcSolution, WbcError> {
        self.build(input)?;
        let qp_solution = self.solver.solve(&self.qp)?;
        let out = &mut self.solution;
        out.qp.copy_from(qp_solution);
        for (j, active) in self.slot_active.iter().enumerate() {
            if !active {
                out.qp.rho[j] = 0.0;
            }
        }
        for (f, foot) in input.feet.iter().enumerate() {
            let mut w = FootWrench {
                sole_position_world: foot.sole_position_world,
                ..FootWrench::default()
            };
            for p in 0..MAX_POINTS_PER_FOOT {
                let mut force = Vector3::zeros();
                for k in 0..RHO_PER_POINT {
                    let j = Self::rho_index(f, p, k);
                    force += self.basis_world[j] * out.qp.rho[j];
                }
                w.point_forces_world[p] = force;
                w.force_world += force;
                w.torque_world += (foot.points_world[p] - foot.sole_position_world).cross(&force);
            }
            let normal = foot.sole_rotation_world.column(2).into_owned();
            w.normal_force = normal.dot(&w.force_world);
            if w.normal_force > self.settings.cop_min_normal_force {
                let torque_sole = foot.sole_rotation_world.transpose() * w.torque_world;
                w.cop_sole = Some(Vector2::new(
                    -torque_sole.y / w.normal_force,
                    torque_sole.x / w.normal_force,
                ));
            }
            out.feet[f] = w;
            self.fz_previous[f] = if foot.in_contact { w.normal_force } else { 0.0 };
        }
        self.vdot_previous.copy_from(&out.qp.vdot);
        Ok(&self.solution)
    }

    /// Assembles this tick's `WbcQp` from the input without solving it.
    pub fn build(&mut self, input: &WbcInput) -> Result<&WbcQp, WbcError> {
        self.validate(input)?;
        let s = &self.settings;
        let nv = self.nv;
        let qp = &mut self.qp;
        qp.h_vdot.fill(0.0);
        qp.g_vdot.fill(0.0);

        // Linear momentum objective: rows 0..3 of A against ḣ_d − (Ȧv)_lin.
        let c_h = match input.momentum_weight {
            MomentumWeight::Normal => s.momentum_weight,
            MomentumWeight::High => s.momentum_weight_high,
            MomentumWeight::Custom(w) => w,
        };
        for (r, &w) in c_h.iter().enumerate() {
            let target = input.momentum_rate_linear_desired[r] - input.centroidal_bias[r];
            add_weighted_row(qp, &input.centroidal_matrix, r, target, w);
        }
        // Motion objectives.
        for task in input.tasks.iter().filter(|t| t.active) {
            for r in 0..task.jacobian.nrows() {
                add_weighted_row(qp, &task.jacobian, r, task.desired[r], task.weight[r]);
            }
        }
        // Posture, v̇ regularisation and rate: all diagonal.
        for i in 0..nv {
            let w_p = input.posture_weight[i];
            let w_rate = s.vdot_rate_weight;
            qp.h_vdot[(i, i)] += 2.0 * (w_p + s.vdot_weight + w_rate);
            qp.g_vdot[i] -= 2.0 * (w_p * input.posture_desired[i] + w_rate * self.vdot_previous[i]);
        }

        // Centroidal dynamics: A v̇ − Q ρ = W_g + ΣW_ext − Ȧv.
        qp.eq_vdot.copy_from(&input.centroidal_matrix);
        qp.eq_rhs
            .copy_from(&(input.gravity_wrench + input.external_wrench - input.centroidal_bias));
        qp.h_rho_diag.fill(2.0 * s.rho_weight);
        qp.g_rho.fill(0.0);
        qp.h_rho_lowrank.fill(0.0);
        qp.rho_max.fill(s.rho_max.unwrap_or(f64::INFINITY));
        qp.ineq_rho.fill(0.0);
        qp.ineq_rhs.fill(1.0);
        for (f, foot) in input.feet.iter().enumerate() {
            let basis = friction_basis_world(s.mu, &foot.sole_rotation_world);
            for p in 0..MAX_POINTS_PER_FOOT {
                let active = foot.in_contact && p < foot.num_points;
                for (k, beta) in basis.iter().enumerate() {
                    let j = Self::rho_index(f, p, k);
                    self.slot_active[j] = active;
                    self.basis_world[j] = *beta;
                    self.point_world[j] = foot.points_world[p];
                    let torque = (foot.points_world[p] - input.com_world).cross(beta);
                    for r in 0..3 {
                        qp.eq_rho[(r, j)] = if active { -beta[r] } else { 0.0 };
                        qp.eq_rho[(r + 3, j)] = if active { -torque[r] } else { 0.0 };
                    }
                    qp.rho_min[j] = if active { s.rho_min } else { 0.0 };
                }
            }
            if let Some(limit) = foot.ankle_torque_limit.filter(|_| foot.in_contact) {
                add_ankle_torque_rows(qp, f, foot, &limit, &self.basis_world);
            }
            // CoP objective ‖(1/F_z) S Q_f ρ_f − r_f‖²_C with S τ = (−τ_y, τ_x) in the sole frame.
            let fz = foot.fz_previous.unwrap_or(self.fz_previous[f]);
            let Some(cop_desired) = foot.cop_desired_sole else {
                continue;
            };
            if !foot.in_contact || fz < s.cop_min_normal_force {
                continue;
            }
            let c_cop = foot.cop_weight.unwrap_or(s.cop_weight);
            let sole_r_world = foot.sole_rotation_world.transpose();
            for p in 0..foot.num_points.min(MAX_POINTS_PER_FOOT) {
                for k in 0..RHO_PER_POINT {
                    let j = Self::rho_index(f, p, k);
                    let lever = foot.points_world[p] - foot.sole_position_world;
                    let torque_sole = sole_r_world * lever.cross(&self.basis_world[j]);
                    let row = [-torque_sole.y / fz, torque_sole.x / fz];
                    for a in 0..2 {
                        qp.h_rho_lowrank[(2 * f + a, j)] = (2.0 * c_cop[a]).sqrt() * row[a];
                        qp.g_rho[j] -= 2.0 * c_cop[a] * cop_desired[a] * row[a];
                    }
                }
            }
        }

        // v̇ bounds: floating base ±vdot_max, joints from their limits.
        for i in 0..FLOATING_BASE_DOF {
            qp.vdot_min[i] = -s.vdot_max;
            qp.vdot_max[i] = s.vdot_max;
        }
        for j in 0..nv - FLOATING_BASE_DOF {
            let (lo, hi) = joint_vdot_bounds(
                input.q_joints[j],
                input.qd_joints[j],
                self.limits.q_min[j],
                self.limits.q_max[j],
                self.limits.qd_max[j],
                s.vdot_max,
                s.dt,
            );
            qp.vdot_min[FLOATING_BASE_DOF + j] = lo;
            qp.vdot_max[FLOATING_BASE_DOF + j] = hi;
        }
        Ok(&self.qp)
    }

    fn validate(&self, input: &WbcInput) -> Result<(), WbcError> {
        let nv = self.nv;
        let nj = nv - FLOATING_BASE_DOF;
        let dims = [
            (
                "centroidal_matrix rows",
                N_EQ,
                input.centroidal_matrix.nrows(),
            ),
            (
                "centroidal_matrix columns",
                nv,
                input.centroidal_matrix.ncols(),
            ),
            ("posture_desired", nv, input.posture_desired.len()),
            ("posture_weight", nv, input.posture_weight.len()),
            ("q_joints", nj, input.q_joints.len()),
            ("qd_joints", nj, input.qd_joints.len()),
        ];
        for (what, expected, got) in dims {
            if expected != got {
                return Err(WbcError::Dimension {
                    what,
                    expected,
                    got,
                });
            }
        }
        check_finite("centroidal_matrix", input.centroidal_matrix.iter())?;
        check_finite("centroidal_bias", input.centroidal_bias.iter())?;
        check_finite("com_world", input.com_world.iter())?;
        check_finite(
            "momentum_rate_linear_desired",
            input.momentum_rate_linear_desired.iter(),
        )?;
        if let MomentumWeight::Custom(w) = &input.momentum_weight {
            check_finite("momentum_weight", w.iter())?;
        }
        check_finite("gravity_wrench", input.gravity_wrench.iter())?;
        check_finite("external_wrench", input.external_wrench.iter())?;
        check_finite("posture_desired", input.posture_desired.iter())?;
        check_finite("posture_weight", input.posture_weight.iter())?;
        check_finite("q_joints", input.q_joints.iter())?;
        check_finite("qd_joints", input.qd_joints.iter())?;
        for task in &input.tasks {
            let rows = task.jacobian.nrows();
            if task.jacobian.ncols() != nv {
                return Err(WbcError::Dimension {
                    what: "task jacobian columns",
                    expected: nv,
                    got: task.jacobian.ncols(),
                });
            }
            if task.desired.len() != rows || task.weight.len() != rows {
                return Err(WbcError::Dimension {
                    what: "task desired/weight rows",
                    expected: rows,
                    got: task.desired.len().min(task.weight.len()),
                });
            }
            if task.active {
                check_finite("task jacobian", task.jacobian.iter())?;
                check_finite("task desired", task.desired.iter())?;
                check_finite("task weight", task.weight.iter())?;
            }
            if task.weight.iter().any(|w| *w < 0.0) {
                return Err(WbcError::InvalidInput("negative task weight"));
            }
        }
        if input.posture_weight.iter().any(|w| *w < 0.0) {
            return Err(WbcError::InvalidInput("negative posture weight"));
        }
        for foot in &input.feet {
            if foot.num_points > MAX_POINTS_PER_FOOT {
                return Err(WbcError::InvalidInput(
                    "more than 4 contact points on a foot",
                ));
            }
            if !foot.in_contact {
                continue;
            }
            check_finite("sole_position_world", foot.sole_position_world.iter())?;
            check_finite("sole_rotation_world", foot.sole_rotation_world.iter())?;
            check_finite(
                "contact points_world",
                foot.points_world[..foot.num_points]
                    .iter()
                    .flat_map(|p| p.iter()),
            )?;
            if let Some(c) = &foot.cop_desired_sole {
                check_finite("cop_desired_sole", c.iter())?;
            }
            if let Some(w) = &foot.cop_weight {
                check_finite("cop_weight", w.iter())?;
            }
            if let Some(fz) = &foot.fz_previous {
                check_finite("fz_previous", std::iter::once(fz))?;
            }
            if let Some(limit) = &foot.ankle_torque_limit {
                check_finite("ankle_world", limit.ankle_world.iter())?;
                let valid = |v: f64| v > 0.0 && v.is_finite();
                if !(valid(limit.roll) && valid(limit.pitch)) {
                    return Err(WbcError::InvalidInput(
                        "ankle torque limits must be positive and finite",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Writes foot `f`'s rows of G ρ ≤ h: the moment of its contact forces about the ankle,
/// m = Σ (p − a) × β ρ, projected on the sole's x and y axes, within ± the limits.
fn add_ankle_torque_rows(
    qp: &mut WbcQp,
    f: usize,
    foot: &FootContact,
    limit: &AnkleTorqueLimit,
    basis_world: &[Vector3<f64>; NRHO],
) {
    let axes = [
        foot.sole_rotation_world.column(0).into_owned(),
        foot.sole_rotation_world.column(1).into_owned(),
    ];
    let row0 = ANKLE_ROWS_PER_FOOT * f;
    for (a, bound) in [limit.roll, limit.pitch].into_iter().enumerate() {
        qp.ineq_rhs[row0 + 2 * a] = bound;
        qp.ineq_rhs[row0 + 2 * a + 1] = bound;
    }
    for p in 0..foot.num_points.min(MAX_POINTS_PER_FOOT) {
        let lever = foot.points_world[p] - limit.ankle_world;
        for k in 0..RHO_PER_POINT {
            let j = WholeBodyQp::rho_index(f, p, k);
            let moment = lever.cross(&basis_world[j]);
            for (a, axis) in axes.iter().enumerate() {
                let m = axis.dot(&moment);
                qp.ineq_rho[(row0 + 2 * a, j)] = m;
                qp.ineq_rho[(row0 + 2 * a + 1, j)] = -m;
            }
        }
    }
}

/// Adds w (j·v̇ − p)² for row `r` of `j` to the v̇ Hessian and gradient (H = 2wjjᵀ,
/// g = −2wpj), without temporaries.
fn add_weighted_row(qp: &mut WbcQp, j: &DMatrix<f64>, r: usize, p: f64, w: f64) {
    if w == 0.0 {
        return;
    }
    let nv = j.ncols();
    for c in 0..nv {
        let jc = j[(r, c)];
        if jc == 0.0 {
            continue;
        }
        let s = 2.0 * w * jc;
        qp.g_vdot[c] -= s * p;
        let mut col = qp.h_vdot.column_mut(c);
        for i in 0..nv {
            col[i] += s * j[(r, i)];
        }
    }
}
