//! The immutable kinematic tree: bodies (links merged across fixed joints), their
//! joints, inertias and named frames. Per-call results live in [`crate::Data`].

use crate::spatial::{Inertia, Motion, Se3};
use nalgebra::Vector3;

/// How the root link is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseKind {
    /// A 6-DoF free-flyer: `q = [x, y, z, qx, qy, qz, qw]`, `v = [v; ω]` in the root's local frame.
    Floating,
    /// The root link is welded to the world frame.
    Fixed,
}

/// The joint that moves a body relative to its parent body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Root of a floating-base model (nq 7, nv 6).
    FreeFlyer,
    /// Root of a fixed-base model (no degree of freedom).
    Root,
    /// Rotation about a unit axis in the joint frame (URDF revolute and continuous; nq = nv = 1).
    Revolute { axis: Vector3<f64> },
    /// Translation along a unit axis in the joint frame.
    Prismatic { axis: Vector3<f64> },
}

impl JointKind {
    /// The motion subspace column `S` of a 1-DoF joint, in the body (joint) frame.
    #[inline]
    pub fn subspace(&self) -> Motion {
        match *self {
            JointKind::Revolute { axis } => Motion::new(Vector3::zeros(), axis),
            JointKind::Prismatic { axis } => Motion::new(axis, Vector3::zeros()),
            _ => Motion::zero(),
        }
    }

    /// Placement of the body frame in the joint's parent-side frame for coordinate `q`.
    #[inline]
    pub fn transform(&self, q: f64) -> Se3 {
        match *self {
            JointKind::Revolute { axis } => {
                let (s, c) = q.sin_cos();
                let t = 1.0 - c;
                let (x, y, z) = (axis.x, axis.y, axis.z);
                let rot = nalgebra::Matrix3::new(
                    c + t * x * x,
                    t * x * y - s * z,
                    t * x * z + s * y,
                    t * x * y + s * z,
                    c + t * y * y,
                    t * y * z - s * x,
                    t * x * z - s * y,
                    t * y * z + s * x,
                    c + t * z * z,
                );
                Se3::new(rot, Vector3::zeros())
            }
            JointKind::Prismatic { axis } => Se3::new(nalgebra::Matrix3::identity(), axis * q),
            _ => Se3::identity(),
        }
    }

    pub fn nq(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 7,
            JointKind::Root => 0,
            _ => 1,
        }
    }

    pub fn nv(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 6,
            JointKind::Root => 0,
            _ => 1,
        }
    }
}

/// A revolute or prismatic axis recognised as a signed coordinate axis, so the joint
/// transform mixes two columns instead of a full Rodrigues product.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisKind {
    X(f64),
    Y(f64),
    Z(f64),
    General,
}

impl AxisKind {
    pub fn of(axis: &Vector3<f64>) -> AxisKind {
        let exact = |a: f64, b: f64, c: f64| b == 0.0 && c == 0.0 && (a == 1.0 || a == -1.0);
        if exact(axis.x, axis.y, axis.z) {
            AxisKind::X(axis.x)
        } else if exact(axis.y, axis.x, axis.z) {
            AxisKind::Y(axis.y)
        } else if exact(axis.z, axis.x, axis.y) {
            AxisKind::Z(axis.z)
        } else {
            AxisKind::General
        }
    }
}

/// Joint limits and damping as written in the URDF (infinite when absent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
    pub damping: f64,
    pub friction: f64,
}

/// One moving body: a URDF link with all links fixed to it merged in.
#[derive(Clone, Debug)]
pub struct Body {
    /// The URDF link that owns the joint.
    pub name: String,
    /// The URDF joint that moves this body (the root has a synthetic name).
    pub joint_name: String,
    /// Parent body index; `None` for the root. Parents always precede children.
    pub parent: Option<usize>,
    /// Placement of the joint frame in the parent body frame (the URDF joint origin,
    /// composed with any fixed joints in between).
    pub placement: Se3,
    pub joint: JointKind,
    pub limits: JointLimits,
    /// Inertia of the body and everything merged into it, in the body frame.
    pub inertia: Inertia,
    pub idx_q: usize,
    pub idx_v: usize,
    /// The joint axis classified for the fast joint transform.
    pub axis_kind: AxisKind,
}

