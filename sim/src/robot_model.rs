//! The robot as Bullet needs it, built once from a URDF: links in tree
//! (parents-first) order, principal inertial frames, joint data and
//! collision primitives. This is the immutable model; per-tick state lives
//! in [`crate::world::World`].

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::ffi::SIM_SHAPE_SPHERE;
use crate::ffi::{SimLinkDesc, SimPose, SimShapeDesc};
use crate::ffi::{SIM_JOINT_FIXED, SIM_JOINT_REVOLUTE, SIM_SHAPE_BOX, SIM_SHAPE_CYLINDER};

/// Why a URDF could not become a simulated robot.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read URDF {path}: {source}")]
    Read {
        path: String,
        source: urdf_rs::UrdfError,
    },
    #[error("URDF: {0}")]
    Structure(String),
}

/// One joint of the robot, in Bullet link order.
#[derive(Clone, Debug)]
pub struct JointInfo {
    pub name: String,
    pub child_link: String,
    /// Locked joints are built as fixed links: they read q = 0 and take no torque.
    pub locked: bool,
    pub lower: f64,
    pub upper: f64,
    pub effort_limit: f64,
    pub velocity_limit: f64,
    /// Viscous joint damping [N m s/rad], applied by the sim explicitly.
    pub damping: f64,
}

/// A floating-base robot ready for [`crate::world::World::new`].
#[derive(Clone, Debug)]
pub struct RobotModel {
    pub name: String,
    pub base_link: String,
    pub base_mass: f64,
    pub base_inertia_diag: [f64; 3],
    pub base_inertial: SimPose,
    /// Per Bullet link (one per URDF joint).
    pub joints: Vec<JointInfo>,
    pub(crate) links: Vec<SimLinkDesc>,
    pub(crate) shapes: Vec<SimShapeDesc>,
    link_index: HashMap<String, i32>,
    /// Massless fixed frames (soles, contact points): Bullet link and offset.
    frames: HashMap<String, (i32, Isometry3<f64>)>,
}

impl RobotModel {
    /// Reads a URDF file. `locked` names joints to build as fixed.
    pub fn from_urdf_file(path: &Path, locked: &[&str]) -> Result<Self, ModelError> {
        let robot = urdf_rs::read_file(path).map_err(|source| ModelError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_urdf(&robot, locked)
    }

    /// A single free rigid body with box collision shapes given in its frame
    /// (used for sole-box contact checks).
    pub fn single_body(mass: f64, inertia_diag: [f64; 3], boxes: &[(SimPose, [f64; 3])]) -> Self {
        let shapes = boxes
            .iter()
            .map(|(origin, size)| SimShapeDesc {
                link: -1,
                shape: SIM_SHAPE_BOX,
                origin: *origin,
                dims: *size,
            })
            .collect();
        let mut link_index = HashMap::new();
        link_index.insert("body".to_string(), -1);
        RobotModel {
            name: "body".into(),
            base_link: "body".into(),
            base_mass: mass,
            base_inertia_diag: inertia_diag,
            base_inertial: identity_pose(),
            joints: Vec::new(),
            links: Vec::new(),
            shapes,
            link_index,
            frames: HashMap::new(),
        }
    }

    pub fn from_urdf(robot: &urdf_rs::Robot, locked: &[&str]) -> Result<Self, ModelError> {
        let links: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        let mut has_parent: HashMap<&str, bool> = HashMap::new();
        for j in &robot.joints {
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err(ModelError::Structure(format!(
                        "joint {} names unknown link {l}",
                        j.name
                    )));
                }
            }
            children.entry(j.parent.link.as_str()).or_default().push(j);
            if has_parent.insert(j.child.link.as_str(), true).is_some() {
                return Err(ModelError::Structure(format!(
                    "link {} has two parent joints",
                    j.child.link
                )));
            }
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !has_parent.contains_key(l))
            .collect();
        let [root] = roots[..] else {
            return Err(ModelError::Structure(format!(
                "expected one root link, found {roots:?}"
            )));
        };
        let root_link = links[root];
        let (base_mass, base_inertia_diag, base_inertial) = principal_inertia(root_link)?;
        let mut model = RobotModel {
            name: robot.name.clone(),
            base_link: root.to_string(),
            base_mass,
            base_inertia_diag,
            base_inertial,
            joints: Vec::new(),
            links: Vec::new(),
            shapes: Vec::new(),
            link_index: HashMap::new(),
            frames: HashMap::new(),
        };
        model.link_index.insert(root.to_string(), -1);
        model.add_shapes(root_link, -1)?;

