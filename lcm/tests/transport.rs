//! The safe API over liblcm, on memq:// (no network) and on loopback
//! multicast (each test its own port).

mod common;

use std::os::fd::AsRawFd;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::{robot_state, url, wait_until};
use lcm::{Delivery, Error, Lcm, Message, ReceiveThread};
use lcmtypes::bot_core::robot_state_t;
use lcmtypes::foothold::{process_status_t, surface_t, terrain_map_t};

const WAIT: Duration = Duration::from_secs(5);
const POLL: Duration = Duration::from_millis(20);

fn collect<T: Message + Send + 'static>(
    lcm: &mut Lcm,
    channel: &str,
) -> (lcm::Subscription, Arc<Mutex<Vec<T>>>) {
    let got = Arc::new(Mutex::new(Vec::new()));
    let sink = got.clone();
    let sub = lcm
        .subscribe(channel, move |_, m: T| sink.lock().unwrap().push(m))
        .unwrap();
    (sub, got)
}

#[test]
fn udpm_typed_round_trip() {
    let mut lcm = Lcm::new(Some(&url(17200))).expect("open udpm");
    let (sub, got) = collect::<robot_state_t>(&mut lcm, "EST_ROBOT_STATE");
    for k in 0..5 {
        lcm.publish("EST_ROBOT_STATE", &robot_state(k)).unwrap();
    }
    assert!(wait_until(WAIT, || {
        lcm.handle_timeout(POLL).unwrap();
        got.lock().unwrap().len() == 5
    }));
    for (k, m) in got.lock().unwrap().iter().enumerate() {
        assert_eq!(*m, robot_state(k as i64));
    }
    let s = sub.stats();
    assert_eq!((s.received, s.delivered, s.decode_errors()), (5, 5, 0));
}

/// Exact names are escaped for liblcm's regex; regex subscriptions see
/// every matching channel and report which one.
#[test]
fn exact_and_regex_subscriptions() {
    let mut lcm = Lcm::new(Some("memq://")).unwrap();
    let seen = Arc::new(Mutex::new(Vec::<String>::new()));
    let s1 = seen.clone();
    let exact = lcm
        .subscribe_raw("A.B", move |info, _| {
            s1.lock().unwrap().push(format!("exact {}", info.channel))
        })
        .unwrap();
    let s2 = seen.clone();
    let regex = lcm
        .subscribe_raw_regex("A.B|C_.*", move |info, _| {
            s2.lock().unwrap().push(format!("regex {}", info.channel))
        })
        .unwrap();
    for ch in ["A.B", "AxB", "C_1", "C", "XA.B"] {
        lcm.publish_raw(ch, b"x").unwrap();
    }
    lcm.handle_pending().unwrap();
    let seen = seen.lock().unwrap().clone();
    assert_eq!(seen, ["exact A.B", "regex A.B", "regex AxB", "regex C_1"]);
    assert_eq!(exact.stats().received, 1);
    assert_eq!(regex.stats().received, 3);
}

#[test]
fn unsubscribe_stops_delivery() {
    let mut lcm = Lcm::new(Some("memq://")).unwrap();
    let (sub, got) = collect::<process_status_t>(&mut lcm, "PROCESS_STATUS");
    lcm.publish("PROCESS_STATUS", &process_status_t::default())
        .unwrap();
    assert_eq!(lcm.handle_pending().unwrap(), 1);
    lcm.unsubscribe(&sub).unwrap();
    assert!(matches!(
        lcm.unsubscribe(&sub),
        Err(Error::UnknownSubscription(_))
    ));
    lcm.publish("PROCESS_STATUS", &process_status_t::default())
        .unwrap();
    lcm.handle_pending().unwrap();
    assert_eq!(got.lock().unwrap().len(), 1);
    assert_eq!(sub.stats().received, 1);
}

