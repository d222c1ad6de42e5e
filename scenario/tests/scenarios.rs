//! Scenario files, the embedded set, and the support-region geometry checked
//! against independent computations (analytic edge clipping and dense
//! point-in-box sampling).

use scenario::polygon::{self, Point2};
use scenario::{
    embedded, from_toml_str, names, support_region, to_toml_string, FootholdKind, ObjectKind,
    ScenarioError, SolePose2, SoleShape, SupportScratch, SupportSettings, TerrainGeometry,
};

#[test]
fn every_embedded_scenario_builds_and_round_trips_through_toml() {
    assert!(names().len() >= 8);
    for name in names() {
        let s = embedded(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        let text = to_toml_string(&s).unwrap();
        let back = from_toml_str(&text).unwrap_or_else(|e| panic!("{name} re-read: {e}\n{text}"));
        assert_eq!(s, back, "{name} changes through TOML");
    }
}

#[test]
fn every_embedded_scenario_starts_and_ends_on_full_footholds() {
    let sole = SoleShape::atlas();
    let settings = SupportSettings::default();
    let mut sc = SupportScratch::default();
    for name in names() {
        let s = embedded(name).unwrap();
        let t = s.geometry();
        for f in s.start_feet_2d() {
            let r = support_region(&t, &sole, &f, &settings, &mut sc);
            assert_eq!(r.kind, FootholdKind::Full, "{name}: start foot {f:?}");
        }
        let g = s.goal.expect("every embedded scenario has a goal");
        for sign in [1.0, -1.0] {
            let f = SolePose2::new(g.x, g.y + sign * 0.125, g.yaw);
            let r = support_region(&t, &sole, &f, &settings, &mut sc);
            assert_eq!(r.kind, FootholdKind::Full, "{name}: goal foot {f:?}");
        }
        let pelvis = s.start_pelvis();
        assert!((pelvis.translation.z - s.robot.pelvis_height).abs() < 1e-9);
    }
}

#[test]
fn unknown_field_is_named_with_its_line() {
    let text = "name = \"x\"\n\n[robot]\nstance_width = 0.25\nstance_widht = 0.3\n";
    let e = from_toml_str(text).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("stance_widht"), "{msg}");
    assert_eq!(e.line(), Some(5), "{msg}");
}

#[test]
fn wrong_type_is_named_with_its_line() {
    let text = "name = \"x\"\n[[terrain]]\nname = \"g\"\nkind = \"ground\"\ncenter = [0, 0, -0.5]\nsize = \"big\"\n";
    let e = from_toml_str(text).unwrap_err();
    assert!(matches!(e, ScenarioError::Parse { .. }));
    assert_eq!(e.line(), Some(6), "{e}");
    let text = "name = \"x\"\n[[terrain]]\nname = \"g\"\nkind = \"lava\"\ncenter = [0, 0, -0.5]\nsize = [1, 1, 1]\n";
    let e = from_toml_str(text).unwrap_err();
    assert!(e.to_string().contains("lava"), "{e}");
    assert_eq!(e.line(), Some(4), "{e}");
}

#[test]
fn invalid_value_is_named_with_its_line() {
    let text = "name = \"x\"\n[[terrain]]\nname = \"a\"\nkind = \"box\"\ncenter = [0, 0, 0]\nsize = [1, 1, 1]\n\n[[terrain]]\nname = \"b\"\nkind = \"post\"\ncenter = [1, 0, 0]\nsize = [0.02, 0.0, 0.5]\n";
    let e = from_toml_str(text).unwrap_err();
    match &e {
        ScenarioError::Invalid { field, line, .. } => {
            assert_eq!(field, "terrain[1].size");
            assert_eq!(*line, Some(12));
        }
        other => panic!("expected Invalid, got {other}"),
    }
    let text = "name = \"x\"\n[[map_error]]\nobjects = [\"nope\"]\noffset = [0, 0.02, 0]\n";
    let e = from_toml_str(text).unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
    assert_eq!(e.line(), Some(3), "{e}");
}

#[test]
fn a_minimal_file_gets_every_default() {
    let s = from_toml_str("name = \"min\"\n").unwrap();
    assert_eq!(s.time_limit, 30.0);
    assert!(s.sensors.enabled && s.sensors.foot_force.std > 0.0);
    assert!(s.goal.is_none() && s.terrain.is_empty());
}

#[test]
fn map_error_moves_only_the_named_blocks() {
    let s = embedded("lines-map-error").unwrap();
    let published = s.published_terrain();
    assert_eq!(published.len(), s.terrain.len());
    for (truth, map) in s.terrain.iter().zip(&published) {
        let d: Vec<f64> = (0..3).map(|i| map.center[i] - truth.center[i]).collect();
        if truth.name.starts_with("left-") {
            assert!((d[1] - 0.02).abs() < 1e-12 && d[0].abs() < 1e-12 && d[2].abs() < 1e-12);
            for i in 0..3 {
                assert!((map.rpy[i] - truth.rpy[i]).abs() < 1e-12);
            }
        } else {
            assert_eq!(truth, map);
        }
    }
}