        // Depth-first, children in file order: the order PyBullet and Pinocchio
        // use. Each entry carries the offset from its Bullet parent link,
        // which is not the identity below a skipped massless frame.
        type Entry<'a> = (&'a urdf_rs::Joint, i32, Isometry3<f64>);
        let mut stack: Vec<Entry> = children
            .get(root)
            .map(|c| {
                c.iter()
                    .rev()
                    .map(|j| (*j, -1, Isometry3::identity()))
                    .collect()
            })
            .unwrap_or_default();
        while let Some((joint, parent, offset)) = stack.pop() {
            let child = links[joint.child.link.as_str()];
            let joint_in_parent = offset * urdf_isometry(&joint.origin);
            if joint.joint_type == urdf_rs::JointType::Fixed && child.inertial.mass.value == 0.0 {
                // A massless frame: no Bullet link, but keep its pose.
                if !child.collision.is_empty() {
                    return Err(ModelError::Structure(format!(
                        "link {}: massless but has collision shapes",
                        child.name
                    )));
                }
                model
                    .frames
                    .insert(child.name.clone(), (parent, joint_in_parent));
                if let Some(c) = children.get(child.name.as_str()) {
                    stack.extend(c.iter().rev().map(|j| (*j, parent, joint_in_parent)));
                }
                continue;
            }
            let index = model.links.len() as i32;
            let (mass, inertia_diag, inertial) = principal_inertia(child)?;
            let is_locked = locked.contains(&joint.name.as_str());
            let joint_type = match joint.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous if !is_locked => {
                    SIM_JOINT_REVOLUTE
                }
                urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Fixed => SIM_JOINT_FIXED,
                ref other => {
                    return Err(ModelError::Structure(format!(
                        "joint {}: type {other:?} is not supported",
                        joint.name
                    )))
                }
            };
            let axis = Vector3::from(joint.axis.xyz.0);
            let axis = axis
                .try_normalize(1e-9)
                .ok_or_else(|| ModelError::Structure(format!("joint {}: zero axis", joint.name)))?;
            let has_limit = joint.joint_type == urdf_rs::JointType::Revolute;
            model.links.push(SimLinkDesc {
                parent,
                joint_type,
                mass,
                inertia_diag,
                inertial,
                joint: crate::world::to_pose(&joint_in_parent),
                axis: [axis.x, axis.y, axis.z],
                has_limit: has_limit as i32,
                lower: joint.limit.lower,
                upper: joint.limit.upper,
            });
            model.joints.push(JointInfo {
                name: joint.name.clone(),
                child_link: child.name.clone(),
                locked: joint_type == SIM_JOINT_FIXED,
                lower: if has_limit {
                    joint.limit.lower
                } else {
                    f64::NEG_INFINITY
                },
                upper: if has_limit {
                    joint.limit.upper
                } else {
                    f64::INFINITY
                },
                effort_limit: if joint.limit.effort > 0.0 {
                    joint.limit.effort
                } else {
                    f64::INFINITY
                },
                velocity_limit: joint.limit.velocity,
                damping: joint.dynamics.as_ref().map_or(0.0, |d| d.damping),
            });
            model.link_index.insert(child.name.clone(), index);
            model.add_shapes(child, index)?;
            if let Some(c) = children.get(child.name.as_str()) {
                stack.extend(c.iter().rev().map(|j| (*j, index, Isometry3::identity())));
            }
        }
        Ok(model)
    }

    /// A massless frame of the URDF (e.g. `l_sole`): its Bullet link and its
    /// pose in that link's frame.
    pub fn frame(&self, name: &str) -> Option<(i32, Isometry3<f64>)> {
        self.frames.get(name).copied()
    }

    fn add_shapes(&mut self, link: &urdf_rs::Link, index: i32) -> Result<(), ModelError> {
        for c in &link.collision {
            let (shape, dims) = match &c.geometry {
                urdf_rs::Geometry::Box { size } => (SIM_SHAPE_BOX, size.0),
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    (SIM_SHAPE_CYLINDER, [*radius, *length, 0.0])
                }
                urdf_rs::Geometry::Sphere { radius } => (SIM_SHAPE_SPHERE, [*radius, 0.0, 0.0]),
                other => {
                    return Err(ModelError::Structure(format!(
                        "link {}: collision geometry {other:?} is not a box, cylinder or sphere",
                        link.name
                    )))
                }
            };
            self.shapes.push(SimShapeDesc {
                link: index,
                shape,
                origin: urdf_pose(&c.origin),
                dims,
            });
        }
        Ok(())
    }

    /// Bullet link index of a URDF link (-1 for the base), if it exists.
    pub fn link_index(&self, link: &str) -> Option<i32> {
        self.link_index.get(link).copied()
    }

    /// Bullet link index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    pub fn num_links(&self) -> usize {
        self.links.len()
    }

    pub fn total_mass(&self) -> f64 {
        self.base_mass + self.links.iter().map(|l| l.mass).sum::<f64>()
    }
}

