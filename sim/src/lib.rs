//! foothold's simulator: Atlas in Debian's Bullet (double precision,
//! Featherstone multibody) through a small C++ shim, with terrain, sensors,
//! ground truth and the `sim` process core (DESIGN §6).

pub mod atlas;
pub mod contact_polygon;
pub mod contact_truth;
pub(crate) mod ffi;
pub mod io;
pub mod joint_command;
pub mod pd_hold;
pub mod robot_model;
pub mod sensors;
pub mod step;
pub mod world;

pub use robot_model::{JointInfo, ModelError, RobotModel};
pub use world::{BaseState, Contact, Momentum, TerrainBox, World, WorldError, WorldSettings};