/// A named frame rigidly attached to a body: every URDF link gets one.
#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    pub body: usize,
    /// Placement of the frame in the body frame.
    pub placement: Se3,
}

/// A collision primitive from the URDF, in the frame of the body it ended up on.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Full side lengths.
    Box {
        size: Vector3<f64>,
    },
    /// Along the local z axis.
    Cylinder {
        radius: f64,
        length: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    Mesh {
        filename: String,
        scale: Vector3<f64>,
    },
}

/// One `<collision>` element, moved onto its (merged) body.
#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    /// The URDF link that declared it.
    pub link: String,
    pub body: usize,
    /// Placement of the shape in the body frame.
    pub placement: Se3,
    pub shape: Shape,
}

/// The immutable model. Build it with [`crate::urdf::load_urdf_str`] or [`crate::atlas::model`].
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub base: BaseKind,
    /// Bodies in depth-first order (children sorted by joint name, as Pinocchio does).
    pub bodies: Vec<Body>,
    pub frames: Vec<Frame>,
    /// Collision primitives, on the bodies after fixed-joint merging.
    pub collisions: Vec<Collision>,
    pub nq: usize,
    pub nv: usize,
    /// Gravity in world axes, `[0, 0, -9.81]` by default.
    pub gravity: Vector3<f64>,
    /// For each velocity index, the body whose joint owns it.
    pub(crate) v_body: Vec<usize>,
    /// For each body, the velocity indices of all joints from the root to it, root first.
    pub(crate) support_v: Vec<Vec<usize>>,
    /// For each body, the bodies from the root to it, root first.
    pub(crate) support_bodies: Vec<Vec<usize>>,
}

impl Model {
    pub(crate) fn finish(
        name: String,
        base: BaseKind,
        bodies: Vec<Body>,
        frames: Vec<Frame>,
        collisions: Vec<Collision>,
    ) -> Self {
        let nq = bodies.iter().map(|b| b.joint.nq()).sum();
        let nv = bodies.iter().map(|b| b.joint.nv()).sum();
        let mut v_body = vec![0; nv];
        let mut support_v: Vec<Vec<usize>> = Vec::with_capacity(bodies.len());
        let mut support_bodies: Vec<Vec<usize>> = Vec::with_capacity(bodies.len());
        for (i, b) in bodies.iter().enumerate() {
            for k in 0..b.joint.nv() {
                v_body[b.idx_v + k] = i;
            }
            let mut s = match b.parent {
                Some(p) => support_v[p].clone(),
                None => Vec::new(),
            };
            s.extend(b.idx_v..b.idx_v + b.joint.nv());
            support_v.push(s);
            let mut sb = match b.parent {
                Some(p) => support_bodies[p].clone(),
                None => Vec::new(),
            };
            sb.push(i);
            support_bodies.push(sb);
        }
        Model {
            name,
            base,
            bodies,
            frames,
            collisions,
            nq,
            nv,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            v_body,
            support_v,
            support_bodies,
        }
    }

    /// Index of the frame called `name` (a URDF link name).
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Index of the body owning the URDF joint `name`.
    pub fn body_of_joint(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.joint_name == name)
    }

    /// Total mass.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    /// Names of the 1-DoF joints in configuration order (the actuated joints).
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.bodies
            .iter()
            .filter(|b| b.joint.nv() == 1)
            .map(|b| b.joint_name.as_str())
    }

    /// Velocity indices of the joints supporting `body`, root first.
    pub fn support(&self, body: usize) -> &[usize] {
        &self.support_v[body]
    }

    /// Index of the first joint (non-base) coordinate in `q` and in `v`.
    pub fn joint_offsets(&self) -> (usize, usize) {
        match self.base {
            BaseKind::Floating => (7, 6),
            BaseKind::Fixed => (0, 0),
        }
    }
}
