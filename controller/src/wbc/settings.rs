//! Settings of the whole-body QP: the weights of every objective (IHMC's public defaults,
//! DESIGN §4) and the solver options. Built from `Default` with named overrides, readable
//! from TOML/JSON through serde; every weight can also be overridden per tick in the input.

use serde::{Deserialize, Serialize};

/// Which algorithm solves the QP (DESIGN §4, "Solving it fast with clarabel").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SolvePath {
    /// The full [v̇; ρ] problem, dense Hessian, clarabel defaults, a new solver every tick.
    Dense,
    /// The full problem, one clarabel solver reused through `update_*`, iterative
    /// refinement and equilibration off.
    Reused,
    /// v̇ eliminated through its positive-definite Hessian block; clarabel solves the ρ
    /// problem with a diagonal Hessian (low-rank terms lifted into auxiliary variables);
    /// violated v̇ bounds are enforced by re-solving with them active.
    #[default]
    Reduced,
}

/// Options of the clarabel-based solve paths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct QpSolverSettings {
    pub path: SolvePath,
    /// Iteration cap of one interior-point solve.
    pub max_iter: u32,
    /// Relative duality gap of the reduced path. Its objective carries the eliminated
    /// v̇ cost ½|y|², large next to the variations that matter, so it needs a tight gap.
    pub reduced_tol_gap_rel: f64,
    pub reduced_tol_gap_abs: f64,
    /// Keep clarabel's equilibration on the reduced path (scaling fixed at setup).
    pub reduced_equilibrate: bool,
    /// A recovered v̇ may exceed a bound by this much (rad/s², m/s²) before it is enforced.
    pub vdot_bound_tolerance: f64,
    /// Cap on the re-solves of the v̇ bound active set within one tick.
    pub max_active_set_rounds: u32,
    /// Re-solves in which held v̇ bounds are released one at a time. After them every
    /// held bound pushing the wrong way is released at once and bounds are only added;
    /// a set still unsettled is then solved as the full problem (path (b)). Releasing one
    /// at a time had cycled past the cap, and ten failed ticks in a row sent the
    /// controller to safe damping mid-swing (`random-lines`, 3 of 5 falls). Returning the
    /// unsettled set's solution instead gave bad commands in the 1.5 s before 4 of 4
    /// falls on `lines`.
    pub max_release_rounds: u32,
    /// Accept clarabel's `AlmostSolved` (reduced accuracy) as a solution.
    pub accept_almost_solved: bool,
}

impl Default for QpSolverSettings {
    fn default() -> Self {
        Self {
            path: SolvePath::Reduced,
            max_iter: 100,
            reduced_tol_gap_rel: 1e-12,
            reduced_tol_gap_abs: 1e-10,
            reduced_equilibrate: true,
            vdot_bound_tolerance: 1e-7,
            max_active_set_rounds: 64,
            max_release_rounds: 16,
            accept_almost_solved: false,
        }
    }
}

/// Weights and limits of the QP objectives and constraints (paper §II, DESIGN §4).
/// Costs follow the paper: c = (J v̇ − p)ᵀ C (J v̇ − p), C = diag(weights).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WbcSettings {
    /// Linear momentum rate weight (x, y, z); angular momentum is left free.
    pub momentum_weight: [f64; 3],
    /// Linear momentum weight while recovering (lunging).
    pub momentum_weight_high: [f64; 3],
    /// Swing foot SE(3): linear and angular weight.
    pub swing_foot_linear_weight: f64,
    pub swing_foot_angular_weight: f64,
    /// Swing foot linear weight while lunging, for a swing onto a point or a line:
    /// raised with the momentum weight, so the lunge comes from the upper body and does
    /// not drag the foot off its landing spot (at the normal weight it pulled a foot 3 cm
    /// back off a post late in its swing).
    pub swing_foot_linear_weight_high: f64,
    /// Support foot (all six rows).
    pub support_foot_weight: f64,
    pub pelvis_orientation_weight: [f64; 3],
    pub chest_orientation_weight: [f64; 3],
    /// Joint-space posture (arms, neck), per selected joint.
    pub posture_weight: f64,
    /// CoP objective weight (x, y in the sole frame).
    pub cop_weight: [f64; 2],
    /// The CoP objective is skipped below this previous-tick normal force (N).
    pub cop_min_normal_force: f64,
    /// C_ρ, regularisation of the basis magnitudes.
    pub rho_weight: f64,
    /// C_v̇, regularisation of the accelerations.
    pub vdot_weight: f64,
    /// Rate (jerk) term: weight on (v̇ − v̇_previous). Not given in DESIGN; a small value.
    pub vdot_rate_weight: f64,
    /// ρ_min per basis vector of a point in contact (N).
    pub rho_min: f64,
    /// Optional ρ_max per basis vector (N); `None` leaves ρ unbounded above.
    pub rho_max: Option<f64>,
    /// Friction coefficient of the basis vectors.
    pub mu: f64,
    /// Horizon of the joint-limit acceleration bounds (s), one control tick.
    pub dt: f64,
    /// |v̇| bound of every coordinate (the floating base too), rad/s² or m/s².
    pub vdot_max: f64,
    pub solver: QpSolverSettings,
}

impl Default for WbcSettings {
    fn default() -> Self {
        Self {
            momentum_weight: [0.05, 0.05, 0.01],
            momentum_weight_high: [0.5, 0.5, 0.05],
            swing_foot_linear_weight: 30.0,
            swing_foot_angular_weight: 0.5,
            swing_foot_linear_weight_high: 300.0,
            support_foot_weight: 50.0,
            pelvis_orientation_weight: [5.0, 5.0, 5.0],
            chest_orientation_weight: [15.0, 10.0, 5.0],
            posture_weight: 1.0,
            cop_weight: [100.0, 200.0],
            cop_min_normal_force: 0.1,
            rho_weight: 1e-5,
            vdot_weight: 0.005,
            vdot_rate_weight: 1e-4,
            rho_min: 4.0,
            rho_max: None,
            mu: 0.8,
            dt: 0.001,
            vdot_max: 200.0,
            solver: QpSolverSettings::default(),
        }
    }
}