#[test]
fn random_lines_depend_on_the_seed_only() {
    let a = scenario::embedded::random_lines(3)
        .unwrap()
        .build()
        .unwrap();
    let b = scenario::embedded::random_lines(3)
        .unwrap()
        .build()
        .unwrap();
    let c = scenario::embedded::random_lines(4)
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(a, b);
    assert_ne!(a.terrain, c.terrain);
}

#[test]
fn a_random_lines_seed_can_be_named() {
    let named = scenario::load("random-lines:4").unwrap();
    let built = scenario::embedded::random_lines(4)
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(named, built);
    assert_eq!(
        scenario::load("random-lines").unwrap(),
        scenario::embedded::random_lines(7)
            .unwrap()
            .build()
            .unwrap()
    );
    for bad in ["random-lines:", "random-lines:x", "random-lines:-1"] {
        let e = scenario::load(bad).unwrap_err().to_string();
        assert!(e.contains("unknown scenario"), "{bad}: {e}");
    }
}

/// The top edge of a box: its two highest vertices (world).
fn top_edge(b: &scenario::TerrainBox) -> ([f64; 3], [f64; 3]) {
    let mut v: Vec<[f64; 3]> = b.vertices.iter().map(|p| [p.x, p.y, p.z]).collect();
    v.sort_by(|a, b| b[2].total_cmp(&a[2]));
    (v[0], v[1])
}

/// Liang-Barsky: the part of segment a-b inside an axis-aligned rectangle.
fn clip_segment(a: Point2, b: Point2, x: (f64, f64), y: (f64, f64)) -> Option<(Point2, Point2)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d[0], a[0] - x.0),
        (d[0], x.1 - a[0]),
        (-d[1], a[1] - y.0),
        (d[1], y.1 - a[1]),
    ] {
        if p.abs() < 1e-15 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then(|| {
        (
            [a[0] + t0 * d[0], a[1] + t0 * d[1]],
            [a[0] + t1 * d[0], a[1] + t1 * d[1]],
        )
    })
}

#[test]
fn a_sole_on_a_45_degree_edge_gets_the_edge_segment() {
    let s = embedded("lines").unwrap();
    let t = s.geometry();
    let sole = SoleShape::atlas();
    let settings = SupportSettings::default();
    let mut sc = SupportScratch::default();
    let block = s.object("left-1").unwrap();
    let b = scenario::TerrainBox::new(block.pose(), block.size);
    let (a, e) = top_edge(&b);
    // Edge runs along x at the row's y and the edge height.
    assert!((a[1] - 0.125).abs() < 1e-9 && (e[1] - 0.125).abs() < 1e-9);
    assert!((a[2] - 0.06).abs() < 1e-9 && (e[2] - 0.06).abs() < 1e-9);
    for (dy, yaw) in [(0.0, 0.0), (0.03, 0.0), (-0.02, 0.3), (0.01, -0.5)] {
        let pose = SolePose2::new(block.center[0], 0.125 + dy, yaw);
        let r = support_region(&t, &sole, &pose, &settings, &mut sc);
        assert_eq!(r.kind, FootholdKind::Line, "{dy} {yaw}: {r:?}");
        assert!((r.sole_z - 0.06).abs() < 1e-9);
        // Independent: the edge in the sole frame clipped by the sole rectangle.
        let (p, q) = clip_segment(
            pose.to_sole([a[0], a[1]]),
            pose.to_sole([e[0], e[1]]),
            (-0.0905, 0.1365),
            (-0.0669435, 0.0669435),
        )
        .unwrap();
        let line = r.line_sole.unwrap();
        let d = |u: Point2, v: Point2| ((u[0] - v[0]).powi(2) + (u[1] - v[1]).powi(2)).sqrt();
        let err = (d(line[0], p).max(d(line[1], q))).min(d(line[0], q).max(d(line[1], p)));
        assert!(err < 0.005, "{dy} {yaw}: line {line:?} vs edge {p:?} {q:?}");
    }
}

/// Dense sampling: the fraction of the sole under which some terrain lies
/// within [sole_z - tol, sole_z], by point-in-box tests at several heights.
fn sampled_support(
    t: &TerrainGeometry,
    pose: &SolePose2,
    sole_z: f64,
    tol: f64,
) -> (f64, Vec<Point2>) {
    let h = 0.001;
    let mut count = 0usize;
    let mut pts = Vec::new();
    let mut x = -0.0905 + 0.5 * h;
    while x < 0.1365 {
        let mut y = -0.0669435 + 0.5 * h;
        while y < 0.0669435 {
            let w = pose.to_world([x, y]);
            let hit = (0..=8).any(|k| {
                let z = sole_z - tol + tol * k as f64 / 8.0;
                let p = nalgebra::Point3::new(w[0], w[1], z);
                t.boxes.iter().any(|b| b.contains(&p, 1e-12))
            });
            if hit {
                count += 1;
                pts.push([x, y]);
            }
            y += h;
        }
        x += h;
    }
    (count as f64 * h * h, pts)
}

