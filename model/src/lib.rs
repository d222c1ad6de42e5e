//! Atlas model and rigid-body dynamics, in Pinocchio's conventions so that results
//! compare directly with Pinocchio 4.1 (see `tests/pinocchio_oracle.rs`):
//!
//! - `q = [x, y, z, qx, qy, qz, qw, joints...]`, the base pose being the root link frame in world;
//! - `v = [v; ω]` of the base in its **local** frame, then joint rates;
//! - spatial vectors are `[linear; angular]`.
//!
//! [`Model`] is immutable; [`Data`] is the workspace every algorithm fills, allocated
//! once. Each algorithm is a free function `f(&model, &mut data, q, ...)` in its own module.

pub mod aba;
pub mod all_terms;
pub mod atlas;
pub mod center_of_mass;
pub mod centroidal;
pub mod configuration;
pub mod crba;
pub mod data;
pub mod error;
pub mod frames;
pub mod jacobian;
pub mod jdot_v;
pub mod kinematics;
pub mod model;
pub mod rnea;
pub mod spatial;
pub mod urdf;
pub mod urdf_gen;

pub use nalgebra;

pub use aba::aba;
pub use all_terms::compute_all_terms;
pub use center_of_mass::{center_of_mass, center_of_mass_velocity, com_jacobian};
pub use centroidal::{centroidal_map, centroidal_map_and_bias};
pub use configuration::{
    base_twist_world, integrate, integrate_into, neutral, set_base_twist_from_world,
};
pub use crba::crba;
pub use data::Data;
pub use error::ModelError;
pub use frames::{
    frame_acceleration, frame_placement, frame_velocity, update_frame_placements, ReferenceFrame,
};
pub use jacobian::{compute_frame_jacobian, compute_joint_jacobians, frame_jacobian};
pub use jdot_v::{compute_bias_accelerations, frame_jdot_v};
pub use kinematics::{
    forward_kinematics, forward_kinematics_acceleration, forward_kinematics_velocity,
};
pub use model::{BaseKind, Body, Collision, Frame, JointKind, JointLimits, Model, Shape};
pub use rnea::{gravity_torque, nonlinear_effects, rnea};
pub use spatial::{Force, Inertia, Motion, Se3};
pub use urdf::{load_urdf_file, load_urdf_str, UrdfError};
