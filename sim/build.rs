//! Compiles the C++ shim against Debian's double-precision Bullet.
fn main() {
    let bullet = match pkg_config::Config::new()
        .cargo_metadata(false)
        .probe("bullet-float64")
    {
        Ok(lib) => lib,
        Err(e) => panic!(
            "sim needs Bullet built for double precision: apt-get install libbullet-dev ({e})"
        ),
    };
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .file("cpp/shim.cpp")
        .flag_if_supported("-std=c++17")
        .flag_if_supported("-Wno-unused-parameter")
        .flag_if_supported("-Wno-unused-variable")
        .opt_level(2);
    for path in &bullet.include_paths {
        build.include(path);
    }
    for (name, value) in &bullet.defines {
        build.define(name, value.as_deref());
    }
    build.compile("foothold_sim_shim");
    // Bullet after the shim, so the static shim's references resolve.
    for path in &bullet.link_paths {
        println!("cargo:rustc-link-search=native={}", path.display());
    }
    for lib in &bullet.libs {
        println!("cargo:rustc-link-lib={lib}");
    }
    println!("cargo:rerun-if-changed=cpp/shim.cpp");
    println!("cargo:rerun-if-changed=cpp/shim.h");
}