#[test]
fn support_areas_match_dense_sampling() {
    let sole = SoleShape::atlas();
    let settings = SupportSettings::default();
    let mut sc = SupportScratch::default();
    let mut checked = 0;
    for name in ["flat", "point", "lines"] {
        let s = embedded(name).unwrap();
        let t = s.geometry();
        // A sweep of poses across edges of platforms, the strip and posts.
        let mut rng = scenario::embedded::SplitMix64::new(11);
        for _ in 0..60 {
            let pose = SolePose2::new(
                rng.uniform(0.0, 2.5),
                rng.uniform(-0.3, 0.3),
                rng.uniform(-0.6, 0.6),
            );
            let r = support_region(&t, &sole, &pose, &settings, &mut sc);
            if matches!(r.kind, FootholdKind::Empty | FootholdKind::Line) {
                continue;
            }
            let (area, pts) = sampled_support(&t, &pose, r.sole_z, settings.height_tolerance);
            let reference = if r.objects.len() == 1 {
                area
            } else {
                // Several pieces: the region is their convex hull, whose area
                // 1 mm sampling can only bracket. The hull of
                // the sample centres is a lower bound, that of the samples grown by one
                // sample spacing an upper bound.
                let lower = polygon::area(&polygon::convex_hull(&pts));
                let corners: Vec<Point2> = pts
                    .iter()
                    .flat_map(|p| {
                        [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
                            .map(|d| [p[0] + 0.001 * d[0], p[1] + 0.001 * d[1]])
                    })
                    .collect();
                let upper = polygon::area(&polygon::convex_hull(&corners));
                assert!(
                    lower - 1e-6 <= r.area && r.area <= upper + 1e-6,
                    "{name} {pose:?}: {} not in [{lower}, {upper}]",
                    r.area
                );
                checked += 1;
                continue;
            };
            assert!(
                (r.area - reference).abs() < 1e-4,
                "{name} {pose:?}: region {} m^2 ({:?}) vs sampled {reference} m^2",
                r.area,
                r.kind
            );
            checked += 1;
        }
    }
    assert!(checked > 50, "only {checked} poses had an area foothold");
}

#[test]
fn a_post_gives_a_point_foothold() {
    let s = embedded("point").unwrap();
    let t = s.geometry();
    let post = s
        .terrain
        .iter()
        .find(|o| o.kind == ObjectKind::Post)
        .unwrap();
    let mut sc = SupportScratch::default();
    let pose = SolePose2::new(post.center[0] - 0.02, post.center[1], 0.0);
    let r = support_region(
        &t,
        &SoleShape::atlas(),
        &pose,
        &SupportSettings::default(),
        &mut sc,
    );
    assert_eq!(r.kind, FootholdKind::Point);
    assert!((r.area - 4e-4).abs() < 1e-9);
    let c = polygon::centroid(&r.polygon_sole);
    assert!((c[0] - 0.02).abs() < 1e-9 && c[1].abs() < 1e-9);
}

#[test]
fn a_sole_rim_on_a_45_degree_face_is_no_support() {
    let s = embedded("lines").unwrap();
    let t = s.geometry();
    let block = s.object("left-1").unwrap();
    let mut sc = SupportScratch::default();
    let settings = SupportSettings::default();
    // Beside the edge: the sole's rim rests on the outer face (it would slip).
    let beside = SolePose2::new(block.center[0], 0.125 + 0.10, 0.0);
    let r = support_region(&t, &SoleShape::atlas(), &beside, &settings, &mut sc);
    assert_eq!(r.kind, FootholdKind::Empty, "{r:?}");
    assert!(r.sole_z.is_nan() || r.sole_z < 0.06);
    // Wedged between the rows: both rims on inner faces.
    let wedged = SolePose2::new(block.center[0], 0.0, 0.0);
    let r = support_region(&t, &SoleShape::atlas(), &wedged, &settings, &mut sc);
    assert_eq!(r.kind, FootholdKind::Empty, "{r:?}");
}

#[test]
fn the_cli_lists_dumps_and_checks() {
    let exe = env!("CARGO_BIN_EXE_scenario");
    let out = std::process::Command::new(exe)
        .arg("list")
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    for name in names() {
        assert!(text.contains(name), "{text}");
    }
    let out = std::process::Command::new(exe)
        .args(["dump", "point"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("scenario-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("point.toml");
    std::fs::write(&good, &out.stdout).unwrap();
    let ok = std::process::Command::new(exe)
        .arg("check")
        .arg(&good)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let bad = dir.join("bad.toml");
    let text = String::from_utf8(out.stdout)
        .unwrap()
        .replacen("time_limit", "time_limt", 1);
    std::fs::write(&bad, text).unwrap();
    let err = std::process::Command::new(exe)
        .arg("check")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!err.status.success());
    let msg = String::from_utf8(err.stderr).unwrap();
    assert!(msg.contains("time_limt") && msg.contains("line"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}
