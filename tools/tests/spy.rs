//! `foothold spy --once --json` against traffic this test publishes at known
//! rates: a project type, a type the spy knows only from a `.lcm` file given
//! with --lcm-path (bytes made by the official LCM Python code), bytes of no
//! known type, and a known type cut short.

use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use lcmtypes::foothold::process_status_t;
use lcmtypes::Message;
use serde_json::Value;

const URL: &str = "udpm://239.255.76.67:17810?ttl=0";
/// The reference LCM vectors: `$FOOTHOLD_REFERENCE/lcm`, else `<workspace>/../shared/reference/lcm`.
fn reference_dir() -> String {
    match std::env::var("FOOTHOLD_REFERENCE") {
        Ok(dir) => format!("{dir}/lcm"),
        Err(_) => format!("{}/../../shared/reference/lcm", env!("CARGO_MANIFEST_DIR")),
    }
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}

/// The official encoding of probe.sample_t from the reference vectors.
fn sample_t_bytes() -> Vec<u8> {
    let dir = reference_dir();
    let text = std::fs::read_to_string(format!("{dir}/vectors.json"))
        .unwrap_or_else(|e| panic!("reference vectors in {dir}: {e} (set FOOTHOLD_REFERENCE)"));
    let v: Value = serde_json::from_str(&text).unwrap();
    let vec = v["vectors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["type"] == "probe.sample_t")
        .unwrap();
    hex(vec["hex"].as_str().unwrap())
}

/// Publish `data` on `channel` at `rate_hz` until `stop`, on a fixed schedule.
fn publisher(
    channel: &'static str,
    rate_hz: f64,
    data: Vec<u8>,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let lcm = lcm::Lcm::new(Some(URL)).expect("LCM on the loopback route");
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        let t0 = Instant::now();
        let mut k = 0u64;
        while !stop.load(Ordering::Relaxed) {
            let due = t0 + period * k as u32;
            if let Some(d) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(d);
            }
            lcm.publish_raw(channel, &data).unwrap();
            k += 1;
        }
        k
    })
}

#[test]
fn once_json_reports_channels_types_and_rates() {
    let status = process_status_t {
        name: "stand-in".into(),
        pid: 7,
        rate_hz: 1000.0,
        message: "fine".into(),
        ..Default::default()
    }
    .encode()
    .unwrap();
    let sample = sample_t_bytes();
    let truncated = sample[..sample.len() - 5].to_vec();
    let stop = Arc::new(AtomicBool::new(false));
    let pubs = vec![
        publisher("PROCESS_STATUS", 200.0, status, stop.clone()),
        publisher("PROBE_SAMPLE", 50.0, sample, stop.clone()),
        publisher("JUNK", 20.0, b"not an lcm message".to_vec(), stop.clone()),
        publisher("BROKEN", 10.0, truncated, stop.clone()),
    ];
    std::thread::sleep(Duration::from_millis(300));
    let out = Command::new(env!("CARGO_BIN_EXE_foothold"))
        .args([
            "--lcm-url",
            URL,
            "spy",
            "--once",
            "--json",
            "--duration",
            "3",
        ])
        .args(["--lcm-path", &reference_dir()])
        .output()
        .expect("foothold runs");
    stop.store(true, Ordering::Relaxed);
    for p in pubs {
        p.join().unwrap();
    }
    assert!(
        out.status.success(),
        "spy failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let snap: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let chans = snap["channels"].as_array().unwrap();
    let get = |name: &str| {
        chans
            .iter()
            .find(|c| c["channel"] == name)
            .unwrap_or_else(|| panic!("{name} missing from {snap:#}"))
    };
    let expect = [
        ("PROCESS_STATUS", Some("foothold.process_status_t"), 200.0),
        ("PROBE_SAMPLE", Some("probe.sample_t"), 50.0),
        ("JUNK", None, 20.0),
        ("BROKEN", Some("probe.sample_t"), 10.0),
    ];
    for (name, ty, rate) in expect {
        let c = get(name);
        assert_eq!(c["type"].as_str(), ty, "{name}: {c:#}");
        let r = c["rate_hz"].as_f64().unwrap();
        assert!(
            (r - rate).abs() / rate < 0.05,
            "{name}: rate {r:.2} Hz, published at {rate} Hz"
        );
        let n = c["count"].as_u64().unwrap() as f64;
        assert!(n >= 2.5 * rate, "{name}: only {n} messages in 3 s");
    }
    assert_eq!(get("PROBE_SAMPLE")["undecodable"], 0);
    assert_eq!(get("PROBE_SAMPLE")["fingerprint"], "c67d6fa3e06cb6d2");
    assert_eq!(get("JUNK")["unknown_type"], get("JUNK")["count"]);
    assert_eq!(get("BROKEN")["undecodable"], get("BROKEN")["count"]);
    assert_eq!(get("PROCESS_STATUS")["undecodable"], 0);
    let bw = get("PROBE_SAMPLE")["bandwidth_bps"].as_f64().unwrap();
    let want = 50.0 * sample_t_bytes().len() as f64;
    assert!((bw - want).abs() / want < 0.05, "bandwidth {bw} vs {want}");
}

#[test]
fn unknown_lcm_path_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_foothold"))
        .args(["--lcm-url", URL, "spy", "--once", "--duration", "0"])
        .args(["--lcm-path", "/no/such/dir"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/no/such/dir"), "{err}");
}
