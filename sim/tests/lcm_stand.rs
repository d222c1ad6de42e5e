//! The sim process over LCM: a joint PD hold keeps Atlas standing 10 s of
//! sim time with the pelvis drifting < 1 cm (judged from SIM_TRUTH), and two
//! lockstep runs give identical SIM_TRUTH streams.

use std::collections::BTreeMap;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use lcm::{Delivery, Lcm, Message};
use lcmtypes::foothold::{atlas_state_t, sim_truth_t};
use sim::io::{ATLAS_COMMAND, ATLAS_STATE, SIM_TRUTH};
use sim::pd_hold::{start_posture, PdGains, PdHold};

/// Ports 17400-17499 are this crate's.
fn url(port: u16) -> String {
    format!("udpm://239.255.76.67:{port}?ttl=0")
}

struct Killer(Child);
impl Drop for Killer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Runs the sim binary on `scenario` for `seconds` of sim time under the PD
/// hold (this thread). Returns SIM_TRUTH by utime, encoded, first copy of each.
fn run_stand(port: u16, scenario: &str, seconds: f64) -> BTreeMap<i64, Vec<u8>> {
    let url = url(port);
    let mut lcm = Lcm::new(Some(&url)).expect("LCM opens (route 239.255.0.0/16 on lo?)");
    let (_s1, states) = lcm
        .subscribe_channel::<atlas_state_t>(ATLAS_STATE, Delivery::Queue(100_000))
        .unwrap();
    let (_s2, truths) = lcm
        .subscribe_channel::<sim_truth_t>(SIM_TRUTH, Delivery::Queue(100_000))
        .unwrap();
    let sc = scenario::load(scenario).unwrap();
    let mut pd = PdHold::new(&PdGains::default(), &start_posture(&sc));
    let child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args(["--lcm-url", &url, "--scenario", scenario, "--max-time"])
        .arg(seconds.to_string())
        .args(["--startup-timeout", "30", "--command-timeout", "5"])
        .stdout(Stdio::null())
        .spawn()
        .expect("the sim binary starts");
    let mut child = Killer(child);
    let mut truth = BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(300);
    let mut last_answered = -1i64;
    loop {
        assert!(Instant::now() < deadline, "run did not finish in 300 s");
        lcm.handle_timeout(Duration::from_millis(20)).unwrap();
        while let Ok(r) = states.try_recv() {
            // Answer each tick once (the sim republishes while it waits).
            if r.msg.utime != last_answered {
                lcm.publish(ATLAS_COMMAND, pd.answer(&r.msg)).unwrap();
                last_answered = r.msg.utime;
            }
        }
        while let Ok(r) = truths.try_recv() {
            truth
                .entry(r.msg.utime)
                .or_insert_with(|| r.msg.encode().unwrap());
        }
        if let Some(status) = child.0.try_wait().unwrap() {
            assert!(status.success(), "sim exited with {status}");
            // Collect what is still in flight.
            while lcm.handle_timeout(Duration::from_millis(50)).unwrap() {}
            while let Ok(r) = truths.try_recv() {
                truth
                    .entry(r.msg.utime)
                    .or_insert_with(|| r.msg.encode().unwrap());
            }
            break;
        }
    }
    truth
}

fn decode(bytes: &[u8]) -> sim_truth_t {
    sim_truth_t::decode(bytes).unwrap()
}

#[test]
fn pd_hold_stands_ten_seconds_with_little_drift() {
    let truth = run_stand(17401, "flat", 10.0);
    let ticks = truth.len();
    assert!(ticks >= 10_000, "only {ticks} SIM_TRUTH ticks arrived");
    let first = decode(truth.values().next().unwrap());
    let p0 = first.pelvis_pose.translation;
    let (mut drift, mut last_t) = (0.0f64, 0);
    for (utime, bytes) in &truth {
        let t = decode(bytes);
        assert!(!t.fallen, "fell at {utime} us");
        let p = t.pelvis_pose.translation;
        drift =
            drift.max(((p.x - p0.x).powi(2) + (p.y - p0.y).powi(2) + (p.z - p0.z).powi(2)).sqrt());
        last_t = *utime;
        // Both feet carry the robot on their full soles.
        if *utime > 500_000 {
            for f in &t.feet {
                assert!(
                    f.num_vertices >= 3,
                    "foot polygon {:?} at {utime}",
                    f.vertices
                );
            }
            let weight: f64 = t.feet.iter().map(|f| f.normal_force).sum();
            assert!(
                (weight - 182.42 * 9.81).abs() < 0.1 * 182.42 * 9.81,
                "feet carry {weight} N"
            );
        }
    }
    eprintln!(
        "stand: {ticks} ticks to t = {:.3} s, max pelvis drift {:.2} mm",
        last_t as f64 * 1e-6,
        drift * 1e3
    );
    assert!(last_t >= 10_000_000);
    assert!(drift < 0.01, "pelvis drifted {drift} m");
}

