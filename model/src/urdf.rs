//! URDF (through urdf-rs) to [`Model`]: the kinematic tree with fixed joints merged.
//!
//! Bodies are ordered depth-first from the root link, the children of a link sorted by
//! joint name. That is the order Pinocchio's URDF parser produces (urdfdom keeps joints
//! in a name-sorted map), so `q` and `v` line up with Pinocchio's vectors.
//!
//! Links attached by a fixed joint become frames of the nearest moving ancestor and their
//! inertia is merged into it; such links may omit `<inertial>` (pure frames such as the
//! sole frames). Every other link needs a positive mass and a positive-definite inertia.

use crate::model::{BaseKind, Body, Collision, Frame, JointKind, JointLimits, Model, Shape};
use crate::spatial::{Inertia, Se3};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;

/// Why a URDF could not become a [`Model`]. Each variant names the offending element.
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("joint '{joint}': unknown or unsupported joint type '{kind}' (supported: revolute, continuous, prismatic, fixed)")]
    UnsupportedJointType { joint: String, kind: String },
    #[error("URDF parse error: {0}")]
    Parse(String),
    #[error("link '{link}': no <inertial> (or zero mass) on a link that moves; only links attached by a fixed joint may be massless")]
    MissingInertial { link: String },
    #[error("link '{link}': inertia is not positive definite ({detail})")]
    InertiaNotPositiveDefinite { link: String, detail: String },
    #[error("link '{link}': invalid mass {mass}")]
    InvalidMass { link: String, mass: f64 },
    #[error("joint '{joint}': references unknown link '{link}'")]
    UnknownLink { joint: String, link: String },
    #[error("link '{link}' is the child of two joints ('{first}' and '{second}'): the links do not form a tree")]
    TwoParents {
        link: String,
        first: String,
        second: String,
    },
    #[error("the links do not form a tree: {0}")]
    NotATree(String),
    #[error("duplicate {what} name '{name}'")]
    Duplicate { what: &'static str, name: String },
    #[error("joint '{joint}': axis has zero length")]
    ZeroAxis { joint: String },
}

/// Load a URDF file.
pub fn load_urdf_file(path: &std::path::Path, base: BaseKind) -> Result<Model, UrdfError> {
    let text = std::fs::read_to_string(path).map_err(|source| UrdfError::Io {
        path: path.display().to_string(),
        source,
    })?;
    load_urdf_str(&text, base)
}

/// Load a URDF from its XML text.
pub fn load_urdf_str(text: &str, base: BaseKind) -> Result<Model, UrdfError> {
    // urdf-rs rejects unknown joint types with a serde message that does not say which
    // joint; look for them first so the error names the element.
    check_joint_types(text)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse(e.to_string()))?;
    build(&robot, base)
}

const SUPPORTED: [&str; 4] = ["revolute", "continuous", "prismatic", "fixed"];

/// Scan `<joint ... type="...">` start tags (skipping comments) for unsupported types.
fn check_joint_types(text: &str) -> Result<(), UrdfError> {
    let mut rest = text;
    while let Some(pos) = rest.find('<') {
        rest = &rest[pos..];
        if rest.starts_with("<!--") {
            match rest.find("-->") {
                Some(end) => rest = &rest[end + 3..],
                None => return Ok(()),
            }
            continue;
        }
        let end = rest.find('>').unwrap_or(rest.len());
        let tag = &rest[..end];
        rest = &rest[end.min(rest.len())..];
        let is_joint =
            tag.starts_with("<joint") && tag[6..].starts_with(|c: char| c.is_whitespace());
        if !is_joint {
            continue;
        }
        let name = attribute(tag, "name").unwrap_or_default();
        if let Some(kind) = attribute(tag, "type") {
            // Transmission joints have no type attribute; URDF joints always do.
            if !SUPPORTED.contains(&kind.as_str()) {
                return Err(UrdfError::UnsupportedJointType { joint: name, kind });
            }
        }
    }
    Ok(())
}

fn attribute(tag: &str, key: &str) -> Option<String> {
    let mut search = tag;
    loop {
        let pos = search.find(key)?;
        let before_ok = pos > 0 && search[..pos].ends_with(|c: char| c.is_whitespace());
        let after = search[pos + key.len()..].trim_start();
        if before_ok && after.starts_with('=') {
            let after = after[1..].trim_start();
            let quote = after.chars().next()?;
            if quote == '"' || quote == '\'' {
                let body = &after[1..];
                let close = body.find(quote)?;
                return Some(body[..close].to_string());
            }
        }
        search = &search[pos + key.len()..];
    }
}

