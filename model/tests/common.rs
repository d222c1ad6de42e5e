//! Shared helpers of the model tests.
#![allow(dead_code)]

use serde_json::Value;
use std::path::PathBuf;

/// The workspace root (/work/main), from this crate's manifest directory.
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The Pinocchio reference vectors: `$PINOCCHIO_VECTORS`, or the shared reference file.
pub fn vectors_path() -> PathBuf {
    match std::env::var_os("PINOCCHIO_VECTORS") {
        Some(p) => PathBuf::from(p),
        None => workspace().join("../shared/reference/pinocchio_atlas_vectors.json"),
    }
}

pub fn reference_urdf_path() -> PathBuf {
    workspace().join("../shared/reference/atlas_pybullet_data/atlas_v4_with_multisense.urdf")
}

pub const TOL: f64 = 1e-8;

pub fn vec_of(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("reference vectors: missing array '{key}'"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

#[derive(Default)]
pub struct Checker {
    pub worst: Vec<(String, f64)>,
    pub failures: Vec<String>,
}

impl Checker {
    pub fn check(&mut self, what: String, ours: &[f64], pin: &[f64]) {
        assert_eq!(ours.len(), pin.len(), "{what}: length");
        let scale = pin.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        let (mut err, mut at) = (0.0f64, 0);
        for (i, (a, b)) in ours.iter().zip(pin).enumerate() {
            let e = (a - b).abs();
            if e > err || e.is_nan() {
                err = e;
                at = i;
            }
        }
        let rel = err / scale;
        if rel.is_nan() || rel > TOL {
            self.failures.push(format!(
                "{what}: relative error {rel:.3e} at [{at}] (ours {}, pinocchio {})",
                ours[at], pin[at]
            ));
        }
        self.worst.push((what, rel));
    }
}

/// The project's Python (`$FOOTHOLD_PYTHON`, else `<workspace>/.venv/bin/python`).
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("FOOTHOLD_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = workspace().join(".venv/bin");
    match std::fs::canonicalize(&venv) {
        Ok(dir) if dir.join("python").exists() => dir.join("python"),
        _ => panic!(
            "no Python at {} (nor $FOOTHOLD_PYTHON): run scripts/python-env.sh (needs pin==4.1.0)",
            venv.display()
        ),
    }
}
