//! The event-log format against the official tools: Debian's lcm-logger and
//! lcm-logplayer, and the Python `lcm.EventLog` reader/writer.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::{lcm_gen_python, python, robot_state, tool, url};
use lcm::eventlog::{read_log, Event, LogError, LogReader, LogWriter, Recovery};
use lcm::playback::{play_file, PlaybackSettings};
use lcm::{Lcm, Message, ReceiveThread};
use lcmtypes::bot_core::robot_state_t;
use lcmtypes::foothold::{surface_t, terrain_map_t};

/// Kills the child if the test fails before it is reaped.
struct Reap(Option<Child>);
impl Drop for Reap {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn big_map() -> terrain_map_t {
    let mut map = terrain_map_t {
        utime: 3,
        map_id: 4,
        ..Default::default()
    };
    for id in 0..600 {
        map.surfaces.push(surface_t {
            id,
            num_vertices: 12,
            vertices: (0..12).map(|v| [id as f64, v as f64 * 0.25]).collect(),
            ..Default::default()
        });
    }
    map.num_surfaces = 600;
    map
}

/// Events read so far from a log that is still being written (a torn last
/// event is just "not yet").
fn events_so_far(path: &Path) -> Vec<Event> {
    let Ok(mut r) = LogReader::open(path, Recovery::Strict) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    while let Ok(Some(e)) = r.next_event() {
        out.push(e);
    }
    out
}

#[test]
fn lcm_logger_records_a_rust_publisher_and_rust_reads_it_back() {
    const N: i64 = 50;
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("recorded.lcmlog");
    let url = url(17220);
    let logger = Command::new(tool("lcm-logger"))
        .arg(format!("--lcm-url={}", lcm::with_default_recv_buf(&url)))
        .args(["-q", "-f", "--flush-interval=20", "-c", "WARMUP|RUST_.*"])
        .arg(&log)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start lcm-logger");
    let mut logger = Reap(Some(logger));
    let lcm = Lcm::new(Some(&url)).unwrap();

    // The logger is listening once a warm-up message lands in its file.
    let start = Instant::now();
    while events_so_far(&log).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "lcm-logger never recorded the warm-up"
        );
        lcm.publish_raw("WARMUP", b"w").unwrap();
        std::thread::sleep(Duration::from_millis(20));
    }
    for k in 0..N {
        lcm.publish("RUST_STATE", &robot_state(k)).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    }
    let map = big_map();
    lcm.publish("RUST_MAP", &map).unwrap();
    let start = Instant::now();
    while events_so_far(&log)
        .iter()
        .filter(|e| e.channel.starts_with("RUST_"))
        .count()
        < N as usize + 1
    {
        // lcm-logger flushes only when a message arrives after its flush
        // interval: keep it flushing.
        lcm.publish_raw("WARMUP", b"w").unwrap();
        let so_far: Vec<String> = events_so_far(&log)
            .iter()
            .map(|e| e.channel.clone())
            .collect();
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "lcm-logger did not record everything: {so_far:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut child = logger.0.take().unwrap();
    // SAFETY: signalling our own child by pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    assert!(
        status.success() || status.code().is_none(),
        "lcm-logger: {status}"
    );

    let events = read_log(&log, Recovery::Strict).expect("lcm-logger's log reads cleanly");
    for (i, e) in events.iter().enumerate() {
        assert_eq!(e.event_number, i as i64, "lcm-logger numbers events from 0");
    }
    // Receive times of the paced states increase (a fragmented message is
    // stamped at its first fragment, so the whole log need not be sorted).
    let state_ts: Vec<i64> = events
        .iter()
        .filter(|e| e.channel == "RUST_STATE")
        .map(|e| e.timestamp_us)
        .collect();
    assert!(state_ts.windows(2).all(|w| w[0] <= w[1]), "{state_ts:?}");
    let now_us = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_micros() as i64;
    assert!(
        (now_us - events[0].timestamp_us).abs() < 60_000_000,
        "timestamps are µs since the epoch"
    );
    let states: Vec<robot_state_t> = events
        .iter()
        .filter(|e| e.channel == "RUST_STATE")
        .map(|e| robot_state_t::decode(&e.data).unwrap())
        .collect();
    assert_eq!(states, (0..N).map(robot_state).collect::<Vec<_>>());
    let maps: Vec<&Event> = events.iter().filter(|e| e.channel == "RUST_MAP").collect();
    assert_eq!(maps.len(), 1);
    assert_eq!(terrain_map_t::decode(&maps[0].data).unwrap(), map);

    // A logger killed mid-write leaves a torn event: cut the log inside the
    // map event. Every event before it still reads, then a clear error at
    // the torn event's offset.
    let mut r = LogReader::open(&log, Recovery::Strict).unwrap();
    let (mut map_at, mut map_index) = (None, 0);
    loop {
        let at = r.position();
        match r.next_event().unwrap() {
            Some(e) if e.channel == "RUST_MAP" => {
                map_at = Some(at);
                break;
            }
            Some(_) => map_index += 1,
            None => break,
        }
    }
    let map_at = map_at.expect("map event position") as usize;
    let map_len = 28 + "RUST_MAP".len() + maps[0].data.len();
    let bytes = std::fs::read(&log).unwrap();
    let torn = dir.path().join("torn.lcmlog");
    std::fs::write(&torn, &bytes[..map_at + map_len / 2]).unwrap();
    let mut r = LogReader::open(&torn, Recovery::Strict).unwrap();
    let mut n = 0;
    let err = loop {
        match r.next_event() {
            Ok(Some(_)) => n += 1,
            Ok(None) => panic!("a torn tail must not look like a clean end"),
            Err(e) => break e,
        }
    };
    assert_eq!(n, map_index);
    match err {
        LogError::Truncated { offset, .. } => assert_eq!(offset as usize, map_at),
        e => panic!("expected Truncated, got {e}"),
    }
}

