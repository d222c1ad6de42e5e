//! Bias accelerations `J̇ v` of frames: the frame acceleration when `v̇ = 0`, which a
//! task-space controller needs for `ẍ = J v̇ + J̇ v`.

use crate::data::Data;
use crate::error::ModelError;
use crate::frames::{frame_acceleration, ReferenceFrame};
use crate::model::Model;
use crate::spatial::Motion;
use nalgebra::DVector;

/// Forward kinematics with zero joint acceleration, leaving every body's bias
/// acceleration in `data.a`; then read frames with [`frame_jdot_v`].
pub fn compute_bias_accelerations(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<(), ModelError> {
    crate::kinematics::forward_kinematics_acceleration(model, data, q, v, None)
}

/// `J̇ v` of `frame` in `rf`, with rows `[linear; angular]`, matching the Jacobian of
/// the same `rf` from [`crate::jacobian::frame_jacobian`]: `d/dt (J v) = J v̇ + J̇ v`.
/// For `LocalWorldAligned` the linear part is the classical acceleration of the frame
/// origin. Needs [`compute_bias_accelerations`] (or `compute_all_terms`) first.
pub fn frame_jdot_v(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
) -> Result<Motion, ModelError> {
    frame_acceleration(model, data, frame, rf)
}
