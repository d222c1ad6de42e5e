//! Figures (PNG, plotters): the plan picture, and from a log the
//! ground-reference-point plot (CoP, CMP, ICP with the detected footholds,
//! as in the paper's figures), ICP error over time, and joint torques against
//! their limits.
//!
//! Text needs a TrueType font: DejaVu Sans from Debian's fonts-dejavu-core
//! (or `$FOOTHOLD_FONT`).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, bail, Context, Result};
use lcm::eventlog::{Event, LogError, LogReader, Recovery};
use lcmtypes::foothold::{
    controller_status_t, footstep_plan_t, footstep_t, sim_truth_t, terrain_map_t,
};
use lcmtypes::Message;
use plotters::prelude::*;

use crate::cli::PlotArgs;
use crate::geometry::{box_top_view, box_top_z, sole_polygon_world, SOLE_OUTLINE};

pub const FONT_PATH: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const FONT: &str = "sans-serif";

/// Register the font once; plotters' text needs it.
pub fn ensure_font() -> Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let path = std::env::var("FOOTHOLD_FONT").unwrap_or_else(|_| FONT_PATH.into());
        let bytes = std::fs::read(&path).map_err(|e| {
            format!("font {path}: {e}; install it with: apt-get install fonts-dejavu-core (or set FOOTHOLD_FONT)")
        })?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font(FONT, FontStyle::Normal, bytes)
            .map_err(|_| format!("font {path} is not a usable TrueType font"))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// Axis ranges with equal scale on x and y for a `w`×`h` plot area.
fn equal_ranges(
    pts: impl Iterator<Item = (f64, f64)>,
    w: f64,
    h: f64,
    margin: f64,
) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts.filter(|p| p.0.is_finite() && p.1.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return ((-1.0, 1.0), (-1.0, 1.0));
    }
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let scale = ((x1 - x0 + 2.0 * margin) / w)
        .max((y1 - y0 + 2.0 * margin) / h)
        .max(1e-6);
    let (hw, hh) = (scale * w / 2.0, scale * h / 2.0);
    ((cx - hw, cx + hw), (cy - hh, cy + hh))
}

fn closed(p: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v = p.to_vec();
    if let Some(&f) = p.first() {
        v.push(f);
    }
    v
}

const LEFT_COLOR: RGBColor = RGBColor(30, 90, 200);
const RIGHT_COLOR: RGBColor = RGBColor(200, 40, 40);

fn side_color(side: i8) -> RGBColor {
    if side == footstep_t::LEFT {
        LEFT_COLOR
    } else {
        RIGHT_COLOR
    }
}

/// Terrain boxes as grey top views, darker when higher.
fn terrain_polygons(t: &terrain_map_t) -> Vec<(Vec<(f64, f64)>, f64)> {
    let mut v: Vec<(Vec<(f64, f64)>, f64)> = t
        .objects
        .iter()
        .filter(|o| o.kind != lcmtypes::foothold::terrain_object_t::KIND_GROUND)
        .map(|o| (box_top_view(&o.pose, o.size), box_top_z(&o.pose, o.size)))
        .collect();
    // Low first, so higher boxes are drawn over them.
    v.sort_by(|a, b| a.1.partial_cmp(&b.1).unwrap_or(std::cmp::Ordering::Equal));
    v
}

/// Plan pictures are this size [pixels].
pub const PLAN_PNG_SIZE: (u32, u32) = (1200, 900);

type PlanCoords = plotters::coord::cartesian::Cartesian2d<
    plotters::coord::types::RangedCoordf64,
    plotters::coord::types::RangedCoordf64,
>;

/// Draw a plan: terrain, start feet, each step's sole outline, and its
/// expected foothold filled (the partial footholds the planner expects).
pub fn plan_png(
    plan: &footstep_plan_t,
    terrain: Option<&terrain_map_t>,
    path: &Path,
) -> Result<()> {
    let root = BitMapBackend::new(path, PLAN_PNG_SIZE).into_drawing_area();
    draw_plan(&root, plan, terrain)?;
    root.present()
        .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
    Ok(())
}

