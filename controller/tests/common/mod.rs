//! Loading the shared reference data (../shared/reference, or $FOOTHOLD_REFERENCE).

#![allow(dead_code)]

use std::path::PathBuf;

use controller::wbc::{JointLimits, WbcInput, WbcQp};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use serde_json::Value;

pub fn reference_dir() -> PathBuf {
    std::env::var_os("FOOTHOLD_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../shared/reference"
            ))
        })
}

pub fn load_json(name: &str) -> Value {
    let path = reference_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "reference file {} missing ({e}); set FOOTHOLD_REFERENCE to the shared/reference directory",
            path.display()
        )
    });
    serde_json::from_str(&text).expect("reference JSON parses")
}

pub fn vec_of(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("reference field {key} missing"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

pub fn dvec(v: &Value, key: &str) -> DVector<f64> {
    DVector::from_vec(vec_of(v, key))
}

pub fn dmat_rowmajor(v: &Value, key: &str, rows: usize, cols: usize) -> DMatrix<f64> {
    let data = vec_of(v, key);
    assert_eq!(data.len(), rows * cols, "{key} size");
    DMatrix::from_row_slice(rows, cols, &data)
}

/// The recorded whole-body QP tick in dense form.
pub struct ReferenceQp {
    pub h: DMatrix<f64>,
    pub g: DVector<f64>,
    pub aeq: DMatrix<f64>,
    pub beq: DVector<f64>,
    pub lb: DVector<f64>,
    pub ub: DVector<f64>,
    pub x_ref: DVector<f64>,
    pub objective_ref: f64,
    pub n_rho_at_zero: usize,
    pub nv: usize,
}

impl ReferenceQp {
    pub fn load() -> Self {
        let v = load_json("wbc_qp_atlas_tick.json");
        let n = v["n"].as_u64().expect("n") as usize;
        let n_eq = v["n_eq"].as_u64().expect("n_eq") as usize;
        Self {
            h: dmat_rowmajor(&v, "H_rowmajor", n, n),
            g: dvec(&v, "g"),
            aeq: dmat_rowmajor(&v, "Aeq_rowmajor", n_eq, n),
            beq: dvec(&v, "beq"),
            lb: dvec(&v, "lb"),
            ub: dvec(&v, "ub"),
            x_ref: dvec(&v, "x_ref_clarabel_tol1e-10"),
            objective_ref: v["objective_ref"].as_f64().expect("objective_ref"),
            n_rho_at_zero: v["n_rho_at_zero"].as_u64().expect("n_rho_at_zero") as usize,
            nv: 36,
        }
    }

    pub fn structured(&self) -> WbcQp {
        WbcQp::from_dense(
            &self.h, &self.g, &self.aeq, &self.beq, &self.lb, &self.ub, self.nv,
        )
        .expect("reference QP has the structured form")
    }

    /// ½xᵀHx + gᵀx with the dense reference matrices (independent of our structure).
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.h * x)) + self.g.dot(x)
    }
}

/// One Pinocchio sample of the Atlas model (pinocchio_atlas_vectors.json).
pub struct AtlasSample {
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub mass_matrix: DMatrix<f64>,
    pub nonlinear_effects: DVector<f64>,
    pub centroidal_map: DMatrix<f64>,
    pub centroidal_bias: DVector<f64>,
    pub com: Vector3<f64>,
    pub total_mass: f64,
    /// (position, rotation, 6×nv LOCAL_WORLD_ALIGNED Jacobian) of l_foot, r_foot.
    pub feet: [(Vector3<f64>, nalgebra::Matrix3<f64>, DMatrix<f64>); 2],
}

/// The samples that carry the full mass matrix and centroidal map (the first two).
pub fn atlas_samples() -> Vec<AtlasSample> {
    let d = load_json("pinocchio_atlas_vectors.json");
    let total_mass = d["total_mass"].as_f64().expect("total_mass");
    let nv = d["conventions"]["nv"].as_u64().expect("nv") as usize;
    d["vectors"]
        .as_array()
        .expect("vectors")
        .iter()
        .filter(|s| s.get("mass_matrix_rowmajor_nvxnv").is_some())
        .map(|s| {
            let foot = |name: &str| {
                let f = &s["feet"][name];
                let t = vec_of(f, "translation");
                (
                    nalgebra::Vector3::new(t[0], t[1], t[2]),
                    nalgebra::Matrix3::from_row_slice(&vec_of(f, "rotation_rowmajor")),
                    dmat_rowmajor(f, "jacobian_local_world_aligned_rowmajor_6xnv", 6, nv),
                )
            };
            let com = vec_of(s, "com");
            AtlasSample {
                q: dvec(s, "q"),
                v: dvec(s, "v"),
                mass_matrix: dmat_rowmajor(s, "mass_matrix_rowmajor_nvxnv", nv, nv),
                nonlinear_effects: dvec(s, "nonlinear_effects"),
                centroidal_map: dmat_rowmajor(s, "centroidal_map_Ag_rowmajor_6xnv", 6, nv),
                centroidal_bias: dvec(s, "dAg_times_v"),
                com: nalgebra::Vector3::new(com[0], com[1], com[2]),
                total_mass,
                feet: [foot("l_foot"), foot("r_foot")],
            }
        })
        .collect::<Vec<_>>()
}

