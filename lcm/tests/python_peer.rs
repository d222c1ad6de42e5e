//! Interop with the official Python `lcm` package (PyPI, in the project
//! venv), using lcm-gen's Python classes generated here from the project's
//! `.lcm` files: Rust → Python and Python → Rust over UDP multicast, in
//! separate processes.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::{lcm_gen_python, python, robot_state, url, PY_ROBOT_STATE};
use lcm::{Lcm, Message};
use lcmtypes::bot_core::robot_state_t;
use lcmtypes::foothold::{surface_t, terrain_map_t};

const N: i64 = 20;

/// Python peer scripts; `robot_state(k)` is the same fixture as Rust's.
const PY_SUBSCRIBER: &str = r#"
import json, sys, time
sys.path.insert(0, sys.argv[1])
import lcm
from bot_core import robot_state_t
from foothold import terrain_map_t
url, n, timeout = sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
got = {"state": 0, "map": 0}
def on_state(channel, data):
    m = robot_state_t.decode(data)
    k = (m.utime - 1000000) // 1000
    print(json.dumps({
        "kind": "state", "k": k, "channel": channel,
        "same_bytes_as_python": data == robot_state(k).encode(),
        "reencodes": m.encode() == data,
        "utime": m.utime, "x": m.pose.translation.x, "last_joint": m.joint_name[-1],
        "q3": m.joint_position[3], "fz": m.force_torque.l_foot_force_z,
    }), flush=True)
    got["state"] += 1
def on_map(channel, data):
    m = terrain_map_t.decode(data)
    print(json.dumps({
        "kind": "map", "size": len(data), "num_surfaces": m.num_surfaces,
        "last_vertex": list(m.surfaces[-1].vertices[-1]), "reencodes": m.encode() == data,
    }), flush=True)
    got["map"] += 1
lc = lcm.LCM(url)
lc.subscribe("RUST_TO_PY", on_state)
lc.subscribe("RUST_TO_PY_MAP", on_map)
print(json.dumps({"kind": "ready"}), flush=True)
end = time.time() + timeout
while (got["state"] < n or got["map"] < 1) and time.time() < end:
    lc.handle_timeout(50)
sys.exit(0 if got["state"] == n and got["map"] == 1 else 3)
"#;

const PY_PUBLISHER: &str = r#"
import sys, time
sys.path.insert(0, sys.argv[1])
import lcm
url, n = sys.argv[2], int(sys.argv[3])
lc = lcm.LCM(url)
for k in range(n):
    data = robot_state(k).encode()
    lc.publish("PY_TO_RUST", data)
    print(data.hex(), flush=True)
    time.sleep(0.005)
"#;

fn spawn_python(script: &str, args: &[&str]) -> Child {
    let src = format!("{}\n{}", PY_ROBOT_STATE, script);
    Command::new(python())
        .arg("-c")
        .arg(src)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start python")
}