fn link_inertia(link: &urdf_rs::Link) -> Result<Option<Inertia>, UrdfError> {
    let i = &link.inertial;
    let m = i.mass.value;
    let ii = &i.inertia;
    let all_zero = m == 0.0
        && [ii.ixx, ii.ixy, ii.ixz, ii.iyy, ii.iyz, ii.izz]
            .iter()
            .all(|x| *x == 0.0);
    if all_zero {
        return Ok(None);
    }
    if !(m.is_finite() && m > 0.0) {
        return Err(UrdfError::InvalidMass {
            link: link.name.clone(),
            mass: m,
        });
    }
    let inertia = Matrix3::new(
        ii.ixx, ii.ixy, ii.ixz, ii.ixy, ii.iyy, ii.iyz, ii.ixz, ii.iyz, ii.izz,
    );
    if inertia.iter().any(|x| !x.is_finite()) {
        return Err(UrdfError::InertiaNotPositiveDefinite {
            link: link.name.clone(),
            detail: "non-finite entry".into(),
        });
    }
    let eig = inertia.symmetric_eigenvalues();
    let min = eig.min();
    if min <= 0.0 {
        return Err(UrdfError::InertiaNotPositiveDefinite {
            link: link.name.clone(),
            detail: format!("eigenvalues {:.3e}, {:.3e}, {:.3e}", eig[0], eig[1], eig[2]),
        });
    }
    let frame = Se3::from_xyz_rpy(i.origin.xyz.0, i.origin.rpy.0);
    Ok(Some(Inertia {
        mass: m,
        lever: frame.trans,
        inertia_com: frame.rot * inertia * frame.rot.transpose(),
    }))
}

/// The link's collision elements, placed in the body frame (`link_in_body`).
fn collect_collisions(
    link: &urdf_rs::Link,
    body: usize,
    link_in_body: &Se3,
    out: &mut Vec<Collision>,
) {
    for c in &link.collision {
        let shape = match &c.geometry {
            urdf_rs::Geometry::Box { size } => Shape::Box {
                size: Vector3::from(size.0),
            },
            urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                radius: *radius,
                length: *length,
            },
            urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
                radius: *radius,
                length: *length,
            },
            urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
            urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
                filename: filename.clone(),
                scale: scale.map_or(Vector3::new(1.0, 1.0, 1.0), |s| Vector3::from(s.0)),
            },
        };
        let origin = Se3::from_xyz_rpy(c.origin.xyz.0, c.origin.rpy.0);
        out.push(Collision {
            link: link.name.clone(),
            body,
            placement: link_in_body.mul(&origin),
            shape,
        });
    }
}

