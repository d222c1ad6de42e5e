//! The whole-body QP on the recorded Atlas tick (shared/reference/wbc_qp_atlas_tick.json):
//! our three clarabel paths against quadprog (cold) and proxsuite (warm, and cold) on the
//! same problem in the same run (benches/qp_baselines.py), checking that every solver
//! reaches the same optimum. Criterion gives the statistics of each path; a second pass
//! times single solves to report median and p99, as ratios to quadprog's median.
//!
//! `cargo bench -p controller --bench wbc_qp`. Python: $FOOTHOLD_PYTHON or
//! <workspace>/.venv/bin/python with numpy, quadprog and proxsuite.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Instant;

use common::{atlas_samples, input_from, wide_limits, ReferenceQp};
use controller::wbc::{
    DenseSolve, MotionTask, QpSolution, QpSolverSettings, ReducedSolve, ReusedSolve, TaskKind,
    WbcInput, WbcQp, WbcSettings, WholeBodyQp,
};
use criterion::Criterion;
use nalgebra::{DVector, Vector2, Vector3};
use serde_json::Value;

/// A realistic double-support tick: momentum, both support feet, pelvis orientation,
/// CoP objectives on both feet.
fn standing_tick() -> WbcInput {
    let sample = &atlas_samples()[0];
    let mut input = input_from(sample, Vector3::new(5.0, -3.0, 0.0));
    let settings = WbcSettings::default();
    for (_, _, jac) in &sample.feet {
        let mut task = MotionTask::new(TaskKind::SupportFoot, 6, common::NV, &settings);
        task.jacobian.copy_from(jac);
        input.tasks.push(task);
    }
    let mut pelvis = MotionTask::new(TaskKind::PelvisOrientation, 3, common::NV, &settings);
    for r in 0..3 {
        pelvis.jacobian[(r, 3 + r)] = 1.0;
    }
    input.tasks.push(pelvis);
    for (f, cop) in [Vector2::new(0.02, 0.0), Vector2::new(0.0, -0.01)]
        .iter()
        .enumerate()
    {
        input.feet[f].cop_desired_sole = Some(*cop);
        input.feet[f].fz_previous = Some(900.0);
    }
    input
}

/// The reference tick with the three most-accelerated joints' bounds cut to half their
/// reference value, so the reduced path holds them active.
fn tick_with_active_bounds(r: &ReferenceQp) -> WbcQp {
    let mut qp = r.structured();
    let mut order: Vec<usize> = (6..r.nv).collect();
    order.sort_by(|&a, &b| r.x_ref[b].abs().total_cmp(&r.x_ref[a].abs()));
    for &i in &order[..3] {
        qp.vdot_min[i] = -0.5 * r.x_ref[i].abs();
        qp.vdot_max[i] = 0.5 * r.x_ref[i].abs();
    }
    qp
}

fn criterion_benches(c: &mut Criterion, r: &ReferenceQp) {
    let qp = r.structured();
    let bounded = tick_with_active_bounds(r);
    let settings = QpSolverSettings::default();
    let mut g = c.benchmark_group("wbc_qp_reference_tick");
    let mut dense = DenseSolve::new(settings.clone());
    g.bench_function("a_dense_default_settings", |b| {
        b.iter(|| dense.solve(black_box(&qp)).expect("solves").objective)
    });
    let mut reused = ReusedSolve::new(settings.clone());
    g.bench_function("b_reused_no_refinement_no_equilibration", |b| {
        b.iter(|| reused.solve(black_box(&qp)).expect("solves").objective)
    });
    let mut reduced = ReducedSolve::new(settings.clone());
    g.bench_function("c_reduced", |b| {
        b.iter(|| reduced.solve(black_box(&qp)).expect("solves").objective)
    });
    let mut reduced_bounded = ReducedSolve::new(settings.clone());
    g.bench_function("c_reduced_3_active_vdot_bounds", |b| {
        b.iter(|| {
            reduced_bounded
                .solve(black_box(&bounded))
                .expect("solves")
                .objective
        })
    });
    // The worst tick: the active set may not settle (capped at one re-solve here), and
    // the full problem solves it again from a fresh reduced solver.
    let mut falling_back = ReducedSolve::new(QpSolverSettings {
        max_active_set_rounds: 1,
        ..settings.clone()
    });
    g.bench_function("d_reduced_unsettled_then_full_problem", |b| {
        b.iter(|| {
            let s = falling_back.solve(black_box(&bounded)).expect("solves");
            assert!(s.full_problem_fallback);
            s.objective
        })
    });
    g.finish();

    let input = standing_tick();
    let mut wbc = WholeBodyQp::new(WbcSettings::default(), wide_limits(), common::NV)
        .expect("valid settings");
    c.bench_function("wbc_tick_build_and_reduced_solve", |b| {
        b.iter(|| wbc.solve(black_box(&input)).expect("solves").qp.objective)
    });
    c.bench_function("wbc_tick_build_only", |b| {
        b.iter(|| wbc.build(black_box(&input)).expect("builds").g_vdot[0])
    });
}