/// A timeout returns false; the fileno becomes readable when a message waits.
#[test]
fn handle_timeout_and_fileno() {
    let mut lcm = Lcm::new(Some(&url(17204))).unwrap();
    let (_sub, got) = collect::<process_status_t>(&mut lcm, "PROCESS_STATUS");
    assert!(!lcm.handle_timeout(Duration::from_millis(30)).unwrap());
    assert!(!lcm.handle_timeout(Duration::from_micros(300)).unwrap());
    lcm.publish("PROCESS_STATUS", &process_status_t::default())
        .unwrap();
    let mut pfd = libc::pollfd {
        fd: lcm.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: one valid pollfd.
    let rc = unsafe { libc::poll(&mut pfd, 1, 5000) };
    assert_eq!(rc, 1, "fileno did not become readable");
    assert!(lcm.handle_timeout(Duration::ZERO).unwrap());
    assert_eq!(got.lock().unwrap().len(), 1);
}

/// Malformed and foreign packets on a typed subscription are counted by
/// kind; valid messages around them still arrive, in order.
#[test]
fn malformed_packets_are_counted_and_the_subscriber_keeps_working() {
    let mut lcm = Lcm::new(Some(&url(17201))).unwrap();
    let (sub, got) = collect::<robot_state_t>(&mut lcm, "EST_ROBOT_STATE");
    let good = robot_state(7).encode().unwrap();
    // num_joints (int16) follows utime 8 + pose 56 + twist 48, after the fingerprint.
    let num_joints_at = 8 + 8 + 7 * 8 + 6 * 8;
    assert_eq!(
        &good[num_joints_at..num_joints_at + 2],
        &30i16.to_be_bytes()
    );
    let mut oversized = good.clone();
    oversized[num_joints_at..num_joints_at + 2].copy_from_slice(&i16::MAX.to_be_bytes());
    let mut negative = good.clone();
    negative[num_joints_at..num_joints_at + 2].copy_from_slice(&(-3i16).to_be_bytes());
    let mut trailing = good.clone();
    trailing.push(0);
    let foreign = process_status_t::default().encode().unwrap();
    let random: Vec<u8> = (0..500u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let bad_malformed: Vec<Vec<u8>> = vec![
        vec![],
        good[..5].to_vec(),
        good[..good.len() - 1].to_vec(),
        good[..good.len() / 2].to_vec(),
        oversized,
        negative,
        trailing,
    ];
    let bad_foreign: Vec<Vec<u8>> = vec![foreign, random];
    lcm.publish("EST_ROBOT_STATE", &robot_state(1)).unwrap();
    for b in bad_malformed.iter().chain(&bad_foreign) {
        lcm.publish_raw("EST_ROBOT_STATE", b).unwrap();
    }
    lcm.publish("EST_ROBOT_STATE", &robot_state(2)).unwrap();
    let total = (2 + bad_malformed.len() + bad_foreign.len()) as u64;
    assert!(
        wait_until(WAIT, || {
            lcm.handle_timeout(POLL).unwrap();
            sub.stats().received == total
        }),
        "received {:?}",
        sub.stats()
    );
    let s = sub.stats();
    assert_eq!(s.delivered, 2);
    assert_eq!(s.malformed, bad_malformed.len() as u64, "{s:?}");
    assert_eq!(s.wrong_fingerprint, bad_foreign.len() as u64, "{s:?}");
    assert_eq!(*got.lock().unwrap(), [robot_state(1), robot_state(2)]);
}

/// A handler that panics is caught (no unwinding into C) and counted; the
/// same subscription keeps receiving.
#[test]
fn panicking_handler_is_contained() {
    let mut lcm = Lcm::new(Some("memq://")).unwrap();
    let got = Arc::new(Mutex::new(Vec::new()));
    let sink = got.clone();
    let sub = lcm
        .subscribe("PROCESS_STATUS", move |_, m: process_status_t| {
            if m.ticks == 1 {
                panic!("handler bug on tick 1");
            }
            sink.lock().unwrap().push(m.ticks);
        })
        .unwrap();
    for ticks in 0..3 {
        let m = process_status_t {
            ticks,
            ..Default::default()
        };
        lcm.publish("PROCESS_STATUS", &m).unwrap();
    }
    assert_eq!(lcm.handle_pending().unwrap(), 3);
    assert_eq!(*got.lock().unwrap(), [0, 2]);
    let s = sub.stats();
    assert_eq!((s.received, s.delivered, s.handler_panics), (3, 2, 1));
}

/// Messages far over one datagram (liblcm fragments them) arrive intact.
#[test]
fn fragmented_messages_arrive_intact() {
    let mut lcm = Lcm::new(Some(&url(17202))).unwrap();
    let (sub, got) = collect::<terrain_map_t>(&mut lcm, "TERRAIN_MAP");
    let raw_got = Arc::new(Mutex::new(Vec::<Vec<u8>>::new()));
    let raw_sink = raw_got.clone();
    lcm.subscribe_raw("BLOB", move |_, d| {
        raw_sink.lock().unwrap().push(d.to_vec())
    })
    .unwrap();

    let mut map = terrain_map_t {
        utime: 5,
        map_id: 9,
        ..Default::default()
    };
    for id in 0..1500 {
        let n = 8 + id % 9;
        map.surfaces.push(surface_t {
            id,
            num_vertices: n,
            vertices: (0..n)
                .map(|v| [id as f64 + v as f64 * 0.5, -(v as f64) * 1e-3])
                .collect(),
            ..Default::default()
        });
    }
    map.num_surfaces = map.surfaces.len() as i32;
    let size = map.encode().unwrap().len();
    assert!(size > 4 * 65_536, "test message is only {size} bytes");
    let blob: Vec<u8> = (0..200_000u32).map(|i| (i ^ (i >> 8)) as u8).collect();

    lcm.publish("TERRAIN_MAP", &map).unwrap();
    assert!(wait_until(WAIT, || {
        lcm.handle_timeout(POLL).unwrap();
        !got.lock().unwrap().is_empty()
    }));
    lcm.publish_raw("BLOB", &blob).unwrap();
    assert!(wait_until(WAIT, || {
        lcm.handle_timeout(POLL).unwrap();
        !raw_got.lock().unwrap().is_empty()
    }));
    assert_eq!(got.lock().unwrap()[0], map);
    assert_eq!(raw_got.lock().unwrap()[0], blob);
    assert_eq!(sub.stats().decode_errors(), 0);
}

/// Under a burst that arrives while nobody handles, keep-latest delivers the
/// newest message; liblcm's own queue (default 30) keeps the oldest.
#[test]
fn keep_latest_keeps_the_newest_under_a_burst() {
    const BURST: i64 = 200;
    let mut rx_lcm = Lcm::new(Some(&url(17203))).unwrap();
    let (latest_sub, latest) = rx_lcm
        .subscribe_channel::<process_status_t>("PROCESS_STATUS", Delivery::KeepLatest)
        .unwrap();
    let (queue_sub, queue) = rx_lcm
        .subscribe_channel::<process_status_t>("PROCESS_STATUS", Delivery::Queue(8))
        .unwrap();
    let (plain_sub, plain) = collect::<process_status_t>(&mut rx_lcm, "PROCESS_STATUS");

    let tx = Lcm::new(Some(&url(17203))).unwrap();
    for ticks in 0..BURST {
        tx.publish(
            "PROCESS_STATUS",
            &process_status_t {
                ticks,
                ..Default::default()
            },
        )
        .unwrap();
    }
    // liblcm's receive thread queues the burst meanwhile; nothing is dispatched yet.
    std::thread::sleep(Duration::from_millis(300));
    let dispatched = rx_lcm.handle_pending().unwrap();
    assert!(
        dispatched >= BURST as usize,
        "only {dispatched} packets queued"
    );

    let newest = latest.try_recv().expect("keep-latest has a message");
    assert_eq!(
        newest.msg.ticks,
        BURST - 1,
        "keep-latest must hold the newest"
    );
    assert!(latest.try_recv().is_err(), "keep-latest holds exactly one");
    let s = latest_sub.stats();
    assert_eq!(
        (s.received, s.delivered, s.replaced),
        (BURST as u64, BURST as u64, BURST as u64 - 1)
    );

    // The contrast this mode exists for: liblcm's full queue drops the newest.
    let plain = plain.lock().unwrap();
    assert!(
        plain.len() < BURST as usize,
        "liblcm queued all {} (queue limit gone?)",
        plain.len()
    );
    assert_eq!(
        plain.last().unwrap().ticks,
        plain.len() as i64 - 1,
        "liblcm kept a prefix"
    );
    assert_eq!(plain_sub.stats().received, plain.len() as u64);

    // A bounded queue keeps the first `n` it is offered and counts the rest.
    let q: Vec<i64> = queue.try_iter().map(|r| r.msg.ticks).collect();
    assert_eq!(q, (0..8).collect::<Vec<_>>());
    let s = queue_sub.stats();
    assert_eq!(s.dropped_queue_full, s.received - 8);
}

/// A receive thread fills a keep-latest channel while another thread
/// publishes through a cloned `Publisher`.
#[test]
fn receive_thread_and_publisher_across_threads() {
    let mut lcm = Lcm::new(Some(&url(17205))).unwrap();
    let (_sub, rx) = lcm
        .subscribe_channel::<robot_state_t>("EST_ROBOT_STATE", Delivery::Queue(100))
        .unwrap();
    let publisher = lcm.publisher();
    let rt = ReceiveThread::spawn(lcm, "lcm-rx-test").unwrap();
    let sender = std::thread::spawn(move || {
        for k in 0..20 {
            publisher
                .publish("EST_ROBOT_STATE", &robot_state(k))
                .unwrap();
            std::thread::sleep(Duration::from_millis(2));
        }
    });
    let mut got = Vec::new();
    while got.len() < 20 {
        let r = rx.recv_timeout(WAIT).expect("message within 5 s");
        assert_eq!(&*r.channel, "EST_ROBOT_STATE");
        assert!(
            r.recv_utime > 1_600_000_000_000_000,
            "recv_utime is µs since the epoch"
        );
        got.push(r.msg);
    }
    sender.join().unwrap();
    assert!(rt.is_running());
    let lcm = rt.stop().unwrap();
    assert!(lcm.url().starts_with(&url(17205)), "{}", lcm.url());
    assert_eq!(got, (0..20).map(robot_state).collect::<Vec<_>>());
}

#[test]
fn invalid_channels_and_urls_are_errors() {
    let lcm = Lcm::new(Some("memq://")).unwrap();
    let long = "X".repeat(64);
    assert!(matches!(
        lcm.publish_raw(&long, b""),
        Err(Error::InvalidChannel { .. })
    ));
    assert!(matches!(
        lcm.publish_raw("", b""),
        Err(Error::InvalidChannel { .. })
    ));
    for bad in [
        "udpm://10.0.0.1:7667",
        "udpm://239.255.76.67:0",
        "nope://x",
        "udpm://239.255.76.67:7667?ttl=x",
    ] {
        let e = Lcm::new(Some(bad)).unwrap_err();
        assert!(matches!(e, Error::InvalidUrl { .. }), "{bad}: {e}");
    }
    // liblcm itself refuses (a log that does not exist): a Create error.
    let e = Lcm::new(Some("file:///nonexistent/dir/x.lcmlog")).unwrap_err();
    assert!(matches!(e, Error::Create { .. }), "{e}");
}

/// In a network namespace with no route (a fresh netns: lo down), creation
/// fails and the message names the cause and the fix.
#[test]
fn no_multicast_route_explains_the_fix() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new("unshare")
        .args(["--net", "--"])
        .arg(exe)
        .args(["--exact", "no_route_child", "--ignored", "--nocapture"])
        .env("LCM_NO_ROUTE_CHILD", "1")
        .output()
        .expect("run unshare (util-linux; needs root or user namespaces)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("CHILD-CHECKED"),
        "child did not run:\n{stdout}"
    );
}

#[test]
#[ignore = "run by no_multicast_route_explains_the_fix inside a new network namespace"]
fn no_route_child() {
    if std::env::var_os("LCM_NO_ROUTE_CHILD").is_none() {
        return;
    }
    let e = Lcm::new(Some(&url(17206))).expect_err("no route in a fresh netns");
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, Error::Create { .. }));
    assert!(
        msg.contains("no route to multicast group 239.255.76.67"),
        "{msg}"
    );
    assert!(msg.contains("ip route add 239.255.0.0/16 dev lo"), "{msg}");
    assert!(
        msg.contains("ip link set lo up"),
        "a fresh netns has lo down: {msg}"
    );
    println!("CHILD-CHECKED");
}