fn build(robot: &urdf_rs::Robot, base: BaseKind) -> Result<Model, UrdfError> {
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(UrdfError::Duplicate {
                what: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        if joint_names.insert(joint.name.as_str(), ()).is_some() {
            return Err(UrdfError::Duplicate {
                what: "joint",
                name: joint.name.clone(),
            });
        }
        match joint.joint_type {
            urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
            | urdf_rs::JointType::Fixed => {}
            ref other => {
                return Err(UrdfError::UnsupportedJointType {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
        let lookup = |name: &str| {
            link_index
                .get(name)
                .copied()
                .ok_or_else(|| UrdfError::UnknownLink {
                    joint: joint.name.clone(),
                    link: name.to_string(),
                })
        };
        let p = lookup(&joint.parent.link)?;
        let c = lookup(&joint.child.link)?;
        if let Some(first) = parent_joint[c] {
            return Err(UrdfError::TwoParents {
                link: robot.links[c].name.clone(),
                first: robot.joints[first].name.clone(),
                second: joint.name.clone(),
            });
        }
        parent_joint[c] = Some(j);
        children[p].push(j);
    }
    for ch in children.iter_mut() {
        ch.sort_by(|a, b| robot.joints[*a].name.cmp(&robot.joints[*b].name));
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(UrdfError::NotATree(
                "every link has a parent joint (the joints form a cycle)".into(),
            ))
        }
        many => {
            return Err(UrdfError::NotATree(format!(
                "{} root links ({}); a model needs exactly one",
                many.len(),
                many.iter()
                    .map(|&l| robot.links[l].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )))
        }
    };

    let mut bodies: Vec<Body> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut collisions: Vec<Collision> = Vec::new();
    let mut visited = vec![false; robot.links.len()];
    let root_link = &robot.links[root];
    let root_inertia = link_inertia(root_link)?;
    let root_joint = match base {
        BaseKind::Floating => {
            if root_inertia.is_none() {
                return Err(UrdfError::MissingInertial {
                    link: root_link.name.clone(),
                });
            }
            JointKind::FreeFlyer
        }
        BaseKind::Fixed => JointKind::Root,
    };
    let inf = JointLimits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
        damping: 0.0,
        friction: 0.0,
    };
    bodies.push(Body {
        name: root_link.name.clone(),
        joint_name: "root_joint".into(),
        parent: None,
        placement: Se3::identity(),
        joint: root_joint,
        limits: inf,
        inertia: root_inertia.unwrap_or_default(),
        idx_q: 0,
        idx_v: 0,
        axis_kind: crate::model::AxisKind::General,
    });
    frames.push(Frame {
        name: root_link.name.clone(),
        body: 0,
        placement: Se3::identity(),
    });
    visited[root] = true;
    collect_collisions(root_link, 0, &Se3::identity(), &mut collisions);
    let (mut nq, mut nv) = (root_joint.nq(), root_joint.nv());

    // Depth-first pre-order walk over joints, as Pinocchio numbers them. Each stack
    // entry: (joint, body owning its parent link, placement of that link in the body).
    let mut stack: Vec<(usize, usize, Se3)> = children[root]
        .iter()
        .rev()
        .map(|&j| (j, 0, Se3::identity()))
        .collect();
    while let Some((j, body, link_in_body)) = stack.pop() {
        let joint = &robot.joints[j];
        let child = link_index[joint.child.link.as_str()];
        if visited[child] {
            return Err(UrdfError::NotATree(format!(
                "joint '{}' closes a cycle",
                joint.name
            )));
        }
        visited[child] = true;
        let origin = Se3::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0);
        let placement = link_in_body.mul(&origin);
        let child_link = &robot.links[child];
        if joint.joint_type == urdf_rs::JointType::Fixed {
            if let Some(y) = link_inertia(child_link)? {
                let merged = bodies[body].inertia.add(&y.transformed(&placement));
                bodies[body].inertia = merged;
            }
            frames.push(Frame {
                name: child_link.name.clone(),
                body,
                placement,
            });
            collect_collisions(child_link, body, &placement, &mut collisions);
            stack.extend(children[child].iter().rev().map(|&c| (c, body, placement)));
            continue;
        }
        let inertia = link_inertia(child_link)?.ok_or_else(|| UrdfError::MissingInertial {
            link: child_link.name.clone(),
        })?;
        let a = Vector3::from(joint.axis.xyz.0);
        let n = a.norm();
        if n.is_nan() || n <= 1e-12 {
            return Err(UrdfError::ZeroAxis {
                joint: joint.name.clone(),
            });
        }
        let axis = a / n;
        let kind = match joint.joint_type {
            urdf_rs::JointType::Prismatic => JointKind::Prismatic { axis },
            _ => JointKind::Revolute { axis },
        };
        let lim = &joint.limit;
        let damping = joint.dynamics.as_ref().map_or(0.0, |d| d.damping);
        let friction = joint.dynamics.as_ref().map_or(0.0, |d| d.friction);
        let limits = if joint.joint_type == urdf_rs::JointType::Continuous {
            JointLimits {
                velocity: if lim.velocity > 0.0 {
                    lim.velocity
                } else {
                    f64::INFINITY
                },
                effort: if lim.effort > 0.0 {
                    lim.effort
                } else {
                    f64::INFINITY
                },
                damping,
                friction,
                ..inf
            }
        } else {
            JointLimits {
                lower: lim.lower,
                upper: lim.upper,
                velocity: lim.velocity,
                effort: lim.effort,
                damping,
                friction,
            }
        };
        let idx = bodies.len();
        bodies.push(Body {
            name: child_link.name.clone(),
            joint_name: joint.name.clone(),
            parent: Some(body),
            placement,
            joint: kind,
            limits,
            inertia,
            idx_q: nq,
            idx_v: nv,
            axis_kind: crate::model::AxisKind::of(&axis),
        });
        nq += 1;
        nv += 1;
        frames.push(Frame {
            name: child_link.name.clone(),
            body: idx,
            placement: Se3::identity(),
        });
        collect_collisions(child_link, idx, &Se3::identity(), &mut collisions);
        stack.extend(
            children[child]
                .iter()
                .rev()
                .map(|&c| (c, idx, Se3::identity())),
        );
    }
    if let Some(l) = visited.iter().position(|v| !v) {
        return Err(UrdfError::NotATree(format!(
            "link '{}' is not reachable from the root '{}' (its joints form a cycle)",
            robot.links[l].name, root_link.name
        )));
    }
    Ok(Model::finish(
        robot.name.clone(),
        base,
        bodies,
        frames,
        collisions,
    ))
}
