//! Success rates on partial footholds (issue 7): whole sessions (`foothold run`, with
//! sim, estimator, controller and planner as processes, lockstep, default noise), judged
//! by the run summary from SIM_TRUTH. Each row's success rate comes with its Wilson 95 %
//! interval (`foothold_tests::success_rate`): 20 runs pin a rate down only to about
//! ±20 points. Too long for CI; run it by hand:
//!
//!     cargo bench -p foothold-tests --bench partial_footholds -- --runs 4
//!
//! Options: `--runs N` sessions per row (default 4; `random-lines` uses seeds 1..=N),
//! `--rows a,b` to run only some rows, `--parallel K` sessions at once (default 2),
//! `--keep-logs` to keep a failed session's LCM log (its summary and figures stay in
//! the temporary directory either way), `--first-seed K` for `random-lines` seeds
//! K..K+N−1, `--controller-config FILE` to add controller settings (TOML) to every row,
//! for experiments (a table a row sets too is refused by the controller),
//! `--poor-stance-swing-time T` to set that planner option for every row, and
//! `--short-line-cost C` the planner's cost of short lines.
//! Rows: the scenario families, and ablations on `lines`: `lines-no-lunging`,
//! `lines-no-exploration`, and `lines-swing-0.4` to `lines-swing-1.0`: the swing time off
//! a line stance (the planner's `--poor-stance-swing-time`; its default is 0.4 s, and
//! full stances swing 0.6 s), which measure the paper's claim that faster swings are more
//! robust on a line stance.
//!
//! Under each row the runs (for `random-lines`, the seeds) that walked end to end are
//! listed: some seeds are far harder than others, so two trials compare best seed by seed.

use anyhow::{bail, Context, Result};
use foothold_tests::success_rate::wilson_interval;
use foothold_tests::{bin_path, private_lcm_url};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

struct Row {
    name: &'static str,
    /// Embedded scenario, or `random-lines` with one seed per run.
    scenario: &'static str,
    /// Controller settings overrides (TOML), for the ablations.
    controller_config: Option<&'static str>,
    /// The swing time off a line stance [s], for the swing-time ablation (the planner's
    /// default when `None`).
    swing_time: Option<f64>,
}

const fn row(name: &'static str, scenario: &'static str) -> Row {
    Row {
        name,
        scenario,
        controller_config: None,
        swing_time: None,
    }
}

const fn swing_row(name: &'static str, swing_time: f64) -> Row {
    Row {
        swing_time: Some(swing_time),
        ..row(name, "lines")
    }
}

const ROWS: [Row; 11] = [
    row("lines", "lines"),
    row("lines-map-error", "lines-map-error"),
    row("lines-unknown", "lines-unknown"),
    row("random-lines", "random-lines"),
    row("point", "point"),
    Row {
        controller_config: Some("[lunging]\nenabled = false\n"),
        ..row("lines-no-lunging", "lines")
    },
    Row {
        controller_config: Some("[walking]\nexplore_footholds = false\n"),
        ..row("lines-no-exploration", "lines")
    },
    swing_row("lines-swing-0.4", 0.4),
    swing_row("lines-swing-0.6", 0.6),
    swing_row("lines-swing-0.8", 0.8),
    swing_row("lines-swing-1.0", 1.0),
];

/// One session's outcome, from its summary.json.
#[derive(Default, Clone)]
struct Outcome {
    success: bool,
    steps: String,
    exploration_s: Vec<f64>,
    /// Foot and step of each exploration, as "left 15".
    exploration_at: Vec<String>,
    line_offset_m: Vec<f64>,
    /// |detected − true| foothold area per finished exploration [cm²], with the kind of
    /// foothold detected.
    area_error_cm2: Vec<f64>,
    area_kind: Vec<String>,
}

