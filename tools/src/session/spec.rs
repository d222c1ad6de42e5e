//! What a session runs: process specs, restart policies, and the session file
//! that lets tests and operators replace the default process list.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

use super::SessionError;

/// What to do when a process ends by itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RestartPolicy {
    /// Leave it ended; the session goes on without it.
    Never,
    /// Restart after a non-zero exit or a signal, at most `max_restarts` times,
    /// waiting `backoff`, doubled after each restart up to `max_backoff`.
    /// A clean exit (status 0) is not a failure and is not restarted.
    OnFailure {
        max_restarts: u32,
        backoff: Duration,
        max_backoff: Duration,
    },
}

/// The policy's answer to one exit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RestartDecision {
    /// Start it again once `after` has passed.
    Restart { after: Duration, attempt: u32 },
    /// It failed and the policy has no restarts left (or allows none).
    GiveUp,
    /// It exited cleanly; nothing to do.
    Done,
}

impl RestartPolicy {
    /// The default for the robot processes: a crashed estimator or planner
    /// should come back quickly, but a crash loop must not spin forever.
    pub fn on_failure_default() -> Self {
        RestartPolicy::OnFailure {
            max_restarts: 5,
            backoff: Duration::from_millis(500),
            max_backoff: Duration::from_secs(8),
        }
    }

    /// Decide after an exit, given how many restarts already happened.
    pub fn decide(&self, failed: bool, restarts_so_far: u32) -> RestartDecision {
        if !failed {
            return RestartDecision::Done;
        }
        match *self {
            RestartPolicy::Never => RestartDecision::GiveUp,
            RestartPolicy::OnFailure {
                max_restarts,
                backoff,
                max_backoff,
            } => {
                if restarts_so_far >= max_restarts {
                    RestartDecision::GiveUp
                } else {
                    let factor = 1u32 << restarts_so_far.min(16);
                    let after = backoff.saturating_mul(factor).min(max_backoff);
                    RestartDecision::Restart {
                        after,
                        attempt: restarts_so_far + 1,
                    }
                }
            }
        }
    }

    /// Short text for tables: `never` or `on-failure(5)`.
    pub fn label(&self) -> String {
        match self {
            RestartPolicy::Never => "never".into(),
            RestartPolicy::OnFailure { max_restarts, .. } => format!("on-failure({max_restarts})"),
        }
    }
}

/// One process of a session.
#[derive(Clone, Debug)]
pub struct ProcessSpec {
    /// Unique within the session; also the name it reports in PROCESS_STATUS
    /// and the stem of its log file.
    pub name: String,
    pub program: PathBuf,
    pub args: Vec<String>,
    /// Extra environment on top of the launcher's (LCM_DEFAULT_URL is always set).
    pub env: Vec<(String, String)>,
    pub restart: RestartPolicy,
    /// How much lower the process's scheduling priority is than the launcher's (a nice
    /// increment, 0 to 19).
    pub nice: i32,
}

impl ProcessSpec {
    pub fn new(name: impl Into<String>, program: impl Into<PathBuf>) -> Self {
        ProcessSpec {
            name: name.into(),
            program: program.into(),
            args: Vec::new(),
            env: Vec::new(),
            restart: RestartPolicy::Never,
            nice: 0,
        }
    }

    pub fn args<I, S>(mut self, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.args.extend(args.into_iter().map(Into::into));
        self
    }

    pub fn restart(mut self, policy: RestartPolicy) -> Self {
        self.restart = policy;
        self
    }

    pub fn nice(mut self, nice: i32) -> Self {
        self.nice = nice;
        self
    }

    pub fn env(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.env.push((key.into(), value.into()));
        self
    }

    /// The command line as one string, for logs.
    pub fn command_line(&self) -> String {
        let mut s = self.program.display().to_string();
        for a in &self.args {
            s.push(' ');
            s.push_str(a);
        }
        s
    }
}

