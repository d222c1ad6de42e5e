//! Encode and decode of a 30-joint `bot_core.robot_state_t`: our generated
//! Rust against the C code `lcm-gen -c` emits, compiled into this same
//! benchmark (feature `c-bench`). Criterion groups first, then a percentile
//! report (median and p99 per op, and the Rust/C ratios) measured with the
//! two implementations interleaved.
//!
//! cargo bench -p lcmtypes --features c-bench --bench codec

use criterion::Criterion;
use lcmtypes::bot_core::robot_state_t;
use lcmtypes::Message;
use std::hint::black_box;
use std::time::Instant;

extern "C" {
    fn c_bench_init(n: i32);
    fn c_bench_encoded_size() -> i32;
    fn c_bench_encode(buf: *mut u8, maxlen: i32) -> i32;
    fn c_bench_decode(buf: *const u8, len: i32) -> i32;
}

const JOINTS: usize = 30;

/// The same message the C shim builds.
fn rust_message(n: usize) -> robot_state_t {
    let mut m = robot_state_t {
        utime: 1234567,
        num_joints: n as i16,
        joint_name: (0..n).map(|i| format!("joint_{i}")).collect(),
        joint_position: (0..n).map(|i| 0.1f32 * i as f32).collect(),
        joint_velocity: (0..n).map(|i| -0.01f32 * i as f32).collect(),
        joint_effort: (0..n).map(|i| 2.0f32 * i as f32).collect(),
        ..Default::default()
    };
    m.pose.translation.x = 0.1;
    m.pose.translation.z = 0.93;
    m.pose.rotation.w = 1.0;
    m.twist.linear_velocity.x = 0.2;
    m.force_torque.l_foot_force_z = 900.0;
    m.force_torque.r_foot_force_z = 890.0;
    m
}

struct Fixture {
    msg: robot_state_t,
    bytes: Vec<u8>,
    rust_buf: Vec<u8>,
    c_buf: Vec<u8>,
}

impl Fixture {
    fn new() -> Fixture {
        unsafe { c_bench_init(JOINTS as i32) };
        let msg = rust_message(JOINTS);
        let bytes = msg.encode().expect("encode");
        let n = unsafe { c_bench_encoded_size() } as usize;
        assert_eq!(n, bytes.len(), "C and Rust sizes differ");
        let mut c_buf = vec![0u8; n];
        let r = unsafe { c_bench_encode(c_buf.as_mut_ptr(), n as i32) };
        assert_eq!(r as usize, n);
        assert_eq!(c_buf, bytes, "C and Rust encodings differ");
        assert!(unsafe { c_bench_decode(bytes.as_ptr(), n as i32) } == n as i32);
        Fixture {
            msg,
            rust_buf: Vec::with_capacity(n),
            bytes,
            c_buf,
        }
    }
    fn rust_encode(&mut self) {
        self.rust_buf.clear();
        self.msg.encode_into(&mut self.rust_buf).expect("encode");
        black_box(&self.rust_buf);
    }
    fn c_encode(&mut self) {
        let r = unsafe { c_bench_encode(self.c_buf.as_mut_ptr(), self.c_buf.len() as i32) };
        black_box(r);
    }
    fn rust_decode(&self) {
        let m = robot_state_t::decode(black_box(&self.bytes)).expect("decode");
        black_box(&m);
    }
    fn c_decode(&self) {
        let b = black_box(&self.bytes);
        black_box(unsafe { c_bench_decode(b.as_ptr(), b.len() as i32) });
    }
}

fn criterion_groups(c: &mut Criterion) {
    let mut f = Fixture::new();
    let mut g = c.benchmark_group("robot_state_t_30_joints");
    g.bench_function("encode/rust", |b| b.iter(|| f.rust_encode()));
    g.bench_function("encode/c", |b| b.iter(|| f.c_encode()));
    g.bench_function("decode/rust", |b| b.iter(|| f.rust_decode()));
    g.bench_function("decode/c", |b| b.iter(|| f.c_decode()));
    g.finish();
}

/// ns per op for `samples` batches of `batch` ops each.
fn sample(samples: usize, batch: usize, mut op: impl FnMut()) -> Vec<f64> {
    let mut v: Vec<f64> = Vec::with_capacity(samples);
    for _ in 0..samples {
        let t = Instant::now();
        for _ in 0..batch {
            op();
        }
        v.push(t.elapsed().as_nanos() as f64 / batch as f64);
    }
    v
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn percentile_report() {
    let mut f = Fixture::new();
    let (rounds, samples, batch) = (10, 300, 20);
    let mut all: [Vec<f64>; 4] = Default::default();
    // Interleave so both implementations see the same machine load.
    for _ in 0..rounds {
        all[0].extend(sample(samples, batch, || f.rust_encode()));
        all[1].extend(sample(samples, batch, || f.c_encode()));
        all[2].extend(sample(samples, batch, || f.rust_decode()));
        all[3].extend(sample(samples, batch, || f.c_decode()));
    }
    let stats: Vec<(f64, f64)> = all
        .iter_mut()
        .map(|v| (pct(v, 0.5), pct(v, 0.99)))
        .collect();
    println!(
        "\nrobot_state_t, {JOINTS} joints, {} bytes; {} samples x {batch} ops per row",
        f.bytes.len(),
        rounds * samples
    );
    println!("{:<14}{:>12}{:>12}", "op", "median ns", "p99 ns");
    for (name, (m, p)) in ["encode rust", "encode C", "decode rust", "decode C"]
        .iter()
        .zip(&stats)
    {
        println!("{name:<14}{m:>12.1}{p:>12.1}");
    }
    println!(
        "ratio Rust/C: encode median {:.2} p99 {:.2}; decode median {:.2} p99 {:.2}",
        stats[0].0 / stats[1].0,
        stats[0].1 / stats[1].1,
        stats[2].0 / stats[3].0,
        stats[2].1 / stats[3].1
    );
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    criterion_groups(&mut c);
    c.final_summary();
    percentile_report();
}
