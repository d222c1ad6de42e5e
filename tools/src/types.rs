//! The runtime type database the spy and the log tools decode with: the
//! project's `.lcm` files plus any directories or files the operator adds.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use lcmgen::{Schema, TypeDb};

/// The `.lcm` files: the project's (from the lcmtypes crate) then each of
/// `extra` (a directory contributes every `*.lcm` in it).
pub fn lcm_files(extra: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = lcmtypes::lcm_files().with_context(|| {
        format!(
            "reading the project's .lcm files in {} (the source tree this binary was built from)",
            lcmtypes::LCM_DIR
        )
    })?;
    for p in extra {
        if p.is_dir() {
            files.extend(
                Schema::lcm_files_in(p).with_context(|| format!("--lcm-path {}", p.display()))?,
            );
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            anyhow::bail!("--lcm-path {}: no such file or directory", p.display());
        }
    }
    Ok(files)
}

/// Parse the files into a type database.
pub fn typedb(extra: &[PathBuf]) -> Result<TypeDb> {
    let files = lcm_files(extra)?;
    TypeDb::from_files(&files).with_context(|| {
        format!(
            "parsing {} .lcm files ({})",
            files.len(),
            files
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

/// Where generated artefacts (the Java type jar) are cached.
pub fn cache_dir() -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("foothold")
}