/// Kills the child if the test fails before waiting on it.
struct Reap(Option<Child>);
impl Drop for Reap {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn terrain_map() -> terrain_map_t {
    let mut map = terrain_map_t {
        utime: 1,
        map_id: 2,
        ..Default::default()
    };
    // ~270 kB: five fragments.
    for id in 0..1200 {
        map.surfaces.push(surface_t {
            id,
            num_vertices: 10,
            vertices: (0..10)
                .map(|v| [id as f64 * 0.01, v as f64 * -0.5])
                .collect(),
            ..Default::default()
        });
    }
    map.num_surfaces = 1200;
    map
}

#[test]
fn python_decodes_what_rust_publishes() {
    let gen = tempfile::tempdir().unwrap();
    lcm_gen_python(gen.path());
    let url = url(17210);
    // The official Python binding takes the URL as given: ask for the receive
    // buffer our `Lcm::new` would pick, so the fragment burst fits.
    let py_url = lcm::with_default_recv_buf(&url);
    let mut child = Reap(Some(spawn_python(
        PY_SUBSCRIBER,
        &[gen.path().to_str().unwrap(), &py_url, &N.to_string(), "10"],
    )));
    let stdout = child.0.as_mut().unwrap().stdout.take().unwrap();
    let lines = Arc::new(Mutex::new(Vec::<serde_like::Line>::new()));
    let reader = {
        let lines = lines.clone();
        std::thread::spawn(move || {
            for l in BufReader::new(stdout).lines().map_while(Result::ok) {
                lines.lock().unwrap().push(serde_like::parse(&l));
            }
        })
    };
    let start = Instant::now();
    while !lines.lock().unwrap().iter().any(|l| l.kind == "ready") {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "python subscriber never got ready"
        );
        if let Some(status) = child.0.as_mut().unwrap().try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(
                child.0.as_mut().unwrap().stderr.as_mut().unwrap(),
                &mut err,
            )
            .unwrap();
            panic!("python subscriber exited early ({status}): {err}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }

    let lcm = Lcm::new(Some(&url)).unwrap();
    let map = terrain_map();
    let map_size = map.encode().unwrap().len();
    assert!(map_size > 65_536 * 2, "map must need fragmenting");
    for k in 0..N {
        lcm.publish("RUST_TO_PY", &robot_state(k)).unwrap();
        std::thread::sleep(Duration::from_millis(5));
    }
    lcm.publish("RUST_TO_PY_MAP", &map).unwrap();

    let mut c = child.0.take().unwrap();
    let status = c.wait().unwrap();
    reader.join().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(c.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(
        status.success(),
        "python subscriber failed ({status}): {err}"
    );

    let lines = lines.lock().unwrap();
    let states: Vec<_> = lines.iter().filter(|l| l.kind == "state").collect();
    assert_eq!(states.len(), N as usize);
    for (k, l) in states.iter().enumerate() {
        let want = robot_state(k as i64);
        assert_eq!(l.int("k"), k as i64, "order or identity");
        assert_eq!(l.str("channel"), "RUST_TO_PY");
        assert!(
            l.bool("same_bytes_as_python"),
            "Rust's bytes differ from lcm-gen Python's for k={k}"
        );
        assert!(l.bool("reencodes"));
        assert_eq!(l.int("utime"), want.utime);
        assert_eq!(l.float("x"), want.pose.translation.x);
        assert_eq!(l.str("last_joint"), want.joint_name[29]);
        assert_eq!(l.float("q3"), want.joint_position[3] as f64);
        assert_eq!(l.float("fz"), want.force_torque.l_foot_force_z as f64);
    }
    let m = lines
        .iter()
        .find(|l| l.kind == "map")
        .expect("python got the fragmented map");
    assert_eq!(m.int("size"), map_size as i64);
    assert_eq!(m.int("num_surfaces"), 1200);
    assert!(m.bool("reencodes"));
    let v = map.surfaces[1199].vertices[9];
    assert_eq!(m.raw("last_vertex"), format!("[{:?}, {:?}]", v[0], v[1]));
}

#[test]
fn rust_decodes_what_python_publishes() {
    let gen = tempfile::tempdir().unwrap();
    lcm_gen_python(gen.path());
    let url = url(17211);
    let mut lcm = Lcm::new(Some(&url)).unwrap();
    let got = Arc::new(Mutex::new(Vec::new()));
    let raw = Arc::new(Mutex::new(Vec::new()));
    let (g, r) = (got.clone(), raw.clone());
    let sub = lcm
        .subscribe("PY_TO_RUST", move |_, m: robot_state_t| {
            g.lock().unwrap().push(m)
        })
        .unwrap();
    lcm.subscribe_raw("PY_TO_RUST", move |_, d| r.lock().unwrap().push(d.to_vec()))
        .unwrap();

    let mut child = Reap(Some(spawn_python(
        PY_PUBLISHER,
        &[gen.path().to_str().unwrap(), &url, &N.to_string()],
    )));
    let end = Instant::now() + Duration::from_secs(20);
    while got.lock().unwrap().len() < N as usize && Instant::now() < end {
        lcm.handle_timeout(Duration::from_millis(20)).unwrap();
    }
    let out = child.0.take().unwrap().wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "python publisher failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let hex: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(hex.len(), N as usize);

    let got = got.lock().unwrap();
    assert_eq!(got.len(), N as usize, "stats {:?}", sub.stats());
    assert_eq!(sub.stats().decode_errors(), 0);
    for (k, m) in got.iter().enumerate() {
        assert_eq!(*m, robot_state(k as i64), "field mismatch at k={k}");
        assert_eq!(
            to_hex(&raw.lock().unwrap()[k]),
            hex[k],
            "bytes on the wire differ from what Python encoded"
        );
        assert_eq!(
            to_hex(&m.encode().unwrap()),
            hex[k],
            "Rust re-encoding differs from Python's"
        );
    }
}

fn to_hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Just enough JSON for the flat objects the peer prints (no serde needed).
mod serde_like {
    #[derive(Debug, Default)]
    pub struct Line {
        pub kind: String,
        fields: Vec<(String, String)>,
    }

    impl Line {
        pub fn raw(&self, k: &str) -> String {
            self.fields
                .iter()
                .find(|(n, _)| n == k)
                .map(|(_, v)| v.clone())
                .unwrap_or_else(|| panic!("no field {k} in {self:?}"))
        }
        pub fn str(&self, k: &str) -> String {
            self.raw(k).trim_matches('"').to_owned()
        }
        pub fn int(&self, k: &str) -> i64 {
            self.raw(k)
                .parse()
                .unwrap_or_else(|_| panic!("{k} not an int in {self:?}"))
        }
        pub fn float(&self, k: &str) -> f64 {
            self.raw(k)
                .parse()
                .unwrap_or_else(|_| panic!("{k} not a float in {self:?}"))
        }
        pub fn bool(&self, k: &str) -> bool {
            self.raw(k) == "true"
        }
    }

    /// Splits `{"a": 1, "b": [1.0, 2.0], "c": "x"}` at top-level commas.
    pub fn parse(line: &str) -> Line {
        let body = line.trim().trim_start_matches('{').trim_end_matches('}');
        let mut parts = Vec::new();
        let (mut depth, mut in_str, mut cur) = (0, false, String::new());
        for ch in body.chars() {
            match ch {
                '"' => in_str = !in_str,
                '[' if !in_str => depth += 1,
                ']' if !in_str => depth -= 1,
                ',' if !in_str && depth == 0 => {
                    parts.push(std::mem::take(&mut cur));
                    continue;
                }
                _ => {}
            }
            cur.push(ch);
        }
        parts.push(cur);
        let mut line = Line::default();
        for p in parts {
            if let Some((k, v)) = p.split_once(':') {
                let (k, v) = (k.trim().trim_matches('"').to_owned(), v.trim().to_owned());
                if k == "kind" {
                    line.kind = v.trim_matches('"').to_owned();
                }
                line.fields.push((k, v));
            }
        }
        line
    }
}
