//! [`LegKinematics`] through the `model` crate (Pinocchio conventions): the
//! pelvis is placed at the world origin, so frame quantities in world axes are
//! pelvis-frame quantities.

use model::nalgebra::{DVector, Matrix6xX};
use model::{atlas, compute_frame_jacobian, frame_placement, Data, Model, ReferenceFrame};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};

use crate::kinematics::{LegKinematics, SoleKinematics, NUM_JOINTS};

/// Why the model could not serve the estimator.
#[derive(Debug, thiserror::Error)]
pub enum ModelKinematicsError {
    #[error("atlas model: {0}")]
    Urdf(#[from] model::UrdfError),
    #[error("atlas model has no frame {0:?}")]
    MissingFrame(&'static str),
    #[error("atlas model has no joint {0:?}")]
    MissingJoint(String),
}

/// The model, its workspace and the index maps, built once.
pub struct ModelKinematics {
    model: Model,
    data: Data,
    q: DVector<f64>,
    jacobian: Matrix6xX<f64>,
    sole_frame: [usize; 2],
    /// For each URDF-order joint, its index in `q`.
    q_index: [usize; NUM_JOINTS],
    /// For each leg joint (hip to ankle), its column in the Jacobian.
    leg_v_column: [[usize; 6]; 2],
    leg_joints: [[usize; 6]; 2],
}

const LEGS: [[&str; 6]; 2] = [
    [
        "l_leg_hpz",
        "l_leg_hpx",
        "l_leg_hpy",
        "l_leg_kny",
        "l_leg_aky",
        "l_leg_akx",
    ],
    [
        "r_leg_hpz",
        "r_leg_hpx",
        "r_leg_hpy",
        "r_leg_kny",
        "r_leg_aky",
        "r_leg_akx",
    ],
];

impl ModelKinematics {
    /// The project's Atlas (the URDF embedded in `model::atlas`).
    pub fn atlas() -> Result<Self, ModelKinematicsError> {
        Self::new(atlas::model()?)
    }

    pub fn new(model: Model) -> Result<Self, ModelKinematicsError> {
        let mut sole_frame = [0; 2];
        for (side, s) in atlas::Side::BOTH.iter().enumerate() {
            let name = s.sole_frame();
            sole_frame[side] = model
                .frame_id(name)
                .ok_or(ModelKinematicsError::MissingFrame(name))?;
        }
        let body = |name: &str| {
            model
                .body_of_joint(name)
                .map(|b| &model.bodies[b])
                .ok_or_else(|| ModelKinematicsError::MissingJoint(name.to_string()))
        };
        let mut q_index = [0; NUM_JOINTS];
        for (i, name) in atlas::JOINT_NAMES.iter().enumerate() {
            q_index[i] = body(name)?.idx_q;
        }
        let mut leg_v_column = [[0; 6]; 2];
        let mut leg_joints = [[0; 6]; 2];
        for side in 0..2 {
            for (j, name) in LEGS[side].iter().enumerate() {
                leg_v_column[side][j] = body(name)?.idx_v;
                leg_joints[side][j] = atlas::JOINT_NAMES
                    .iter()
                    .position(|n| n == name)
                    .ok_or_else(|| ModelKinematicsError::MissingJoint(name.to_string()))?;
            }
        }
        let mut q = model::neutral(&model);
        // Pelvis at the world origin, identity orientation.
        for k in 0..7 {
            q[k] = if k == 6 { 1.0 } else { 0.0 };
        }
        Ok(Self {
            data: Data::new(&model),
            jacobian: Matrix6xX::zeros(model.nv),
            q,
            model,
            sole_frame,
            q_index,
            leg_v_column,
            leg_joints,
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }
}

impl LegKinematics for ModelKinematics {
    fn leg_joints(&self) -> [[usize; 6]; 2] {
        self.leg_joints
    }

    fn soles(&mut self, q: &[f64; NUM_JOINTS], out: &mut [SoleKinematics; 2]) {
        for (i, &k) in self.q_index.iter().enumerate() {
            self.q[k] = q[i];
        }
        for (side, out) in out.iter_mut().enumerate() {
            let frame = self.sole_frame[side];
            // Indices were checked at construction; an error here cannot happen,
            // and if it did the previous value is kept rather than panicking.
            if compute_frame_jacobian(
                &self.model,
                &mut self.data,
                &self.q,
                frame,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jacobian,
            )
            .is_err()
            {
                continue;
            }
            let Ok(m) = frame_placement(&self.model, &mut self.data, frame) else {
                continue;
            };
            let rot =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m.rot));
            out.pelvis_t_sole =
                Isometry3::from_parts(Translation3::new(m.trans.x, m.trans.y, m.trans.z), rot);
            for (j, &c) in self.leg_v_column[side].iter().enumerate() {
                for r in 0..6 {
                    out.jacobian_pelvis[(r, j)] = self.jacobian[(r, c)];
                }
            }
        }
    }
}
