//! Oracle test: the project's Atlas model file through this crate reproduces
//! Pinocchio 4.1's outputs (shared/reference/pinocchio_atlas_vectors.json, or the file
//! named by $PINOCCHIO_VECTORS) to 1e-8 relative, quantity by quantity.
//!
//! Conventions (from the file): q = [x, y, z, qx, qy, qz, qw, 30 joints]; v with the
//! base twist in the local pelvis frame; Jacobians LOCAL_WORLD_ALIGNED with rows
//! [linear; angular]; h about the CoM in world axes; matrices row-major.
//! "Relative" is per quantity: max |ours − pin| ≤ 1e-8 · max |pin|.

mod common;

use common::{vec_of, Checker};
use model::nalgebra::{DMatrix, DVector, Matrix6xX};
use model::{BaseKind, Data, Model, ReferenceFrame};
use serde_json::Value;

fn load_vectors() -> Value {
    let path = common::vectors_path();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "cannot read the Pinocchio reference vectors {} ({e}); set PINOCCHIO_VECTORS",
            path.display()
        )
    });
    serde_json::from_str(&text).expect("reference vectors are JSON")
}

fn run_oracle(model: &Model, label: &str) {
    let refs = load_vectors();
    let order: Vec<String> = refs["conventions"]["joint_order"]
        .as_array()
        .expect("joint_order")
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect();
    let ours: Vec<&str> = model.joint_names().collect();
    assert_eq!(ours, order, "{label}: joint order differs from Pinocchio's");
    let g = vec_of(&refs["conventions"], "gravity");
    let mut model = model.clone();
    model.gravity = model::nalgebra::Vector3::new(g[0], g[1], g[2]);
    let model = &model;
    assert_eq!(
        model.nq,
        refs["conventions"]["nq"].as_u64().unwrap() as usize
    );
    assert_eq!(
        model.nv,
        refs["conventions"]["nv"].as_u64().unwrap() as usize
    );
    let total = refs["total_mass"].as_f64().unwrap();
    let mut ck = Checker::default();
    ck.check(
        format!("{label} total mass"),
        &[model.total_mass()],
        &[total],
    );

    let nv = model.nv;
    let mut data = Data::new(model);
    let mut data2 = Data::new(model);
    let vectors = refs["vectors"].as_array().expect("vectors");
    assert!(!vectors.is_empty());
    for (n, vset) in vectors.iter().enumerate() {
        let q = DVector::from_vec(vec_of(vset, "q"));
        let v = DVector::from_vec(vec_of(vset, "v"));
        let a = DVector::from_vec(vec_of(vset, "a"));
        let tag = |s: &str| format!("{label} set {n} {s}");

        let tau = model::rnea(model, &mut data, &q, &v, &a, None).unwrap();
        ck.check(tag("rnea_tau"), tau.as_slice(), &vec_of(vset, "rnea_tau"));
        let nle = model::nonlinear_effects(model, &mut data, &q, &v).unwrap();
        ck.check(
            tag("nonlinear_effects"),
            nle.as_slice(),
            &vec_of(vset, "nonlinear_effects"),
        );
        let gt = model::gravity_torque(model, &mut data, &q).unwrap();
        ck.check(
            tag("gravity_torque"),
            gt.as_slice(),
            &vec_of(vset, "gravity_torque"),
        );

        let m = model::crba(model, &mut data, &q).unwrap().clone();
        ck.check(
            tag("mass_matrix_diag"),
            m.diagonal().as_slice(),
            &vec_of(vset, "mass_matrix_diag"),
        );
        if vset.get("mass_matrix_rowmajor_nvxnv").is_some() {
            let pin = DMatrix::from_row_slice(nv, nv, &vec_of(vset, "mass_matrix_rowmajor_nvxnv"));
            ck.check(tag("mass_matrix"), m.as_slice(), pin.as_slice());
        }

        model::centroidal_map_and_bias(model, &mut data, &q, &v).unwrap();
        if vset.get("centroidal_map_Ag_rowmajor_6xnv").is_some() {
            let pin =
                DMatrix::from_row_slice(6, nv, &vec_of(vset, "centroidal_map_Ag_rowmajor_6xnv"));
            ck.check(tag("centroidal_map_Ag"), data.ag.as_slice(), pin.as_slice());
        }
        ck.check(
            tag("centroidal_momentum_h"),
            data.hg.as_slice(),
            &vec_of(vset, "centroidal_momentum_h"),
        );
        ck.check(
            tag("dAg_times_v"),
            data.dag_v.as_slice(),
            &vec_of(vset, "dAg_times_v"),
        );
        ck.check(tag("com"), data.com.as_slice(), &vec_of(vset, "com"));
        ck.check(tag("vcom"), data.vcom.as_slice(), &vec_of(vset, "vcom"));

        // compute_all_terms must agree with the single-purpose functions.
        model::compute_all_terms(model, &mut data2, &q, &v).unwrap();
        ck.check(
            tag("all_terms nle"),
            data2.nle.as_slice(),
            &vec_of(vset, "nonlinear_effects"),
        );
        ck.check(
            tag("all_terms g"),
            data2.g.as_slice(),
            &vec_of(vset, "gravity_torque"),
        );
        ck.check(
            tag("all_terms M"),
            data2.mass_matrix.diagonal().as_slice(),
            &vec_of(vset, "mass_matrix_diag"),
        );
        ck.check(
            tag("all_terms dAg_v"),
            data2.dag_v.as_slice(),
            &vec_of(vset, "dAg_times_v"),
        );

        model::forward_kinematics(model, &mut data, &q).unwrap();
        for (foot, fref) in vset["feet"].as_object().expect("feet") {
            let fid = model
                .frame_id(foot)
                .unwrap_or_else(|| panic!("no frame {foot}"));
            let m = model::frame_placement(model, &mut data, fid).unwrap();
            ck.check(
                tag(&format!("{foot} translation")),
                m.trans.as_slice(),
                &vec_of(fref, "translation"),
            );
            let rot_rm: Vec<f64> = (0..3)
                .flat_map(|r| (0..3).map(move |c| (r, c)))
                .map(|(r, c)| m.rot[(r, c)])
                .collect();
            ck.check(
                tag(&format!("{foot} rotation")),
                &rot_rm,
                &vec_of(fref, "rotation_rowmajor"),
            );
            let pin = DMatrix::from_row_slice(
                6,
                nv,
                &vec_of(fref, "jacobian_local_world_aligned_rowmajor_6xnv"),
            );
            let mut j = Matrix6xX::zeros(nv);
            model::compute_frame_jacobian(
                model,
                &mut data,
                &q,
                fid,
                ReferenceFrame::LocalWorldAligned,
                &mut j,
            )
            .unwrap();
            ck.check(
                tag(&format!("{foot} jacobian")),
                j.as_slice(),
                pin.as_slice(),
            );
            let mut j2 = Matrix6xX::zeros(nv);
            model::frame_jacobian(
                model,
                &data2,
                fid,
                ReferenceFrame::LocalWorldAligned,
                &mut j2,
            )
            .unwrap();
            ck.check(
                tag(&format!("{foot} jacobian (all terms)")),
                j2.as_slice(),
                pin.as_slice(),
            );
        }
    }
    let worst = ck.worst.iter().fold(0.0f64, |m, (_, e)| m.max(*e));
    eprintln!(
        "{label}: {} quantities checked, worst relative error {worst:.2e}",
        ck.worst.len()
    );
    assert!(
        ck.failures.is_empty(),
        "{label}: mismatches:\n{}",
        ck.failures.join("\n")
    );
}

#[test]
fn project_atlas_model_matches_pinocchio() {
    let path = common::workspace().join("models/atlas/atlas.urdf");
    let model = model::load_urdf_file(&path, BaseKind::Floating).expect("project URDF loads");
    run_oracle(&model, "models/atlas/atlas.urdf");
}

#[test]
fn embedded_atlas_is_the_model_file() {
    let file =
        std::fs::read_to_string(common::workspace().join("models/atlas/atlas.urdf")).unwrap();
    assert_eq!(model::atlas::URDF, file);
}

/// The loader on the original reference URDF gives the same numbers: the project's
/// file is the same robot and the loader does not depend on how the file is written.
#[test]
fn reference_urdf_matches_pinocchio() {
    let path = common::reference_urdf_path();
    let model = model::load_urdf_file(&path, BaseKind::Floating)
        .unwrap_or_else(|e| panic!("cannot load the reference URDF {}: {e}", path.display()));
    run_oracle(&model, "reference URDF");
}