/// Left foot on a 45° edge, right foot on a platform (as in `edge_truth`),
/// written as a scenario file for the sim binary.
fn edge_scenario_file() -> std::path::PathBuf {
    let s = scenario::Scenario::builder("edge-determinism")
        .ground(0.0)
        .line_block("edge", [0.02, 0.5 * 0.223, 0.06], 60f64.to_radians(), 1.0)
        .platform("platform", [-0.3, 0.3], [-0.3, -0.03], 0.06)
        .build()
        .unwrap();
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("foothold-sim-edge-{}.toml", std::process::id()));
    std::fs::write(&path, scenario::to_toml_string(&s).unwrap()).unwrap();
    path
}

#[test]
fn two_lockstep_runs_give_identical_truth() {
    let file = edge_scenario_file();
    let name = file.to_str().unwrap();
    let a = run_stand(17402, name, 2.0);
    let b = run_stand(17403, name, 2.0);
    let _ = std::fs::remove_file(&file);
    assert!(a.len() >= 2000, "run a: {} ticks", a.len());
    assert_eq!(a.len(), b.len(), "different numbers of ticks");
    for ((ta, ma), (tb, mb)) in a.iter().zip(&b) {
        assert_eq!(ta, tb);
        assert!(ma == mb, "SIM_TRUTH differs at utime {ta}");
    }
    // The left foot is on the edge: the stream carries a line contact.
    let last = decode(a.values().last().unwrap());
    eprintln!(
        "edge after 2 s: left {:?}, right {} vertices, fallen {}",
        last.feet[0].vertices, last.feet[1].num_vertices, last.fallen
    );
    assert_eq!(last.feet[0].num_vertices, 2);
    assert!(!last.fallen);
}

/// Real time: the sim keeps the wall-clock pace when the controller stops
/// answering, and counts every tick without a command as a miss.
#[test]
fn real_time_counts_misses_when_the_controller_goes_quiet() {
    let url = url(17404);
    let mut lcm = Lcm::new(Some(&url)).unwrap();
    let (_s1, states) = lcm
        .subscribe_channel::<atlas_state_t>(ATLAS_STATE, Delivery::Queue(100_000))
        .unwrap();
    let (_s2, truths) = lcm
        .subscribe_channel::<sim_truth_t>(SIM_TRUTH, Delivery::Queue(100_000))
        .unwrap();
    let sc = scenario::load("flat").unwrap();
    let mut pd = PdHold::new(&PdGains::default(), &start_posture(&sc));
    let child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args([
            "--lcm-url",
            &url,
            "--scenario",
            "flat",
            "--realtime",
            "--max-time",
            "1.0",
        ])
        .args(["--startup-timeout", "30"])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut child = Killer(child);
    let mut started: Option<Instant> = None;
    let mut last = None;
    let deadline = Instant::now() + Duration::from_secs(60);
    let wall = loop {
        assert!(Instant::now() < deadline, "real-time run did not end");
        lcm.handle_timeout(Duration::from_millis(5)).unwrap();
        while let Ok(r) = states.try_recv() {
            // Answer for the first 0.3 s of sim time, then go quiet.
            if r.msg.utime < 300_000 {
                started.get_or_insert_with(Instant::now);
                lcm.publish(ATLAS_COMMAND, pd.answer(&r.msg)).unwrap();
            }
        }
        while let Ok(r) = truths.try_recv() {
            last = Some(r.msg);
        }
        if let Some(status) = child.0.try_wait().unwrap() {
            assert!(status.success());
            break started.expect("the sim started").elapsed();
        }
    };
    while lcm.handle_timeout(Duration::from_millis(50)).unwrap() {}
    while let Ok(r) = truths.try_recv() {
        last = Some(r.msg);
    }
    let last = last.expect("SIM_TRUTH arrived");
    eprintln!(
        "real time: 1 s of sim in {:.3} s wall, {} misses at utime {}",
        wall.as_secs_f64(),
        last.command_misses,
        last.utime
    );
    // Paced by the wall clock: never faster than real time.
    assert!(
        wall.as_secs_f64() > 0.95,
        "ran ahead of the clock: {wall:?}"
    );
    // At least the 0.7 s without answers were misses (700 ticks).
    assert!(last.command_misses >= 690, "misses {}", last.command_misses);
}