struct Timing {
    median_us: f64,
    p99_us: f64,
}

fn timing(mut samples_ns: Vec<u64>) -> Timing {
    samples_ns.sort_unstable();
    let n = samples_ns.len();
    let at = |q: f64| samples_ns[((q * n as f64).ceil() as usize).clamp(1, n) - 1] as f64 / 1e3;
    Timing {
        median_us: if n % 2 == 1 {
            samples_ns[n / 2] as f64 / 1e3
        } else {
            (samples_ns[n / 2 - 1] + samples_ns[n / 2]) as f64 / 2e3
        },
        p99_us: at(0.99),
    }
}

/// Times `k` single solves, keeping the last solution.
fn time_solves(
    k: usize,
    samples: &mut Vec<u64>,
    last: &mut Option<QpSolution>,
    mut solve: impl FnMut() -> QpSolution,
) {
    for _ in 0..k {
        let t0 = Instant::now();
        let s = solve();
        samples.push(t0.elapsed().as_nanos() as u64);
        *last = Some(s);
    }
}

fn python() -> PathBuf {
    let path = std::env::var_os("FOOTHOLD_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.venv/bin/python"))
        });
    assert!(
        path.exists(),
        "python interpreter {} missing: run scripts/python-env.sh (needs numpy, quadprog, proxsuite)",
        path.display()
    );
    path
}

/// The baselines in a Python process that times them on request, so that their samples
/// interleave with ours round by round and share the machine's load.
struct Baselines {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Baselines {
    fn start() -> Self {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/qp_baselines.py");
        let json_path = common::reference_dir().join("wbc_qp_atlas_tick.json");
        let mut child = Command::new(python())
            .arg(script)
            .arg("--serve")
            .arg(&json_path)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("python starts");
        let stdin = child.stdin.take().expect("piped");
        let stdout = BufReader::new(child.stdout.take().expect("piped"));
        let mut b = Self {
            child,
            stdin,
            stdout,
        };
        let line = b.line();
        assert_eq!(
            line.trim(),
            "ready",
            "qp_baselines.py did not start (needs numpy, quadprog, proxsuite: run scripts/python-env.sh)"
        );
        b
    }

    fn line(&mut self) -> String {
        let mut line = String::new();
        self.stdout
            .read_line(&mut line)
            .expect("read baseline output");
        line
    }

