//! Logs round-trip through Debian's lcm-logger and lcm-logplayer: what
//! `foothold log record` writes, lcm-logplayer plays; what lcm-logger writes,
//! `foothold log play`, `info` and `export` read.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use lcm::eventlog::{read_log, Event, Recovery};
use lcmtypes::foothold::process_status_t;
use lcmtypes::Message;
use serde_json::Value;

const N: i64 = 120;

fn url(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-logtest-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn debian_tool(name: &str) -> Command {
    let path = format!("/usr/bin/{name}");
    assert!(
        Path::new(&path).exists(),
        "{path} is missing: apt-get install liblcm-bin"
    );
    Command::new(path)
}

fn foothold(port: u16) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_foothold"));
    c.args(["--lcm-url", &url(port)]);
    c
}

/// Start a recorder and give it time to join the group.
fn start(mut cmd: Command) -> Child {
    let c = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("recorder starts");
    std::thread::sleep(Duration::from_millis(700));
    c
}

fn interrupt_and_wait(mut c: Child) {
    unsafe { libc::kill(c.id() as i32, libc::SIGINT) };
    let deadline = Instant::now() + Duration::from_secs(5);
    while c.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            c.kill().unwrap();
            panic!("recorder did not stop on SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Publish N heartbeats (ticks = 0..N) and N/4 raw blobs at 200 Hz.
fn publish_known(port: u16) {
    let lcm = lcm::Lcm::new(Some(&url(port))).expect("LCM on the loopback route");
    let t0 = Instant::now();
    for k in 0..N {
        let due = t0 + Duration::from_millis(5 * k as u64);
        if let Some(d) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        let m = process_status_t {
            name: "logtest".into(),
            ticks: k,
            rate_hz: 200.0,
            ..Default::default()
        };
        lcm.publish("PROCESS_STATUS", &m).unwrap();
        if k % 4 == 0 {
            lcm.publish_raw("BLOB", &[k as u8; 37]).unwrap();
        }
    }
    std::thread::sleep(Duration::from_millis(300));
}

fn events(path: &Path) -> Vec<Event> {
    read_log(path, Recovery::Strict).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// (channel, data) of every event, without liblcm's start-up self-test
/// messages (each LCM instance publishes one, and whoever listens logs it).
fn payloads(ev: &[Event]) -> Vec<(String, Vec<u8>)> {
    ev.iter()
        .filter(|e| e.channel != "LCM_SELF_TEST")
        .map(|e| (e.channel.clone(), e.data.clone()))
        .collect()
}

/// Equal event sequences, reported briefly when they are not.
fn assert_same(a: &[Event], b: &[Event], what: &str) {
    let (pa, pb) = (payloads(a), payloads(b));
    if pa != pb {
        let first = pa.iter().zip(&pb).position(|(x, y)| x != y);
        panic!(
            "{what}: {} vs {} events, first difference at {first:?}: {:?} vs {:?}",
            pa.len(),
            pb.len(),
            first.map(|i| &pa[i].0),
            first.map(|i| &pb[i].0)
        );
    }
}

fn check_known(ev: &[Event]) {
    let ev: Vec<Event> = ev
        .iter()
        .filter(|e| e.channel != "LCM_SELF_TEST")
        .cloned()
        .collect();
    let ticks: Vec<i64> = ev
        .iter()
        .filter(|e| e.channel == "PROCESS_STATUS")
        .map(|e| process_status_t::decode(&e.data).unwrap().ticks)
        .collect();
    assert_eq!(
        ticks,
        (0..N).collect::<Vec<_>>(),
        "every heartbeat, in order"
    );
    assert_eq!(
        ev.iter().filter(|e| e.channel == "BLOB").count() as i64,
        N / 4
    );
    for w in ev.windows(2) {
        assert!(w[1].timestamp_us >= w[0].timestamp_us);
        assert!(w[1].event_number > w[0].event_number);
    }
}

#[test]
fn record_alongside_lcm_logger_then_cross_play() {
    // 1. Debian's lcm-logger and ours record the same traffic.
    let a = tmp("debian.lcmlog");
    let b = tmp("ours.lcmlog");
    let mut logger = debian_tool("lcm-logger");
    logger
        .args(["-f", &format!("--lcm-url={}", url(17820))])
        .arg(&a);
    let deb = start(logger);
    let mut rec = foothold(17820);
    rec.args(["log", "record"]).arg(&b);
    let ours = start(rec);
    publish_known(17820);
    interrupt_and_wait(deb);
    interrupt_and_wait(ours);
    let (ea, eb) = (events(&a), events(&b));
    check_known(&ea);
    check_known(&eb);
    assert_same(&ea, &eb, "lcm-logger and foothold log record");

    // 2. `log info` and `log export` on lcm-logger's file.
    let out = foothold(17820)
        .args(["log", "info", "--json"])
        .arg(&a)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    let self_tests = ea.iter().filter(|e| e.channel == "LCM_SELF_TEST").count() as i64;
    assert_eq!(info["events"], N + N / 4 + self_tests);
    let chans = info["channels"]["channels"].as_array().unwrap();
    let ps = chans
        .iter()
        .find(|c| c["channel"] == "PROCESS_STATUS")
        .unwrap();
    assert_eq!(ps["type"], "foothold.process_status_t");
    assert_eq!(ps["count"], N);
    let rate = ps["rate_hz"].as_f64().unwrap();
    assert!((rate - 200.0).abs() < 10.0, "logged rate {rate}");
    let blob = chans.iter().find(|c| c["channel"] == "BLOB").unwrap();
    assert_eq!(blob["type"], Value::Null);
    assert_eq!(blob["unknown_type"], N / 4);

    let jsonl = tmp("export.jsonl");
    let out = foothold(17820)
        .args(["log", "export", "--channels", "PROCESS_STATUS", "-o"])
        .arg(&jsonl)
        .arg(&a)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<Value> = std::fs::read_to_string(&jsonl)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len() as i64, N);
    for (k, l) in lines.iter().enumerate() {
        assert_eq!(l["type"], "foothold.process_status_t");
        assert_eq!(l["data"]["ticks"], k as i64);
        assert_eq!(l["data"]["name"], "logtest");
        assert_eq!(
            l["utime"],
            ea.iter()
                .filter(|e| e.channel == "PROCESS_STATUS")
                .nth(k)
                .unwrap()
                .timestamp_us
        );
    }

    // 3. lcm-logplayer plays our file; we record it again.
    let d = tmp("replayed-by-debian.lcmlog");
    let mut rec = foothold(17821);
    rec.args(["log", "record"]).arg(&d);
    let ours = start(rec);
    let st = debian_tool("lcm-logplayer")
        .arg(format!("--lcm-url={}", url(17821)))
        .arg(&b)
        .status()
        .unwrap();
    assert!(st.success());
    std::thread::sleep(Duration::from_millis(300));
    interrupt_and_wait(ours);
    let ed = events(&d);
    assert_same(&ed, &eb, "lcm-logplayer replaying our log");

    // 4. We play lcm-logger's file at 2x; lcm-logger records it again.
    let c = tmp("replayed-by-us.lcmlog");
    let mut logger = debian_tool("lcm-logger");
    logger
        .args(["-f", &format!("--lcm-url={}", url(17822))])
        .arg(&c);
    let deb = start(logger);
    let st = foothold(17822)
        .args(["log", "play", "--speed", "2"])
        .arg(&a)
        .status()
        .unwrap();
    assert!(st.success());
    std::thread::sleep(Duration::from_millis(300));
    interrupt_and_wait(deb);
    let ec = events(&c);
    assert_same(&ec, &ea, "our playback recorded by lcm-logger");
    // Timing kept, scaled by the speed: the span halves (within 10 ms).
    let span = |e: &[Event]| {
        let t: Vec<i64> = e
            .iter()
            .filter(|e| e.channel != "LCM_SELF_TEST")
            .map(|e| e.timestamp_us)
            .collect();
        (t[t.len() - 1] - t[0]) as f64
    };
    let (sa, sc) = (span(&ea), span(&ec));
    assert!(
        (sc - sa / 2.0).abs() < 10_000.0,
        "logged span {sa} us, replayed at 2x in {sc} us"
    );
    for f in [&a, &b, &c, &d, &jsonl] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn bad_log_files_are_reported_not_panicked_on() {
    // Not a log at all: nothing decodes, the skipped bytes are reported.
    let junk = tmp("junk.lcmlog");
    std::fs::write(&junk, b"this is not an LCM log at all").unwrap();
    let out = foothold(17823)
        .args(["log", "info", "--json"])
        .arg(&junk)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["events"], 0);
    assert_eq!(info["resyncs"], 1);
    let out = foothold(17823)
        .args(["log", "export"])
        .arg(&junk)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(out.stdout.is_empty());

    // A log cut mid-event (a logger killed while writing): every complete
    // event is kept and the cut is reported.
    let mut w = lcm::eventlog::LogWriter::create(tmp("cut.lcmlog")).unwrap();
    for k in 0..3 {
        w.write_event(1_000 + k, "CUT", &[k as u8; 100]).unwrap();
    }
    w.finish().unwrap();
    let bytes = std::fs::read(tmp("cut.lcmlog")).unwrap();
    std::fs::write(tmp("cut.lcmlog"), &bytes[..bytes.len() - 40]).unwrap();
    let out = foothold(17823)
        .args(["log", "info", "--json"])
        .arg(tmp("cut.lcmlog"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let info: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["events"], 2);
    assert!(info["truncated_at"].as_u64().is_some());

    let out = foothold(17823)
        .args(["log", "info", "/no/such/file.lcmlog"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/file.lcmlog"));
}

#[test]
fn session_logger_pattern_leaves_out_the_raw_streams() {
    let port = 17824;
    let f = tmp("pattern.lcmlog");
    let mut rec = foothold(port);
    rec.args(["log", "record"])
        .arg(&f)
        .args(["--channels", foothold::run::LOG_CHANNELS]);
    let r = start(rec);
    let lcm = lcm::Lcm::new(Some(&url(port))).unwrap();
    for ch in [
        "ATLAS_STATE",
        "ATLAS_COMMAND",
        "SIM_TRUTH",
        "ATLAS_STATE_RAW",
        "CONTROLLER_STATUS",
    ] {
        lcm.publish_raw(ch, b"x").unwrap();
    }
    std::thread::sleep(Duration::from_millis(300));
    interrupt_and_wait(r);
    let mut chans: Vec<String> = events(&f)
        .into_iter()
        .map(|e| e.channel)
        .filter(|c| c != "LCM_SELF_TEST")
        .collect();
    chans.sort();
    assert_eq!(chans, ["ATLAS_STATE_RAW", "CONTROLLER_STATUS", "SIM_TRUTH"]);
    let _ = std::fs::remove_file(&f);
}