pub const NV: usize = 36;
pub const G: f64 = 9.81;
/// Sole plane and outline in the ankle (foot) frame (DESIGN §3, atlas_model_summary.md).
pub const SOLE_Z: f64 = -0.074119;
pub const SOLE_CORNERS: [[f64; 2]; 4] = [
    [-0.0905, 0.0669],
    [-0.0905, -0.0669],
    [0.1725, 0.04],
    [0.1725, -0.04],
];

pub fn wide_limits() -> JointLimits {
    JointLimits {
        q_min: DVector::from_element(NV - 6, -10.0),
        q_max: DVector::from_element(NV - 6, 10.0),
        qd_max: DVector::from_element(NV - 6, 100.0),
    }
}

/// The URDF limits in Pinocchio joint order (atlas_model_summary.md).
pub fn atlas_limits() -> JointLimits {
    #[rustfmt::skip]
    #[allow(clippy::approx_constant)] // the URDF's values, as written there
    let lim: [(f64, f64, f64); 30] = [
        (-0.663225, 0.663225, 12.0), (-0.219388, 0.538783, 9.0), (-0.523599, 0.523599, 12.0),
        (-1.5708, 0.785398, 12.0), (-1.5708, 1.5708, 12.0), (0.0, 3.14159, 12.0), (0.0, 2.35619, 12.0),
        (0.0, 3.14159, 12.0), (-1.1781, 1.1781, 12.0), (-0.001, 0.001, 1.0),
        (-0.602139, 1.14319, 6.28),
        (-0.785398, 1.5708, 12.0), (-1.5708, 1.5708, 12.0), (0.0, 3.14159, 12.0), (-2.35619, 0.0, 12.0),
        (0.0, 3.14159, 12.0), (-1.1781, 1.1781, 12.0), (-0.001, 0.001, 1.0),
        (-0.174358, 0.786794, 12.0), (-0.523599, 0.523599, 12.0), (-1.61234, 0.65764, 12.0),
        (0.0, 2.35637, 12.0), (-1.0, 0.7, 12.0), (-0.8, 0.8, 12.0),
        (-0.786794, 0.174358, 12.0), (-0.523599, 0.523599, 12.0), (-1.61234, 0.65764, 12.0),
        (0.0, 2.35637, 12.0), (-1.0, 0.7, 12.0), (-0.8, 0.8, 12.0),
    ];
    JointLimits {
        q_min: DVector::from_iterator(30, lim.iter().map(|l| l.0)),
        q_max: DVector::from_iterator(30, lim.iter().map(|l| l.1)),
        qd_max: DVector::from_iterator(30, lim.iter().map(|l| l.2)),
    }
}

/// A tick from a sample: both feet in full contact on their soles, momentum task only.
pub fn input_from(sample: &AtlasSample, hdot_desired: Vector3<f64>) -> WbcInput {
    let mut input = WbcInput::new(NV);
    input.centroidal_matrix.copy_from(&sample.centroidal_map);
    input.centroidal_bias = Vector6::from_column_slice(sample.centroidal_bias.as_slice());
    input.com_world = sample.com;
    input.momentum_rate_linear_desired = hdot_desired;
    input.gravity_wrench = Vector6::new(0.0, 0.0, -sample.total_mass * G, 0.0, 0.0, 0.0);
    for (f, (pos, rot, _)) in sample.feet.iter().enumerate() {
        let foot = &mut input.feet[f];
        foot.in_contact = true;
        foot.sole_rotation_world = *rot;
        foot.sole_position_world = pos + rot * Vector3::new(0.0, 0.0, SOLE_Z);
        foot.num_points = 4;
        for (p, c) in SOLE_CORNERS.iter().enumerate() {
            foot.points_world[p] = pos + rot * Vector3::new(c[0], c[1], SOLE_Z);
        }
    }
    input.q_joints.copy_from(&sample.q.rows(7, NV - 6));
    input.qd_joints.copy_from(&sample.v.rows(6, NV - 6));
    input
}
