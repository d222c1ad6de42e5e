//! Spatial algebra on nalgebra fixed-size types, in Pinocchio's conventions:
//! a motion is `[linear; angular]`, a force is `[force; torque]`, and an [`Se3`]
//! `aMb` maps coordinates in frame b to frame a (`p_a = rot * p_b + trans`).
//!
//! Everything is `Copy` and stack-only, so the algorithms allocate nothing.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// Skew-symmetric matrix of `v`, so that `skew(v) * w == v.cross(&w)`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A rigid placement `aMb`: rotation and translation of frame b seen from frame a.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    pub rot: Matrix3<f64>,
    pub trans: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    #[inline]
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }

    #[inline]
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }

    /// From URDF `xyz` and `rpy` (fixed-axis roll, pitch, yaw: `R = Rz(y) Ry(p) Rx(r)`).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let r = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Self::new(*r.matrix(), Vector3::from(xyz))
    }

    /// From a translation and a quaternion given as `(qx, qy, qz, qw)`. The quaternion
    /// need not be unit: the rotation uses `2 / |q|²`, which normalises without a sqrt.
    #[inline]
    pub fn from_translation_quaternion(t: Vector3<f64>, x: f64, y: f64, z: f64, w: f64) -> Self {
        let s = 2.0 / (x * x + y * y + z * z + w * w);
        let (xs, ys, zs) = (x * s, y * s, z * s);
        let (wx, wy, wz) = (w * xs, w * ys, w * zs);
        let (xx, xy, xz) = (x * xs, x * ys, x * zs);
        let (yy, yz, zz) = (y * ys, y * zs, z * zs);
        let rot = Matrix3::new(
            1.0 - (yy + zz),
            xy - wz,
            xz + wy,
            xy + wz,
            1.0 - (xx + zz),
            yz - wx,
            xz - wy,
            yz + wx,
            1.0 - (xx + yy),
        );
        Self::new(rot, t)
    }

    /// The rotation as a unit quaternion (direct conversion; `rot` must be a rotation).
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(self.rot))
    }

    /// `self * other` (`aMb * bMc = aMc`).
    #[inline]
    pub fn mul(&self, other: &Se3) -> Se3 {
        Se3 {
            rot: self.rot * other.rot,
            trans: self.rot * other.trans + self.trans,
        }
    }

    /// `self⁻¹ * other` (`(aMb)⁻¹ * aMc = bMc`) without forming the inverse.
    #[inline]
    pub fn inv_mul(&self, other: &Se3) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt * other.rot,
            trans: rt * (other.trans - self.trans),
        }
    }

    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }

    /// Point in b coordinates to a coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }

    /// Motion in b to a: `ω' = R ω`, `v' = R v + p × ω'`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion {
            lin: self.rot * m.lin + self.trans.cross(&ang),
            ang,
        }
    }

    /// Motion in a to b (inverse action).
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rot.transpose();
        Motion {
            lin: rt * (m.lin - self.trans.cross(&m.ang)),
            ang: rt * m.ang,
        }
    }

    /// Force in b to a: `f' = R f`, `n' = R n + p × f'`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force {
            ang: self.rot * f.ang + self.trans.cross(&lin),
            lin,
        }
    }

    /// Force in a to b (inverse action).
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rot.transpose();
        Force {
            lin: rt * f.lin,
            ang: rt * (f.ang - self.trans.cross(&f.lin)),
        }
    }

    /// The 6×6 matrix acting on forces (`[f; n]`), used by ABA's inertia transport.
    pub fn force_action_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(skew(&self.trans) * self.rot));
        x
    }
}

/// Spatial velocity or acceleration `[linear; angular]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub lin: Vector3<f64>,
    pub ang: Vector3<f64>,
}

impl Motion {
    #[inline]
    pub fn zero() -> Self {
        Self {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }
    #[inline]
    pub fn new(lin: Vector3<f64>, ang: Vector3<f64>) -> Self {
        Self { lin, ang }
    }
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            lin: v.fixed_rows::<3>(0).into(),
            ang: v.fixed_rows::<3>(3).into(),
        }
    }
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }
    /// Motion cross product `self × m`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }
    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }
    /// Power pairing `self · f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl std::ops::Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}

/// Spatial force (wrench) `[force; torque]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub lin: Vector3<f64>,
    pub ang: Vector3<f64>,
}

