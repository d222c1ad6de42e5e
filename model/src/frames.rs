//! Frame placements, velocities and accelerations from the body quantities that
//! forward kinematics left in [`Data`] (Pinocchio's `updateFramePlacements`,
//! `getFrameVelocity`, `getFrameClassicalAcceleration`).

use crate::data::Data;
use crate::error::ModelError;
use crate::model::Model;
use crate::spatial::{Motion, Se3};

/// In which coordinates a frame quantity (velocity, Jacobian, ...) is expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// The frame's own axes, at its origin (body coordinates).
    Local,
    /// World axes, at the frame's origin (Pinocchio `LOCAL_WORLD_ALIGNED`).
    LocalWorldAligned,
}

#[inline]
pub(crate) fn check_frame(model: &Model, frame: usize) -> Result<(), ModelError> {
    if frame < model.frames.len() {
        Ok(())
    } else {
        Err(ModelError::FrameIndex(frame))
    }
}

/// Fill `data.o_m_f` for every frame, after [`crate::kinematics::forward_kinematics`].
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, f) in model.frames.iter().enumerate() {
        data.o_m_f[k] = data.o_m_i[f.body].mul(&f.placement);
    }
}

/// World placement of one frame (after forward kinematics); also stored in `data.o_m_f`.
pub fn frame_placement(model: &Model, data: &mut Data, frame: usize) -> Result<Se3, ModelError> {
    check_frame(model, frame)?;
    let f = &model.frames[frame];
    let m = data.o_m_i[f.body].mul(&f.placement);
    data.o_m_f[frame] = m;
    Ok(m)
}

/// Spatial velocity of a frame (after forward kinematics with velocity).
pub fn frame_velocity(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
) -> Result<Motion, ModelError> {
    check_frame(model, frame)?;
    let f = &model.frames[frame];
    let local = f.placement.act_inv_motion(&data.v[f.body]);
    Ok(match rf {
        ReferenceFrame::Local => local,
        ReferenceFrame::LocalWorldAligned => {
            let r = data.o_m_i[f.body].rot * f.placement.rot;
            Motion::new(r * local.lin, r * local.ang)
        }
    })
}

/// Spatial acceleration of a frame (after [`crate::kinematics::forward_kinematics_acceleration`]).
/// `Local`: the body-coordinate spatial acceleration, the time derivative of the
/// `Local` velocity. `LocalWorldAligned`: the classical acceleration `[p̈; ω̇]` of the
/// frame origin in world axes, the time derivative of the `LocalWorldAligned` velocity.
pub fn frame_acceleration(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
) -> Result<Motion, ModelError> {
    check_frame(model, frame)?;
    let f = &model.frames[frame];
    let a = f.placement.act_inv_motion(&data.a[f.body]);
    Ok(match rf {
        ReferenceFrame::Local => a,
        ReferenceFrame::LocalWorldAligned => {
            let v = f.placement.act_inv_motion(&data.v[f.body]);
            let r = data.o_m_i[f.body].rot * f.placement.rot;
            Motion::new(r * (a.lin + v.ang.cross(&v.lin)), r * a.ang)
        }
    })
}
