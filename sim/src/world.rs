//! Safe wrapper over the C++ shim: one Bullet Featherstone world holding one
//! floating-base robot and static terrain boxes.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use crate::ffi;
use crate::robot_model::RobotModel;

/// Physics-engine settings. Defaults are PyBullet 3.2.7's, which DESIGN §6
/// measured on this engine; change them with the builder-style setters.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldSettings {
    pub gravity: [f64; 3],
    /// Step [s]; the control rate is 1 kHz.
    pub dt: f64,
    pub solver_iterations: i32,
    /// Error reduction of joint limits.
    pub erp: f64,
    pub contact_erp: f64,
    pub friction_erp: f64,
    /// Penetration allowed before contact ERP acts [m].
    pub linear_slop: f64,
    pub warmstarting_factor: f64,
    pub least_squares_residual_threshold: f64,
    pub collision_margin: f64,
    /// Robot-side friction; Bullet multiplies it with the terrain's.
    pub robot_friction: f64,
    pub terrain_friction: f64,
    /// Bullet clamps every generalised velocity (base included) to this [rad/s, m/s].
    pub max_coordinate_velocity: f64,
    /// Robot links collide with each other (parent-child pairs never do).
    pub self_collision: bool,
}

impl Default for WorldSettings {
    fn default() -> Self {
        WorldSettings {
            gravity: [0.0, 0.0, -9.81],
            dt: 1e-3,
            solver_iterations: 50,
            erp: 0.2,
            contact_erp: 0.08,
            friction_erp: 0.2,
            linear_slop: 1e-5,
            warmstarting_factor: 0.1,
            least_squares_residual_threshold: 1e-7,
            collision_margin: 1e-3,
            // mu = 0.8 * 1.0 (DESIGN §3).
            robot_friction: 0.8,
            terrain_friction: 1.0,
            // Above Atlas's 12 rad/s joint limits and a fall's base speed,
            // below Bullet's default 100 that lets a glitch explode.
            max_coordinate_velocity: 30.0,
            self_collision: false,
        }
    }
}

impl WorldSettings {
    pub fn gravity(mut self, g: [f64; 3]) -> Self {
        self.gravity = g;
        self
    }
    pub fn solver_iterations(mut self, n: i32) -> Self {
        self.solver_iterations = n;
        self
    }
}

/// A static terrain box (ground, cinder block, post).
#[derive(Clone, Debug, PartialEq)]
pub struct TerrainBox {
    pub pose_world: Isometry3<f64>,
    /// Full extents [m].
    pub size: [f64; 3],
}

/// Base state of the robot: link-frame pose, twist at the link origin in world axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseState {
    pub pose_world: Isometry3<f64>,
    pub linear_velocity_world: Vector3<f64>,
    pub angular_velocity_world: Vector3<f64>,
}

/// Whole-robot mass properties and momentum about the world origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Momentum {
    pub mass: f64,
    pub com_world: Vector3<f64>,
    pub com_velocity_world: Vector3<f64>,
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

pub use ffi::SimContact as Contact;
/// A pose as the shim takes it (position, quaternion x y z w).
pub use ffi::SimPose as SimPoseValue;

/// Converts an isometry to the shim's pose.
pub fn pose_value(iso: &Isometry3<f64>) -> SimPoseValue {
    to_pose(iso)
}

#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("invalid world settings: {0}")]
    Settings(String),
    #[error("terrain box {index} has non-positive size {size:?}")]
    Terrain { index: usize, size: [f64; 3] },
    #[error("Bullet rejected the robot (shim code {0})")]
    Robot(i32),
}

/// The live simulation. Not `Sync`; one thread steps it.
pub struct World {
    ptr: *mut ffi::SimWorld,
    num_links: usize,
    contacts: Vec<Contact>,
    num_contacts: usize,
}

// The world is only ever used from one thread at a time; Bullet keeps no thread-local state.
unsafe impl Send for World {}

