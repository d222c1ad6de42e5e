//! Benchmarks of the dynamics on Atlas (criterion), then a ratio table against
//! Pinocchio timed in the same run through `pinocchio_timing.py` (pin from PyPI, in
//! `$FOOTHOLD_PYTHON` or `<workspace>/.venv`). Without Pinocchio the DESIGN section 8
//! anchors (C++ -march=native) are the baseline, and the report says so loudly.
//!
//! Run: `cargo bench -p model --bench dynamics`. The table reports medians and p99 of
//! per-call times (each sample is a batch of calls), Rust / Pinocchio ratios, and is
//! also written to `<target>/criterion/model_vs_pinocchio.md`.

use criterion::Criterion;
use model::nalgebra::{DVector, Matrix6xX};
use model::{atlas, Data, Model, ReferenceFrame};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

struct State {
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
}

/// A generic walking-like state (reference vector set 1 when available, else a fixed one).
fn state(model: &Model) -> State {
    let path = std::env::var_os("PINOCCHIO_VECTORS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../shared/reference/pinocchio_atlas_vectors.json")
        });
    if let Ok(text) = std::fs::read_to_string(&path) {
        if let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) {
            let get = |k: &str| -> Option<DVector<f64>> {
                let arr = json["vectors"][1][k].as_array()?;
                Some(DVector::from_iterator(
                    arr.len(),
                    arr.iter().filter_map(|x| x.as_f64()),
                ))
            };
            if let (Some(q), Some(v), Some(a)) = (get("q"), get("v"), get("a")) {
                if q.len() == model.nq && v.len() == model.nv && a.len() == model.nv {
                    return State { q, v, a };
                }
            }
        }
    }
    let mut q = model::neutral(model);
    q[2] = 0.9;
    for k in 7..model.nq {
        q[k] = 0.1 * ((k as f64) * 0.7).sin();
    }
    let v = DVector::from_fn(model.nv, |i, _| 0.3 * ((i as f64) * 1.3).cos());
    let a = DVector::from_fn(model.nv, |i, _| 0.5 * ((i as f64) * 0.9).sin());
    State { q, v, a }
}

type Case<'a> = (&'static str, Box<dyn FnMut() + 'a>);

/// The timed calls; each owns its `Data`, as a tick loop would.
fn cases<'a>(model: &'a Model, st: &'a State) -> Vec<Case<'a>> {
    let lf = model.frame_id("l_foot").expect("l_foot");
    let rf = model.frame_id("r_foot").expect("r_foot");
    let lwa = ReferenceFrame::LocalWorldAligned;
    let (q, v, a) = (&st.q, &st.v, &st.a);
    let mut d: Vec<Data> = (0..7).map(|_| Data::new(model)).collect();
    let (mut jl, mut jr) = (Matrix6xX::zeros(model.nv), Matrix6xX::zeros(model.nv));
    let mut d6 = d.pop().unwrap();
    let mut d5 = d.pop().unwrap();
    let mut d4 = d.pop().unwrap();
    let mut d3 = d.pop().unwrap();
    let mut d2 = d.pop().unwrap();
    let mut d1 = d.pop().unwrap();
    let mut d0 = d.pop().unwrap();
    vec![
        (
            "rnea",
            Box::new(move || {
                black_box(
                    model::rnea(model, &mut d0, q, v, a, None)
                        .map(|t| t[6])
                        .ok(),
                );
            }),
        ),
        (
            "crba",
            Box::new(move || {
                black_box(model::crba(model, &mut d1, q).map(|m| m[(7, 7)]).ok());
            }),
        ),
        (
            "centroidal_map_and_bias",
            Box::new(move || {
                black_box(model::centroidal_map_and_bias(model, &mut d2, q, v).ok());
                black_box(d2.dag_v[0]);
            }),
        ),
        (
            "foot_jacobians",
            Box::new(move || {
                black_box(model::compute_frame_jacobian(model, &mut d3, q, lf, lwa, &mut jl).ok());
                black_box(model::compute_frame_jacobian(model, &mut d3, q, rf, lwa, &mut jr).ok());
            }),
        ),
        (
            "forward_kinematics",
            Box::new(move || {
                black_box(model::forward_kinematics(model, &mut d4, q).ok());
            }),
        ),
        (
            "compute_all_terms",
            Box::new(move || {
                black_box(model::compute_all_terms(model, &mut d5, q, v).ok());
            }),
        ),
        (
            "aba",
            Box::new(move || {
                black_box(model::aba(model, &mut d6, q, v, a, None).map(|x| x[6]).ok());
            }),
        ),
    ]
}

