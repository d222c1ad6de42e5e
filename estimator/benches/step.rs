//! Processing time per ATLAS_STATE message of `Estimator::step` (the goal is a
//! median of at most 50 us), with the leg kinematics alone (`ModelKinematics::soles`)
//! as the baseline measured in the same run. Criterion reports the means; the
//! per-call median and p99 are printed from a separate timed loop.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use estimator::{
    Estimator, EstimatorSettings, ImuSample, LegKinematics, ModelKinematics, SensorsIn,
    SoleKinematics, Wrench,
};

/// A recorded-like message stream: standing posture with small joint motion
/// and noise-like perturbations, feet loaded.
struct Stream {
    names: Vec<String>,
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    tau: Vec<f64>,
}

fn stream(n: usize) -> Stream {
    let names: Vec<String> = model::atlas::JOINT_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut q = Vec::with_capacity(n);
    let mut qd = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * 1e-3;
        let mut qk = vec![0.0; 30];
        let mut qdk = vec![0.0; 30];
        for base in [18, 24] {
            qk[base + 2] = -0.5 + 0.02 * (3.0 * t).sin();
            qk[base + 3] = 1.0 - 0.04 * (3.0 * t).sin();
            qk[base + 4] = -0.5 + 0.02 * (3.0 * t).sin();
            qdk[base + 2] = 0.06 * (3.0 * t).cos();
            qdk[base + 3] = -0.12 * (3.0 * t).cos();
            qdk[base + 4] = 0.06 * (3.0 * t).cos();
        }
        q.push(qk);
        qd.push(qdk);
    }
    Stream {
        names,
        q,
        qd,
        tau: vec![0.0; 30],
    }
}

fn view<'a>(s: &'a Stream, k: usize) -> SensorsIn<'a> {
    view_at(s, k, k as i64 * 1000)
}

fn view_at<'a>(s: &'a Stream, k: usize, utime: i64) -> SensorsIn<'a> {
    SensorsIn {
        utime,
        joint_name: &s.names,
        joint_position: &s.q[k],
        joint_velocity: &s.qd[k],
        joint_effort: &s.tau,
        foot_wrench_sole: [Wrench {
            force: [0.0, 0.0, 895.0],
            torque: [1.0, -2.0, 0.0],
        }; 2],
        imu: ImuSample {
            orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
            angular_velocity_imu: [0.001, -0.002, 0.0005],
            linear_acceleration_imu: [0.01, 0.0, 9.81],
        },
    }
}

fn percentiles(mut ns: Vec<f64>) -> (f64, f64) {
    ns.sort_by(|a, b| a.total_cmp(b));
    (ns[ns.len() / 2], ns[ns.len() * 99 / 100])
}

fn bench(c: &mut Criterion) {
    let n = 20_000;
    let s = stream(n);
    let mut est = Estimator::new(
        EstimatorSettings::default(),
        ModelKinematics::atlas().unwrap(),
        model::atlas::JOINT_NAMES.map(String::from),
    )
    .unwrap();
    let mut kin = ModelKinematics::atlas().unwrap();
    let mut soles = [SoleKinematics::default(); 2];
    let mut qa = [0.0; 30];

    // Per-call timing for median and p99, after a warm-up pass.
    for k in 0..n {
        black_box(est.step(&view(&s, k)));
    }
    let mut est = Estimator::new(
        EstimatorSettings::default(),
        ModelKinematics::atlas().unwrap(),
        model::atlas::JOINT_NAMES.map(String::from),
    )
    .unwrap();
    let mut t_step = Vec::with_capacity(n);
    let mut t_fk = Vec::with_capacity(n);
    for k in 0..n {
        let v = view(&s, k);
        let t0 = Instant::now();
        black_box(est.step(black_box(&v)));
        t_step.push(t0.elapsed().as_secs_f64() * 1e6);
        qa.copy_from_slice(&s.q[k]);
        let t0 = Instant::now();
        kin.soles(black_box(&qa), &mut soles);
        black_box(&soles);
        t_fk.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    let (sm, s99) = percentiles(t_step);
    let (fm, f99) = percentiles(t_fk);
    println!(
        "estimator step: median {sm:.2} us, p99 {s99:.2} us; baseline leg kinematics: median {fm:.2} us, p99 {f99:.2} us; \
         ratio step/baseline: median {:.2}, p99 {:.2}",
        sm / fm,
        s99 / f99
    );

    // Time keeps running forward across laps of the stream.
    let mut tick = n as i64;
    c.bench_function("estimator_step", |b| {
        b.iter(|| {
            tick += 1;
            let v = view_at(&s, tick as usize % n, tick * 1000);
            black_box(est.step(&v).0.pelvis_position_world);
        })
    });
    let mut k = 0usize;
    c.bench_function("baseline_leg_kinematics", |b| {
        b.iter(|| {
            k = (k + 1) % n;
            qa.copy_from_slice(&s.q[k]);
            kin.soles(black_box(&qa), &mut soles);
            black_box(&soles);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