/// Draw a plan on `root`; returns the world-to-pixel mapping.
pub fn draw_plan<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    plan: &footstep_plan_t,
    terrain: Option<&terrain_map_t>,
) -> Result<PlanCoords> {
    ensure_font()?;
    let (w, h) = root.dim_in_pixel();
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for s in &plan.steps {
        pts.extend(sole_polygon_world(&s.sole_pose, &SOLE_OUTLINE));
    }
    for f in &plan.start_feet {
        pts.extend(sole_polygon_world(f, &SOLE_OUTLINE));
    }
    let ((x0, x1), (y0, y1)) =
        equal_ranges(pts.iter().copied(), (w - 100) as f64, (h - 100) as f64, 0.3);
    root.fill(&WHITE).map_err(draw_err)?;
    let title = format!(
        "plan {}: {} steps, {}",
        plan.plan_id,
        plan.steps.len(),
        crate::operator::status_name(plan.status)
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 24))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("x world [m]")
        .y_desc("y world [m]")
        .label_style((FONT, 14))
        .draw()
        .map_err(draw_err)?;
    if let Some(t) = terrain {
        for (poly, z) in terrain_polygons(t) {
            let shade = (215.0 - (z.clamp(-0.5, 0.5) + 0.5) * 100.0) as u8;
            let c = RGBColor(shade, shade, shade);
            chart
                .draw_series(std::iter::once(Polygon::new(poly.clone(), c.filled())))
                .map_err(draw_err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    closed(&poly),
                    BLACK.mix(0.4),
                )))
                .map_err(draw_err)?;
        }
    }
    for f in &plan.start_feet {
        let poly = sole_polygon_world(f, &SOLE_OUTLINE);
        chart
            .draw_series(std::iter::once(PathElement::new(
                closed(&poly),
                BLACK.stroke_width(2),
            )))
            .map_err(draw_err)?;
    }
    for s in &plan.steps {
        let c = side_color(s.side);
        let outline = sole_polygon_world(&s.sole_pose, &SOLE_OUTLINE);
        let fh = sole_polygon_world(&s.sole_pose, &s.expected_foothold.vertices);
        if fh.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    fh.clone(),
                    FOOTHOLD_COLOR.filled(),
                )))
                .map_err(draw_err)?;
        } else if fh.len() == 2 {
            // A line foothold: draw it thick.
            chart
                .draw_series(std::iter::once(PathElement::new(
                    fh.clone(),
                    FOOTHOLD_COLOR.stroke_width(4),
                )))
                .map_err(draw_err)?;
        } else if fh.len() == 1 {
            chart
                .draw_series(std::iter::once(Circle::new(
                    fh[0],
                    5,
                    FOOTHOLD_COLOR.filled(),
                )))
                .map_err(draw_err)?;
        }
        let style = if s.feasible {
            c.stroke_width(2)
        } else {
            MAGENTA.stroke_width(3)
        };
        chart
            .draw_series(std::iter::once(PathElement::new(closed(&outline), style)))
            .map_err(draw_err)?;
        let t = &s.sole_pose.translation;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{}", s.id),
                (t.x - 0.05, t.y),
                (FONT, 14).into_font().color(&c),
            )))
            .map_err(draw_err)?;
    }
    Ok(chart.as_coord_spec().clone())
}

/// Expected footholds in the plan picture.
pub const FOOTHOLD_COLOR: RGBColor = RGBColor(40, 170, 60);

/// What `plot` reads from a log.
#[derive(Default)]
pub struct LogSeries {
    pub status: Vec<controller_status_t>,
    pub truth: Vec<sim_truth_t>,
    pub terrain: Option<terrain_map_t>,
    pub undecodable: u64,
}

/// Read CONTROLLER_STATUS, SIM_TRUTH and TERRAIN_MAP from a log, keeping
/// every `truth_every`-th SIM_TRUTH (they come at up to 1 kHz).
pub fn read_series(path: &Path, truth_every: usize) -> Result<LogSeries> {
    let mut r = LogReader::open(path, Recovery::Resync)
        .with_context(|| format!("opening {}", path.display()))?;
    let mut ev = Event::default();
    let mut s = LogSeries::default();
    let mut truth_seen = 0usize;
    loop {
        match r.read_into(&mut ev) {
            Ok(true) => {}
            Ok(false) | Err(LogError::Truncated { .. }) => break,
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        }
        match ev.channel.as_str() {
            crate::operator::CONTROLLER_STATUS => match controller_status_t::decode(&ev.data) {
                Ok(m) => s.status.push(m),
                Err(_) => s.undecodable += 1,
            },
            crate::operator::SIM_TRUTH => {
                truth_seen += 1;
                if (truth_seen - 1).is_multiple_of(truth_every.max(1)) {
                    match sim_truth_t::decode(&ev.data) {
                        Ok(m) => s.truth.push(m),
                        Err(_) => s.undecodable += 1,
                    }
                }
            }
            crate::operator::TERRAIN_MAP => {
                if let Ok(m) = terrain_map_t::decode(&ev.data) {
                    s.terrain = Some(m);
                }
            }
            _ => {}
        }
    }
    Ok(s)
}