/// A flood of bad packets produces one log line per second per
/// subscription, not one per packet; every packet is still counted.
#[test]
fn bad_packet_logging_is_rate_limited() {
    use std::io::Write;

    #[derive(Clone, Default)]
    struct Capture(Arc<Mutex<Vec<u8>>>);
    impl Write for Capture {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let capture = Capture::default();
    let writer = capture.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .finish();
    let mut lcm = Lcm::new(Some("memq://")).unwrap();
    let (sub, got) = collect::<robot_state_t>(&mut lcm, "EST_ROBOT_STATE");
    for i in 0..100u8 {
        lcm.publish_raw("EST_ROBOT_STATE", &[i; 12]).unwrap();
    }
    tracing::subscriber::with_default(subscriber, || {
        assert_eq!(lcm.handle_pending().unwrap(), 100);
    });
    let log = String::from_utf8(capture.0.lock().unwrap().clone()).unwrap();
    let lines: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("does not decode"))
        .collect();
    assert_eq!(lines.len(), 1, "{log}");
    assert!(
        lines[0].contains("WARN") && lines[0].contains("bot_core.robot_state_t"),
        "{}",
        lines[0]
    );
    assert_eq!(sub.stats().wrong_fingerprint, 100);
    assert!(got.lock().unwrap().is_empty());
}