/// TERRAIN_MAP carries the scenario's map error; PROCESS_STATUS comes at start.
#[test]
fn terrain_map_carries_the_map_error() {
    use lcmtypes::foothold::{process_status_t, terrain_map_t};
    let url = url(17405);
    let mut lcm = Lcm::new(Some(&url)).unwrap();
    let (_s1, states) = lcm
        .subscribe_channel::<atlas_state_t>(ATLAS_STATE, Delivery::Queue(100_000))
        .unwrap();
    let (_s2, maps) = lcm
        .subscribe_channel::<terrain_map_t>(sim::io::TERRAIN_MAP, Delivery::Queue(100))
        .unwrap();
    let (_s3, status) = lcm
        .subscribe_channel::<process_status_t>(sim::io::PROCESS_STATUS, Delivery::Queue(100))
        .unwrap();
    let sc = scenario::load("lines-map-error").unwrap();
    let mut pd = PdHold::new(&PdGains::default(), &start_posture(&sc));
    let child = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args([
            "--lcm-url",
            &url,
            "--scenario",
            "lines-map-error",
            "--max-time",
            "0.2",
        ])
        .args(["--startup-timeout", "30"])
        .spawn()
        .unwrap();
    let mut child = Killer(child);
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut last = -1;
    while child.0.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline);
        lcm.handle_timeout(Duration::from_millis(10)).unwrap();
        while let Ok(r) = states.try_recv() {
            if r.msg.utime != last {
                last = r.msg.utime;
                lcm.publish(ATLAS_COMMAND, pd.answer(&r.msg)).unwrap();
            }
        }
    }
    while lcm.handle_timeout(Duration::from_millis(50)).unwrap() {}
    let map = maps.try_recv().expect("a TERRAIN_MAP").msg;
    let published = sc.published_terrain();
    assert_eq!(map.num_objects as usize, published.len());
    // The map's objects differ from the truth exactly where the scenario says.
    let truth_objects = &sc.terrain;
    let moved: Vec<usize> = (0..truth_objects.len())
        .filter(|&i| {
            let p = &map.objects[i].pose.translation;
            let c = truth_objects[i].pose().translation.vector;
            ((p.x - c.x).powi(2) + (p.y - c.y).powi(2) + (p.z - c.z).powi(2)).sqrt() > 1e-6
        })
        .collect();
    // Expected: the objects the scenario's map errors name, by their offsets.
    assert!(!sc.map_errors.is_empty());
    let mut expected_moved = Vec::new();
    for (i, o) in truth_objects.iter().enumerate() {
        let mut offset = [0.0; 3];
        for e in &sc.map_errors {
            assert!(!e.remove && e.rpy == [0.0; 3], "test handles offsets only");
            if e.objects.contains(&o.name) {
                (0..3).for_each(|k| offset[k] += e.offset[k]);
            }
        }
        if offset != [0.0; 3] {
            expected_moved.push(i);
            let p = &map.objects[i].pose.translation;
            let c = o.pose().translation.vector;
            let d = [
                p.x - c.x - offset[0],
                p.y - c.y - offset[1],
                p.z - c.z - offset[2],
            ];
            assert!(
                d.iter().all(|v| v.abs() < 1e-9),
                "{}: map off by {d:?} from the error",
                o.name
            );
        }
    }
    eprintln!(
        "map objects off the truth: {moved:?} of {}",
        truth_objects.len()
    );
    assert_eq!(moved, expected_moved);
    let st = status.try_recv().expect("a PROCESS_STATUS").msg;
    assert_eq!(st.name, "sim");
}
