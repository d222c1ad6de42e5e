//! Planner parameters: defaults first, a few named overrides, checked once.
//!
//! The reach limits are relative to the stance foot, in its frame: a step
//! of the left foot lands at (dx, +width, dyaw) from the right foot.

use scenario::SupportSettings;
use thiserror::Error;

/// A parameter that makes no sense.
#[derive(Debug, Error, PartialEq)]
#[error("bad parameter `{name}`: {reason}")]
pub struct ParameterError {
    pub name: &'static str,
    pub reason: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlannerParameters {
    /// Largest forward reach of the swing foot from the stance foot [m].
    pub max_step_length: f64,
    /// Largest forward reach when the stance or the new foothold is a line or a point
    /// [m]: single support on a line is balanced only through the next step, so the
    /// steps there stay short (with 0.4 m the controller's 0.8 m swings off a line stance
    /// caught the next block).
    pub max_poor_step_length: f64,
    /// The longest swing (foot travel) when the stance foot, the lifting foot or the new
    /// foothold is on a line [m]. Off the last stones of `random-lines` (seed 13), a
    /// 0.69 m swing onto the end platform left the other leg stretched behind, and its
    /// swing landed 11 cm short and behind the ICP.
    pub max_line_swing_length: f64,
    /// Largest backward reach [m].
    pub max_step_back: f64,
    /// Lateral distance between the feet [m].
    pub max_step_width: f64,
    pub min_step_width: f64,
    /// When a goal has no plan within `max_step_width`, the search runs once more with
    /// steps up to this wide [m] (0: it does not). On `random-lines` seed 6 two stones
    /// turned 0.72 rad against each other run 37 cm apart where they start and 13 cm
    /// where they end: no plan within 0.35 m (431 000 expansions), one within 0.40 m
    /// (82 000) and within 0.42 m (17 000). Searching every goal with 0.42 m changed
    /// every seed's plan (one or two steps fewer in most), so it is a second search,
    /// and the other seeds' plans stay as they were. It has `max_expansions` of its own,
    /// within the same `time_budget`.
    pub wide_step_width: f64,
    /// Step width used for the goal feet and the lattice centre [m].
    pub nominal_step_width: f64,
    /// Largest yaw change between the feet [rad].
    pub max_step_yaw: f64,
    /// Largest toe-in between the feet (the swing foot turned towards the stance foot)
    /// [rad]. The hip yaw turns a foot in 0.174 rad at most, and the pelvis faces the
    /// feet's mean yaw, so toe-in uses up both hips' inward range at 0.35 rad; at 0.32 rad
    /// the stance hip stood at its limit and the foot rolled 14° about its line
    /// (`random-lines`).
    pub max_step_toe_in: f64,
    /// Largest height change between the feet [m].
    pub max_step_height: f64,
    /// Nominal swing and transfer (DESIGN §4: 0.6 s and 0.25 s) [s].
    pub swing_time: f64,
    pub transfer_time: f64,
    /// Swing time off a point or line stance (the paper: shorter swings help on a
    /// poor stance); interpolated by stance quality towards `swing_time` [s]. It may be
    /// set longer, for the swing-time ablation. On `lines`, 0.4 s walked 13 of 15 runs
    /// end to end, 0.45 s 5 of 9, 0.6 s 0 of 3 (the partial-footholds benchmark).
    pub fast_swing_time: f64,
    /// Swing apex above the higher of the two footholds [m].
    pub swing_height: f64,
    /// Smallest accepted area foothold [m^2].
    pub min_foothold_area: f64,
    /// Shortest accepted line foothold [m].
    pub min_line_length: f64,
    /// Whether point footholds are accepted at all.
    pub allow_points: bool,
    /// The farthest a line or point foothold may pass from the ankle (the sole origin)
    /// once the sole has slid to centre it [m]: with this model's ankle roll (45 N m) a
    /// foot carrying the weight 2.5 cm beside a line rolled off it at the next lift-off.
    pub max_hinge_ankle_offset: f64,
    /// The farthest a line foothold may end short of the point beside the ankle, along
    /// the line [m]; negative, how far it must reach past that point on both sides. The
    /// search judges a line by where its extension passes the ankle, and stones ending
    /// under the toe (the line from 4.8 cm ahead of the ankle) or the heel saturated the
    /// ankle pitch or roll as the foot took the weight (`random-lines`). At 3 cm, lines
    /// under the front half of the sole only, from 1.3 and 2.9 cm ahead of the ankle,
    /// left the ICP behind the support at touchdown, so exploration was skipped, and the
    /// foot rolled 16 to 26 degrees off the line in the next single support (seeds 30
    /// and 38, session 25). At 0, 49 of seeds 1 to 50 plan (48 at 3 cm: seed 6 plans
    /// now); at -2 cm only 38 do.
    pub max_line_end_gap: f64,
    /// Terrain within this distance of the sole's footprint may not rise more than
    /// `OBSTACLE_RISE_TOLERANCE` (5 mm) above the sole plane [m]. On `random-lines`
    /// (session 26) a toe 8 mm short of the next stone's end, 1.6 cm higher, caught on it
    /// as the swing began and the foot pitched 52° about it (seed 11); a heel 7.5 mm from
    /// the last stone's end, over the end platform's rim, landed on that stone 1.4 cm
    /// short of its target, the foot pitched 17° toe-down, and rolled off (seed 19).
    /// At 2 cm and at 3 cm 47 of seeds 1 to 50 plan within 50 000 expansions (seed 45
    /// needs 63 000, seed 6 more than 150 000; without it 49 plan), 48 within 80 000;
    /// 3 cm also moves the first step onto `lines` off the start platform's middle (its
    /// toe 2.75 cm from the first block).
    pub obstacle_clearance: f64,
    /// How far inside a partial foothold the ankle (the sole origin) must be [m]: with the
    /// heel alone on a platform's rim (the ankle 4 cm past it) the ICP reached the
    /// support's edge as the other foot lifted (`random-lines`). 2 cm made the plan onto
    /// `point` skip a post and turn every foot 0.2 rad to stay within reach (3 of 6 runs
    /// walked it, against 4 of 6 with 0).
    pub min_partial_ankle_margin: f64,
    /// The two footholds of a double support, together, must span this
    /// area [m^2] and this width [m] so the robot can regain balance.
    pub min_double_support_area: f64,
    pub min_double_support_width: f64,
    /// Weighted A*: f = g + w h.
    pub heuristic_weight: f64,
    /// Search budget of one request, in node expansions. Counting expansions, not
    /// seconds, makes a plan the same on a loaded machine as on an idle one: with a
    /// 12 s wall-clock budget, two sessions side by side on two cores ran out on
    /// `random-lines` seeds 2 and 17, which plan within 18 500 expansions. Seed 40 takes
    /// 25 000, seed 9 77 000 (session 25). With `obstacle_clearance` seed 45 takes
    /// 63 000 (session 26); 80 000 take 10 to 13 s on an idle core (seeds 6 and 9).
    pub max_expansions: usize,
    /// Wall-clock backstop for one request [s], for a machine too loaded to finish
    /// `max_expansions` in reasonable time. It stays below the launcher's 35 s wait for
    /// a plan.
    pub time_budget: f64,
    pub max_steps: usize,
    /// Lattice resolution of step positions [m] and yaws [rad].
    pub position_resolution: f64,
    pub yaw_resolution: f64,
    /// Lattice resolution of step widths [m].
    pub width_resolution: f64,
    /// Cost per step, per metre of swing travel, per radian of turning,
    /// for a poor foothold (1 - quality) and per metre of foothold centre
    /// offset from the sole centre.
    pub cost_per_step: f64,
    pub cost_per_metre: f64,
    pub cost_per_radian: f64,
    pub cost_poor_foothold: f64,
    pub cost_off_centre: f64,
    /// Cost of a line foothold shorter than a full line (0.2 m), per unit of
    /// `1 - length / 0.2 m`. On `random-lines` the seeds whose plans had three or four
    /// lines under 12 cm walked end to end less often (41 %) than those with up to two
    /// (69 %). Off by default: at 1 the plans had fewer short lines, but 4 of 20 seeds
    /// ran out of `time_budget` (session 21). The planner's `--short-line-cost`.
    pub cost_short_line: f64,
    /// Cost per radian a step's yaw is off the goal's heading: without it a plan onto
    /// `lines` walked crabwise, every foot turned 11.5° (one turn costs less than two).
    pub cost_off_heading: f64,
    pub support: SupportSettings,
}

impl Default for PlannerParameters {
    fn default() -> Self {
        PlannerParameters {
            max_step_length: 0.40,
            max_poor_step_length: 0.25,
            max_line_swing_length: 0.35,
            max_step_back: 0.15,
            max_step_width: 0.35,
            min_step_width: 0.18,
            wide_step_width: 0.42,
            nominal_step_width: 0.25,
            max_step_yaw: 0.45,
            max_step_toe_in: 0.25,
            max_step_height: 0.25,
            swing_time: 0.6,
            transfer_time: 0.25,
            fast_swing_time: 0.4,
            swing_height: 0.10,
            min_foothold_area: 0.004,
            min_line_length: 0.08,
            allow_points: true,
            max_hinge_ankle_offset: 0.01,
            max_line_end_gap: 0.0,
            obstacle_clearance: 0.02,
            min_partial_ankle_margin: 0.0,
            min_double_support_area: 0.015,
            min_double_support_width: 0.08,
            heuristic_weight: 3.0,
            max_expansions: 80_000,
            time_budget: 30.0,
            max_steps: 60,
            position_resolution: 0.05,
            yaw_resolution: 0.2,
            width_resolution: 0.06,
            cost_per_step: 1.0,
            cost_per_metre: 1.0,
            cost_per_radian: 0.5,
            cost_poor_foothold: 1.0,
            cost_off_centre: 4.0,
            cost_short_line: 0.0,
            cost_off_heading: 0.2,
            support: SupportSettings::default(),
        }
    }
}

impl PlannerParameters {
    /// Checks ranges and consistency; every failure names the parameter.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let bad = |name: &'static str, reason: String| Err(ParameterError { name, reason });
        let positive: [(&'static str, f64); 22] = [
            ("max_step_length", self.max_step_length),
            ("max_poor_step_length", self.max_poor_step_length),
            ("max_line_swing_length", self.max_line_swing_length),
            ("max_step_width", self.max_step_width),
            ("min_step_width", self.min_step_width),
            ("nominal_step_width", self.nominal_step_width),
            ("max_step_yaw", self.max_step_yaw),
            ("max_step_toe_in", self.max_step_toe_in),
            ("max_step_height", self.max_step_height),
            ("swing_time", self.swing_time),
            ("transfer_time", self.transfer_time),
            ("fast_swing_time", self.fast_swing_time),
            ("swing_height", self.swing_height),
            ("min_foothold_area", self.min_foothold_area),
            ("min_line_length", self.min_line_length),
            ("max_hinge_ankle_offset", self.max_hinge_ankle_offset),
            ("heuristic_weight", self.heuristic_weight),
            ("time_budget", self.time_budget),
            ("position_resolution", self.position_resolution),
            ("yaw_resolution", self.yaw_resolution),
            ("width_resolution", self.width_resolution),
            ("support.height_tolerance", self.support.height_tolerance),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, format!("must be positive and finite, got {v}"));
            }
        }
        let non_negative: [(&'static str, f64); 12] = [
            ("max_step_back", self.max_step_back),
            ("wide_step_width", self.wide_step_width),
            ("min_partial_ankle_margin", self.min_partial_ankle_margin),
            ("min_double_support_area", self.min_double_support_area),
            ("min_double_support_width", self.min_double_support_width),
            ("cost_per_step", self.cost_per_step),
            ("cost_per_metre", self.cost_per_metre),
            ("cost_per_radian", self.cost_per_radian),
            ("cost_poor_foothold", self.cost_poor_foothold),
            ("cost_off_centre", self.cost_off_centre),
            ("cost_short_line", self.cost_short_line),
            ("cost_off_heading", self.cost_off_heading),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, format!("must be >= 0 and finite, got {v}"));
            }
        }
        if self.min_step_width > self.max_step_width {
            return bad(
                "min_step_width",
                format!(
                    "{} exceeds max_step_width {}",
                    self.min_step_width, self.max_step_width
                ),
            );
        }
        if !(self.min_step_width..=self.max_step_width).contains(&self.nominal_step_width) {
            return bad(
                "nominal_step_width",
                format!(
                    "{} is outside min_step_width..max_step_width ({}..{})",
                    self.nominal_step_width, self.min_step_width, self.max_step_width
                ),
            );
        }
        if self.max_step_length > 1.5 || self.max_step_width > 1.5 {
            return bad(
                "max_step_length",
                "steps longer than 1.5 m are not walkable".into(),
            );
        }
        if self.wide_step_width > 1.5 {
            return bad(
                "wide_step_width",
                format!(
                    "{} m: steps wider than 1.5 m are not walkable",
                    self.wide_step_width
                ),
            );
        }
        if self.max_step_yaw > std::f64::consts::PI {
            return bad("max_step_yaw", format!("{} exceeds pi", self.max_step_yaw));
        }
        if self.heuristic_weight < 1.0 {
            return bad(
                "heuristic_weight",
                format!("must be >= 1, got {}", self.heuristic_weight),
            );
        }
        if self.time_budget > 60.0 {
            return bad(
                "time_budget",
                format!("{} s exceeds 60 s", self.time_budget),
            );
        }
        if !(self.max_line_end_gap.is_finite() && self.max_line_end_gap >= -0.1) {
            return bad(
                "max_line_end_gap",
                format!(
                    "must be finite and at least -0.1 m (a line reaching 10 cm past the ankle), got {}",
                    self.max_line_end_gap
                ),
            );
        }
        if !(self.obstacle_clearance.is_finite() && (0.0..=0.1).contains(&self.obstacle_clearance))
        {
            return bad(
                "obstacle_clearance",
                format!("must be within 0..0.1 m, got {}", self.obstacle_clearance),
            );
        }
        if self.max_expansions == 0 {
            return bad("max_expansions", "must be at least 1".to_string());
        }
        if self.max_steps == 0 || self.max_steps > 1000 {
            return bad(
                "max_steps",
                format!("must be within 1..1000, got {}", self.max_steps),
            );
        }
        if self.position_resolution > 0.5 * self.max_step_length {
            return bad(
                "position_resolution",
                format!(
                    "{} is coarser than half the step length",
                    self.position_resolution
                ),
            );
        }
        Ok(())
    }
}