    fn request(&mut self, cmd: &str) -> Value {
        writeln!(self.stdin, "{cmd}").expect("write to baselines");
        self.stdin.flush().expect("flush");
        let line = self.line();
        serde_json::from_str(&line)
            .unwrap_or_else(|e| panic!("qp_baselines.py answered {line:?} to {cmd:?}: {e}"))
    }
}

impl Drop for Baselines {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

const OURS: [&str; 3] = [
    "a dense, default settings",
    "b reused, no IR/equilibration",
    "c reduced (vdot eliminated)",
];
const THEIRS: [(&str, &str); 3] = [
    ("quadprog_cold", "quadprog, cold"),
    ("proxsuite_warm", "proxsuite, warm (own previous solution)"),
    ("proxsuite_cold", "proxsuite, cold"),
];

fn percentile_table(r: &ReferenceQp, rounds: usize, k: usize) {
    let qp = r.structured();
    let settings = QpSolverSettings::default();
    let mut dense = DenseSolve::new(settings.clone());
    let mut reused = ReusedSolve::new(settings.clone());
    let mut reduced = ReducedSolve::new(settings.clone());
    for _ in 0..20 {
        dense.solve(&qp).expect("solves");
        reused.solve(&qp).expect("solves");
        reduced.solve(&qp).expect("solves");
    }
    let mut baselines = Baselines::start();
    let mut ours: Vec<(Vec<u64>, Option<QpSolution>)> = vec![(Vec::new(), None); 3];
    let mut theirs: Vec<Vec<u64>> = vec![Vec::new(); 3];
    for _ in 0..rounds {
        let (s, l) = &mut ours[0];
        time_solves(k, s, l, || dense.solve(&qp).expect("solves").clone());
        let (s, l) = &mut ours[1];
        time_solves(k, s, l, || reused.solve(&qp).expect("solves").clone());
        let (s, l) = &mut ours[2];
        time_solves(k, s, l, || reduced.solve(&qp).expect("solves").clone());
        let v = baselines.request(&format!("run {k}"));
        for (i, (key, _)) in THEIRS.iter().enumerate() {
            theirs[i].extend(
                v[*key]
                    .as_array()
                    .expect("samples")
                    .iter()
                    .map(|t| t.as_u64().expect("ns")),
            );
        }
    }
    let accuracy = baselines.request("result");

    let mut rows: Vec<(String, Timing, f64, f64)> = Vec::new();
    for (i, (samples, last)) in ours.into_iter().enumerate() {
        let s = last.expect("rounds > 0");
        let x = DVector::from_iterator(r.h.nrows(), s.vdot.iter().chain(s.rho.iter()).copied());
        rows.push((
            OURS[i].to_string(),
            timing(samples),
            r.objective(&x),
            (&x - &r.x_ref).amax(),
        ));
    }
    for (i, (key, label)) in THEIRS.iter().enumerate() {
        let a = &accuracy[*key];
        rows.push((
            label.to_string(),
            timing(std::mem::take(&mut theirs[i])),
            a["objective"].as_f64().expect("objective"),
            a["max_dx"].as_f64().expect("max_dx"),
        ));
    }
    let base = rows[3].1.median_us;
    println!(
        "\nwbc_qp_atlas_tick: {} solves each, interleaved in {rounds} rounds; µs; ratio = median / quadprog median",
        rounds * k
    );
    println!(
        "{:<42} {:>10} {:>10} {:>7}  {:>10} {:>9}",
        "solver", "median", "p99", "ratio", "obj rel", "max|dx|"
    );
    for (name, t, f, dx) in &rows {
        let rel = (f - r.objective_ref) / r.objective_ref.abs();
        println!(
            "{name:<42} {:>10.1} {:>10.1} {:>7.2}  {rel:>10.1e} {dx:>9.1e}",
            t.median_us,
            t.p99_us,
            t.median_us / base
        );
        assert!(
            rel.abs() < 1e-6,
            "{name} did not reach the reference optimum ({rel:e})"
        );
        assert!(*dx < 4e-3, "{name} is {dx:e} from the reference solution");
    }
}

fn main() {
    let r = ReferenceQp::load();
    // `cargo test --benches` runs this without `--bench`: do everything, briefly.
    let full = std::env::args().any(|a| a == "--bench");
    let mut c = Criterion::default().configure_from_args();
    criterion_benches(&mut c, &r);
    c.final_summary();
    if full {
        percentile_table(&r, 60, 50);
    } else {
        percentile_table(&r, 2, 5);
    }
}