impl Force {
    #[inline]
    pub fn zero() -> Self {
        Self {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }
    #[inline]
    pub fn new(lin: Vector3<f64>, ang: Vector3<f64>) -> Self {
        Self { lin, ang }
    }
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self {
            lin: v.fixed_rows::<3>(0).into(),
            ang: v.fixed_rows::<3>(3).into(),
        }
    }
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}

/// Rigid-body inertia: mass, centre of mass `lever` in the body frame, and the
/// rotational inertia about the centre of mass in body axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub lever: Vector3<f64>,
    pub inertia_com: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            lever: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// Momentum `I v`: `f = m (v − c × ω)`, `n = I_c ω + c × f`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let lin = (v.lin - self.lever.cross(&v.ang)) * self.mass;
        Force {
            ang: self.inertia_com * v.ang + self.lever.cross(&lin),
            lin,
        }
    }

    /// The same body expressed in the parent frame of `m` (`m` = parentMbody).
    pub fn transformed(&self, m: &Se3) -> Inertia {
        Inertia {
            mass: self.mass,
            lever: m.act_point(&self.lever),
            inertia_com: m.rot * self.inertia_com * m.rot.transpose(),
        }
    }

    /// Sum of two bodies expressed in the same frame (parallel-axis theorem).
    pub fn add(&self, o: &Inertia) -> Inertia {
        let mass = self.mass + o.mass;
        if mass <= 0.0 {
            return Inertia::zero();
        }
        let lever = (self.lever * self.mass + o.lever * o.mass) / mass;
        let d1 = self.lever - lever;
        let d2 = o.lever - lever;
        let s1 = skew(&d1);
        let s2 = skew(&d2);
        let inertia_com = self.inertia_com + o.inertia_com - s1 * s1 * self.mass - s2 * s2 * o.mass;
        Inertia {
            mass,
            lever,
            inertia_com,
        }
    }

    /// The 6×6 spatial inertia matrix mapping `[v; ω]` to `[f; n]`.
    pub fn matrix(&self) -> Matrix6<f64> {
        let c = skew(&self.lever);
        let m = self.mass;
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-c * m));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(c * m));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.inertia_com - c * c * m));
        out
    }
}

/// A rigid-body inertia about a frame's origin, in the form that adds by components:
/// mass `m`, first moment `h = m c`, and rotational inertia about the origin
/// `I_o = I_c − m [c]×²`. Composite (subtree) inertias in world axes use it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OriginInertia {
    pub mass: f64,
    pub h: Vector3<f64>,
    pub inertia_o: Matrix3<f64>,
}

impl Default for OriginInertia {
    fn default() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            inertia_o: Matrix3::zeros(),
        }
    }
}

impl OriginInertia {
    /// `Y` (about its body frame) placed by `m`, about the origin of `m`'s parent frame.
    #[inline]
    pub fn from_placed(y: &Inertia, m: &Se3) -> Self {
        let c = m.act_point(&y.lever);
        let ic = m.rot * y.inertia_com * m.rot.transpose();
        let s = skew(&c);
        OriginInertia {
            mass: y.mass,
            h: c * y.mass,
            inertia_o: ic - s * s * y.mass,
        }
    }

    #[inline]
    pub fn add_assign(&mut self, o: &OriginInertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.inertia_o += o.inertia_o;
    }

    /// Momentum `Y v` about the origin: `f = m v − h × ω`, `n = I_o ω + h × v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            lin: v.lin * self.mass - self.h.cross(&v.ang),
            ang: self.inertia_o * v.ang + self.h.cross(&v.lin),
        }
    }

    /// Centre of mass (undefined for zero mass).
    #[inline]
    pub fn com(&self) -> Vector3<f64> {
        self.h / self.mass
    }
}

/// SE(3) exponential of a twist `[v; ω]` (body coordinates) integrated over unit time.
pub fn exp6(nu: &Motion) -> Se3 {
    let w = nu.ang;
    let theta2 = w.norm_squared();
    let theta = theta2.sqrt();
    let sw = skew(&w);
    let sw2 = sw * sw;
    let (a, b, c) = if theta < 1e-6 {
        (
            1.0 - theta2 / 6.0,
            0.5 - theta2 / 24.0,
            1.0 / 6.0 - theta2 / 120.0,
        )
    } else {
        let (s, co) = theta.sin_cos();
        (
            s / theta,
            (1.0 - co) / theta2,
            (theta - s) / (theta2 * theta),
        )
    };
    let rot = Matrix3::identity() + sw * a + sw2 * b;
    let v_mat = Matrix3::identity() + sw * b + sw2 * c;
    Se3::new(rot, v_mat * nu.lin)
}

