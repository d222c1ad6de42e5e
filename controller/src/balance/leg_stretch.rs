//! How high the CoM may be before a support leg is stretched straight. Atlas's leg is
//! longest with its knee 0.13 rad bent (the knee sits behind the hip), and the robot
//! stands with its knees at 0.37 rad, 6 mm short of that, so a stride of 0.35 m at that
//! height pulls a support knee through it to its 0 rad limit: the leg cannot push on,
//! and an unloading foot behind is dragged and rolled (`point`, 5.4 s: the trailing
//! foot on the platform rim rolled 42° as the weight went to the other foot). The cap
//! keeps each support leg within the length it has at `min_knee`, from where its hip
//! is heading (the CoM runs towards the ICP, so the caller moves the hips on by the
//! ICP's lead); the caller adds the swing leg, at where it lands.

use model::{JointKind, Model};
use nalgebra::{Rotation3, Unit, Vector3};

/// One leg's fixed geometry, from the model: the knee's placement in the hip-pitch
/// joint's frame and the ankle's in the knee's.
#[derive(Clone, Copy, Debug)]
pub struct LegGeometry {
    knee_in_hip: Vector3<f64>,
    knee_rotation: nalgebra::Matrix3<f64>,
    knee_axis: Unit<Vector3<f64>>,
    ankle_in_knee: Vector3<f64>,
}

impl LegGeometry {
    /// From the bodies moved by `knee` and `ankle_pitch` (URDF joint names), the knee's
    /// parent being the hip-pitch joint's body; `None` if the model lacks them or the
    /// knee is not revolute.
    pub fn from_model(model: &Model, knee: &str, ankle_pitch: &str) -> Option<Self> {
        let knee_body = &model.bodies[model.body_of_joint(knee)?];
        let ankle_body = &model.bodies[model.body_of_joint(ankle_pitch)?];
        let JointKind::Revolute { axis } = knee_body.joint else {
            return None;
        };
        Some(Self {
            knee_in_hip: knee_body.placement.trans,
            knee_rotation: knee_body.placement.rot,
            knee_axis: Unit::new_normalize(axis),
            ankle_in_knee: ankle_body.placement.trans,
        })
    }

    /// Hip-pitch joint to ankle-pitch joint [m] with the knee at `q` [rad].
    pub fn length_at_knee(&self, q: f64) -> f64 {
        let bend = Rotation3::from_axis_angle(&self.knee_axis, q);
        (self.knee_in_hip + self.knee_rotation * (bend * self.ankle_in_knee)).norm()
    }
}

/// A support leg this tick: its hip-pitch and ankle-pitch joints, world frame.
#[derive(Clone, Copy, Debug)]
pub struct SupportLeg {
    pub hip: Vector3<f64>,
    pub ankle: Vector3<f64>,
}

/// The highest CoM [m, world z] at which every support leg is at most `max_length`
/// long; `None` without support legs.
/// A leg already reaching further sideways than `max_length` allows gives the ankle's
/// height, which keeps the cap finite.
pub fn com_height_cap(
    com_z: f64,
    legs: impl IntoIterator<Item = SupportLeg>,
    max_length: f64,
) -> Option<f64> {
    legs.into_iter()
        .map(|leg| {
            let reach = (leg.hip.xy() - leg.ankle.xy()).norm();
            let max_rise = (max_length * max_length - reach * reach).max(0.0).sqrt();
            com_z + (leg.ankle.z + max_rise - leg.hip.z)
        })
        .reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn atlas_left() -> LegGeometry {
        let model = model::atlas::model().expect("the embedded Atlas model loads");
        LegGeometry::from_model(&model, "l_leg_kny", "l_leg_aky").expect("Atlas has a left leg")
    }

    /// The URDF's leg: the knee 0.05 m behind and 0.374 m below the hip pitch joint,
    /// the ankle 0.422 m below the knee, both axes along y.
    fn urdf_length(q: f64) -> f64 {
        (0.05 + 0.422 * q.sin()).hypot(0.374 + 0.422 * q.cos())
    }

    #[test]
    fn the_leg_is_longest_a_little_bent_and_shortens_either_side() {
        let leg = atlas_left();
        for k in 0..=30 {
            let q = 0.1 * k as f64;
            assert!(
                (leg.length_at_knee(q) - urdf_length(q)).abs() < 1e-12,
                "at {q:.1} rad"
            );
        }
        // the knee sits 5 cm behind the hip, so the leg is longest at atan(0.05 / 0.374),
        // shorter both straight and at the standing bend
        let longest = 0.05f64.atan2(0.374);
        assert!(leg.length_at_knee(longest) > leg.length_at_knee(0.0));
        assert!(leg.length_at_knee(longest) > leg.length_at_knee(0.3));
        assert!((leg.length_at_knee(longest) - (0.05f64.hypot(0.374) + 0.422)).abs() < 1e-12);
    }

    fn leg(hip: [f64; 3], ankle: [f64; 3]) -> SupportLeg {
        SupportLeg {
            hip: Vector3::from(hip),
            ankle: Vector3::from(ankle),
        }
    }

    #[test]
    fn a_leg_standing_under_its_hip_caps_nothing_below_its_length() {
        // hip 0.78 m over the ankle, legs 0.79 m long: the CoM may rise 1 cm
        let cap = com_height_cap(1.0, [leg([0.0, 0.1, 0.86], [0.0, 0.1, 0.08])], 0.79).unwrap();
        assert!((cap - 1.01).abs() < 1e-12);
    }

    #[test]
    fn a_stride_lowers_the_cap_and_the_longer_reach_decides() {
        let legs = [
            leg([0.0, 0.09, 0.86], [0.2, 0.12, 0.08]),
            leg([0.0, -0.09, 0.86], [-0.25, -0.12, 0.08]),
        ];
        let cap = com_height_cap(1.0, legs, 0.79).unwrap();
        let rear = 0.25f64.hypot(0.03);
        let expected = 1.0 + (0.79f64.powi(2) - rear * rear).sqrt() - 0.78;
        assert!((cap - expected).abs() < 1e-12);
        assert!(cap < 1.0, "a 0.45 m stride at 0.78 m stretches the legs");
        let front_only = com_height_cap(1.0, [legs[0]], 0.79).unwrap();
        assert!(front_only > cap);
    }

    #[test]
    fn no_support_leg_no_cap_and_an_overreach_stays_finite() {
        assert_eq!(com_height_cap(1.0, [], 0.79), None);
        let far = com_height_cap(1.0, [leg([0.0, 0.0, 0.86], [1.0, 0.0, 0.08])], 0.79).unwrap();
        assert!((far - (1.0 + 0.08 - 0.86)).abs() < 1e-12);
    }
}
