//! The launcher's walking task: once the controller reports, request a plan
//! to the scenario's goal, commit it, and follow the walk until the robot
//! stands at the end of the plan, falls, or runs out of time. A pure state
//! machine: it is given what arrived and returns what to send.

use std::time::{Duration, Instant};

use lcmtypes::foothold::{
    controller_status_t, footstep_plan_request_t, footstep_plan_t, sim_truth_t,
};

use crate::operator::{commit_check, plan_request, status_name};

#[derive(Clone, Debug, PartialEq)]
pub enum WalkPhase {
    /// Waiting for CONTROLLER_STATUS to settle.
    WaitingForRobot {
        first_status: Option<Instant>,
    },
    Planning {
        request_id: i64,
        /// Sim time of the request [µs].
        request_utime: i64,
        since: Instant,
        attempt: u32,
    },
    Walking {
        plan_id: i64,
        since: Instant,
        steps: usize,
        /// Steps whose swing has finished.
        completed: usize,
        /// The step in swing, if one is.
        swinging: Option<i32>,
    },
    Done(String),
    Failed(String),
}

/// What the task wants sent.
#[derive(Clone, Debug)]
pub enum WalkAction {
    RequestPlan(Box<footstep_plan_request_t>),
    Commit(Box<footstep_plan_t>),
}

/// Settings, with defaults.
#[derive(Clone, Debug)]
pub struct WalkSettings {
    pub goal: [f64; 3],
    /// Let the controller settle this long after its first status.
    pub settle: Duration,
    pub plan_timeout: Duration,
    pub plan_attempts: u32,
    /// Give up if the controller has not taken the plan after this long.
    pub accept_timeout: Duration,
    /// Sim time limit [s] (the scenario's).
    pub time_limit_s: f64,
}

impl WalkSettings {
    pub fn new(goal: [f64; 3], time_limit_s: f64) -> Self {
        WalkSettings {
            goal,
            settle: Duration::from_secs(2),
            // Above the planner's 30 s wall-clock backstop: a loaded machine
            // still gets its answer, timeout or plan.
            plan_timeout: Duration::from_secs(35),
            plan_attempts: 2,
            accept_timeout: Duration::from_secs(10),
            time_limit_s,
        }
    }
}

pub struct WalkTask {
    pub settings: WalkSettings,
    pub phase: WalkPhase,
    plans_rejected_at_commit: i64,
    first_truth_utime: Option<i64>,
}

impl WalkTask {
    pub fn new(settings: WalkSettings) -> Self {
        WalkTask {
            settings,
            phase: WalkPhase::WaitingForRobot { first_status: None },
            plans_rejected_at_commit: 0,
            first_truth_utime: None,
        }
    }

    pub fn finished(&self) -> bool {
        matches!(self.phase, WalkPhase::Done(_) | WalkPhase::Failed(_))
    }

    /// Advance with the latest status and truth and any plan responses.
    pub fn step(
        &mut self,
        now: Instant,
        status: Option<&controller_status_t>,
        truth: Option<&sim_truth_t>,
        responses: &[footstep_plan_t],
    ) -> Vec<WalkAction> {
        let mut out = Vec::new();
        if let Some(t) = truth {
            let t0 = *self.first_truth_utime.get_or_insert(t.utime);
            if !self.finished() {
                if t.fallen {
                    self.phase = WalkPhase::Failed("the robot fell".into());
                    return out;
                }
                let sim_s = (t.utime - t0) as f64 * 1e-6;
                if sim_s > self.settings.time_limit_s {
                    self.phase = WalkPhase::Failed(format!(
                        "time limit of {:.0} s sim time reached",
                        self.settings.time_limit_s
                    ));
                    return out;
                }
            }
        }
        match self.phase.clone() {
            WalkPhase::WaitingForRobot { first_status } => {
                let Some(s) = status else { return out };
                let first = first_status.unwrap_or(now);
                if now.duration_since(first) < self.settings.settle {
                    self.phase = WalkPhase::WaitingForRobot {
                        first_status: Some(first),
                    };
                    return out;
                }
                out.push(self.request(s, now, 1));
            }
            WalkPhase::Planning {
                request_id,
                request_utime,
                since,
                attempt,
            } => {
                if let Some(p) = responses.iter().find(|p| p.request_id == request_id) {
                    match commit_check(p) {
                        Ok(()) => {
                            self.plans_rejected_at_commit =
                                status.map(|s| s.plans_rejected).unwrap_or(0);
                            self.phase = WalkPhase::Walking {
                                plan_id: p.plan_id,
                                since: now,
                                steps: p.steps.len(),
                                completed: 0,
                                swinging: None,
                            };
                            // The plan answers a request made at sim time
                            // `request_utime`: stamp it so (the planner binary
                            // stamps wall time, which the controller's age
                            // check, in sim time, refuses).
                            let mut c = p.clone();
                            c.utime = request_utime;
                            out.push(WalkAction::Commit(Box::new(c)));
                        }
                        Err(e) => {
                            self.phase = WalkPhase::Failed(format!(
                                "planner: {} ({}): {e:#}",
                                status_name(p.status),
                                p.reason
                            ))
                        }
                    }
                } else if now.duration_since(since) > self.settings.plan_timeout {
                    match status {
                        Some(s) if attempt < self.settings.plan_attempts => {
                            out.push(self.request(s, now, attempt + 1))
                        }
                        _ => {
                            self.phase = WalkPhase::Failed(format!(
                                "no plan after {attempt} requests: is the planner running?"
                            ))
                        }
                    }
                }
            }
            WalkPhase::Walking {
                plan_id,
                since,
                steps,
                mut completed,
                mut swinging,
            } => {
                let Some(s) = status else { return out };
                if s.plan_id != plan_id {
                    if s.plans_rejected > self.plans_rejected_at_commit {
                        self.phase = WalkPhase::Failed(format!(
                            "the controller refused plan {plan_id}: {}",
                            s.last_plan_rejection
                        ));
                    } else if now.duration_since(since) > self.settings.accept_timeout {
                        self.phase = WalkPhase::Failed(format!(
                            "the controller did not take plan {plan_id} within {:.0} s",
                            self.settings.accept_timeout.as_secs_f64()
                        ));
                    }
                } else {
                    // The controller counts steps from 0 and sets -1 when done.
                    if swinging.is_some_and(|k| s.step_index != k) {
                        completed += 1;
                        swinging = None;
                    }
                    if s.state == controller_status_t::STATE_SWING && s.step_index >= 0 {
                        swinging = Some(s.step_index);
                    }
                    self.phase =
                        if completed >= steps && s.state == controller_status_t::STATE_STANDING {
                            WalkPhase::Done(format!("walked all {steps} steps of plan {plan_id}"))
                        } else {
                            WalkPhase::Walking {
                                plan_id,
                                since,
                                steps,
                                completed,
                                swinging,
                            }
                        };
                }
            }
            WalkPhase::Done(_) | WalkPhase::Failed(_) => {}
        }
        out
    }