/// Per-call median and p99 over `samples` batches of `batch` calls.
fn sample(f: &mut dyn FnMut(), samples: usize, batch: usize) -> (f64, f64) {
    for _ in 0..batch * 5 {
        f();
    }
    let mut t: Vec<f64> = (0..samples)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..batch {
                f();
            }
            t0.elapsed().as_secs_f64() * 1e6 / batch as f64
        })
        .collect();
    t.sort_by(|a, b| a.total_cmp(b));
    (
        t[t.len() / 2],
        t[((t.len() as f64 * 0.99) as usize).min(t.len() - 1)],
    )
}

fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("FOOTHOLD_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    // Canonical, so that Python finds its venv (it normalises `..` lexically).
    let dir = std::fs::canonicalize(p.parent()?).ok()?;
    let p = dir.join("python");
    p.exists().then_some(p)
}

/// Pinocchio's timings from the Python script, or the reason they are missing.
fn pinocchio_timings(
    st: &State,
    samples: usize,
    batch: usize,
) -> Result<serde_json::Value, String> {
    let py = python().ok_or("no Python: run scripts/python-env.sh (needs pin==4.1.0)")?;
    let dir = std::env::temp_dir().join(format!("model-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let urdf = dir.join("atlas.urdf");
    std::fs::write(&urdf, atlas::URDF).map_err(|e| e.to_string())?;
    let state = dir.join("state.json");
    let js = serde_json::json!({"q": st.q.as_slice(), "v": st.v.as_slice(), "a": st.a.as_slice()});
    std::fs::write(&state, js.to_string()).map_err(|e| e.to_string())?;
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/pinocchio_timing.py");
    let out = std::process::Command::new(&py)
        .arg(&script)
        .arg(&urdf)
        .arg(&state)
        .arg(samples.to_string())
        .arg(batch.to_string())
        .output()
        .map_err(|e| format!("cannot run {}: {e}", py.display()))?;
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        return Err(format!(
            "{} failed (pip install pin==4.1.0 / run scripts/python-env.sh): {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("bad timing output: {e}"))
}

/// DESIGN section 8 anchors: Pinocchio C++ -march=native, µs per call.
const ANCHORS: [(&str, f64); 4] = [
    ("rnea", 4.1),
    ("crba", 1.9),
    ("centroidal_map_and_bias", 6.1),
    ("foot_jacobians", 0.7),
];

fn main() {
    let model = atlas::model().expect("Atlas model");
    let st = state(&model);

    let mut c = Criterion::default().configure_from_args();
    {
        let mut list = cases(&model, &st);
        for (name, f) in list.iter_mut() {
            c.bench_function(name, |b| b.iter(&mut **f));
        }
    }
    c.final_summary();

    // Ratio table: Rust and Pinocchio sampled the same way, in the same run.
    let (samples, batch) = (300, 200);
    let mut rust = Vec::new();
    for (name, mut f) in cases(&model, &st) {
        rust.push((name, sample(&mut *f, samples, batch)));
    }
    let pin = pinocchio_timings(&st, samples, batch);
    let mut report = String::new();
    match &pin {
        Ok(p) => report += &format!(
            "Pinocchio {} (Python bindings, same machine, same run; includes Python call overhead)\n\n",
            p["version"].as_str().unwrap_or("?")
        ),
        Err(e) => {
            eprintln!("\n!!! PINOCCHIO NOT TIMED: {e}\n!!! falling back to the DESIGN section 8 anchors\n");
            report += &format!("Pinocchio not timed ({e}); baseline = DESIGN section 8 anchors\n\n");
        }
    }
    report += "| function | ours median µs | ours p99 µs | pin median µs | pin p99 µs | ratio (median) | anchor µs (C++ native) | ratio to anchor |\n|---|---|---|---|---|---|---|---|\n";
    for (name, (med, p99)) in &rust {
        let (pm, pp) = match &pin {
            Ok(p) => (p[*name]["median_us"].as_f64(), p[*name]["p99_us"].as_f64()),
            Err(_) => (None, None),
        };
        let anchor = ANCHORS.iter().find(|(n, _)| n == name).map(|(_, a)| *a);
        let f = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
        report += &format!(
            "| {name} | {med:.3} | {p99:.3} | {} | {} | {} | {} | {} |\n",
            f(pm),
            f(pp),
            f(pm.map(|pm| med / pm)),
            f(anchor),
            f(anchor.map(|a| med / a)),
        );
    }
    println!("\n{report}");
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"));
    let dir = target.join("criterion");
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join("model_vs_pinocchio.md"), &report);
    }
}