/// The session `foothold run` would start, with this row's settings: the sim, estimator
/// and controller at its lockstep niceness (`LOCKSTEP_NICE`, 10), so the planner is not
/// starved by two lockstep sessions on two cores.
fn session_file(dir: &Path, scenario: &str, row: &Row, opts: &Options) -> Result<PathBuf> {
    let bin = |n: &str| -> Result<String> { Ok(bin_path(n)?.display().to_string()) };
    let mut controller_args = String::new();
    let config = format!(
        "{}\n{}",
        row.controller_config.unwrap_or(""),
        opts.extra_config
    );
    if !config.trim().is_empty() {
        let p = dir.join("controller.toml");
        std::fs::write(&p, config)?;
        controller_args = format!(r#"args = ["--config", "{}"]"#, p.display());
    }
    let mut planner_flags = Vec::new();
    if let Some(t) = row.swing_time.or(opts.swing_time) {
        planner_flags.push(format!(r#""--poor-stance-swing-time", "{t}""#));
    }
    if let Some(c) = opts.short_line_cost {
        planner_flags.push(format!(r#""--short-line-cost", "{c}""#));
    }
    let planner_args = if planner_flags.is_empty() {
        String::new()
    } else {
        format!("args = [{}]", planner_flags.join(", "))
    };
    let text = format!(
        r#"
[[process]]
name = "sim"
command = "{sim}"
args = ["--scenario", "{scenario}"]
nice = 10
[[process]]
name = "estimator"
command = "{estimator}"
nice = 10
[[process]]
name = "controller"
command = "{controller}"
nice = 10
{controller_args}
[[process]]
name = "planner"
command = "{planner}"
{planner_args}
"#,
        sim = bin("sim")?,
        estimator = bin("estimator")?,
        controller = bin("controller")?,
        planner = bin("planner")?,
    );
    let p = dir.join("session.toml");
    std::fs::write(&p, text)?;
    Ok(p)
}

/// What every run of this invocation shares.
struct Options {
    keep_logs: bool,
    first_seed: u64,
    extra_config: String,
    /// The planner's `--poor-stance-swing-time` for rows that do not set their own.
    swing_time: Option<f64>,
    /// The planner's `--short-line-cost`.
    short_line_cost: Option<f64>,
}

impl Options {
    /// The `random-lines` seed of run `run` (from 1).
    fn seed(&self, run: usize) -> u64 {
        self.first_seed + run as u64 - 1
    }
}

fn run_one(row: &Row, run: usize, opts: &Options) -> Result<Outcome> {
    let dir = std::env::temp_dir().join(format!(
        "foothold-bench-{}-{}-{run}",
        std::process::id(),
        row.name
    ));
    std::fs::create_dir_all(&dir)?;
    let scenario = if row.scenario == "random-lines" {
        let seed = opts.seed(run);
        let s = scenario::embedded::random_lines(seed)?.build()?;
        let p = dir.join("scenario.toml");
        std::fs::write(&p, scenario::to_toml_string(&s)?)?;
        p.display().to_string()
    } else {
        row.scenario.to_string()
    };
    let session = session_file(&dir, &scenario, row, opts)?;
    let run_dir = dir.join("run");
    let out = Command::new(bin_path("foothold")?)
        // A port the kernel gave no one else: two benches side by side once shared a
        // fixed one, and a `point` run walked on a `lines-unknown` session's traffic.
        .args(["--lcm-url", &private_lcm_url()?])
        .args([
            "run",
            "--no-tui",
            "--duration",
            "400",
            "--status-period",
            "100",
        ])
        .arg("--session")
        .arg(&session)
        .arg("--run-dir")
        .arg(&run_dir)
        .arg(&scenario)
        .output()
        .context("running foothold run")?;
    let summary = std::fs::read_to_string(run_dir.join("summary.json")).with_context(|| {
        format!(
            "no summary from run {run} of {}: {}",
            row.name,
            String::from_utf8_lossy(&out.stdout)
        )
    })?;
    let s: serde_json::Value = serde_json::from_str(&summary)?;
    let planned = s["steps_planned"].as_i64().unwrap_or(0);
    let taken = s["steps_taken"].as_i64().unwrap_or(0);
    let falls = s["falls"].as_i64().unwrap_or(1);
    let mut o = Outcome {
        success: planned > 0 && taken == planned && falls == 0,
        steps: format!("{taken}/{planned}"),
        ..Default::default()
    };
    for e in s["explorations"].as_array().into_iter().flatten() {
        if e["finished"].as_bool() == Some(true) {
            o.exploration_s
                .push(e["duration_s"].as_f64().unwrap_or(f64::NAN));
            o.exploration_at.push(format!(
                "{} {}",
                e["foot"].as_str().unwrap_or("?"),
                e["step_index"].as_i64().unwrap_or(-1)
            ));
            if let Some(off) = e["line_offset_m"].as_f64() {
                o.line_offset_m.push(off);
            }
            if let (Some(det), Some(truth)) =
                (e["detected_area_cm2"].as_f64(), e["true_area_cm2"].as_f64())
            {
                o.area_error_cm2.push((det - truth).abs());
                o.area_kind
                    .push(e["kind"].as_str().unwrap_or("unknown").to_string());
            }
        }
    }
    if o.success {
        let _ = std::fs::remove_dir_all(&dir);
    } else if !opts.keep_logs {
        // A failed session keeps its summary, plan and figures; its log (hundreds of MB
        // for a long walk) only with --keep-logs, or a big table fills the disk.
        let _ = std::fs::remove_file(run_dir.join("session.lcmlog"));
    }
    Ok(o)
}

/// A row's (run, outcome) pairs.
type RowResults = Vec<(usize, Result<Outcome>)>;

/// Issue 7's goals per foothold: exploration time, area error against the true contact
/// polygon, and a fitted line's offset.
const EXPLORE_GOAL_S: f64 = 1.5;
const AREA_GOAL_CM2: f64 = 2.0;
const OFFSET_GOAL_M: f64 = 0.01;

/// "line 790/790, partial 30/78": the area goal's share for each kind of foothold
/// detected, in the order first seen.
fn area_goal_by_kind(ok: &[Outcome]) -> String {
    let mut kinds: Vec<(&str, Vec<f64>)> = Vec::new();
    for o in ok {
        for (e, k) in o.area_error_cm2.iter().zip(&o.area_kind) {
            match kinds.iter_mut().find(|(name, _)| name == k) {
                Some((_, v)) => v.push(*e),
                None => kinds.push((k, vec![*e])),
            }
        }
    }
    if kinds.is_empty() {
        return "none".to_string();
    }
    kinds
        .iter()
        .map(|(k, v)| format!("{k} {}", share_within(v, AREA_GOAL_CM2)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// "k/n" of the values at or below `goal`.
fn share_within(v: &[f64], goal: f64) -> String {
    let k = v.iter().filter(|&&x| x <= goal).count();
    format!("{k}/{}", v.len())
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Options that take a value, and switches (`--bench` is cargo's).
const VALUE_OPTIONS: [&str; 7] = [
    "--runs",
    "--parallel",
    "--first-seed",
    "--controller-config",
    "--poor-stance-swing-time",
    "--short-line-cost",
    "--rows",
];
const SWITCHES: [&str; 2] = ["--keep-logs", "--bench"];

const USAGE: &str = "partial_footholds [--runs N] [--rows a,b] [--parallel K] [--keep-logs] \
[--first-seed K] [--controller-config FILE] [--poor-stance-swing-time T] [--short-line-cost C]
(see the top of tests/benches/partial_footholds.rs)";

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
        return Ok(());
    }
    // An unknown option is refused: ignored, `--help` once ran every row.
    let mut rest = args.iter();
    while let Some(a) = rest.next() {
        if VALUE_OPTIONS.contains(&a.as_str()) {
            rest.next()
                .with_context(|| format!("{a} needs a value\n{USAGE}"))?;
        } else if !SWITCHES.contains(&a.as_str()) {
            bail!("unknown option {a:?}\n{USAGE}");
        }
    }
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let runs: usize = value("--runs").map_or(Ok(4), |v| v.parse())?;
    let parallel: usize = value("--parallel").map_or(Ok(2), |v| v.parse())?;
    let opts = Options {
        keep_logs: args.iter().any(|a| a == "--keep-logs"),
        first_seed: value("--first-seed").map_or(Ok(1), |v| v.parse())?,
        extra_config: match value("--controller-config") {
            Some(f) => std::fs::read_to_string(&f).with_context(|| format!("reading {f}"))?,
            None => String::new(),
        },
        swing_time: value("--poor-stance-swing-time")
            .map(|v| v.parse())
            .transpose()?,
        short_line_cost: value("--short-line-cost").map(|v| v.parse()).transpose()?,
    };
    let only: Option<Vec<String>> =
        value("--rows").map(|v| v.split(',').map(str::to_string).collect());
    let rows: Vec<&Row> = ROWS
        .iter()
        .filter(|r| only.as_ref().is_none_or(|o| o.iter().any(|n| n == r.name)))
        .collect();
    if rows.is_empty() || runs == 0 || parallel == 0 {
        bail!("nothing to run: check --rows, --runs and --parallel");
    }
    let jobs: Vec<(usize, usize)> = (0..rows.len())
        .flat_map(|r| (1..=runs).map(move |k| (r, k)))
        .collect();
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} sessions, {elapsed} ({msg})",
    )?);
    // (run, outcome): runs finish out of order, the table lists them by run (seed).
    let results: Mutex<Vec<RowResults>> = Mutex::new(rows.iter().map(|_| Vec::new()).collect());
    let next = Mutex::new(0usize);
    std::thread::scope(|scope| {
        for _ in 0..parallel {
            let (rows, jobs, results, next, bar, opts) =
                (&rows, &jobs, &results, &next, &bar, &opts);
            scope.spawn(move || loop {
                let i = {
                    let mut n = next.lock().unwrap();
                    let i = *n;
                    *n += 1;
                    i
                };
                let Some(&(r, k)) = jobs.get(i) else { break };
                bar.set_message(format!("{} #{k}", rows[r].name));
                let o = run_one(rows[r], k, opts);
                results.lock().unwrap()[r].push((k, o));
                bar.inc(1);
            });
        }
    });
    bar.finish();
    println!(
        "\n{:<24} {:>8} {:>19}  {:>16} {:>15} {:>15}  steps per run",
        "row", "success", "rate (95 % CI)", "exploration s", "line offset mm", "area err cm2"
    );
    for (row, mut outcomes) in rows.iter().zip(results.into_inner().unwrap()) {
        outcomes.sort_by_key(|(k, _)| *k);
        // Seeds differ in how hard they are, so trials compare best run by run.
        let seeded = row.scenario == "random-lines";
        let walked: Vec<String> = outcomes
            .iter()
            .filter(|(_, o)| o.as_ref().is_ok_and(|o| o.success))
            .map(|(k, _)| if seeded { opts.seed(*k) } else { *k as u64 }.to_string())
            .collect();
        // where the worst line offset and area error were, so they can be run again
        let worst = |values: fn(&Outcome) -> &[f64], unit: &str, scale: f64| {
            let found = outcomes
                .iter()
                .filter_map(|(k, o)| {
                    let m = values(o.as_ref().ok()?)
                        .iter()
                        .cloned()
                        .fold(f64::NAN, f64::max);
                    m.is_finite().then_some((*k, m))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match found {
                Some((k, m)) if seeded => {
                    format!("{:.1} {unit} (seed {})", m * scale, opts.seed(k))
                }
                Some((k, m)) => format!("{:.1} {unit} (run {k})", m * scale),
                None => "none".to_string(),
            }
        };
        // and which explorations took longer than the goal
        let slow: Vec<String> = outcomes
            .iter()
            .filter_map(|(k, o)| Some((*k, o.as_ref().ok()?)))
            .flat_map(|(k, o)| {
                let run = if seeded {
                    format!("seed {}", opts.seed(k))
                } else {
                    format!("run {k}")
                };
                o.exploration_s
                    .iter()
                    .zip(&o.exploration_at)
                    .filter(|(t, _)| **t > EXPLORE_GOAL_S)
                    .map(move |(t, at)| format!("{run} {at} {t:.2} s"))
            })
            .collect();
        let worst_offset = worst(|o| &o.line_offset_m, "mm", 1e3);
        let worst_area = worst(|o| &o.area_error_cm2, "cm2", 1.0);
        let outcomes: Vec<Result<Outcome>> = outcomes.into_iter().map(|(_, o)| o).collect();
        let ok: Vec<Outcome> = outcomes
            .iter()
            .filter_map(|o| o.as_ref().ok().cloned())
            .collect();
        let errors = outcomes.len() - ok.len();
        let wins = ok.iter().filter(|o| o.success).count();
        let mut explore: Vec<f64> = ok.iter().flat_map(|o| o.exploration_s.clone()).collect();
        let mut offsets: Vec<f64> = ok.iter().flat_map(|o| o.line_offset_m.clone()).collect();
        let max_offset = offsets.iter().cloned().fold(f64::NAN, f64::max);
        let mut areas: Vec<f64> = ok.iter().flat_map(|o| o.area_error_cm2.clone()).collect();
        let max_area = areas.iter().cloned().fold(f64::NAN, f64::max);
        println!(
            "{:<24} {:>4}/{:<3} {:>19}  {:>7.2} median {:>6.1} max {:>5.1} {:>5.1} max {:>5.1}  {}{}",
            row.name,
            wins,
            outcomes.len(),
            rate_with_interval(wins, outcomes.len()),
            median(&mut explore),
            median(&mut offsets) * 1e3,
            max_offset * 1e3,
            median(&mut areas),
            max_area,
            ok.iter()
                .map(|o| o.steps.as_str())
                .collect::<Vec<_>>()
                .join(" "),
            if errors > 0 {
                format!(" ({errors} sessions failed to run)")
            } else {
                String::new()
            }
        );
        let walked = match (walked.is_empty(), seeded) {
            (true, _) => "none".to_string(),
            (false, true) => format!("seeds {}", walked.join(" ")),
            (false, false) => format!("runs {}", walked.join(" ")),
        };
        println!("{:<24} walked end to end: {walked}", "");
        println!(
            "{:<24} within issue 7's goals: exploration <= {EXPLORE_GOAL_S} s {}, area error \
             <= {AREA_GOAL_CM2} cm2 {}, line offset <= {} mm {}; exploration max {:.2} s",
            "",
            share_within(&explore, EXPLORE_GOAL_S),
            share_within(&areas, AREA_GOAL_CM2),
            OFFSET_GOAL_M * 1e3,
            share_within(&offsets, OFFSET_GOAL_M),
            explore.iter().cloned().fold(f64::NAN, f64::max),
        );
        println!(
            "{:<24} area error <= {AREA_GOAL_CM2} cm2 by the kind detected: {}",
            "",
            area_goal_by_kind(&ok)
        );
        println!(
            "{:<24} largest line offset {worst_offset}, largest area error {worst_area}",
            ""
        );
        if !slow.is_empty() {
            println!(
                "{:<24} explorations over {EXPLORE_GOAL_S} s: {}",
                "",
                slow.join(", ")
            );
        }
        for e in outcomes.iter().filter_map(|o| o.as_ref().err()) {
            eprintln!("  {}: {e:#}", row.name);
        }
    }
    Ok(())
}

/// "45% (26-66)": the success rate and its Wilson 95 % interval.
fn rate_with_interval(wins: usize, runs: usize) -> String {
    match wilson_interval(wins, runs) {
        Some((lo, hi)) => format!(
            "{:.0}% ({:.0}-{:.0})",
            100.0 * wins as f64 / runs as f64,
            100.0 * lo,
            100.0 * hi
        ),
        None => "-".to_string(),
    }
}
