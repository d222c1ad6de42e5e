//! Binds Debian's liblcm (`lcm.h`) with bindgen; link flags come from
//! `pkg-config lcm` (which needs glib's `.pc` file, i.e. libglib2.0-dev).

use std::env;
use std::path::PathBuf;

const INSTALL_HINT: &str = "apt-get install -y liblcm-dev libglib2.0-dev pkg-config libclang-dev";

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    let lib = match pkg_config::Config::new()
        .atleast_version("1.3")
        .probe("lcm")
    {
        Ok(lib) => lib,
        Err(e) => panic!("`pkg-config lcm` failed ({e}); install the C library: {INSTALL_HINT}"),
    };

    let mut builder = bindgen::Builder::default()
        .header("wrapper.h")
        .allowlist_function("lcm_.*")
        .allowlist_type("lcm_.*")
        .allowlist_var("LCM_.*")
        .layout_tests(false)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
    for dir in &lib.include_paths {
        builder = builder.clang_arg(format!("-I{}", dir.display()));
    }
    let bindings = builder.generate().unwrap_or_else(|e| {
        panic!("bindgen could not parse <lcm/lcm.h> ({e}); install: {INSTALL_HINT}")
    });
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("lcm_bindings.rs"))
        .expect("write lcm_bindings.rs into OUT_DIR");
}
