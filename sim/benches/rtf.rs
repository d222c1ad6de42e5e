//! Real-time factor of the sim (issue 4), compared in the same run with
//! PyBullet 3.2.7 stepping the reference Atlas URDF at the same step and
//! solver iterations.
//!
//! 1. in-process: `Sim::step` under a joint PD hold (physics, sensors, truth);
//! 2. the `sim` process in lockstep with `sim-pd-hold` over LCM: both blocking on
//!    the socket; both busy-polling it (`--spin-us`); and the sim blocking while the
//!    controller busy-polls for the next state (how a dedicated-core controller runs);
//! 3. PyBullet: `stepSimulation` under a PD computed in Python.
//!
//! Run: `cargo bench -p sim --bench rtf` (needs the project venv with
//! pybullet==3.2.7: scripts/python-env.sh).

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use sim::pd_hold::{start_posture, PdGains, PdHold};
use sim::step::{Actuation, Sim, SimSettings};

const TICKS: usize = 5000;
/// Busy-poll window of the lockstep process pair: longer than one answer takes.
const PROCESS_SPIN_US: u64 = 300;
/// The controller's busy-poll window when only it polls: longer than a sim tick takes,
/// p99 included, so it never sleeps between states.
const CONTROLLER_SPIN_US: u64 = 1000;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// CPU time of the calling thread [µs]: on a shared machine the wall clock
/// also counts other processes' turns.
fn thread_cpu_us() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime fills ts.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e6 + ts.tv_nsec as f64 * 1e-3
}

