//! Generates the Rust message types from `lcm/*.lcm` with our own lcmgen.
//! Also generates the reference probe types (`<reference>/lcm/*.lcm`) into
//! `probe.rs` for this crate's tests; when the reference data is absent that
//! file is a `compile_error!`, so only the tests that need it fail.

use std::path::{Path, PathBuf};

fn main() {
    let manifest =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let lcm_dir = manifest.join("lcm");
    println!("cargo:rerun-if-changed={}", lcm_dir.display());

    let schema = match lcmgen::Schema::from_dir(&lcm_dir) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("lcmtypes: {e}");
            std::process::exit(1);
        }
    };
    for f in lcmgen::Schema::lcm_files_in(&lcm_dir).unwrap_or_default() {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    let code = lcmgen::generate_rust(&schema, &lcmgen::GenOptions::default()).single_file();
    write(&out.join("lcmtypes.rs"), &code);

    // Probe types for the reference vectors (tests only).
    println!("cargo:rerun-if-env-changed=FOOTHOLD_REFERENCE");
    let reference = std::env::var_os("FOOTHOLD_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest.join("../../shared/reference"));
    let probe_dir = reference.join("lcm");
    println!("cargo:rerun-if-changed={}", probe_dir.display());
    let probe = match lcmgen::Schema::from_dir(&probe_dir) {
        Ok(s) => lcmgen::generate_rust(&s, &lcmgen::GenOptions::default()).single_file(),
        Err(e) => format!(
            "compile_error!({:?});\n",
            format!(
                "reference LCM types not usable ({e}); set FOOTHOLD_REFERENCE to the reference directory (it holds lcm/*.lcm)"
            )
        ),
    };
    write(&out.join("probe.rs"), &probe);

    // lcmgen's edge-case types (the whole type language), for tests only.
    let edge_dir = manifest.join("../lcmgen/tests/data");
    println!("cargo:rerun-if-changed={}", edge_dir.display());
    let edge = match lcmgen::Schema::from_dir(&edge_dir) {
        Ok(s) => lcmgen::generate_rust(&s, &lcmgen::GenOptions::default()).single_file(),
        Err(e) => format!("compile_error!({:?});\n", e.to_string()),
    };
    write(&out.join("edge.rs"), &edge);

    if std::env::var_os("CARGO_FEATURE_C_BENCH").is_some() {
        build_c_bench(&manifest, &out);
    }
}

/// `lcm-gen -c` on the bot_core files, compiled with a small shim, so the
/// codec benchmark can compare against the official C code in the same run.
#[cfg(feature = "c-bench")]
fn build_c_bench(manifest: &Path, out: &Path) {
    let cdir = out.join("lcmgen_c");
    let _ = std::fs::create_dir_all(&cdir);
    let files: Vec<PathBuf> = lcmgen::Schema::lcm_files_in(&manifest.join("lcm"))
        .unwrap_or_default()
        .into_iter()
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("bot_core_"))
        })
        .collect();
    let status = std::process::Command::new("lcm-gen")
        .args(["-c", "--c-no-pubsub", "--c-cpath"])
        .arg(&cdir)
        .arg("--c-hpath")
        .arg(&cdir)
        .args(&files)
        .status();
    match status {
        Ok(s) if s.success() => {}
        other => {
            eprintln!("lcmtypes c-bench: lcm-gen -c failed ({other:?}): apt-get install liblcm-bin liblcm-dev");
            std::process::exit(1);
        }
    }
    let mut build = cc::Build::new();
    build
        .include(&cdir)
        .include("/usr/include")
        .opt_level(3)
        .warnings(false);
    for e in std::fs::read_dir(&cdir).into_iter().flatten().flatten() {
        if e.path().extension().is_some_and(|x| x == "c") {
            build.file(e.path());
        }
    }
    build.file(manifest.join("c/bench_shim.c"));
    println!(
        "cargo:rerun-if-changed={}",
        manifest.join("c/bench_shim.c").display()
    );
    build.compile("lcmgen_c_bench");
}

#[cfg(not(feature = "c-bench"))]
fn build_c_bench(_: &Path, _: &Path) {}

fn write(path: &Path, text: &str) {
    // Only touch the file when it changes, to keep dependants from rebuilding.
    if std::fs::read_to_string(path).ok().as_deref() == Some(text) {
        return;
    }
    if let Err(e) = std::fs::write(path, text) {
        eprintln!("lcmtypes: writing {}: {e}", path.display());
        std::process::exit(1);
    }
}
