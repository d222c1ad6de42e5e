//! `foothold spy`: watch LCM traffic like lcm-spy, decoding through the
//! runtime type database (no Java), or start the official lcm-spy.

pub mod state;
pub mod ui;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

pub use state::{ChannelSnapshot, ChannelStats, Snapshot, SpyState};

use crate::bus::{self, RawTap};
use crate::cli::SpyArgs;
use crate::util::wall_us;

pub fn run(lcm_url: &str, args: SpyArgs) -> Result<()> {
    if args.java {
        return run_java(lcm_url, &args.lcm_path, args.print_command);
    }
    let db = crate::types::typedb(&args.lcm_path)?;
    let mut state = SpyState::new(db);
    let mut tap = RawTap::new(bus::open(lcm_url)?, &args.channels)?;
    if args.once {
        let listen = Duration::try_from_secs_f64(args.duration)
            .context("--duration must be a non-negative number of seconds")?;
        let t0 = Instant::now();
        tap.pump(listen, |m| {
            state.on_message(&m.channel, m.recv_utime, &m.data)
        })?;
        let snap = state.snapshot(t0.elapsed().as_secs_f64());
        if args.json {
            println!("{}", serde_json::to_string_pretty(&snap)?);
        } else {
            print_table(&snap);
        }
        return Ok(());
    }
    if args.json {
        bail!("--json needs --once (the live view is a terminal UI)");
    }
    if !std::io::stdout().is_terminal() {
        bail!("the live spy needs a terminal; use `spy --once [--json]` in scripts");
    }
    let mut term = ratatui::try_init().context("starting the terminal UI")?;
    let result = (|| -> Result<()> {
        while !state.quit {
            tap.pump(Duration::from_millis(50), |m| {
                state.on_message(&m.channel, m.recv_utime, &m.data)
            })?;
            term.draw(|f| ui::draw(f, &state, wall_us(), lcm_url))?;
            handle_keys(&mut state)?;
        }
        Ok(())
    })();
    ratatui::restore();
    result
}

fn handle_keys(s: &mut SpyState) -> Result<()> {
    use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
    while event::poll(Duration::ZERO)? {
        if let Event::Key(k) = event::read()? {
            if k.kind != KeyEventKind::Press {
                continue;
            }
            match k.code {
                KeyCode::Char('q') => s.quit = true,
                KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => s.quit = true,
                KeyCode::Esc if s.watching => s.watching = false,
                KeyCode::Esc => s.quit = true,
                KeyCode::Down | KeyCode::Char('j') => s.select_next(),
                KeyCode::Up | KeyCode::Char('k') => s.select_prev(),
                KeyCode::Enter | KeyCode::Char(' ') => s.toggle_watch(),
                _ => {}
            }
        }
    }
    Ok(())
}

fn print_table(snap: &Snapshot) {
    println!(
        "{:<28} {:<36} {:>8} {:>9} {:>12} {:>9} {:>6} {:>6}",
        "channel", "type", "count", "rate Hz", "bytes/s", "jitter ms", "undec", "unkn"
    );
    let opt = |v: Option<f64>, p: usize| v.map(|x| format!("{x:.p$}")).unwrap_or("-".into());
    for c in &snap.channels {
        println!(
            "{:<28} {:<36} {:>8} {:>9} {:>12} {:>9} {:>6} {:>6}",
            c.channel,
            c.type_name.as_deref().unwrap_or("?"),
            c.count,
            opt(c.rate_hz, 1),
            opt(c.bandwidth_bps, 0),
            opt(c.jitter_ms, 3),
            c.undecodable,
            c.unknown_type
        );
    }
}

/// The Java command that starts lcm-spy with the type jar. Not Debian's
/// `lcm-spy` script: it passes `-Xincgc`, which current JVMs refuse.
pub fn java_command(jar: &std::path::Path, lcm_url: &str) -> Command {
    let lcm_jar = lcmgen::java::lcm_jar_path();
    let jchart = std::env::var_os("JCHART2D_JAR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/java/jchart2d.jar"));
    let mut cmd = Command::new("java");
    cmd.arg("-Djava.net.preferIPv4Stack=true")
        .arg("-cp")
        .arg(format!(
            "{}:{}:{}",
            jar.display(),
            lcm_jar.display(),
            jchart.display()
        ))
        .arg("lcm.spy.Spy")
        .arg(format!("--lcm-url={lcm_url}"))
        .env("LCM_DEFAULT_URL", lcm_url);
    cmd
}

/// Build the type jar into the cache and start lcm-spy (or, with
/// `dry_run`, print the command instead).
pub fn run_java(lcm_url: &str, extra: &[PathBuf], dry_run: bool) -> Result<()> {
    let files = crate::types::lcm_files(extra)?;
    let jar = crate::types::cache_dir().join("lcmtypes-spy.jar");
    if let Some(dir) = jar.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    lcmgen::build_spy_jar(&files, &jar).context("building the Java type jar for lcm-spy")?;
    let jchart = PathBuf::from("/usr/share/java/jchart2d.jar");
    if std::env::var_os("JCHART2D_JAR").is_none() && !jchart.exists() {
        bail!(
            "{} is missing; install it with: apt-get install libjchart2d-java",
            jchart.display()
        );
    }
    let mut cmd = java_command(&jar, lcm_url);
    if dry_run {
        println!("{cmd:?}");
        return Ok(());
    }
    eprintln!("type jar: {}", jar.display());
    let status = cmd
        .status()
        .context("starting java (install it with: apt-get install default-jre)")?;
    if !status.success() {
        bail!("lcm-spy ended with {status}");
    }
    Ok(())
}