/// Median and p99 of per-tick wall time, median CPU time [µs] of the in-process core.
fn in_process(scenario_name: &str) -> (f64, f64, f64, bool) {
    let mut scenario = scenario::load(scenario_name).unwrap();
    scenario.sensors.enabled = true;
    let mut sim = Sim::new(scenario.clone(), SimSettings::default()).unwrap();
    let mut pd = PdHold::new(&PdGains::default(), &start_posture(&scenario));
    let mut times = Vec::with_capacity(TICKS);
    let mut cpu = Vec::with_capacity(TICKS);
    for _ in 0..TICKS {
        let t = Instant::now();
        let c = thread_cpu_us();
        let cmd = pd.answer(&sim.state).clone();
        sim.step(Actuation::Command(&cmd)).unwrap();
        cpu.push(thread_cpu_us() - c);
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    let (m, p99, c) = (
        percentile(&times, 0.5),
        percentile(&times, 0.99),
        percentile(&cpu, 0.5),
    );
    (m, p99, c, sim.truth.fallen)
}

/// Real-time factor and CPU µs per tick of the `sim` process in lockstep with
/// `sim-pd-hold`, both busy-polling `spin_us` for their next message (0: blocking).
/// RTF and CPU per tick [µs] of the sim process, busy-polling `sim_spin_us` for each
/// command, with `sim-pd-hold` busy-polling `pd_spin_us` for each state.
fn process_rtf(scenario: &str, port: u16, sim_spin_us: u64, pd_spin_us: u64) -> (f64, f64) {
    let spin = sim_spin_us.to_string();
    let pd_spin = pd_spin_us.to_string();
    let url = format!("udpm://239.255.76.67:{port}?ttl=0");
    let seconds = TICKS as f64 * 1e-3;
    let sim = Command::new(env!("CARGO_BIN_EXE_sim"))
        .args([
            "--lcm-url",
            &url,
            "--scenario",
            scenario,
            "--startup-timeout",
            "20",
            "--spin-us",
            &spin,
        ])
        .args(["--max-time", &seconds.to_string()])
        .stderr(Stdio::piped())
        .spawn()
        .expect("sim starts");
    std::thread::sleep(Duration::from_millis(200));
    let mut pd = Command::new(env!("CARGO_BIN_EXE_sim-pd-hold"))
        .args(["--lcm-url", &url, "--scenario", scenario, "--idle", "1"])
        .args(["--spin-us", &pd_spin])
        .stderr(Stdio::null())
        .spawn()
        .expect("sim-pd-hold starts");
    let out = sim.wait_with_output().unwrap();
    let _ = pd.wait();
    let text = String::from_utf8_lossy(&out.stderr);
    let field = |key: &str, end: char| {
        text.split(key)
            .nth(1)
            .and_then(|s| s.split(end).next())
            .and_then(|s| s.trim().parse::<f64>().ok())
            .unwrap_or_else(|| panic!("sim did not report {key:?}: {text}"))
    };
    (field("real-time factor ", ')'), field("cpu ", 'u'))
}

const PYBULLET: &str = r#"
import sys, time, pybullet as p
urdf, ticks = sys.argv[1], int(sys.argv[2])
p.connect(p.DIRECT)
p.setGravity(0, 0, -9.81)
p.setPhysicsEngineParameter(fixedTimeStep=0.001, numSolverIterations=50)
ground = p.createCollisionShape(p.GEOM_BOX, halfExtents=[5, 5, 0.05])
p.createMultiBody(0, ground, basePosition=[0, 0, -0.05])
robot = p.loadURDF(urdf, [0, 0, 0.94], useFixedBase=False)
n = p.getNumJoints(robot)
names = [p.getJointInfo(robot, j)[1].decode() for j in range(n)]
target = {"l_leg_hpy": -0.15, "l_leg_kny": 0.3, "l_leg_aky": -0.15, "r_leg_hpy": -0.15,
          "r_leg_kny": 0.3, "r_leg_aky": -0.15, "l_arm_shx": -1.3, "r_arm_shx": 1.3}
q_d = [target.get(nm, 0.0) for nm in names]
def gains(nm):
    if "_leg_ak" in nm: return 5000.0, 10.0
    if "_leg_" in nm or nm.startswith("back_"): return 5000.0, 50.0
    if nm.endswith("wry2"): return 0.0, 0.0
    if "_arm_wr" in nm or nm.startswith("neck"): return 50.0, 1.0
    return 300.0, 5.0
kp, kd = zip(*[gains(nm) for nm in names])
limit = [p.getJointInfo(robot, j)[10] for j in range(n)]
for j in range(n):
    p.resetJointState(robot, j, q_d[j])
p.setJointMotorControlArray(robot, list(range(n)), p.VELOCITY_CONTROL, forces=[0.0] * n)
joints = list(range(n))
step_us, loop_us, cpu_us = [], [], []
for k in range(ticks):
    c0 = time.thread_time()
    t0 = time.perf_counter()
    st = p.getJointStates(robot, joints)
    tau = [max(-limit[j], min(limit[j], kp[j] * (q_d[j] - st[j][0]) - kd[j] * st[j][1])) for j in joints]
    p.setJointMotorControlArray(robot, joints, p.TORQUE_CONTROL, forces=tau)
    t1 = time.perf_counter()
    p.stepSimulation()
    t2 = time.perf_counter()
    cpu_us.append((time.thread_time() - c0) * 1e6)
    step_us.append((t2 - t1) * 1e6)
    loop_us.append((t2 - t0) * 1e6)
z = p.getBasePositionAndOrientation(robot)[0][2]
step_us.sort(); loop_us.sort(); cpu_us.sort()
pick = lambda v, q: v[round((len(v) - 1) * q)]
print(pick(step_us, 0.5), pick(step_us, 0.99), pick(loop_us, 0.5), pick(loop_us, 0.99), pick(cpu_us, 0.5), z)
"#;

/// PyBullet's (stepSimulation median, p99, whole tick median, p99, tick CPU
/// median) [µs] and the final pelvis height [m].
fn pybullet() -> Option<[f64; 6]> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let python = std::env::var_os("FOOTHOLD_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    let urdf = root.join("../shared/reference/atlas_pybullet_data/atlas_v4_with_multisense.urdf");
    let out = Command::new(&python)
        .args(["-c", PYBULLET])
        .arg(&urdf)
        .arg(TICKS.to_string())
        .output();
    let out = match out {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            eprintln!(
                "PyBullet run failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            return None;
        }
        Err(e) => {
            eprintln!(
                "no Python at {} ({e}): run scripts/python-env.sh",
                python.display()
            );
            return None;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let v: Vec<f64> = text
        .split_whitespace()
        .filter_map(|s| s.parse().ok())
        .collect();
    (v.len() == 6).then(|| [v[0], v[1], v[2], v[3], v[4], v[5]])
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` runs it as a smoke test.
    let quick = !std::env::args().any(|a| a == "--bench");
    if quick {
        eprintln!("rtf: run with `cargo bench -p sim --bench rtf`");
        return;
    }
    let py = pybullet();
    match py {
        Some([s50, s99, l50, l99, c50, z]) => println!(
            "pybullet 3.2.7 (reference URDF, flat): stepSimulation median {s50:.0} us p99 {s99:.0} us; \
             whole tick median {l50:.0} us p99 {l99:.0} us (RTF {:.2}), CPU median {c50:.0} us; \
             base z at end {z:.3} m",
            1e3 / l50
        ),
        None => println!("pybullet: not measured (run scripts/python-env.sh)"),
    }
    for (i, scenario) in ["flat", "lines"].iter().enumerate() {
        let (m, p99, cpu, fallen) = in_process(scenario);
        // Median of three runs each: a run is one 5 s sample of a shared machine.
        let process = |sim_spin_us: u64, pd_spin_us: u64| {
            let mut runs: Vec<(f64, f64)> = (0..3)
                .map(|k| {
                    let port = 17480 + 8 * i as u16 + k;
                    process_rtf(scenario, port, sim_spin_us, pd_spin_us)
                })
                .collect();
            runs.sort_by(|a, b| a.0.total_cmp(&b.0));
            runs[1]
        };
        let (rtf, process_cpu) = process(0, 0);
        let (rtf_spin, process_cpu_spin) = process(PROCESS_SPIN_US, PROCESS_SPIN_US);
        let (rtf_polled, process_cpu_polled) = process(0, CONTROLLER_SPIN_US);
        let ratio = |ours: f64, k: usize| {
            py.map(|v| format!("{:.2}", v[k] / ours))
                .unwrap_or("n/a".into())
        };
        println!(
            "sim {scenario:6}: in-process tick median {m:.0} us p99 {p99:.0} us (RTF {:.2}; {}x PyBullet's \
             tick rate), CPU median {cpu:.0} us (RTF {:.2}; {}x PyBullet's){}; \
             sim process lockstep over LCM with sim-pd-hold: blocking RTF {rtf:.2} (CPU {process_cpu:.0} us/tick), \
             both busy-polling {PROCESS_SPIN_US} us RTF {rtf_spin:.2} (CPU {process_cpu_spin:.0} us/tick), \
             sim blocking and the controller busy-polling {CONTROLLER_SPIN_US} us RTF {rtf_polled:.2} \
             (CPU {process_cpu_polled:.0} us/tick)",
            1e3 / m,
            ratio(m, 2),
            1e3 / cpu,
            ratio(cpu, 4),
            if fallen { " FELL" } else { "" }
        );
    }
}