fn draw_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e}")
}

/// The ground reference points in a top view: CoP (measured), desired CMP,
/// ICP and desired ICP of every `every`-th sample, with the controller's
/// footholds (each distinct one drawn once, in world).
pub fn grp_png(s: &LogSeries, every: usize, path: &Path) -> Result<()> {
    ensure_font()?;
    let every = every.max(1);
    let samples: Vec<&controller_status_t> = s.status.iter().step_by(every).collect();
    // Footholds per foot, in world: one at each touchdown and one after
    // each change of the controller's polygon (a crop, a line fit).
    let mut footholds: Vec<(i8, Vec<(f64, f64)>)> = Vec::new();
    let mut last: [Option<Vec<[f64; 2]>>; 2] = [None, None];
    for m in &s.status {
        for (side, f) in m.feet.iter().enumerate() {
            if !f.in_contact || f.current_foothold.vertices.is_empty() {
                last[side] = None;
                continue;
            }
            let v = &f.current_foothold.vertices;
            let changed = last[side].as_ref().is_none_or(|p| {
                p.len() != v.len()
                    || p.iter()
                        .zip(v)
                        .any(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]) > 0.001)
            });
            if changed {
                footholds.push((side as i8, sole_polygon_world(&f.sole_pose, v)));
                last[side] = Some(v.clone());
            }
        }
    }
    let (w, h) = (1200u32, 900u32);
    let pts = samples
        .iter()
        .flat_map(|m| {
            [
                (m.icp[0], m.icp[1]),
                (m.cop[0], m.cop[1]),
                (m.cmp_desired[0], m.cmp_desired[1]),
            ]
        })
        .chain(footholds.iter().flat_map(|(_, p)| p.iter().copied()));
    let ((x0, x1), (y0, y1)) = equal_ranges(pts, (w - 100) as f64, (h - 100) as f64, 0.1);
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "ground reference points ({} samples, every {every}th)",
                samples.len()
            ),
            (FONT, 24),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("x world [m]")
        .y_desc("y world [m]")
        .label_style((FONT, 14))
        .draw()
        .map_err(draw_err)?;
    if let Some(t) = &s.terrain {
        for (poly, _) in terrain_polygons(t) {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    poly,
                    RGBColor(225, 225, 225).filled(),
                )))
                .map_err(draw_err)?;
        }
    }
    for (side, poly) in &footholds {
        let c = side_color(*side);
        let shape = if poly.len() >= 3 {
            closed(poly)
        } else {
            poly.clone()
        };
        chart
            .draw_series(std::iter::once(PathElement::new(
                shape,
                c.mix(0.5).stroke_width(2),
            )))
            .map_err(draw_err)?;
    }
    type Point = fn(&controller_status_t) -> (f64, f64);
    let series: [(&str, RGBColor, Point); 4] = [
        ("CoP", RGBColor(0, 150, 0), |m| (m.cop[0], m.cop[1])),
        ("CMP desired", RGBColor(230, 140, 0), |m| {
            (m.cmp_desired[0], m.cmp_desired[1])
        }),
        ("ICP", RGBColor(20, 20, 160), |m| (m.icp[0], m.icp[1])),
        ("ICP desired", RGBColor(140, 0, 140), |m| {
            (m.icp_desired[0], m.icp_desired[1])
        }),
    ];
    for (name, color, f) in series {
        chart
            .draw_series(samples.iter().map(|m| Circle::new(f(m), 2, color.filled())))
            .map_err(draw_err)?
            .label(name)
            .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(draw_err)?;
    root.present()
        .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
    Ok(())
}

fn time_s(utime: i64, t0: i64) -> f64 {
    (utime - t0) as f64 * 1e-6
}