pub(crate) fn identity_pose() -> SimPose {
    SimPose {
        p: [0.0; 3],
        q: [0.0, 0.0, 0.0, 1.0],
    }
}

fn urdf_isometry(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, pi, y] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::from(Vector3::from(p.xyz.0)),
        UnitQuaternion::from_euler_angles(r, pi, y),
    )
}

fn urdf_pose(p: &urdf_rs::Pose) -> SimPose {
    let [r, pi, y] = p.rpy.0;
    let q = UnitQuaternion::from_euler_angles(r, pi, y);
    SimPose {
        p: p.xyz.0,
        q: [q.i, q.j, q.k, q.w],
    }
}

/// Mass, principal moments and the principal frame in the link frame. Bullet
/// wants a diagonal inertia in each link's frame, so a full URDF inertia is
/// diagonalised and its eigenvectors become the frame's axes.
fn principal_inertia(link: &urdf_rs::Link) -> Result<(f64, [f64; 3], SimPose), ModelError> {
    let i = &link.inertial.inertia;
    let mass = link.inertial.mass.value;
    if mass.is_nan() || mass <= 0.0 {
        return Err(ModelError::Structure(format!(
            "link {}: mass must be positive, got {mass}",
            link.name
        )));
    }
    let inertia_origin = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let [r, p, y] = link.inertial.origin.rpy.0;
    let rot_origin = Rotation3::from_euler_angles(r, p, y);
    let off_diagonal = i.ixy.abs() + i.ixz.abs() + i.iyz.abs();
    let (diag, rot) = if off_diagonal <= 1e-12 * (i.ixx.abs() + i.iyy.abs() + i.izz.abs()) {
        ([i.ixx, i.iyy, i.izz], rot_origin)
    } else {
        let eig = inertia_origin.symmetric_eigen();
        let mut v = eig.eigenvectors;
        if v.determinant() < 0.0 {
            v.column_mut(2).neg_mut();
        }
        let e = eig.eigenvalues;
        (
            [e[0], e[1], e[2]],
            rot_origin * Rotation3::from_matrix_unchecked(v),
        )
    };
    if diag.iter().any(|d| d.is_nan() || *d <= 0.0) {
        return Err(ModelError::Structure(format!(
            "link {}: inertia is not positive definite ({diag:?})",
            link.name
        )));
    }
    let q = UnitQuaternion::from_rotation_matrix(&rot);
    Ok((
        mass,
        diag,
        SimPose {
            p: link.inertial.origin.xyz.0,
            q: [q.i, q.j, q.k, q.w],
        },
    ))
}