    fn request(&mut self, s: &controller_status_t, now: Instant, attempt: u32) -> WalkAction {
        let feet = [s.feet[0].sole_pose.clone(), s.feet[1].sole_pose.clone()];
        let req = plan_request(s.utime, feet, Some(self.settings.goal), Vec::new());
        self.phase = WalkPhase::Planning {
            request_id: req.request_id,
            request_utime: req.utime,
            since: now,
            attempt,
        };
        WalkAction::RequestPlan(Box::new(req))
    }

    /// Lines for the monitor.
    pub fn progress(
        &self,
        status: Option<&controller_status_t>,
        truth: Option<&sim_truth_t>,
    ) -> Vec<String> {
        let g = self.settings.goal;
        let mut v = vec![match &self.phase {
            WalkPhase::WaitingForRobot { .. } => "waiting for the controller to report".to_string(),
            WalkPhase::Planning {
                request_id,
                attempt,
                ..
            } => {
                format!(
                    "planning to ({:.2}, {:.2}, {:.2}): request {request_id}, attempt {attempt}",
                    g[0], g[1], g[2]
                )
            }
            WalkPhase::Walking {
                plan_id,
                steps,
                completed,
                ..
            } => format!("walking plan {plan_id}: {completed} of {steps} steps done"),
            WalkPhase::Done(r) => format!("done: {r}"),
            WalkPhase::Failed(r) => format!("FAILED: {r}"),
        }];
        if let Some(s) = status {
            v.push(format!(
                "controller {} step {}/{} ICP err {:.3} m{}",
                s.state_name,
                s.step_index,
                s.num_steps,
                (s.icp[0] - s.icp_desired[0]).hypot(s.icp[1] - s.icp_desired[1]),
                if s.lunging { " LUNGING" } else { "" }
            ));
        }
        if let Some(t) = truth {
            v.push(format!(
                "pelvis at ({:.2}, {:.2}, {:.2}) m{}",
                t.pelvis_pose.translation.x,
                t.pelvis_pose.translation.y,
                t.pelvis_pose.translation.z,
                if t.fallen { ", FALLEN" } else { "" }
            ));
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(plan_id: i64, step: i32, state: i8) -> controller_status_t {
        controller_status_t {
            plan_id,
            step_index: step,
            state,
            ..Default::default()
        }
    }

    fn plan_for(req: &footstep_plan_request_t, steps: usize, st: i8) -> footstep_plan_t {
        footstep_plan_t {
            plan_id: 42,
            request_id: req.request_id,
            status: st,
            num_steps: steps as i32,
            steps: (0..steps)
                .map(|i| lcmtypes::foothold::footstep_t {
                    id: i as i32,
                    feasible: true,
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        }
    }

    #[test]
    fn settles_plans_commits_and_finishes_standing() {
        let t0 = Instant::now();
        let mut w = WalkTask::new(WalkSettings::new([1.0, 0.0, 0.0], 30.0));
        let standing = status(0, 0, controller_status_t::STATE_STANDING);
        assert!(w.step(t0, None, None, &[]).is_empty());
        assert!(
            w.step(t0, Some(&standing), None, &[]).is_empty(),
            "settling"
        );
        let a = w.step(t0 + Duration::from_secs(3), Some(&standing), None, &[]);
        let WalkAction::RequestPlan(req) = &a[0] else {
            panic!("{a:?}")
        };
        assert_eq!(req.goal, [1.0, 0.0, 0.0]);
        // A foreign response is ignored, the right one committed.
        let mut foreign = plan_for(req, 4, footstep_plan_t::STATUS_OK);
        foreign.request_id += 1;
        assert!(w
            .step(
                t0 + Duration::from_secs(3),
                Some(&standing),
                None,
                &[foreign]
            )
            .is_empty());
        let p = plan_for(req, 4, footstep_plan_t::STATUS_OK);
        let a = w.step(t0 + Duration::from_secs(4), Some(&standing), None, &[p]);
        assert!(matches!(&a[0], WalkAction::Commit(c) if c.plan_id == 42));
        // Taking the plan, still standing before the first step: not done.
        let taken = status(42, -1, controller_status_t::STATE_STANDING);
        w.step(t0 + Duration::from_secs(4), Some(&taken), None, &[]);
        assert!(!w.finished(), "{:?}", w.phase);
        // As the controller reports it: transfer and swing per step, then
        // -1 in to_standing and standing.
        let mut t = t0 + Duration::from_secs(5);
        for k in 0..4 {
            for st in [
                controller_status_t::STATE_TRANSFER,
                controller_status_t::STATE_SWING,
            ] {
                w.step(t, Some(&status(42, k, st)), None, &[]);
                t += Duration::from_millis(300);
            }
        }
        let to_standing = status(42, -1, controller_status_t::STATE_TO_STANDING);
        w.step(t, Some(&to_standing), None, &[]);
        assert!(!w.finished(), "{:?}", w.phase);
        let end = status(42, -1, controller_status_t::STATE_STANDING);
        w.step(t, Some(&end), None, &[]);
        assert_eq!(
            w.phase,
            WalkPhase::Done("walked all 4 steps of plan 42".into())
        );
    }

    #[test]
    fn refusals_falls_and_time_limits_fail_with_a_reason() {
        let t0 = Instant::now();
        let standing = status(0, 0, controller_status_t::STATE_STANDING);
        let start = |w: &mut WalkTask| {
            w.step(t0, Some(&standing), None, &[]);
            match w
                .step(t0 + Duration::from_secs(3), Some(&standing), None, &[])
                .remove(0)
            {
                WalkAction::RequestPlan(r) => r,
                a => panic!("{a:?}"),
            }
        };
        // The planner finds no path.
        let mut w = WalkTask::new(WalkSettings::new([9.0, 0.0, 0.0], 30.0));
        let req = start(&mut w);
        let mut p = plan_for(&req, 0, footstep_plan_t::STATUS_NO_PATH);
        p.reason = "goal off the map".into();
        assert!(w
            .step(t0 + Duration::from_secs(4), Some(&standing), None, &[p])
            .is_empty());
        assert!(matches!(&w.phase, WalkPhase::Failed(r) if r.contains("goal off the map")));

        // The controller refuses the plan.
        let mut w = WalkTask::new(WalkSettings::new([1.0, 0.0, 0.0], 30.0));
        let req = start(&mut w);
        w.step(
            t0 + Duration::from_secs(4),
            Some(&standing),
            None,
            &[plan_for(&req, 2, 0)],
        );
        let mut refused = standing.clone();
        refused.plans_rejected = 1;
        refused.last_plan_rejection = "stale start feet".into();
        w.step(t0 + Duration::from_secs(5), Some(&refused), None, &[]);
        assert!(matches!(&w.phase, WalkPhase::Failed(r) if r.contains("stale start feet")));

        // A fall, then the time limit on another run.
        let mut w = WalkTask::new(WalkSettings::new([1.0, 0.0, 0.0], 30.0));
        let fallen = sim_truth_t {
            fallen: true,
            ..Default::default()
        };
        w.step(t0, Some(&standing), Some(&fallen), &[]);
        assert_eq!(w.phase, WalkPhase::Failed("the robot fell".into()));
        let mut w = WalkTask::new(WalkSettings::new([1.0, 0.0, 0.0], 5.0));
        w.step(
            t0,
            None,
            Some(&sim_truth_t {
                utime: 1_000_000,
                ..Default::default()
            }),
            &[],
        );
        w.step(
            t0,
            None,
            Some(&sim_truth_t {
                utime: 7_000_000,
                ..Default::default()
            }),
            &[],
        );
        assert!(matches!(&w.phase, WalkPhase::Failed(r) if r.contains("time limit")));
    }
}