const PY_SUBSCRIBER: &str = r#"
import sys, time, json
sys.path.insert(0, sys.argv[1])
import lcm
url, n, timeout = sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
got = []
def on(channel, data):
    got.append(1)
    print(json.dumps([channel, data.hex()]), flush=True)
lc = lcm.LCM(url)
lc.subscribe("REPLAY.*", on)
print("READY", flush=True)
end = time.time() + timeout
while len(got) < n and time.time() < end:
    lc.handle_timeout(50)
sys.exit(0 if len(got) == n else 3)
"#;

#[test]
fn a_rust_written_log_replays_through_lcm_logplayer_to_python() {
    const N: i64 = 30;
    let dir = tempfile::tempdir().unwrap();
    let gen = dir.path().join("py");
    lcm_gen_python(&gen);
    let log = dir.path().join("rust.lcmlog");
    let mut w = LogWriter::create(&log).unwrap();
    let mut expected = Vec::new();
    for k in 0..N {
        let data = robot_state(k).encode().unwrap();
        w.write_event(1_700_000_000_000_000 + 10_000 * k, "REPLAY_STATE", &data)
            .unwrap();
        expected.push(("REPLAY_STATE".to_owned(), data));
    }
    let map = big_map().encode().unwrap();
    w.write_event(1_700_000_000_000_000 + 10_000 * N, "REPLAY_MAP", &map)
        .unwrap();
    expected.push(("REPLAY_MAP".to_owned(), map));
    w.finish().unwrap();

    let url = lcm::with_default_recv_buf(&url(17221));
    let n = expected.len().to_string();
    let mut sub = Reap(Some(
        Command::new(python())
            .arg("-c")
            .arg(PY_SUBSCRIBER)
            .args([gen.to_str().unwrap(), &url, &n, "15"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start python"),
    ));
    let mut lines = std::io::BufRead::lines(std::io::BufReader::new(
        sub.0.as_mut().unwrap().stdout.take().unwrap(),
    ));
    assert_eq!(
        lines.next().and_then(Result::ok).as_deref(),
        Some("READY"),
        "python subscriber did not start"
    );

    let player = Command::new(tool("lcm-logplayer"))
        .arg(format!("--lcm-url={url}"))
        .args(["--speed=1.0"])
        .arg(&log)
        .output()
        .expect("run lcm-logplayer");
    assert!(
        player.status.success(),
        "lcm-logplayer: {}",
        String::from_utf8_lossy(&player.stderr)
    );

    let got: Vec<String> = lines.map_while(Result::ok).collect();
    let mut child = sub.0.take().unwrap();
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(
        status.success(),
        "python subscriber ({status}) got {} of {n}: {err}",
        got.len()
    );
    let want: Vec<String> = expected
        .iter()
        .map(|(c, d)| {
            format!(
                "[\"{c}\", \"{}\"]",
                d.iter().map(|b| format!("{b:02x}")).collect::<String>()
            )
        })
        .collect();
    assert_eq!(
        got, want,
        "lcm-logplayer did not replay the Rust log's events verbatim and in order"
    );
}

const PY_EVENTLOG: &str = r#"
import sys, json
import lcm
mode, path = sys.argv[1], sys.argv[2]
if mode == "read":
    for e in lcm.EventLog(path, "r"):
        print(json.dumps([e.eventnum, e.timestamp, e.channel, e.data.hex()]))
else:
    log = lcm.EventLog(path, "w", overwrite=True)
    for k in range(25):
        log.write_event(1000 * k + 7, "PY_CH_%d" % (k % 3), bytes((k * j) % 256 for j in range(k * 11)))
    log.close()
"#;

/// Our writer against Python's reader, Python's writer against our reader.
#[test]
fn python_eventlog_reads_rust_logs_and_rust_reads_python_logs() {
    let dir = tempfile::tempdir().unwrap();
    let ours = dir.path().join("ours.lcmlog");
    let mut w = LogWriter::create(&ours).unwrap();
    let mut want = Vec::new();
    for k in 0..40i64 {
        let data: Vec<u8> = (0..(k * 37) as usize)
            .map(|j| (j as i64 * k % 251) as u8)
            .collect();
        let ch = format!("CH_{}", k % 4);
        let num = w.write_event(5_000 + k * k, &ch, &data).unwrap();
        assert_eq!(num, k);
        want.push(format!(
            "[{k}, {}, \"{ch}\", \"{}\"]",
            5_000 + k * k,
            data.iter().map(|b| format!("{b:02x}")).collect::<String>()
        ));
    }
    w.finish().unwrap();
    let out = Command::new(python())
        .args(["-c", PY_EVENTLOG, "read"])
        .arg(&ours)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(got, want);

    let theirs = dir.path().join("theirs.lcmlog");
    let out = Command::new(python())
        .args(["-c", PY_EVENTLOG, "write"])
        .arg(&theirs)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let events = read_log(&theirs, Recovery::Strict).unwrap();
    assert_eq!(events.len(), 25);
    for (k, e) in events.iter().enumerate() {
        assert_eq!(e.event_number, k as i64);
        assert_eq!(e.timestamp_us, 1000 * k as i64 + 7);
        assert_eq!(e.channel, format!("PY_CH_{}", k % 3));
        assert_eq!(
            e.data,
            (0..k * 11)
                .map(|j| ((k * j) % 256) as u8)
                .collect::<Vec<_>>()
        );
    }
}

/// Our playback: paced by the logged gaps over the speed, filtered by
/// channel, bytes verbatim; a torn tail plays every complete event.
#[test]
fn rust_playback_paces_filters_and_survives_a_torn_tail() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("play.lcmlog");
    let mut w = LogWriter::create(&log).unwrap();
    let t0 = 1_700_000_000_000_000i64;
    for k in 0..40i64 {
        w.write_event(t0 + k * 10_000, "PLAY_A", &robot_state(k).encode().unwrap())
            .unwrap();
        if k % 4 == 0 {
            w.write_event(t0 + k * 10_000 + 1, "PLAY_B", b"not for us")
                .unwrap();
        }
    }
    w.finish().unwrap();

    let url = url(17222);
    let mut rx = Lcm::new(Some(&url)).unwrap();
    let got = Arc::new(Mutex::new(Vec::new()));
    let other = Arc::new(Mutex::new(0usize));
    let (g, o) = (got.clone(), other.clone());
    let sub_a = rx
        .subscribe("PLAY_A", move |_, m: robot_state_t| {
            g.lock().unwrap().push(m)
        })
        .unwrap();
    // The as-fast-as-possible replay below is a burst; liblcm's default
    // queue of 30 would drop its newest messages.
    rx.set_queue_capacity(&sub_a, 1000).unwrap();
    rx.subscribe_raw("PLAY_B", move |_, _| *o.lock().unwrap() += 1)
        .unwrap();
    let rx = ReceiveThread::spawn(rx, "play-rx").unwrap();
    let tx = Lcm::new(Some(&url)).unwrap();

    let settings = PlaybackSettings::default()
        .speed(2.0)
        .channels("PLAY_A")
        .unwrap();
    let stats = play_file(&log, &tx.publisher(), &settings, None).unwrap();
    assert_eq!(
        (stats.published, stats.filtered, stats.publish_errors),
        (40, 10, 0)
    );
    assert_eq!(stats.log_span, Duration::from_millis(390));
    // 390 ms of log at 2x: the player must not run ahead of the schedule.
    assert!(
        stats.elapsed >= Duration::from_millis(194),
        "played too fast: {:?}",
        stats.elapsed
    );

    let start = Instant::now();
    while got.lock().unwrap().len() < 40 && start.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        *got.lock().unwrap(),
        (0..40).map(robot_state).collect::<Vec<_>>()
    );
    assert_eq!(
        *other.lock().unwrap(),
        0,
        "filtered channel reached the bus"
    );

    // Torn tail, as fast as possible: the complete events all play.
    let bytes = std::fs::read(&log).unwrap();
    let torn = dir.path().join("torn.lcmlog");
    std::fs::write(&torn, &bytes[..bytes.len() - 20]).unwrap();
    got.lock().unwrap().clear();
    let fast = PlaybackSettings::default()
        .speed(0.0)
        .channels("PLAY_A")
        .unwrap();
    let stats = play_file(&torn, &tx.publisher(), &fast, None).unwrap();
    assert_eq!(stats.published, 39);
    assert!(stats.truncated_at.is_some());
    let start = Instant::now();
    while got.lock().unwrap().len() < 39 && start.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(got.lock().unwrap().len(), 39);
    rx.stop().unwrap();
}
