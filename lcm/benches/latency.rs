//! Publish-to-receive latency on loopback at 1 kHz, with the loss count.
//!
//! Three paths in the same run, each for the same duration:
//! - `udp-baseline`: a plain `std::net::UdpSocket` on 127.0.0.1 carrying the
//!   same bytes (the kernel's share of the cost, no liblcm);
//! - `lcm-handler`: liblcm udpm, typed `robot_state_t` (30 joints) handler on
//!   a `ReceiveThread` (encode + liblcm receive thread + notify pipe + decode);
//! - `lcm-keep-latest`: the same into a `Delivery::KeepLatest` channel, read
//!   by a consumer thread (adds the crossbeam hop);
//! - `lcm-2-process`: the handler path with the publisher in another process
//!   (this binary re-run), as between the product's processes.
//!
//! Latency is measured from just before publish to the receiving callback
//! (or consumer), on CLOCK_MONOTONIC (shared by processes). The paths run interleaved in 1 s
//! rounds; ratios are against the baseline of the same run.
//!
//! `cargo bench -p lcm --bench latency` runs 10 s per path;
//! `LCM_BENCH_SMOKE=1` runs 1 s per path; `LCM_BENCH_SECONDS=N` overrides.

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use lcm::{Delivery, Lcm, Message, ReceiveThread};
use lcmtypes::bot_core::robot_state_t;

const RATE_HZ: u64 = 1000;

/// CLOCK_MONOTONIC in ns: one clock for every thread and process here.
#[allow(clippy::unnecessary_cast)] // time_t / c_long are not i64 everywhere
fn now_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec out-pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as i64 * 1_000_000_000 + ts.tv_nsec as i64
}

struct Run {
    name: &'static str,
    sent: u64,
    received: u64,
    /// Keep-latest only: delivered to the slot but replaced before read.
    replaced: u64,
    latencies_ns: Vec<i64>,
}

impl Run {
    fn percentile_us(&self, p: f64) -> f64 {
        let mut v = self.latencies_ns.clone();
        v.sort_unstable();
        if v.is_empty() {
            return f64::NAN;
        }
        let i = ((v.len() - 1) as f64 * p).round() as usize;
        v[i] as f64 / 1e3
    }
}

/// Calls `send(k)` at RATE_HZ on an absolute schedule for `dur`.
fn paced(dur: Duration, mut send: impl FnMut(i64)) -> u64 {
    let period = Duration::from_nanos(1_000_000_000 / RATE_HZ);
    let n = dur.as_nanos() as u64 / period.as_nanos() as u64;
    let start = Instant::now();
    for k in 0..n {
        let due = start + period * k as u32;
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        send(k as i64);
    }
    n
}

fn fixture() -> robot_state_t {
    robot_state_t {
        num_joints: 30,
        joint_name: (0..30).map(|j| format!("joint_{j:02}")).collect(),
        joint_position: vec![0.1; 30],
        joint_velocity: vec![0.2; 30],
        joint_effort: vec![0.3; 30],
        ..Default::default()
    }
}

fn udp_baseline(dur: Duration) -> Run {
    let rx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    rx.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let tx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    tx.connect(rx.local_addr().unwrap()).unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let d = done.clone();
    let cap = (dur.as_secs() + 1) as usize * RATE_HZ as usize;
    let recv = std::thread::spawn(move || {
        let mut lat = Vec::with_capacity(cap);
        let mut buf = vec![0u8; 65536];
        while !d.load(Ordering::Relaxed) {
            if let Ok(n) = rx.recv(&mut buf) {
                let t = now_ns();
                if n >= 16 {
                    let sent = i64::from_be_bytes(buf[8..16].try_into().unwrap());
                    lat.push(t - sent);
                }
            }
        }
        lat
    });
    let mut msg = fixture();
    let mut bytes = Vec::new();
    let sent = paced(dur, |_| {
        msg.utime = now_ns();
        bytes.clear();
        msg.encode_into(&mut bytes).unwrap();
        tx.send(&bytes).unwrap();
    });
    std::thread::sleep(Duration::from_millis(200));
    done.store(true, Ordering::Relaxed);
    let latencies_ns = recv.join().unwrap();
    Run {
        name: "udp-baseline",
        sent,
        received: latencies_ns.len() as u64,
        replaced: 0,
        latencies_ns,
    }
}

fn lcm_handler(dur: Duration, url: &str) -> Run {
    let mut rx = Lcm::new(Some(url)).expect("open LCM (route 239.255.0.0/16 dev lo?)");
    let cap = (dur.as_secs() + 1) as usize * RATE_HZ as usize;
    let lat = Arc::new(Mutex::new(Vec::with_capacity(cap)));
    let l = lat.clone();
    let sub = rx
        .subscribe("BENCH_STATE", move |_, m: robot_state_t| {
            let t = now_ns();
            l.lock().unwrap().push(t - m.utime);
        })
        .unwrap();
    let rt = ReceiveThread::spawn(rx, "bench-rx").unwrap();
    let tx = Lcm::new(Some(url)).unwrap();
    let mut msg = fixture();
    let sent = paced(dur, |_| {
        msg.utime = now_ns();
        tx.publish("BENCH_STATE", &msg).unwrap();
    });
    std::thread::sleep(Duration::from_millis(200));
    drop(rt.stop().unwrap());
    let stats = sub.stats();
    assert_eq!(stats.decode_errors(), 0);
    let latencies_ns = std::mem::take(&mut *lat.lock().unwrap());
    Run {
        name: "lcm-handler",
        sent,
        received: stats.delivered,
        replaced: 0,
        latencies_ns,
    }
}