const CONTACT_CAPACITY: usize = 512;

pub(crate) fn to_pose(iso: &Isometry3<f64>) -> ffi::SimPose {
    let q = iso.rotation;
    ffi::SimPose {
        p: [iso.translation.x, iso.translation.y, iso.translation.z],
        q: [q.i, q.j, q.k, q.w],
    }
}

pub(crate) fn from_pose(p: &ffi::SimPose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.p[0], p.p[1], p.p[2]),
        UnitQuaternion::new_normalize(Quaternion::new(p.q[3], p.q[0], p.q[1], p.q[2])),
    )
}

impl World {
    pub fn new(
        settings: &WorldSettings,
        robot: &RobotModel,
        terrain: &[TerrainBox],
    ) -> Result<World, WorldError> {
        if settings.dt.is_nan() || settings.dt <= 0.0 || settings.solver_iterations < 1 {
            return Err(WorldError::Settings(format!(
                "dt {} and solver_iterations {} must be positive",
                settings.dt, settings.solver_iterations
            )));
        }
        let raw = ffi::SimWorldSettings {
            gravity: settings.gravity,
            dt: settings.dt,
            solver_iterations: settings.solver_iterations,
            erp: settings.erp,
            contact_erp: settings.contact_erp,
            friction_erp: settings.friction_erp,
            linear_slop: settings.linear_slop,
            warmstarting_factor: settings.warmstarting_factor,
            least_squares_residual_threshold: settings.least_squares_residual_threshold,
            collision_margin: settings.collision_margin,
        };
        // SAFETY: settings is a valid pointer for the call.
        let ptr = unsafe { ffi::sim_world_new(&raw) };
        let world = World {
            ptr,
            num_links: robot.num_links(),
            contacts: vec![Contact::default(); CONTACT_CAPACITY],
            num_contacts: 0,
        };
        for (index, b) in terrain.iter().enumerate() {
            let pose = to_pose(&b.pose_world);
            // SAFETY: pointers valid for the call; the shim copies them.
            let id = unsafe {
                ffi::sim_world_add_box(world.ptr, &pose, b.size.as_ptr(), settings.terrain_friction)
            };
            if id < 0 {
                return Err(WorldError::Terrain {
                    index,
                    size: b.size,
                });
            }
        }
        let desc = ffi::SimRobotDesc {
            base_mass: robot.base_mass,
            base_inertia_diag: robot.base_inertia_diag,
            base_inertial: robot.base_inertial,
            num_links: robot.links.len() as i32,
            links: robot.links.as_ptr(),
            num_shapes: robot.shapes.len() as i32,
            shapes: robot.shapes.as_ptr(),
            friction: settings.robot_friction,
            max_coordinate_velocity: settings.max_coordinate_velocity,
            self_collision: settings.self_collision as i32,
        };
        // SAFETY: desc and its arrays outlive the call; the shim copies them.
        let code = unsafe { ffi::sim_world_add_robot(world.ptr, &desc) };
        if code != 0 {
            return Err(WorldError::Robot(code));
        }
        Ok(world)
    }

    pub fn num_links(&self) -> usize {
        self.num_links
    }

    pub fn set_base(&mut self, base: &BaseState) {
        let pose = to_pose(&base.pose_world);
        let v = base.linear_velocity_world;
        let w = base.angular_velocity_world;
        // SAFETY: valid pointers for the call.
        unsafe { ffi::sim_robot_set_base(self.ptr, &pose, v.as_ptr(), w.as_ptr()) }
    }

    pub fn base(&self) -> BaseState {
        let mut pose = ffi::SimPose::default();
        let mut v = [0.0; 3];
        let mut w = [0.0; 3];
        // SAFETY: valid out pointers.
        unsafe { ffi::sim_robot_get_base(self.ptr, &mut pose, v.as_mut_ptr(), w.as_mut_ptr()) }
        BaseState {
            pose_world: from_pose(&pose),
            linear_velocity_world: Vector3::from(v),
            angular_velocity_world: Vector3::from(w),
        }
    }

