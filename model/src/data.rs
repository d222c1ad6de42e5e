//! The per-call workspace: allocated once per model, reused by every algorithm call.

use crate::model::Model;
use crate::spatial::{Force, Motion, OriginInertia, Se3};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6, Matrix6xX, Vector3, Vector6};

/// Results and scratch of the algorithms, like Pinocchio's `Data`. Create one per
/// thread or tick loop with [`Data::new`]; no algorithm allocates afterwards.
#[derive(Clone, Debug)]
pub struct Data {
    /// Placement of each body in its parent body (`liMi`).
    pub li_m_i: Vec<Se3>,
    /// Placement of each body in the world (`oMi`).
    pub o_m_i: Vec<Se3>,
    /// Placement of each frame in the world (`oMf`), from [`crate::frames::update_frame_placements`].
    pub o_m_f: Vec<Se3>,
    /// Body spatial velocities in body coordinates.
    pub v: Vec<Motion>,
    /// Body spatial accelerations in body coordinates (RNEA and ABA include the
    /// gravity offset `-g`; the kinematics functions do not).
    pub a: Vec<Motion>,
    /// Body forces in body coordinates (RNEA's net joint wrenches).
    pub f: Vec<Force>,
    /// Composite (subtree) inertias about the world origin, in world axes.
    pub o_ycrb: Vec<OriginInertia>,
    /// Joint Jacobian columns: the motion of each velocity direction, in world
    /// coordinates at the world origin (Pinocchio's `data.J`).
    pub j: Vec<Motion>,
    /// Generalised forces from RNEA.
    pub tau: DVector<f64>,
    /// Nonlinear effects `h(q, v) = C(q, v) v + g(q)`.
    pub nle: DVector<f64>,
    /// Gravity torques `g(q)`.
    pub g: DVector<f64>,
    /// Joint-space inertia matrix (both triangles filled).
    pub mass_matrix: DMatrix<f64>,
    /// Centroidal momentum matrix `A_g`, rows `[linear; angular about the CoM]`, world axes.
    pub ag: Matrix6xX<f64>,
    /// Centroidal momentum `h = A_g v`.
    pub hg: Vector6<f64>,
    /// `Ȧ_g v`, so that `ḣ = A_g v̇ + Ȧ_g v`.
    pub dag_v: Vector6<f64>,
    /// Centre of mass in world, its velocity and its Jacobian (3 × nv).
    pub com: Vector3<f64>,
    pub vcom: Vector3<f64>,
    pub jcom: Matrix3xX<f64>,
    /// Joint accelerations from ABA.
    pub ddq: DVector<f64>,
    // ABA scratch.
    pub(crate) aba_ia: Vec<Matrix6<f64>>,
    pub(crate) aba_pa: Vec<Vector6<f64>>,
    pub(crate) aba_u: Vec<Vector6<f64>>,
    pub(crate) aba_dinv: Vec<f64>,
    pub(crate) aba_uu: Vec<f64>,
    pub(crate) aba_c: Vec<Motion>,
}

impl Data {
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies.len();
        let nv = model.nv;
        Data {
            li_m_i: vec![Se3::identity(); nb],
            o_m_i: vec![Se3::identity(); nb],
            o_m_f: vec![Se3::identity(); model.frames.len()],
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            o_ycrb: vec![OriginInertia::default(); nb],
            j: vec![Motion::zero(); nv],
            tau: DVector::zeros(nv),
            nle: DVector::zeros(nv),
            g: DVector::zeros(nv),
            mass_matrix: DMatrix::zeros(nv, nv),
            ag: Matrix6xX::zeros(nv),
            hg: Vector6::zeros(),
            dag_v: Vector6::zeros(),
            com: Vector3::zeros(),
            vcom: Vector3::zeros(),
            jcom: Matrix3xX::zeros(nv),
            ddq: DVector::zeros(nv),
            aba_ia: vec![Matrix6::zeros(); nb],
            aba_pa: vec![Vector6::zeros(); nb],
            aba_u: vec![Vector6::zeros(); nb],
            aba_dinv: vec![0.0; nb],
            aba_uu: vec![0.0; nb],
            aba_c: vec![Motion::zero(); nb],
        }
    }
}
