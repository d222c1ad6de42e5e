//! Builds the Java type jar that lcm-spy needs to show our messages:
//! `lcm-gen --java`, then `javac` against liblcm-java's `lcm.jar`, then `jar`.

use std::path::{Path, PathBuf};
use std::process::Command;
use thiserror::Error;

/// Where Debian's liblcm-java installs the LCM Java runtime.
pub const DEFAULT_LCM_JAR: &str = "/usr/share/java/lcm.jar";

#[derive(Debug, Error)]
pub enum JavaJarError {
    #[error("cannot run '{tool}': {source}; install it with: {hint}")]
    ToolMissing {
        tool: String,
        hint: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("'{tool}' failed ({status}):\n{output}")]
    ToolFailed {
        tool: String,
        status: String,
        output: String,
    },
    #[error("LCM Java runtime not found at {0}; install it with: apt-get install liblcm-java (or set LCM_JAR)")]
    NoLcmJar(PathBuf),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("no .lcm files given")]
    NoFiles,
}

/// The lcm.jar to compile against: `$LCM_JAR`, else the Debian location.
pub fn lcm_jar_path() -> PathBuf {
    std::env::var_os("LCM_JAR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(DEFAULT_LCM_JAR))
}

fn run(cmd: &mut Command, tool: &str, hint: &'static str) -> Result<(), JavaJarError> {
    let out = cmd.output().map_err(|source| JavaJarError::ToolMissing {
        tool: tool.into(),
        hint,
        source,
    })?;
    if !out.status.success() {
        return Err(JavaJarError::ToolFailed {
            tool: tool.into(),
            status: out.status.to_string(),
            output: format!(
                "{}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            ),
        });
    }
    Ok(())
}

fn java_sources(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), JavaJarError> {
    let rd = std::fs::read_dir(dir).map_err(|source| JavaJarError::Io {
        path: dir.into(),
        source,
    })?;
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            java_sources(&p, out)?;
        } else if p.extension().is_some_and(|x| x == "java") {
            out.push(p);
        }
    }
    Ok(())
}

/// Generate, compile and package Java classes for `lcm_files` into `jar`.
/// Scratch files go to `<jar>.build/`, which is replaced on every call.
pub fn build_spy_jar<P: AsRef<Path>>(lcm_files: &[P], jar: &Path) -> Result<(), JavaJarError> {
    if lcm_files.is_empty() {
        return Err(JavaJarError::NoFiles);
    }
    let lcm_jar = lcm_jar_path();
    if !lcm_jar.is_file() {
        return Err(JavaJarError::NoLcmJar(lcm_jar));
    }
    let mut scratch = jar.as_os_str().to_owned();
    scratch.push(".build");
    let scratch = PathBuf::from(scratch);
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| JavaJarError::Io { path, source }
    };
    if scratch.exists() {
        std::fs::remove_dir_all(&scratch).map_err(io(&scratch))?;
    }
    let src = scratch.join("src");
    let classes = scratch.join("classes");
    std::fs::create_dir_all(&src).map_err(io(&src))?;
    std::fs::create_dir_all(&classes).map_err(io(&classes))?;

    let mut gen = Command::new("lcm-gen");
    gen.arg("--java").arg("--jpath").arg(&src);
    for f in lcm_files {
        gen.arg(f.as_ref());
    }
    run(&mut gen, "lcm-gen", "apt-get install liblcm-bin")?;

    let mut sources = Vec::new();
    java_sources(&src, &mut sources)?;
    sources.sort();
    let mut javac = Command::new("javac");
    javac
        .arg("-nowarn")
        .arg("-cp")
        .arg(&lcm_jar)
        .arg("-d")
        .arg(&classes)
        .args(&sources);
    run(&mut javac, "javac", "apt-get install default-jdk-headless")?;

    if let Some(parent) = jar.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    let mut jarcmd = Command::new("jar");
    jarcmd.arg("cf").arg(jar).arg("-C").arg(&classes).arg(".");
    run(&mut jarcmd, "jar", "apt-get install default-jdk-headless")?;
    Ok(())
}
