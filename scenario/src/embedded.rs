//! The embedded scenarios, built in code (`--list` shows them; `dump` writes
//! any of them as an editable TOML file).
//!
//! Layouts for walking on lines, lines stones and posts put the stones over
//! a pit (a floor 0.5 m down), so there is no full foothold next to them and
//! every step of the section really lands on an edge or a post.

use crate::builder::ScenarioBuilder;
use crate::file::ScenarioError;
use crate::model::{FootholdPrior, Scenario};

/// Nominal distance between the left and right edge lines [m]; the planner's
/// nominal step width, so each sole lands with its edge along its centre line.
pub const LINE_ROW_SPACING: f64 = 0.25;
/// Height of the edges above the start platform [m]: a small step up.
pub const LINE_EDGE_HEIGHT: f64 = 0.06;
/// Where the pit's floor is [m].
pub const PIT_FLOOR_Z: f64 = -0.5;

/// Names and one-line descriptions of the embedded scenarios.
pub const EMBEDDED: [(&str, &str); 8] = [
    ("flat", "flat ground, walk 2 m forward"),
    (
        "lines",
        "two rows of cinder blocks tilted 45 deg, each foot on an edge (paper Fig. 1)",
    ),
    (
        "lines-unknown",
        "`lines`, but the plan expects full footholds: lines must be found by exploration",
    ),
    (
        "lines-map-error",
        "`lines` with the left edge line 2 cm off in the published map",
    ),
    (
        "random-lines",
        "randomly yawed line stones over a pit (seed 7; `random-lines:SEED` for another)",
    ),
    (
        "point",
        "full footholds for the right foot, 2x2 cm posts for the left",
    ),
    ("push", "flat ground walk with a lateral and a forward push"),
    (
        "partial",
        "cinder blocks on their side, crosswise over a pit: each covers 2/3 of the sole",
    ),
];

/// Names of the embedded scenarios.
pub fn names() -> Vec<&'static str> {
    EMBEDDED.iter().map(|(n, _)| *n).collect()
}

/// The seed of a `random-lines:SEED` name (the benchmark's layouts by seed).
fn random_lines_seed(name: &str) -> Option<u64> {
    name.strip_prefix("random-lines:")?.parse().ok()
}

/// An embedded scenario by name; `random-lines:SEED` is `random-lines` laid out from
/// that seed (the plain name uses seed 7).
pub fn embedded(name: &str) -> Result<Scenario, ScenarioError> {
    if let Some(seed) = random_lines_seed(name) {
        return random_lines(seed).and_then(ScenarioBuilder::build);
    }
    match name {
        "flat" => flat(),
        "lines" => lines("lines"),
        "lines-unknown" => lines("lines-unknown").map(|b| b
            .footholds(FootholdPrior::Unknown)
            .description("Two rows of 45 deg cinder blocks; the plan expects full footholds, so the controller must detect the lines.")),
        "lines-map-error" => lines("lines-map-error").map(|b| b
            .map_offset(&["left-0", "left-1", "left-2", "left-3", "left-4"], [0.0, 0.02, 0.0])
            .description("Two rows of 45 deg cinder blocks; the left row is published 2 cm to the left of where it is.")),
        "random-lines" => random_lines(7),
        "point" => point(),
        "push" => push(),
        "partial" => partial(),
        _ => {
            return Err(ScenarioError::UnknownName {
                name: name.to_string(),
                available: names().join(", "),
            })
        }
    }
    .and_then(ScenarioBuilder::build)
}

/// An embedded scenario by name, or else a scenario file by path.
pub fn load(name_or_path: &str) -> Result<Scenario, ScenarioError> {
    if names().contains(&name_or_path) || random_lines_seed(name_or_path).is_some() {
        embedded(name_or_path)
    } else if std::path::Path::new(name_or_path).exists() {
        crate::file::from_file(std::path::Path::new(name_or_path))
    } else {
        Err(ScenarioError::UnknownName {
            name: name_or_path.to_string(),
            available: names().join(", "),
        })
    }
}

fn flat() -> Result<ScenarioBuilder, ScenarioError> {
    Ok(Scenario::builder("flat")
        .description("Flat ground; walk 2 m forward.")
        .ground(0.0)
        .goal(2.0, 0.0, 0.0)
        .expected_steps(10)
        .time_limit(30.0))
}

/// The start and end platforms around a pit section from `x_in` to `x_out`.
fn pit(b: ScenarioBuilder, x_in: f64, x_out: f64) -> ScenarioBuilder {
    b.ground(PIT_FLOOR_Z)
        .platform("start", [-1.0, x_in], [-1.0, 1.0], 0.0)
        .platform("end", [x_out, x_out + 1.5], [-1.0, 1.0], 0.0)
}

/// Two rows of five 45° blocks laid end to end. The edges run along x
/// (the walking direction) at y = ±0.125, the nominal step width, so a sole
/// facing forward lands with the edge along its centre line and gets the
/// longest line the sole allows (0.227 m) and the CoP can move along it.
fn lines(name: &str) -> Result<ScenarioBuilder, ScenarioError> {
    let n = 5;
    let x0 = 0.40;
    let len = crate::builder::CINDER_BLOCK[0];
    let x_out = x0 + n as f64 * len;
    let mut b = pit(Scenario::builder(name), x0, x_out)
        .description(
            "Two rows of cinder blocks tilted 45 deg so each foot lands on an edge (paper Fig. 1).",
        )
        .goal(x_out + 0.45, 0.0, 0.0)
        .expected_steps(14)
        .time_limit(90.0);
    for i in 0..n {
        let x = x0 + (i as f64 + 0.5) * len;
        b = b
            .line_block(
                &format!("left-{i}"),
                [x, 0.5 * LINE_ROW_SPACING, LINE_EDGE_HEIGHT],
                0.0,
                1.0,
            )
            .line_block(
                &format!("right-{i}"),
                [x, -0.5 * LINE_ROW_SPACING, LINE_EDGE_HEIGHT],
                0.0,
                -1.0,
            );
    }
    Ok(b)
}