fn lcm_keep_latest(dur: Duration, url: &str) -> Run {
    let mut rx = Lcm::new(Some(url)).expect("open LCM");
    let (sub, chan) = rx
        .subscribe_channel::<robot_state_t>("BENCH_STATE", Delivery::KeepLatest)
        .unwrap();
    let rt = ReceiveThread::spawn(rx, "bench-rx").unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let d = done.clone();
    let cap = (dur.as_secs() + 1) as usize * RATE_HZ as usize;
    let consumer = std::thread::spawn(move || {
        let mut lat = Vec::with_capacity(cap);
        while !d.load(Ordering::Relaxed) {
            if let Ok(r) = chan.recv_timeout(Duration::from_millis(50)) {
                lat.push(now_ns() - r.msg.utime);
            }
        }
        lat
    });
    let tx = Lcm::new(Some(url)).unwrap();
    let mut msg = fixture();
    let sent = paced(dur, |_| {
        msg.utime = now_ns();
        tx.publish("BENCH_STATE", &msg).unwrap();
    });
    std::thread::sleep(Duration::from_millis(200));
    done.store(true, Ordering::Relaxed);
    let latencies_ns = consumer.join().unwrap();
    drop(rt.stop().unwrap());
    let stats = sub.stats();
    Run {
        name: "lcm-keep-latest",
        sent,
        received: stats.delivered,
        replaced: stats.replaced,
        latencies_ns,
    }
}

/// Env var that turns this binary into the publisher of the two-process path.
const CHILD_ENV: &str = "LCM_BENCH_CHILD_PUBLISH";

/// Child side: publish at RATE_HZ for the given time, print the count.
fn child_publish(spec: &str) {
    let (url, ms) = spec.rsplit_once(' ').expect("url and duration");
    let tx = Lcm::new(Some(url)).expect("open LCM");
    let mut msg = fixture();
    let sent = paced(Duration::from_millis(ms.parse().expect("ms")), |_| {
        msg.utime = now_ns();
        tx.publish("BENCH_STATE", &msg).unwrap();
    });
    println!("{sent}");
}

/// Publisher in another process (this binary again), typed handler here.
fn lcm_two_process(dur: Duration, url: &str) -> Run {
    let mut rx = Lcm::new(Some(url)).expect("open LCM");
    let cap = (dur.as_secs() + 1) as usize * RATE_HZ as usize;
    let lat = Arc::new(Mutex::new(Vec::with_capacity(cap)));
    let l = lat.clone();
    let sub = rx
        .subscribe("BENCH_STATE", move |_, m: robot_state_t| {
            let t = now_ns();
            l.lock().unwrap().push(t - m.utime);
        })
        .unwrap();
    let rt = ReceiveThread::spawn(rx, "bench-rx").unwrap();
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .env(CHILD_ENV, format!("{url} {}", dur.as_millis()))
        .output()
        .expect("spawn publisher process");
    assert!(out.status.success(), "publisher process failed");
    let sent: u64 = String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("sent count");
    std::thread::sleep(Duration::from_millis(200));
    drop(rt.stop().unwrap());
    let latencies_ns = std::mem::take(&mut *lat.lock().unwrap());
    Run {
        name: "lcm-2-process",
        sent,
        received: sub.stats().delivered,
        replaced: 0,
        latencies_ns,
    }
}

fn main() {
    if let Ok(spec) = std::env::var(CHILD_ENV) {
        return child_publish(&spec);
    }
    // `cargo bench` passes `--bench`; ignore arguments.
    let secs = std::env::var("LCM_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(if std::env::var_os("LCM_BENCH_SMOKE").is_some() {
            1
        } else {
            10
        });
    let payload = fixture().encode().unwrap().len();
    println!(
        "publish-to-receive latency, loopback, {RATE_HZ} Hz for {secs} s per path (1 s rounds, interleaved), robot_state_t 30 joints ({payload} B), liblcm {:?}",
        lcm::LIBLCM_VERSION
    );
    // Interleave the paths in 1 s rounds, so load from other processes on
    // this shared machine hits all of them alike.
    let round = Duration::from_secs(1);
    let mut runs: Vec<Run> = Vec::new();
    for _ in 0..secs {
        let this_round = [
            udp_baseline(round),
            lcm_handler(round, "udpm://239.255.76.67:17290?ttl=0"),
            lcm_keep_latest(round, "udpm://239.255.76.67:17291?ttl=0"),
            lcm_two_process(round, "udpm://239.255.76.67:17292?ttl=0"),
        ];
        if runs.is_empty() {
            runs.extend(this_round);
        } else {
            for (acc, r) in runs.iter_mut().zip(this_round) {
                acc.sent += r.sent;
                acc.received += r.received;
                acc.replaced += r.replaced;
                acc.latencies_ns.extend(r.latencies_ns);
            }
        }
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "load average (1/5/15 min) after the run: {}",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    let (b50, b99) = (runs[0].percentile_us(0.5), runs[0].percentile_us(0.99));
    println!(
        "{:<16} {:>7} {:>8} {:>5} {:>8} {:>9} {:>9} {:>9} {:>8} {:>8}",
        "path",
        "sent",
        "received",
        "lost",
        "replaced",
        "p50 us",
        "p99 us",
        "max us",
        "p50/base",
        "p99/base"
    );
    for r in &runs {
        let (p50, p99, max) = (
            r.percentile_us(0.5),
            r.percentile_us(0.99),
            r.percentile_us(1.0),
        );
        println!(
            "{:<16} {:>7} {:>8} {:>5} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>8.2} {:>8.2}",
            r.name,
            r.sent,
            r.received,
            r.sent.saturating_sub(r.received),
            r.replaced,
            p50,
            p99,
            max,
            p50 / b50,
            p99 / b99
        );
    }
}
