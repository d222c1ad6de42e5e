//! Regenerate models/atlas/atlas.urdf from models/atlas/atlas.toml.
//! Usage: cargo run -p model --bin gen-atlas-urdf [-- <table.toml> <out.urdf>]

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/atlas");
    let mut args = std::env::args().skip(1);
    let table = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("atlas.toml"));
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("atlas.urdf"));
    let text = std::fs::read_to_string(&table)
        .map_err(|e| format!("cannot read {}: {e}", table.display()))?;
    let urdf = model::urdf_gen::generate_urdf(&text)?;
    // Check the result loads as a model before writing it.
    model::urdf::load_urdf_str(&urdf, model::BaseKind::Floating)?;
    std::fs::write(&out, urdf).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    println!("wrote {}", out.display());
    Ok(())
}
