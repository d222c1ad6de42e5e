//! Conversion between terrain objects and `foothold.terrain_map_t`
//! (TERRAIN_MAP, and the inline terrain of a plan request).

use lcmtypes::bot_core::{position_3d_t, quaternion_t, vector_3d_t};
use lcmtypes::foothold::{surface_t, terrain_map_t, terrain_object_t};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use thiserror::Error;

use crate::terrain::{ObjectKind, TerrainBox, TerrainObject, BOX_FACES};

/// Why a terrain map cannot be turned into terrain objects.
#[derive(Debug, Error, PartialEq)]
pub enum TerrainMapError {
    #[error("num_objects is {num} but {len} objects are present")]
    ObjectCount { num: i32, len: usize },
    #[error("num_surfaces is {num} but {len} surfaces are present")]
    SurfaceCount { num: i32, len: usize },
    #[error("object {index} (id {id}): {what}")]
    BadObject { index: usize, id: i32, what: String },
    #[error("surface {index} (id {id}): {what}")]
    BadSurface { index: usize, id: i32, what: String },
}

/// Objects beyond this distance or of this size are rejected [m].
pub const MAX_EXTENT: f64 = 1.0e5;

/// Thickness given to a planar surface turned into a box [m].
pub const SURFACE_THICKNESS: f64 = 0.05;