/// The documented thread rules, checked by the compiler.
#[test]
fn thread_traits() {
    fn send<T: Send>() {}
    fn sync<T: Sync>() {}
    send::<Lcm>();
    send::<lcm::Publisher>();
    sync::<lcm::Publisher>();
    send::<ReceiveThread>();
    send::<lcm::Subscription>();
    sync::<lcm::Subscription>();
}

/// `Lcm::new(None)` follows `$LCM_DEFAULT_URL` (checked in a child process,
/// since the environment is process-wide).
#[test]
fn none_url_follows_lcm_default_url() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new(exe)
        .args(["--exact", "default_url_child", "--ignored", "--nocapture"])
        .env("LCM_DEFAULT_URL", url(17207))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "child failed:\n{stdout}");
    assert!(
        stdout.contains("CHILD-CHECKED"),
        "child did not run:\n{stdout}"
    );
}

#[test]
#[ignore = "run by none_url_follows_lcm_default_url with LCM_DEFAULT_URL set"]
fn default_url_child() {
    let Ok(want) = std::env::var("LCM_DEFAULT_URL") else {
        return;
    };
    let mut rx = Lcm::new(None).unwrap();
    assert!(rx.url().starts_with(&want), "{} vs {want}", rx.url());
    let (_sub, got) = collect::<process_status_t>(&mut rx, "PROCESS_STATUS");
    // An explicit URL on the same port reaches it: the env URL was really used.
    let tx = Lcm::new(Some(&want)).unwrap();
    tx.publish(
        "PROCESS_STATUS",
        &process_status_t {
            ticks: 42,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(wait_until(WAIT, || {
        rx.handle_timeout(POLL).unwrap();
        !got.lock().unwrap().is_empty()
    }));
    assert_eq!(got.lock().unwrap()[0].ticks, 42);
    println!("CHILD-CHECKED");
}

/// A `file://...?mode=w` Lcm writes what it publishes as a log (liblcm's
/// file provider); our reader reads it back.
#[test]
fn file_provider_write_mode_makes_a_log() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.lcmlog");
    let mut lcm = Lcm::new(Some(&format!("file://{}?mode=w", path.display()))).unwrap();
    for k in 0..3 {
        lcm.publish("EST_ROBOT_STATE", &robot_state(k)).unwrap();
    }
    assert!(matches!(
        lcm.handle_timeout(POLL),
        Err(Error::Handle { .. })
    ));
    drop(lcm);
    let events = lcm::eventlog::read_log(&path, lcm::eventlog::Recovery::Strict).unwrap();
    let states: Vec<robot_state_t> = events
        .iter()
        .map(|e| robot_state_t::decode(&e.data).unwrap())
        .collect();
    assert_eq!(states, (0..3).map(robot_state).collect::<Vec<_>>());
}

#[test]
fn a_subscription_of_one_lcm_cannot_remove_anothers() {
    let mut a = Lcm::new(Some("memq://")).unwrap();
    let mut b = Lcm::new(Some("memq://")).unwrap();
    let sub_a = a.subscribe_raw("X", |_, _| {}).unwrap();
    let sub_b = b.subscribe_raw("X", |_, _| {}).unwrap();
    assert!(matches!(
        b.unsubscribe(&sub_a),
        Err(Error::UnknownSubscription(_))
    ));
    b.publish_raw("X", b"1").unwrap();
    b.handle_pending().unwrap();
    assert_eq!(sub_b.stats().received, 1);
}