/// SO(3) logarithm `ω` with `exp([ω]×) = r`, accurate for small angles too (an
/// `acos` of the trace loses half the digits near identity; `atan2` does not).
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let vee = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = vee.norm();
    let c = (r.trace() - 1.0) * 0.5;
    let theta = s.atan2(c);
    if s > 1e-6 {
        return vee * (theta / s);
    }
    if c > 0.0 {
        // Near identity: theta/sin(theta) = 1 + theta^2/6.
        return vee * (1.0 + theta * theta / 6.0);
    }
    // Near pi: through a quaternion (Shepperd's method); `Rotation3::scaled_axis` takes
    // acos of the trace, NaN once rounding puts it past -1.
    let rot = nalgebra::Rotation3::from_matrix_unchecked(*r);
    nalgebra::UnitQuaternion::from_rotation_matrix(&rot).scaled_axis()
}

/// SE(3) logarithm: the twist `ν` with `exp6(ν) = m`.
pub fn log6(m: &Se3) -> Motion {
    let w = log3(&m.rot);
    let theta = w.norm();
    let sw = skew(&w);
    let v_inv = if theta < 1e-6 {
        Matrix3::identity() - sw * 0.5 + sw * sw / 12.0
    } else {
        let (s, c) = theta.sin_cos();
        let k = (1.0 - theta * s / (2.0 * (1.0 - c))) / (theta * theta);
        Matrix3::identity() - sw * 0.5 + sw * sw * k
    };
    Motion::new(v_inv * m.trans, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_se3() -> Se3 {
        Se3::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -0.7, 1.1])
    }

    #[test]
    fn actions_match_matrices() {
        let m = sample_se3();
        let f = Force::new(Vector3::new(1.0, 2.0, -3.0), Vector3::new(0.5, -0.1, 0.2));
        let xf = m.force_action_matrix();
        assert!((xf * f.to_vector() - m.act_force(&f).to_vector()).norm() < 1e-12);
        let back = m.act_inv_force(&m.act_force(&f));
        assert!((back.to_vector() - f.to_vector()).norm() < 1e-12);
        let v = Motion::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(-1.0, 0.4, 0.9));
        let back = m.act_inv_motion(&m.act_motion(&v));
        assert!((back.to_vector() - v.to_vector()).norm() < 1e-12);
        // Power is frame independent.
        assert!((m.act_motion(&v).dot(&m.act_force(&f)) - v.dot(&f)).abs() < 1e-12);
    }

    #[test]
    fn inertia_forms_agree() {
        let y = Inertia {
            mass: 2.5,
            lever: Vector3::new(0.1, -0.05, 0.2),
            inertia_com: Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.2, -0.03, 0.02, -0.03, 0.25),
        };
        let m = sample_se3();
        let v = Motion::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(-1.0, 0.4, 0.9));
        // Momentum of the placed body about the parent origin, two ways.
        let direct = m.act_force(&y.mul_motion(&m.act_inv_motion(&v)));
        let origin = OriginInertia::from_placed(&y, &m).mul_motion(&v);
        assert!((direct.to_vector() - origin.to_vector()).norm() < 1e-12);
        let via_matrix = y.matrix() * v.to_vector();
        assert!((via_matrix - y.mul_motion(&v).to_vector()).norm() < 1e-12);
    }

    #[test]
    fn quaternion_conversion_matches_nalgebra() {
        let uq = UnitQuaternion::from_euler_angles(0.3, -1.2, 2.5);
        let m = Se3::from_translation_quaternion(
            Vector3::zeros(),
            uq.i * 3.0,
            uq.j * 3.0,
            uq.k * 3.0,
            uq.w * 3.0,
        );
        assert!((m.rot - uq.to_rotation_matrix().matrix()).norm() < 1e-14);
        let back = m.quaternion();
        assert!(back.angle_to(&uq) < 1e-12);
    }

    #[test]
    fn exp_log_roundtrip() {
        let nu = Motion::new(Vector3::new(0.3, -0.1, 0.7), Vector3::new(0.4, 0.9, -1.3));
        let back = log6(&exp6(&nu));
        assert!((back.to_vector() - nu.to_vector()).norm() < 1e-10);
        let small = nu.scale(1e-8);
        let back = log6(&exp6(&small));
        assert!((back.to_vector() - small.to_vector()).norm() < 1e-18);
    }
}