    /// Sets joint positions and velocities (Bullet link order, one per link).
    pub fn set_joints(&mut self, q: &[f64], qd: &[f64]) {
        assert!(q.len() == self.num_links && qd.len() == self.num_links);
        // SAFETY: both slices hold num_links entries.
        unsafe { ffi::sim_robot_set_joints(self.ptr, q.as_ptr(), qd.as_ptr()) }
    }

    pub fn joints(&self, q: &mut [f64], qd: &mut [f64]) {
        assert!(q.len() == self.num_links && qd.len() == self.num_links);
        // SAFETY: both slices hold num_links entries.
        unsafe { ffi::sim_robot_get_joints(self.ptr, q.as_mut_ptr(), qd.as_mut_ptr()) }
    }

    /// Joint torques for the following steps (held until set again).
    pub fn set_joint_torques(&mut self, tau: &[f64]) {
        assert!(tau.len() == self.num_links);
        // SAFETY: tau holds num_links entries.
        unsafe { ffi::sim_robot_set_joint_torques(self.ptr, tau.as_ptr()) }
    }

    /// A force (world axes) at a world point on `link`, for the next step only.
    pub fn add_external_force(
        &mut self,
        link: i32,
        force_world: &Vector3<f64>,
        point_world: &Point3<f64>,
    ) {
        // SAFETY: valid pointers; the shim range-checks link.
        unsafe {
            ffi::sim_robot_add_external_force(
                self.ptr,
                link,
                force_world.as_ptr(),
                point_world.coords.as_ptr(),
            )
        }
    }

    /// A torque (world axes) on `link`, for the next step only.
    pub fn add_external_torque(&mut self, link: i32, torque_world: &Vector3<f64>) {
        // SAFETY: valid pointer; the shim range-checks link.
        unsafe { ffi::sim_robot_add_external_torque(self.ptr, link, torque_world.as_ptr()) }
    }

    /// URDF link frame in world; -1 is the base.
    pub fn link_pose(&self, link: i32) -> Isometry3<f64> {
        let mut pose = ffi::SimPose {
            q: [0.0, 0.0, 0.0, 1.0],
            ..Default::default()
        };
        // SAFETY: valid out pointer; the shim range-checks link.
        unsafe { ffi::sim_robot_link_pose(self.ptr, link, &mut pose) }
        from_pose(&pose)
    }

    pub fn momentum(&self) -> Momentum {
        let mut mass = 0.0;
        let mut c = [0.0; 3];
        let mut cv = [0.0; 3];
        let mut l = [0.0; 3];
        let mut a = [0.0; 3];
        // SAFETY: valid out pointers.
        unsafe {
            ffi::sim_robot_momentum(
                self.ptr,
                &mut mass,
                c.as_mut_ptr(),
                cv.as_mut_ptr(),
                l.as_mut_ptr(),
                a.as_mut_ptr(),
            )
        }
        Momentum {
            mass,
            com_world: c.into(),
            com_velocity_world: cv.into(),
            linear: l.into(),
            angular: a.into(),
        }
    }

    /// Advances one step and refreshes the contact list.
    pub fn step(&mut self) {
        // SAFETY: the world is valid; the buffer holds CONTACT_CAPACITY entries.
        unsafe {
            ffi::sim_world_step(self.ptr);
            self.num_contacts = ffi::sim_world_contacts(
                self.ptr,
                self.contacts.as_mut_ptr(),
                CONTACT_CAPACITY as i32,
            ) as usize;
        }
    }

    /// Robot-terrain manifold points of the last step.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts[..self.num_contacts]
    }
}

impl Drop for World {
    fn drop(&mut self) {
        // SAFETY: ptr came from sim_world_new and is freed once.
        unsafe { ffi::sim_world_free(self.ptr) }
    }
}