/// A session file (TOML): replaces the default process list.
///
/// ```toml
/// [[process]]
/// name = "sim"
/// command = "sim"            # a name next to this executable or on $PATH, or a path
/// args = ["--lockstep"]
/// restart = "on-failure"     # or "never"
/// nice = 10                  # a nice increment, 0 to 19 (default 0)
/// max_restarts = 3
/// backoff_s = 0.5
/// ```
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionFile {
    #[serde(default)]
    pub process: Vec<ProcessEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessEntry {
    pub name: String,
    pub command: String,
    #[serde(default)]
    pub args: Vec<String>,
    #[serde(default)]
    pub env: std::collections::BTreeMap<String, String>,
    #[serde(default = "default_restart")]
    pub restart: String,
    #[serde(default)]
    pub nice: i32,
    pub max_restarts: Option<u32>,
    pub backoff_s: Option<f64>,
    pub max_backoff_s: Option<f64>,
}

fn default_restart() -> String {
    "on-failure".into()
}

impl SessionFile {
    pub fn parse(text: &str) -> Result<Self, SessionError> {
        toml::from_str(text).map_err(|e| SessionError::SessionFile(e.to_string()))
    }

    pub fn load(path: &Path) -> Result<Self, SessionError> {
        let text = std::fs::read_to_string(path).map_err(|e| SessionError::Io {
            what: format!("reading session file {}", path.display()),
            source: e,
        })?;
        Self::parse(&text)
    }

    /// Turn the entries into specs, resolving each command like
    /// [`find_program`].
    pub fn into_specs(self, search: &ProgramSearch) -> Result<Vec<ProcessSpec>, SessionError> {
        let mut specs = Vec::with_capacity(self.process.len());
        for e in self.process {
            let restart = match e.restart.as_str() {
                "never" => RestartPolicy::Never,
                "on-failure" => {
                    let d = RestartPolicy::on_failure_default();
                    let RestartPolicy::OnFailure {
                        max_restarts,
                        backoff,
                        max_backoff,
                    } = d
                    else {
                        unreachable!("on_failure_default is OnFailure")
                    };
                    RestartPolicy::OnFailure {
                        max_restarts: e.max_restarts.unwrap_or(max_restarts),
                        backoff: seconds(e.backoff_s, backoff, &e.name)?,
                        max_backoff: seconds(e.max_backoff_s, max_backoff, &e.name)?,
                    }
                }
                other => {
                    return Err(SessionError::SessionFile(format!(
                        "process {:?}: restart must be \"never\" or \"on-failure\", not {other:?}",
                        e.name
                    )))
                }
            };
            if !(0..=19).contains(&e.nice) {
                return Err(SessionError::SessionFile(format!(
                    "process {:?}: nice must be 0 to 19 (raising priority needs privileges), got {}",
                    e.name, e.nice
                )));
            }
            let program = search.find(&e.command)?;
            specs.push(ProcessSpec {
                name: e.name,
                program,
                args: e.args,
                env: e.env.into_iter().collect(),
                restart,
                nice: e.nice,
            });
        }
        check_names(&specs)?;
        Ok(specs)
    }
}

fn seconds(v: Option<f64>, default: Duration, name: &str) -> Result<Duration, SessionError> {
    match v {
        None => Ok(default),
        Some(s) => Duration::try_from_secs_f64(s).map_err(|_| {
            SessionError::SessionFile(format!(
                "process {name:?}: backoff must be a non-negative number of seconds, got {s}"
            ))
        }),
    }
}

/// Names must be unique and usable as file names.
pub fn check_names(specs: &[ProcessSpec]) -> Result<(), SessionError> {
    let mut seen = std::collections::HashSet::new();
    for s in specs {
        if s.name.is_empty()
            || !s
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.')
        {
            return Err(SessionError::SessionFile(format!(
                "process name {:?} must be non-empty ASCII letters, digits, '-', '_' or '.'",
                s.name
            )));
        }
        if !seen.insert(s.name.as_str()) {
            return Err(SessionError::SessionFile(format!(
                "process name {:?} appears twice",
                s.name
            )));
        }
    }
    Ok(())
}

/// Where process binaries are looked for: first the directory of the running
/// executable (so `target/release/foothold run` finds `target/release/sim`),
/// then `$PATH`.
#[derive(Clone, Debug)]
pub struct ProgramSearch {
    pub dirs: Vec<PathBuf>,
}

impl ProgramSearch {
    /// Next to the current executable, then `$PATH`. If the current
    /// executable is a test harness in `target/*/deps`, its parent is tried too.
    pub fn from_env(extra_first: Option<&Path>) -> Self {
        let mut dirs = Vec::new();
        if let Some(d) = extra_first {
            dirs.push(d.to_path_buf());
        }
        if let Ok(exe) = std::env::current_exe() {
            if let Some(dir) = exe.parent() {
                dirs.push(dir.to_path_buf());
                if dir.file_name().is_some_and(|n| n == "deps") {
                    if let Some(up) = dir.parent() {
                        dirs.push(up.to_path_buf());
                    }
                }
            }
        }
        if let Some(path) = std::env::var_os("PATH") {
            dirs.extend(std::env::split_paths(&path));
        }
        ProgramSearch { dirs }
    }

    /// A command with a `/` is taken as a path; a bare name is searched for.
    pub fn find(&self, command: &str) -> Result<PathBuf, SessionError> {
        if command.contains('/') {
            let p = PathBuf::from(command);
            return if is_executable(&p) {
                Ok(p)
            } else {
                Err(SessionError::ProgramNotFound {
                    name: command.into(),
                    searched: vec![],
                })
            };
        }
        for d in &self.dirs {
            let p = d.join(command);
            if is_executable(&p) {
                return Ok(p);
            }
        }
        Err(SessionError::ProgramNotFound {
            name: command.into(),
            searched: self.dirs.clone(),
        })
    }
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p)
        .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        .unwrap_or(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_up_to_cap_then_gives_up() {
        let p = RestartPolicy::OnFailure {
            max_restarts: 4,
            backoff: Duration::from_millis(300),
            max_backoff: Duration::from_millis(1000),
        };
        let afters: Vec<_> = (0..4)
            .map(|n| match p.decide(true, n) {
                RestartDecision::Restart { after, attempt } => {
                    assert_eq!(attempt, n + 1);
                    after.as_millis()
                }
                d => panic!("expected restart, got {d:?}"),
            })
            .collect();
        assert_eq!(afters, vec![300, 600, 1000, 1000]);
        assert_eq!(p.decide(true, 4), RestartDecision::GiveUp);
        assert_eq!(p.decide(false, 0), RestartDecision::Done);
        assert_eq!(
            RestartPolicy::Never.decide(true, 0),
            RestartDecision::GiveUp
        );
    }

    #[test]
    fn session_file_parses_and_rejects_bad_entries() {
        let search = ProgramSearch::from_env(None);
        let f = SessionFile::parse(
            r#"
            [[process]]
            name = "a"
            command = "sleep"
            args = ["10"]
            restart = "on-failure"
            max_restarts = 2
            backoff_s = 0.1
            [[process]]
            name = "b"
            command = "sleep"
            restart = "never"
            nice = 10
            "#,
        )
        .unwrap();
        let specs = f.into_specs(&search).unwrap();
        assert_eq!(specs.len(), 2);
        assert_eq!(specs[0].args, vec!["10"]);
        assert!(matches!(
            specs[0].restart,
            RestartPolicy::OnFailure {
                max_restarts: 2,
                ..
            }
        ));
        assert_eq!(specs[1].restart, RestartPolicy::Never);
        assert_eq!((specs[0].nice, specs[1].nice), (0, 10));
        for nice in [-1, 20] {
            let e = SessionFile::parse(&format!(
                "[[process]]\nname='a'\ncommand='sleep'\nnice={nice}"
            ))
            .unwrap()
            .into_specs(&search)
            .unwrap_err()
            .to_string();
            assert!(e.contains("nice must be 0 to 19"), "{e}");
        }

        let bad = SessionFile::parse("[[process]]\nname='a'\ncommand='sleep'\nrestart='always'")
            .unwrap()
            .into_specs(&search);
        assert!(bad.unwrap_err().to_string().contains("on-failure"));
        let dup = SessionFile::parse(
            "[[process]]\nname='a'\ncommand='sleep'\n[[process]]\nname='a'\ncommand='sleep'",
        )
        .unwrap()
        .into_specs(&search);
        assert!(dup.unwrap_err().to_string().contains("twice"));
        let missing = SessionFile::parse("[[process]]\nname='a'\ncommand='no-such-binary-xyz'")
            .unwrap()
            .into_specs(&search);
        assert!(missing
            .unwrap_err()
            .to_string()
            .contains("no-such-binary-xyz"));
        assert!(SessionFile::parse("[[process]]\nname='a'\ncomand='x'").is_err());
    }
}
