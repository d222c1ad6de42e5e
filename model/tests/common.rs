//! Shared helpers of the model tests.
#![allow(dead_code)]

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
