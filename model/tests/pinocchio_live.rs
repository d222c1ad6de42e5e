//! Live oracle: Pinocchio 4.1 (pin from PyPI, in the project venv) evaluates the
//! project's Atlas URDF at 20 fresh random states, including what the shared reference
//! file lacks (ABA, RNEA with external forces, LOCAL Jacobians, J̇v, sole frames);
//! this crate must agree to 1e-8 relative. Fails with the install hint without Python.

mod common;

use common::{vec_of, Checker};
use model::nalgebra::{DMatrix, DVector, Matrix6xX};
use model::{BaseKind, Data, Force, ReferenceFrame};

#[test]
fn agrees_with_live_pinocchio_at_random_states() {
    let urdf = common::workspace().join("models/atlas/atlas.urdf");
    let script = common::workspace().join("model/tests/pinocchio_live.py");
    let py = common::python();
    let out = std::process::Command::new(&py)
        .arg(&script)
        .arg(&urdf)
        .arg("7")
        .arg("20")
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {}: {e}; run scripts/python-env.sh",
                py.display()
            )
        });
    assert!(
        out.status.success(),
        "{} failed (is pin==4.1.0 installed? run scripts/python-env.sh):\n{}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let refs: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("JSON from pinocchio_live.py");
    let m = model::load_urdf_file(&urdf, BaseKind::Floating).unwrap();
    let nv = m.nv;
    let mut d = Data::new(&m);
    let mut ck = Checker::default();
    let sets = refs["vectors"].as_array().unwrap();
    assert_eq!(sets.len(), 20);
    for (n, s) in sets.iter().enumerate() {
        let tag = |x: &str| format!("live set {n} {x}");
        let q = DVector::from_vec(vec_of(s, "q"));
        let v = DVector::from_vec(vec_of(s, "v"));
        let a = DVector::from_vec(vec_of(s, "a"));
        let tau_in = DVector::from_vec(vec_of(s, "tau_in"));
        let fext: Vec<Force> = s["fext"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| {
                let f: Vec<f64> = f
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                Force::from_vector(&model::nalgebra::Vector6::from_column_slice(&f))
            })
            .collect();
        // Pinocchio's joint j+1 is our body j (its joint frame is the body frame).
        assert_eq!(fext.len(), m.bodies.len());
        let t = model::rnea(&m, &mut d, &q, &v, &a, None).unwrap();
        ck.check(tag("rnea"), t.as_slice(), &vec_of(s, "rnea_tau"));
        let t = model::rnea(&m, &mut d, &q, &v, &a, Some(&fext)).unwrap();
        ck.check(tag("rnea fext"), t.as_slice(), &vec_of(s, "rnea_fext_tau"));
        let t = model::nonlinear_effects(&m, &mut d, &q, &v).unwrap();
        ck.check(tag("nle"), t.as_slice(), &vec_of(s, "nonlinear_effects"));
        let t = model::gravity_torque(&m, &mut d, &q).unwrap();
        ck.check(tag("g"), t.as_slice(), &vec_of(s, "gravity_torque"));
        let mm = model::crba(&m, &mut d, &q).unwrap();
        let pin = DMatrix::from_row_slice(nv, nv, &vec_of(s, "mass_matrix_rowmajor_nvxnv"));
        ck.check(tag("M"), mm.as_slice(), pin.as_slice());
        let dd = model::aba(&m, &mut d, &q, &v, &tau_in, None).unwrap();
        ck.check(tag("aba"), dd.as_slice(), &vec_of(s, "aba_ddq"));
        model::compute_all_terms(&m, &mut d, &q, &v).unwrap();
        let pin = DMatrix::from_row_slice(6, nv, &vec_of(s, "centroidal_map_Ag_rowmajor_6xnv"));
        ck.check(tag("Ag"), d.ag.as_slice(), pin.as_slice());
        ck.check(
            tag("h"),
            d.hg.as_slice(),
            &vec_of(s, "centroidal_momentum_h"),
        );
        ck.check(tag("dAg v"), d.dag_v.as_slice(), &vec_of(s, "dAg_times_v"));
        ck.check(tag("com"), d.com.as_slice(), &vec_of(s, "com"));
        ck.check(tag("vcom"), d.vcom.as_slice(), &vec_of(s, "vcom"));
        for (name, f) in s["feet"].as_object().unwrap() {
            let fid = m.frame_id(name).unwrap();
            let mf = d.o_m_f[fid];
            ck.check(
                tag(&format!("{name} translation")),
                mf.trans.as_slice(),
                &vec_of(f, "translation"),
            );
            let rot: Vec<f64> = (0..9).map(|k| mf.rot[(k / 3, k % 3)]).collect();
            ck.check(
                tag(&format!("{name} rotation")),
                &rot,
                &vec_of(f, "rotation_rowmajor"),
            );
            for (rf, jkey, dkey) in [
                (
                    ReferenceFrame::LocalWorldAligned,
                    "jacobian_local_world_aligned_rowmajor_6xnv",
                    "jdot_v_local_world_aligned",
                ),
                (
                    ReferenceFrame::Local,
                    "jacobian_local_rowmajor_6xnv",
                    "jdot_v_local",
                ),
            ] {
                let mut j = Matrix6xX::zeros(nv);
                model::frame_jacobian(&m, &d, fid, rf, &mut j).unwrap();
                let pin = DMatrix::from_row_slice(6, nv, &vec_of(f, jkey));
                ck.check(
                    tag(&format!("{name} {rf:?} J")),
                    j.as_slice(),
                    pin.as_slice(),
                );
                let jd = model::frame_jdot_v(&m, &d, fid, rf).unwrap().to_vector();
                ck.check(
                    tag(&format!("{name} {rf:?} Jdot v")),
                    jd.as_slice(),
                    &vec_of(f, dkey),
                );
            }
        }
    }
    let worst = ck.worst.iter().fold(0.0f64, |w, (_, e)| w.max(*e));
    eprintln!(
        "live Pinocchio: {} quantities, worst relative error {worst:.2e}",
        ck.worst.len()
    );
    assert!(
        ck.failures.is_empty(),
        "mismatches:\n{}",
        ck.failures.join("\n")
    );
}