/// A small deterministic generator (splitmix64), so layouts from a seed do
/// not change with a dependency's version.
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// Randomly yawed line stones over a pit: ten, alternating left and right (issue 7's
/// must-show (b)), each yawed up to ±0.4 rad and jittered a little.
pub fn random_lines(seed: u64) -> Result<ScenarioBuilder, ScenarioError> {
    let mut rng = SplitMix64::new(seed);
    let per_side = 5;
    let spacing = 0.5;
    let x_in = 0.35;
    // The rows start 0.1 m apart and the pit ends 0.3 m past the last stone's centre,
    // so the first and last steps are no longer than those between stones.
    let (x_left, x_right) = (x_in + 0.25, x_in + 0.35);
    let x_out = x_right + spacing * (per_side - 1) as f64 + 0.3;
    let mut b = pit(Scenario::builder("random-lines"), x_in, x_out)
        .description("Randomly yawed line stones (45 deg cinder blocks) over a pit.")
        .seed(seed)
        .goal(x_out + 0.45, 0.0, 0.0)
        .expected_steps(14)
        .time_limit(110.0);
    for i in 0..per_side {
        for (side, sign, x_first) in [("left", 1.0, x_left), ("right", -1.0, x_right)] {
            let x = x_first + spacing * i as f64 + rng.uniform(-0.03, 0.03);
            let y = sign * 0.5 * LINE_ROW_SPACING + rng.uniform(-0.03, 0.03);
            let z = LINE_EDGE_HEIGHT + rng.uniform(-0.02, 0.02);
            let yaw = rng.uniform(-0.4, 0.4);
            let tilt = if rng.uniform(0.0, 1.0) < 0.5 {
                -1.0
            } else {
                1.0
            };
            b = b.line_block(&format!("{side}-{i}"), [x, y, z], yaw, tilt);
        }
    }
    Ok(b)
}

/// The right foot walks on a flat strip (full footholds), the left on 2 x 2
/// cm posts, so full and point footholds alternate (paper §V).
fn point() -> Result<ScenarioBuilder, ScenarioError> {
    let x_in = 0.35;
    let posts = 4;
    let x_out = x_in + 0.4 * posts as f64 + 0.25;
    let mut b = pit(Scenario::builder("point"), x_in, x_out)
        .description("Full footholds alternating with 2x2 cm posts over a pit.")
        .platform(
            "strip",
            [x_in, x_out],
            [-0.5 * LINE_ROW_SPACING - 0.1, -0.5 * LINE_ROW_SPACING + 0.1],
            0.0,
        )
        .goal(x_out + 0.45, 0.0, 0.0)
        .expected_steps(12)
        .time_limit(90.0);
    for i in 0..posts {
        b = b.post(
            &format!("post-{i}"),
            [x_in + 0.25 + 0.4 * i as f64, 0.5 * LINE_ROW_SPACING, 0.0],
        );
    }
    Ok(b)
}

/// Cinder blocks standing on their side (0.15 m of their top along x), one
/// per step: the sole (0.227 m long) always overhangs, so every foothold
/// in the section is partial.
fn partial() -> Result<ScenarioBuilder, ScenarioError> {
    let x_in = 0.35;
    let per_side = 4;
    let x_out = x_in + 0.25 + 0.5 * per_side as f64;
    let mut b = pit(Scenario::builder("partial"), x_in, x_out)
        .description(
            "Cinder blocks on their side, crosswise over a pit; each covers about 2/3 of the sole.",
        )
        .goal(x_out + 0.45, 0.0, 0.0)
        .expected_steps(12)
        .time_limit(90.0);
    for i in 0..per_side {
        for (side, y, dx) in [
            ("left", 0.5 * LINE_ROW_SPACING, 0.25),
            ("right", -0.5 * LINE_ROW_SPACING, 0.5),
        ] {
            let x = x_in + dx + 0.5 * i as f64;
            b = b.object(crate::terrain::TerrainObject {
                name: format!("{side}-{i}"),
                kind: crate::terrain::ObjectKind::Block,
                center: [x, y, -0.20],
                rpy: [0.0; 3],
                size: [0.15, 0.40, 0.40],
            });
        }
    }
    Ok(b)
}

fn push() -> Result<ScenarioBuilder, ScenarioError> {
    Ok(Scenario::builder("push")
        .description(
            "Flat ground walk with a lateral push to the pelvis and a forward push to the chest.",
        )
        .ground(0.0)
        .goal(2.0, 0.0, 0.0)
        .expected_steps(10)
        .push(3.0, "pelvis", [0.0, 300.0, 0.0], [0.0, 0.0, 0.0], 0.1)
        .push(6.0, "utorso", [200.0, 0.0, 0.0], [0.0, 0.0, 0.3], 0.1)
        .time_limit(30.0))
}
