//! Shared test helpers: the Atlas model and a standing start.
#![allow(dead_code)]

use std::path::PathBuf;

use nalgebra::{Isometry3, Vector3};
use sim::{atlas, BaseState, RobotModel, World};

/// The project's Atlas URDF; during development, the reference URDF when
/// the project's file is not there yet.
pub fn atlas_urdf() -> PathBuf {
    let project = atlas::default_urdf_path();
    if project.exists() {
        return project;
    }
    let reference = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/reference/atlas_pybullet_data/atlas_v4_with_multisense.urdf");
    assert!(
        reference.exists(),
        "no Atlas URDF: expected {} (or set FOOTHOLD_ATLAS_URDF)",
        project.display()
    );
    eprintln!("note: using the reference URDF {}", reference.display());
    reference
}

pub fn atlas_model() -> RobotModel {
    RobotModel::from_urdf_file(&atlas_urdf(), &atlas::LOCKED_JOINTS).expect("Atlas URDF loads")
}

/// Joint vector (Bullet order) of the standing posture.
pub fn stand_q(model: &RobotModel) -> Vec<f64> {
    let mut q = vec![0.0; model.num_links()];
    for (name, v) in atlas::STAND_POSTURE {
        q[model.joint_index(name).expect("joint exists")] = v;
    }
    q
}

pub fn base_at(pose: Isometry3<f64>) -> BaseState {
    BaseState {
        pose_world: pose,
        linear_velocity_world: Vector3::zeros(),
        angular_velocity_world: Vector3::zeros(),
    }
}

/// Lowest sole height in world [m] for the current state.
pub fn lowest_sole_z(world: &World, model: &RobotModel) -> f64 {
    atlas::FOOT_LINKS
        .iter()
        .map(|f| {
            let pose = world.link_pose(model.link_index(f).unwrap());
            let sole = sim::contact_truth::sole_pose(&pose, atlas::SOLE_Z_IN_FOOT);
            sole.translation.z
        })
        .fold(f64::INFINITY, f64::min)
}
