//! Raw bindings to `cpp/shim.h`; mirror its structs exactly.
#![allow(dead_code)]

use std::os::raw::c_int;

#[repr(C)]
pub struct SimWorld {
    _private: [u8; 0],
}

#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SimWorldSettings {
    pub gravity: [f64; 3],
    pub dt: f64,
    pub solver_iterations: i32,
    pub erp: f64,
    pub contact_erp: f64,
    pub friction_erp: f64,
    pub linear_slop: f64,
    pub warmstarting_factor: f64,
    pub least_squares_residual_threshold: f64,
    pub collision_margin: f64,
}

pub const SIM_JOINT_FIXED: i32 = 0;
pub const SIM_JOINT_REVOLUTE: i32 = 1;
pub const SIM_SHAPE_BOX: i32 = 0;
pub const SIM_SHAPE_CYLINDER: i32 = 1;
pub const SIM_SHAPE_SPHERE: i32 = 2;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SimPose {
    pub p: [f64; 3],
    /// x, y, z, w
    pub q: [f64; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SimLinkDesc {
    pub parent: i32,
    pub joint_type: i32,
    pub mass: f64,
    pub inertia_diag: [f64; 3],
    pub inertial: SimPose,
    pub joint: SimPose,
    pub axis: [f64; 3],
    pub has_limit: i32,
    pub lower: f64,
    pub upper: f64,
}

#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SimShapeDesc {
    pub link: i32,
    pub shape: i32,
    pub origin: SimPose,
    pub dims: [f64; 3],
}

#[repr(C)]
pub struct SimRobotDesc {
    pub base_mass: f64,
    pub base_inertia_diag: [f64; 3],
    pub base_inertial: SimPose,
    pub num_links: i32,
    pub links: *const SimLinkDesc,
    pub num_shapes: i32,
    pub shapes: *const SimShapeDesc,
    pub friction: f64,
    pub max_coordinate_velocity: f64,
    pub self_collision: i32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct SimContact {
    pub link: i32,
    pub terrain: i32,
    pub position_world: [f64; 3],
    pub normal_world: [f64; 3],
    pub distance: f64,
    pub normal_force: f64,
    pub friction_force_world: [f64; 3],
}

extern "C" {
    pub fn sim_world_new(settings: *const SimWorldSettings) -> *mut SimWorld;
    pub fn sim_world_free(w: *mut SimWorld);
    pub fn sim_world_add_box(
        w: *mut SimWorld,
        pose: *const SimPose,
        size: *const f64,
        friction: f64,
    ) -> i32;
    pub fn sim_world_add_robot(w: *mut SimWorld, desc: *const SimRobotDesc) -> i32;
    pub fn sim_robot_num_links(w: *const SimWorld) -> i32;
    pub fn sim_robot_set_base(
        w: *mut SimWorld,
        pose: *const SimPose,
        lin_vel: *const f64,
        ang_vel: *const f64,
    );
    pub fn sim_robot_get_base(
        w: *const SimWorld,
        pose: *mut SimPose,
        lin_vel: *mut f64,
        ang_vel: *mut f64,
    );
    pub fn sim_robot_set_joints(w: *mut SimWorld, q: *const f64, qd: *const f64);
    pub fn sim_robot_get_joints(w: *const SimWorld, q: *mut f64, qd: *mut f64);
    pub fn sim_robot_set_joint_torques(w: *mut SimWorld, tau: *const f64);
    pub fn sim_robot_add_external_force(
        w: *mut SimWorld,
        link: i32,
        force_world: *const f64,
        point_world: *const f64,
    );
    pub fn sim_robot_add_external_torque(w: *mut SimWorld, link: i32, torque_world: *const f64);
    pub fn sim_robot_link_pose(w: *const SimWorld, link: i32, pose: *mut SimPose);
    pub fn sim_robot_momentum(
        w: *const SimWorld,
        mass: *mut f64,
        com: *mut f64,
        com_vel: *mut f64,
        lin: *mut f64,
        ang: *mut f64,
    );
    pub fn sim_world_step(w: *mut SimWorld);
    pub fn sim_world_contacts(w: *const SimWorld, out: *mut SimContact, capacity: c_int) -> i32;
}
