//! Planning time for 10, 20 and 40 steps across line fields (two rows of
//! 45° blocks) and stepping-stone fields (flat stones over a pit), with
//! flat ground of the same length as the baseline measured in the same run.
//! Goal (issue 8): 20 steps in under 50 ms.
//!
//! `cargo bench -p planner --bench planning_time` prints a table of median
//! and p99 per case (and their ratio to the flat baseline), then runs the
//! criterion groups.

use std::time::Instant;

use criterion::{criterion_group, BenchmarkId, Criterion};
use planner::{plan, request_for_scenario, PlanStatus, PlannerParameters};
use scenario::embedded::SplitMix64;
use scenario::{Scenario, TerrainGeometry};

/// A walk of about `steps` steps: start platform, `len` metres of field, end platform.
fn field_length(steps: usize) -> f64 {
    // Each step advances the mid-feet frame about 0.4 m; four go to
    // stepping on, off and squaring up.
    0.4 * steps.saturating_sub(4) as f64
}

fn flat(steps: usize) -> Scenario {
    let len = field_length(steps);
    Scenario::builder("bench-flat")
        .ground(0.0)
        .goal(len + 0.85, 0.0, 0.0)
        .build()
        .unwrap()
}

fn lines(steps: usize) -> Scenario {
    let len = field_length(steps);
    let n = (len / 0.4).ceil().max(1.0) as usize;
    let x0 = 0.40;
    let x_out = x0 + 0.4 * n as f64;
    let mut b = Scenario::builder("bench-lines")
        .ground(-0.5)
        .platform("start", [-1.0, x0], [-1.0, 1.0], 0.0)
        .platform("end", [x_out, x_out + 1.5], [-1.0, 1.0], 0.0)
        .goal(x_out + 0.45, 0.0, 0.0);
    for i in 0..n {
        let x = x0 + 0.4 * (i as f64 + 0.5);
        b = b
            .line_block(&format!("l{i}"), [x, 0.125, 0.06], 0.0, 1.0)
            .line_block(&format!("r{i}"), [x, -0.125, 0.06], 0.0, -1.0);
    }
    b.build().unwrap()
}

fn stones(steps: usize, seed: u64) -> Scenario {
    let len = field_length(steps);
    let mut rng = SplitMix64::new(seed);
    let x0 = 0.35;
    let n = (len / 0.4).ceil().max(1.0) as usize;
    let x_out = x0 + 0.4 * n as f64 + 0.2;
    let mut b = Scenario::builder("bench-stones")
        .ground(-0.5)
        .platform("start", [-1.0, x0], [-1.0, 1.0], 0.0)
        .platform("end", [x_out, x_out + 1.5], [-1.0, 1.0], 0.0)
        .goal(x_out + 0.45, 0.0, 0.0);
    for i in 0..n {
        for (side, y, dx) in [("l", 0.14, 0.2), ("r", -0.14, 0.4)] {
            let x = x0 + dx + 0.4 * i as f64 + rng.uniform(-0.03, 0.03);
            let y = y + rng.uniform(-0.03, 0.03);
            let z = rng.uniform(-0.03, 0.03);
            b = b.platform(
                &format!("{side}{i}"),
                [x - 0.13, x + 0.13],
                [y - 0.09, y + 0.09],
                z,
            );
        }
    }
    b.build().unwrap()
}

struct Case {
    name: String,
    steps: usize,
    scenario: Scenario,
    terrain: TerrainGeometry,
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for steps in [10, 20, 40] {
        for (kind, s) in [
            ("flat", flat(steps)),
            ("lines", lines(steps)),
            ("stones", stones(steps, 5)),
        ] {
            let terrain = s.geometry();
            v.push(Case {
                name: kind.to_string(),
                steps,
                scenario: s,
                terrain,
            });
        }
    }
    v
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

fn table(cases: &[Case], params: &PlannerParameters) {
    println!("planning time, 40 runs each (ms); ratio = case / flat of the same length");
    println!(
        "{:>7} {:>6} {:>6} {:>9} {:>9} {:>7} {:>7} {:>6}",
        "field", "target", "steps", "median", "p99", "r_med", "r_p99", "status"
    );
    let mut baseline = (1.0, 1.0);
    for c in cases {
        let req = request_for_scenario(&c.scenario, 1).unwrap();
        let mut t = Vec::new();
        let mut last = None;
        for _ in 0..40 {
            let t0 = Instant::now();
            let p = plan(&req, &c.terrain, params);
            t.push(t0.elapsed().as_secs_f64() * 1e3);
            last = Some(p);
        }
        t.sort_by(f64::total_cmp);
        let (med, p99) = (percentile(&t, 0.5), percentile(&t, 0.99));
        if c.name == "flat" {
            baseline = (med, p99);
        }
        let p = last.unwrap();
        println!(
            "{:>7} {:>6} {:>6} {:>9.2} {:>9.2} {:>7.2} {:>7.2} {:>6}",
            c.name,
            c.steps,
            p.steps.len(),
            med,
            p99,
            med / baseline.0,
            p99 / baseline.1,
            if p.status == PlanStatus::Ok {
                "ok".to_string()
            } else {
                format!("{:?}", p.status)
            }
        );
    }
}

fn bench(c: &mut Criterion) {
    let params = PlannerParameters::default();
    let cases = cases();
    table(&cases, &params);
    let mut g = c.benchmark_group("plan");
    g.sample_size(20);
    for case in &cases {
        let req = request_for_scenario(&case.scenario, 1).unwrap();
        g.bench_with_input(BenchmarkId::new(&case.name, case.steps), &req, |b, req| {
            b.iter(|| plan(req, &case.terrain, &params))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
