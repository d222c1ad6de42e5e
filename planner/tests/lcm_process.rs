//! The planner as its own process over LCM (UDP multicast on this machine):
//! malformed and bad requests each get an answer with a reason within the
//! time budget, the process keeps serving, and it plans on the TERRAIN_MAP
//! it received.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use lcm::{Delivery, Lcm, Received};
use lcmtypes::foothold::{footstep_plan_request_t, footstep_plan_t, process_status_t};
use lcmtypes::Message;
use planner::io::{
    foot_to_msg, FOOTSTEP_PLAN_REQUEST, FOOTSTEP_PLAN_RESPONSE, PROCESS_STATUS, TERRAIN_MAP,
};
use planner::request_for_scenario;
use scenario::terrain_map::to_terrain_map;

const URL: &str = "udpm://239.255.76.67:17501?ttl=0";

/// Kills the planner when the test ends, however it ends.
struct Planner(Child);

impl Drop for Planner {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn wait_for<T: Clone>(
    lcm: &mut Lcm,
    rx: &crossbeam_channel::Receiver<Received<T>>,
    within: Duration,
    mut pred: impl FnMut(&T) -> bool,
) -> Option<T> {
    let deadline = Instant::now() + within;
    while Instant::now() < deadline {
        lcm.handle_timeout(Duration::from_millis(20))
            .expect("LCM receive");
        while let Ok(r) = rx.try_recv() {
            if pred(&r.msg) {
                return Some(r.msg);
            }
        }
    }
    None
}

fn request(name: &str, id: i64, goal: [f64; 3], inline: bool) -> footstep_plan_request_t {
    let s = scenario::embedded(name).unwrap();
    let r = request_for_scenario(&s, id).unwrap();
    footstep_plan_request_t {
        request_id: id,
        mode: footstep_plan_request_t::MODE_GOAL,
        start_feet: [foot_to_msg(&r.start_feet[0]), foot_to_msg(&r.start_feet[1])],
        first_side: -1,
        goal,
        terrain_source: if inline {
            footstep_plan_request_t::TERRAIN_INLINE
        } else {
            footstep_plan_request_t::TERRAIN_FROM_MAP
        },
        terrain: if inline {
            to_terrain_map(&s.terrain, 0, 0)
        } else {
            Default::default()
        },
        ..Default::default()
    }
}

#[test]
fn planner_process_answers_every_request_over_lcm_and_keeps_serving() {
    let mut lcm = Lcm::new(Some(URL))
        .expect("LCM over UDP multicast (needs the route 239.255.0.0/16 dev lo)");
    let (_plans_sub, plans) = lcm
        .subscribe_channel::<footstep_plan_t>(FOOTSTEP_PLAN_RESPONSE, Delivery::Queue(256))
        .unwrap();
    let (_status_sub, statuses) = lcm
        .subscribe_channel::<process_status_t>(PROCESS_STATUS, Delivery::Queue(256))
        .unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_planner"))
        .args(["--lcm-url", URL, "--exit-after", "60"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the planner binary");
    let mut planner = Planner(child);

    // Up: its heartbeat arrives, saying it has no map yet.
    let hb = wait_for(&mut lcm, &statuses, Duration::from_secs(10), |s| {
        s.name == "planner"
    })
    .expect("a PROCESS_STATUS from the planner within 10 s");
    assert_eq!(hb.health, process_status_t::HEALTH_WARN, "{}", hb.message);

    // Bad requests, each answered with a reason within the time budget.
    let good = request("lines", 100, [2.85, 0.0, 0.0], true);
    let bytes = good.encode().unwrap();
    let mut empty = request("flat", 3, [1.0, 0.0, 0.0], true);
    empty.terrain = Default::default();
    let cases: Vec<(Vec<u8>, i64, i8, &str)> = vec![
        (
            bytes[..bytes.len() - 9].to_vec(),
            -1,
            footstep_plan_t::STATUS_BAD_REQUEST,
            "malformed",
        ),
        (
            vec![7u8; 40],
            -1,
            footstep_plan_t::STATUS_BAD_REQUEST,
            "malformed",
        ),
        (
            request("flat", 1, [f64::NAN, 0.0, 0.0], true)
                .encode()
                .unwrap(),
            1,
            footstep_plan_t::STATUS_BAD_REQUEST,
            "not finite",
        ),
        (
            request("flat", 2, [1000.0, 0.0, 0.0], true)
                .encode()
                .unwrap(),
            2,
            footstep_plan_t::STATUS_NO_PATH,
            "away",
        ),
        (
            empty.encode().unwrap(),
            3,
            footstep_plan_t::STATUS_START_OFF_TERRAIN,
            "empty",
        ),
    ];
    for (payload, id, status, words) in &cases {
        let sent = Instant::now();
        lcm.publish_raw(FOOTSTEP_PLAN_REQUEST, payload).unwrap();
        let p = wait_for(&mut lcm, &plans, Duration::from_secs(3), |p| {
            p.request_id == *id
        })
        .unwrap_or_else(|| panic!("no answer to request {id} ({words}) within 3 s"));
        let rtt = sent.elapsed().as_secs_f64();
        assert_eq!(p.status, *status, "request {id}: {}", p.reason);
        assert!(
            p.reason.to_lowercase().contains(words),
            "request {id}: {}",
            p.reason
        );
        assert!(
            p.planning_time < 0.5 && rtt < 0.5 + 0.5,
            "request {id}: planned {} s, answered in {rtt} s",
            p.planning_time
        );
        assert!(
            planner.0.try_wait().unwrap().is_none(),
            "the planner died on request {id}"
        );
    }

    // Still serving: a good inline request plans the line walk.
    lcm.publish(FOOTSTEP_PLAN_REQUEST, &good).unwrap();
    let p = wait_for(&mut lcm, &plans, Duration::from_secs(5), |p| {
        p.request_id == 100
    })
    .expect("an answer to the good request");
    assert_eq!(p.status, footstep_plan_t::STATUS_OK, "{}", p.reason);
    assert!(
        p.steps
            .iter()
            .filter(|s| s.expected_foothold.kind == lcmtypes::foothold::foothold_t::KIND_LINE)
            .count()
            >= 4
    );

    // A request on the map's terrain before any map is held for the map, not refused.
    lcm.publish(
        FOOTSTEP_PLAN_REQUEST,
        &request("lines", 4, [2.85, 0.0, 0.0], false),
    )
    .unwrap();
    assert!(
        wait_for(&mut lcm, &plans, Duration::from_secs(1), |p| p.request_id
            == 4)
        .is_none(),
        "a request for the map's terrain was answered before any map"
    );

    // A TERRAIN_MAP arrives: the held request plans on it, and so does a new one.
    let s = scenario::embedded("lines").unwrap();
    let map = to_terrain_map(&s.terrain, 0, 77);
    let mut got_map = None;
    for _ in 0..5 {
        lcm.publish(TERRAIN_MAP, &map).unwrap();
        got_map = wait_for(&mut lcm, &statuses, Duration::from_millis(1500), |s| {
            s.message.starts_with("map 77")
        });
        if got_map.is_some() {
            break;
        }
    }
    let hb = got_map.expect("the planner reports map 77");
    let held = wait_for(&mut lcm, &plans, Duration::from_secs(5), |p| {
        p.request_id == 4
    })
    .expect("an answer to the held request once the map came");
    assert_eq!(held.status, footstep_plan_t::STATUS_OK, "{}", held.reason);
    assert_eq!(hb.health, process_status_t::HEALTH_OK);
    assert!(
        hb.decode_errors >= 2,
        "the malformed requests are counted: {}",
        hb.decode_errors
    );
    lcm.publish(
        FOOTSTEP_PLAN_REQUEST,
        &request("lines", 101, [2.85, 0.0, 0.0], false),
    )
    .unwrap();
    let p = wait_for(&mut lcm, &plans, Duration::from_secs(5), |p| {
        p.request_id == 101
    })
    .expect("an answer on the map");
    assert_eq!(p.status, footstep_plan_t::STATUS_OK, "{}", p.reason);
    assert!(
        planner.0.try_wait().unwrap().is_none(),
        "the planner still runs"
    );

    // A request bigger than one UDP datagram (inline terrain of 600 posts
    // off to the side) is reassembled and answered.
    let mut b = scenario::Scenario::builder("big")
        .ground(0.0)
        .goal(1.0, 0.0, 0.0);
    for i in 0..600 {
        b = b.post(
            &format!("p{i}"),
            [(i % 30) as f64 * 0.1, 3.0 + (i / 30) as f64 * 0.1, 0.3],
        );
    }
    let big = b.build().unwrap();
    let mut m = request("flat", 102, [1.0, 0.0, 0.0], true);
    m.terrain = to_terrain_map(&big.terrain, 0, 0);
    let size = m.encode().unwrap().len();
    assert!(size > 65_536, "request of {size} bytes");
    lcm.publish(FOOTSTEP_PLAN_REQUEST, &m).unwrap();
    let p = wait_for(&mut lcm, &plans, Duration::from_secs(5), |p| {
        p.request_id == 102
    })
    .expect("an answer to the big request");
    assert_eq!(p.status, footstep_plan_t::STATUS_OK, "{}", p.reason);
}

#[test]
fn help_names_the_lcm_url_option() {
    let out = Command::new(env!("CARGO_BIN_EXE_planner"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("--lcm-url") && text.contains("LCM_DEFAULT_URL"),
        "{text}"
    );
}