/// |ICP - ICP desired| over time [m].
pub fn icp_error_png(s: &LogSeries, path: &Path) -> Result<()> {
    ensure_font()?;
    let Some(t0) = s.status.first().map(|m| m.utime) else {
        bail!("no CONTROLLER_STATUS in the log");
    };
    let data: Vec<(f64, f64)> = s
        .status
        .iter()
        .map(|m| {
            (
                time_s(m.utime, t0),
                (m.icp[0] - m.icp_desired[0]).hypot(m.icp[1] - m.icp_desired[1]),
            )
        })
        .filter(|p| p.1.is_finite())
        .collect();
    let tmax = data.last().map(|p| p.0).unwrap_or(1.0).max(1e-3);
    let emax = data.iter().map(|p| p.1).fold(0.0, f64::max).max(1e-3) * 1.1;
    let root = BitMapBackend::new(path, (1200, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("ICP error |icp - icp desired|", (FONT, 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(65)
        .build_cartesian_2d(0.0..tmax, 0.0..emax)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("ICP error [m]")
        .label_style((FONT, 14))
        .draw()
        .map_err(draw_err)?;
    chart
        .draw_series(LineSeries::new(data, RGBColor(20, 20, 160).stroke_width(2)))
        .map_err(draw_err)?;
    // Where the robot lunged, if it did.
    let lunging: Vec<(f64, f64)> = s
        .status
        .iter()
        .filter(|m| m.lunging)
        .map(|m| (time_s(m.utime, t0), 0.0))
        .collect();
    chart
        .draw_series(lunging.into_iter().map(|p| Circle::new(p, 2, RED.filled())))
        .map_err(draw_err)?;
    root.present()
        .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
    Ok(())
}

/// Joint torques from SIM_TRUTH as a fraction of each joint's effort limit:
/// the largest over all joints, and each leg joint's.
pub fn torques_png(s: &LogSeries, path: &Path) -> Result<()> {
    ensure_font()?;
    let Some(t0) = s.truth.first().map(|m| m.utime) else {
        bail!("no SIM_TRUTH in the log");
    };
    let model = model::atlas::model().map_err(|e| anyhow!("loading the Atlas model: {e}"))?;
    let limits: Vec<f64> = model::atlas::joint_limits(&model)
        .iter()
        .map(|l| l.effort)
        .collect();
    let names = model::atlas::JOINT_NAMES;
    let ratio = |m: &sim_truth_t, j: usize| -> f64 {
        match (m.joint_torque.get(j), limits.get(j)) {
            (Some(t), Some(l)) if *l > 0.0 && l.is_finite() => t.abs() / l,
            _ => 0.0,
        }
    };
    let tmax = s
        .truth
        .last()
        .map(|m| time_s(m.utime, t0))
        .unwrap_or(1.0)
        .max(1e-3);
    let root = BitMapBackend::new(path, (1200, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("joint torque / effort limit (SIM_TRUTH)", (FONT, 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..tmax, 0.0..1.2)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("|tau| / limit")
        .label_style((FONT, 14))
        .draw()
        .map_err(draw_err)?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 1.0), (tmax, 1.0)],
            BLACK.stroke_width(2),
        ))
        .map_err(draw_err)?
        .label("limit")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    let palette = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    let legs: Vec<usize> = (0..names.len())
        .filter(|&j| names[j].contains("_leg_"))
        .collect();
    for (k, &j) in legs.iter().enumerate() {
        let color = palette[k % palette.len()];
        let style = if names[j].starts_with('l') {
            color.stroke_width(1)
        } else {
            color.mix(0.5).stroke_width(1)
        };
        chart
            .draw_series(LineSeries::new(
                s.truth.iter().map(|m| (time_s(m.utime, t0), ratio(m, j))),
                style,
            ))
            .map_err(draw_err)?
            .label(names[j])
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
    }
    chart
        .draw_series(LineSeries::new(
            s.truth.iter().map(|m| {
                (
                    time_s(m.utime, t0),
                    (0..names.len()).map(|j| ratio(m, j)).fold(0.0, f64::max),
                )
            }),
            BLACK.mix(0.3).stroke_width(1),
        ))
        .map_err(draw_err)?
        .label("max over all joints")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.6)));
    chart
        .configure_series_labels()
        .label_font((FONT, 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(draw_err)?;
    root.present()
        .map_err(|e| anyhow!("writing {}: {e}", path.display()))?;
    Ok(())
}

/// Draw every figure the log has data for; returns the files written.
pub fn plot_log(log: &Path, out: &Path, every: usize) -> Result<Vec<PathBuf>> {
    let s = read_series(log, 10)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut written = Vec::new();
    if s.status.is_empty() && s.truth.is_empty() {
        bail!(
            "{}: no CONTROLLER_STATUS or SIM_TRUTH to plot{}",
            log.display(),
            if s.undecodable > 0 {
                format!(" ({} messages did not decode)", s.undecodable)
            } else {
                String::new()
            }
        );
    }
    if !s.status.is_empty() {
        let p = out.join("grp.png");
        grp_png(&s, every, &p)?;
        written.push(p);
        let p = out.join("icp_error.png");
        icp_error_png(&s, &p)?;
        written.push(p);
    }
    if !s.truth.is_empty() {
        let p = out.join("torques.png");
        torques_png(&s, &p)?;
        written.push(p);
    }
    Ok(written)
}

pub fn run(args: PlotArgs) -> Result<()> {
    let out = args.out.clone().unwrap_or_else(|| {
        args.log
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    });
    for p in plot_log(&args.log, &out, args.every)? {
        println!("{}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmtypes::bot_core::position_3d_t;
    use lcmtypes::foothold::{foothold_t, terrain_object_t};
    use plotters::coord::CoordTranslate;

    fn pose(x: f64, y: f64) -> position_3d_t {
        let mut p = position_3d_t::default();
        p.translation.x = x;
        p.translation.y = y;
        p.rotation.w = 1.0;
        p
    }

    /// The plan picture puts the expected foothold where the step is: the
    /// pixel at a step's foothold centre is green, one outside the soles is not.
    #[test]
    fn plan_picture_marks_expected_footholds() {
        let steps: Vec<footstep_t> = (0..4)
            .map(|i| footstep_t {
                id: i,
                side: (i % 2) as i8,
                sole_pose: pose(0.3 * (i + 1) as f64, if i % 2 == 0 { 0.11 } else { -0.11 }),
                expected_foothold: foothold_t {
                    kind: foothold_t::KIND_PARTIAL,
                    confidence: 0.5,
                    num_vertices: 4,
                    vertices: vec![[0.0, -0.05], [0.1, -0.05], [0.1, 0.05], [0.0, 0.05]],
                },
                feasible: true,
                ..Default::default()
            })
            .collect();
        let plan = footstep_plan_t {
            num_steps: 4,
            steps,
            start_feet: [pose(0.0, 0.11), pose(0.0, -0.11)],
            ..Default::default()
        };
        let terrain = terrain_map_t {
            num_objects: 1,
            objects: vec![terrain_object_t {
                kind: terrain_object_t::KIND_BLOCK,
                pose: pose(0.6, 0.3),
                size: [0.4, 0.2, 0.15],
                ..Default::default()
            }],
            ..Default::default()
        };
        let (w, h) = PLAN_PNG_SIZE;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        let coords = {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let c = draw_plan(&root, &plan, Some(&terrain)).unwrap();
            root.present().unwrap();
            c
        };
        let px = |x: f64, y: f64| {
            let (u, v) = coords.translate(&(x, y));
            let i = ((v as u32 * w + u as u32) * 3) as usize;
            (buf[i], buf[i + 1], buf[i + 2])
        };
        let g = (FOOTHOLD_COLOR.0, FOOTHOLD_COLOR.1, FOOTHOLD_COLOR.2);
        for st in &plan.steps {
            let t = &st.sole_pose.translation;
            assert_eq!(
                px(t.x + 0.05, t.y),
                g,
                "foothold of step {} drawn at its place",
                st.id
            );
            // The heel is on the sole but outside the expected foothold.
            assert_ne!(px(t.x - 0.06, t.y), g);
        }
        // The block (top z 0.075) is grey, the ground around it white.
        let (r, gg, b) = px(0.6, 0.38);
        assert!(r == gg && gg == b && r < 200, "block shade {r},{gg},{b}");
        assert_eq!(
            px(0.013, 0.437),
            (255, 255, 255),
            "off the grid lines, nothing drawn"
        );
        // FOOTHOLD_KEEP_FIGURES=DIR keeps the picture for a look.
        let keep = std::env::var_os("FOOTHOLD_KEEP_FIGURES").map(std::path::PathBuf::from);
        let dir = keep.clone().unwrap_or_else(std::env::temp_dir);
        let path = dir.join(format!("foothold-plan-{}.png", std::process::id()));
        plan_png(&plan, Some(&terrain), &path).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 5_000);
        if keep.is_none() {
            let _ = std::fs::remove_file(&path);
        }
    }
}