pub fn to_position(pose: &Isometry3<f64>) -> position_3d_t {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    position_3d_t {
        translation: vector_3d_t {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: quaternion_t {
            w: q.w,
            x: q.i,
            y: q.j,
            z: q.k,
        },
    }
}

/// A pose from a message, rejecting non-finite values and quaternions far
/// from unit length (a zero quaternion is an unset field, not identity).
pub fn from_position(p: &position_3d_t) -> Result<Isometry3<f64>, String> {
    let t = &p.translation;
    let r = &p.rotation;
    let all = [t.x, t.y, t.z, r.w, r.x, r.y, r.z];
    if !all.iter().all(|v| v.is_finite()) {
        return Err(format!("non-finite pose {all:?}"));
    }
    let q = Quaternion::new(r.w, r.x, r.y, r.z);
    let n = q.norm();
    if (n - 1.0).abs() > 1e-3 {
        return Err(format!("quaternion norm {n} is not 1"));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// The map message for a set of terrain objects: every object as a box,
/// and the upward faces of the boxes as planar surfaces.
pub fn to_terrain_map(objects: &[TerrainObject], utime: i64, map_id: i64) -> terrain_map_t {
    let mut out = terrain_map_t {
        utime,
        map_id,
        ..Default::default()
    };
    for (i, o) in objects.iter().enumerate() {
        let pose = o.pose();
        out.objects.push(terrain_object_t {
            id: i as i32,
            kind: o.kind.code(),
            pose: to_position(&pose),
            size: o.size,
        });
        let b = TerrainBox::new(pose, o.size);
        for (f, face) in BOX_FACES.iter().enumerate() {
            // The face's outward normal in world.
            let axis = f / 2;
            let sign = if f % 2 == 0 { -1.0 } else { 1.0 };
            let mut n_local = Vector3::zeros();
            n_local[axis] = sign;
            let n = pose.rotation * n_local;
            // Walkable faces only: within 30 deg of horizontal.
            if n.z < 0.866 {
                continue;
            }
            // Plane frame: origin at the face centre, z along the normal,
            // x along the face's first edge.
            let c = face
                .iter()
                .map(|&k| b.vertices[k].coords)
                .sum::<Vector3<f64>>()
                / 4.0;
            let e = (b.vertices[face[1]].coords - b.vertices[face[0]].coords).normalize();
            let rot = UnitQuaternion::from_basis_unchecked(&[e, n.cross(&e), n]);
            let frame = Isometry3::from_parts(Translation3::from(c), rot);
            let inv = frame.inverse();
            let mut verts: Vec<[f64; 2]> = face
                .iter()
                .map(|&k| {
                    let p = inv * b.vertices[k];
                    [p.x, p.y]
                })
                .collect();
            if crate::polygon::signed_area(&verts) < 0.0 {
                verts.reverse();
            }
            out.surfaces.push(surface_t {
                id: i as i32,
                pose: to_position(&frame),
                num_vertices: verts.len() as i32,
                vertices: verts,
            });
        }
    }
    out.num_objects = out.objects.len() as i32;
    out.num_surfaces = out.surfaces.len() as i32;
    out
}

/// Terrain objects from a map message. Objects are used as they are;
/// surfaces are used only when the map has no objects (a map of planar
/// surfaces only), each turned into a slab under its polygon. Only
/// rectangular surfaces can become a box; others are rejected.
pub fn from_terrain_map(map: &terrain_map_t) -> Result<Vec<TerrainObject>, TerrainMapError> {
    if map.num_objects < 0 || map.num_objects as usize != map.objects.len() {
        return Err(TerrainMapError::ObjectCount {
            num: map.num_objects,
            len: map.objects.len(),
        });
    }
    if map.num_surfaces < 0 || map.num_surfaces as usize != map.surfaces.len() {
        return Err(TerrainMapError::SurfaceCount {
            num: map.num_surfaces,
            len: map.surfaces.len(),
        });
    }
    let mut out = Vec::with_capacity(map.objects.len());
    for (index, o) in map.objects.iter().enumerate() {
        let bad = |what: String| TerrainMapError::BadObject {
            index,
            id: o.id,
            what,
        };
        let kind =
            ObjectKind::from_code(o.kind).ok_or_else(|| bad(format!("unknown kind {}", o.kind)))?;
        let pose = from_position(&o.pose).map_err(bad)?;
        if !o
            .size
            .iter()
            .all(|s| s.is_finite() && *s > 0.0 && *s <= MAX_EXTENT)
        {
            return Err(bad(format!(
                "size {:?} must be positive and at most {MAX_EXTENT} m",
                o.size
            )));
        }
        let t = pose.translation.vector;
        if t.iter().any(|c| c.abs() > MAX_EXTENT) {
            return Err(bad(format!(
                "centre {:?} is more than {MAX_EXTENT} m from the origin",
                [t.x, t.y, t.z]
            )));
        }
        out.push(TerrainObject::from_pose(
            &format!("object-{}", o.id),
            kind,
            &pose,
            o.size,
        ));
    }
    if !map.objects.is_empty() {
        return Ok(out);
    }
    for (index, s) in map.surfaces.iter().enumerate() {
        let bad = |what: String| TerrainMapError::BadSurface {
            index,
            id: s.id,
            what,
        };
        let frame = from_position(&s.pose).map_err(bad)?;
        if s.num_vertices < 0 || s.num_vertices as usize != s.vertices.len() {
            return Err(bad(format!(
                "num_vertices is {} but {} vertices are present",
                s.num_vertices,
                s.vertices.len()
            )));
        }
        let v = &s.vertices;
        if !v
            .iter()
            .flatten()
            .all(|x| x.is_finite() && x.abs() <= MAX_EXTENT)
        {
            return Err(bad(format!(
                "vertices must be finite and within {MAX_EXTENT} m"
            )));
        }
        let t = frame.translation.vector;
        if t.iter().any(|c| c.abs() > MAX_EXTENT) {
            return Err(bad(format!(
                "frame is more than {MAX_EXTENT} m from the origin"
            )));
        }
        if v.len() != 4 {
            return Err(bad(format!(
                "{} vertices; only rectangles are supported",
                v.len()
            )));
        }
        let d = |a: [f64; 2], b: [f64; 2]| [b[0] - a[0], b[1] - a[1]];
        let (e0, e1, e2) = (d(v[0], v[1]), d(v[1], v[2]), d(v[2], v[3]));
        let dot = e0[0] * e1[0] + e0[1] * e1[1];
        let len0 = e0[0].hypot(e0[1]);
        let len1 = e1[0].hypot(e1[1]);
        let parallel = (e0[0] + e2[0]).abs() + (e0[1] + e2[1]).abs();
        if len0 < 1e-6 || len1 < 1e-6 || dot.abs() > 1e-6 * len0 * len1 || parallel > 1e-6 {
            return Err(bad("not a rectangle; only rectangles are supported".into()));
        }
        let c = [
            0.25 * (v[0][0] + v[1][0] + v[2][0] + v[3][0]),
            0.25 * (v[0][1] + v[1][1] + v[2][1] + v[3][1]),
        ];
        let yaw = e0[1].atan2(e0[0]);
        let local = Isometry3::from_parts(
            Translation3::new(c[0], c[1], -0.5 * SURFACE_THICKNESS),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
        );
        let pose = frame * local;
        out.push(TerrainObject::from_pose(
            &format!("surface-{}", s.id),
            ObjectKind::Box,
            &pose,
            [len0, len1, SURFACE_THICKNESS],
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_survive_the_map_and_surfaces_rebuild_the_tops() {
        let s = crate::embedded("lines").unwrap();
        let map = to_terrain_map(&s.terrain, 7, 3);
        assert_eq!(map.num_objects as usize, s.terrain.len());
        let back = from_terrain_map(&map).unwrap();
        for (a, b) in s.terrain.iter().zip(&back) {
            let (pa, pb) = (a.pose(), b.pose());
            assert!((pa.translation.vector - pb.translation.vector).norm() < 1e-12);
            assert!(pa.rotation.angle_to(&pb.rotation) < 1e-9);
            assert_eq!(a.size, b.size);
        }
        // The platforms' tops come back from the surfaces alone; the 45 deg
        // blocks have no upward face.
        let mut only_surfaces = map.clone();
        only_surfaces.objects.clear();
        only_surfaces.num_objects = 0;
        let tops = from_terrain_map(&only_surfaces).unwrap();
        assert_eq!(tops.len(), 3, "ground, start and end platform");
        let g = crate::TerrainGeometry::new(&tops);
        assert!(g.height_at(0.0, 0.0).unwrap().0.abs() < 1e-9);
    }

    #[test]
    fn bad_maps_are_rejected_with_a_reason() {
        let s = crate::embedded("flat").unwrap();
        let mut map = to_terrain_map(&s.terrain, 0, 0);
        map.num_objects = 5;
        assert!(matches!(
            from_terrain_map(&map),
            Err(TerrainMapError::ObjectCount { .. })
        ));
        let mut map = to_terrain_map(&s.terrain, 0, 0);
        map.objects[0].pose.rotation.w = 0.0;
        assert!(from_terrain_map(&map)
            .unwrap_err()
            .to_string()
            .contains("quaternion"));
        let mut map = to_terrain_map(&s.terrain, 0, 0);
        map.objects[0].size[2] = f64::NAN;
        assert!(from_terrain_map(&map).is_err());
    }
}
