//! The paper's Fig. 2 for each movement of a plan, as SVG files ([`write_plots`]):
//!
//! * `movement{index}_hand_path.svg`: the palm point's path, top view (x-y) and side view (x-z),
//!   equal scales, start and end marked;
//! * `movement{index}_velocity.svg`: the tangential hand velocity (mm/s) against time, its peaks
//!   marked;
//! * `movement{index}_joints.svg`: the 7 arm joints and the 4 hand joints of the moving arm
//!   (degrees) against time;
//! * `movement{index}_scene.svg`: the robot and the scene at 4 instants (start, 1/3, 2/3, end),
//!   top view and side view: the spheres of both arms and of carried objects as circles, the
//!   objects as the outlines of their ellipsoids' projections, the torso, the table top.
//!
//! Rendered with plotters' SVG backend into a string (text as `<text>` elements: no font files
//! needed) and written with [`crate::files::write_atomic`].

use crate::plan::Plan;
use crate::report::humanlike::{peaks, profile, HandProfile, PEAK_FRACTION, SAMPLES_PER_SEGMENT};
use crate::verify::{parse_plan, MalformedPlan, Mov};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use robot_model::{Arm, Robot, SolidKind};
use std::error::Error;
use std::path::{Path, PathBuf};

/// Why plots could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plan cannot be read.
    #[error(transparent)]
    Malformed(#[from] MalformedPlan),
    /// Drawing failed.
    #[error("drawing `{file}`: {message}")]
    Draw {
        /// The file being drawn.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// Writing a file failed.
    #[error("writing `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

type Res = Result<(), Box<dyn Error>>;
type Drawer<'x> = Box<dyn Fn(&Area) -> Res + 'x>;
/// Circles: centre in W, radius (mm).
type Circles = Vec<([f64; 3], f64)>;
type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

const FONT: &str = "sans-serif";
const CAPTION: u32 = 18;
const X_LABELS: u32 = 45;
const Y_LABELS: u32 = 65;
const MARGIN: u32 = 12;

/// Writes the four plots of every movement into `dir` (created if missing) and returns their
/// paths.
pub fn write_plots(plan: &Plan, robot: &Robot, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let movs = parse_plan(plan)?;
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out = Vec::new();
    for mov in &movs {
        // Both hands' profiles in a movement of both arms (issue 16), the first arm's first.
        let mut p = vec![(
            mov.arm.key().to_string(),
            profile(mov, robot, SAMPLES_PER_SEGMENT),
        )];
        if let Some(second) = mov.second_view() {
            p.push((
                second.arm.key().to_string(),
                profile(&second, robot, SAMPLES_PER_SEGMENT),
            ));
        }
        let title = format!("Movement {} ({})", mov.index, mov.name);
        let plots: [(&str, (u32, u32), Drawer); 4] = [
            (
                "hand_path",
                (1200, 620),
                Box::new(|a| hand_path(a, &title, &p)),
            ),
            (
                "velocity",
                (900, 520),
                Box::new(|a| velocity(a, &title, &p)),
            ),
            (
                "joints",
                (1100, 620),
                Box::new(|a| joints(a, &title, &p[0].1)),
            ),
            (
                "scene",
                (1600, 860),
                Box::new(|a| scene(a, &title, mov, robot, plan.table_height)),
            ),
        ];
        for (kind, size, draw) in plots {
            let name = format!("movement{}_{kind}.svg", mov.index);
            let svg = render(size, |a| draw(a)).map_err(|e| PlotError::Draw {
                file: name.clone(),
                message: e.to_string(),
            })?;
            let path = dir.join(&name);
            crate::files::write_atomic(&path, svg.as_bytes()).map_err(|source| PlotError::Io {
                path: path.clone(),
                source,
            })?;
            out.push(path);
        }
    }
    Ok(out)
}

fn render(size: (u32, u32), draw: impl FnOnce(&Area) -> Res) -> Result<String, Box<dyn Error>> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(s)
}

/// `[min, max]` of `v`, padded by 5% (and at least 1 wide).
fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = (0.05 * (hi - lo)).max(0.5);
    (lo - pad, hi + pad)
}

/// Widens `xr` or `yr` so that one mm is as long on both axes of a panel of `px` pixels.
fn equal_aspect(xr: (f64, f64), yr: (f64, f64), px: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let w = (px.0.saturating_sub(Y_LABELS + 2 * MARGIN)).max(10) as f64;
    let h = (px.1.saturating_sub(X_LABELS + 2 * MARGIN + CAPTION + 10)).max(10) as f64;
    let s = ((xr.1 - xr.0) / w).max((yr.1 - yr.0) / h);
    let grow = |r: (f64, f64), len: f64| {
        let c = 0.5 * (r.0 + r.1);
        (c - 0.5 * s * len, c + 0.5 * s * len)
    };
    (grow(xr, w), grow(yr, h))
}

fn panel<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    xr: (f64, f64),
    yr: (f64, f64),
    labels: (&str, &str),
) -> Result<Chart<'a, 'b>, Box<dyn Error>> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, CAPTION))
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .x_desc(labels.0)
        .y_desc(labels.1)
        .x_labels(8)
        .y_labels(8)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    Ok(chart)
}

/// Colours of the first and the second hand's curves.
const HAND_COLOURS: [RGBColor; 2] = [BLUE, RGBColor(200, 30, 30)];

/// A curve's label: the hand's, where there are two.
fn hand_label(what: &str, arm: &str, hands: usize) -> String {
    if hands > 1 {
        format!("{what} ({arm} hand)")
    } else {
        what.to_string()
    }
}

fn hand_path(root: &Area, title: &str, hands: &[(String, HandProfile)]) -> Res {
    let root = root.titled(&format!("{title}: hand path (palm point H)"), (FONT, 22))?;
    let halves = root.split_evenly((1, 2));
    for (area, (b, view)) in halves
        .iter()
        .zip([(1, "top view (x-y)"), (2, "side view (x-z)")])
    {
        let axis = ["x (mm)", "y (mm)", "z (mm)"];
        let curves: Vec<Vec<(f64, f64)>> = hands
            .iter()
            .map(|(_, p)| p.positions.iter().map(|q| (q[0], q[b])).collect())
            .collect();
        let (xr, yr) = equal_aspect(
            range(curves.iter().flatten().map(|q| q.0)),
            range(curves.iter().flatten().map(|q| q.1)),
            area.dim_in_pixel(),
        );
        let mut chart = panel(area, view, xr, yr, (axis[0], axis[b]))?;
        for (k, ((arm, _), pts)) in hands.iter().zip(&curves).enumerate() {
            let colour = HAND_COLOURS[k % 2];
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))?
                .label(hand_label("path", arm, hands.len()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        for (k, pts) in curves.iter().enumerate() {
            let (Some(&s), Some(&e)) = (pts.first(), pts.last()) else {
                continue;
            };
            let start = chart.draw_series([Circle::new(s, 6, GREEN.filled())])?;
            if k == 0 {
                start
                    .label("start")
                    .legend(|(x, y)| Circle::new((x + 10, y), 5, GREEN.filled()));
            }
            let end = chart.draw_series([TriangleMarker::new(e, 8, RED.filled())])?;
            if k == 0 {
                end.label("end")
                    .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, RED.filled()));
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

fn velocity(root: &Area, title: &str, hands: &[(String, HandProfile)]) -> Res {
    let t1 = hands
        .iter()
        .filter_map(|(_, p)| p.times.last().copied())
        .fold(1e-9, f64::max);
    let vmax = hands
        .iter()
        .flat_map(|(_, p)| p.speeds.iter().cloned())
        .fold(0.0, f64::max);
    let which = if hands.len() > 1 {
        "both hands'"
    } else {
        "hand"
    };
    let mut chart = panel(
        root,
        &format!("{title}: tangential {which} velocity"),
        (0.0, t1),
        (0.0, (1.08 * vmax).max(1.0)),
        ("t (s)", "hand velocity (mm/s)"),
    )?;
    for (k, (arm, p)) in hands.iter().enumerate() {
        let colour = HAND_COLOURS[k % 2];
        let pts: Vec<(f64, f64)> = p
            .times
            .iter()
            .cloned()
            .zip(p.speeds.iter().cloned())
            .collect();
        let series = chart.draw_series(LineSeries::new(pts, colour.stroke_width(2)))?;
        if hands.len() > 1 {
            series
                .label(hand_label("speed", arm, hands.len()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        let pk = peaks(&p.speeds, PEAK_FRACTION);
        chart.draw_series(
            pk.iter()
                .map(|&i| Circle::new((p.times[i], p.speeds[i]), 5, BLACK.filled())),
        )?;
    }
    if hands.len() > 1 {
        chart
            .configure_series_labels()
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

const JOINT_LABELS: [&str; 11] = [
    "theta1",
    "theta2",
    "theta3",
    "theta4",
    "theta5",
    "theta6",
    "theta7",
    "spread (theta8)",
    "flexion 1 (theta9)",
    "flexion 2 (theta10)",
    "flexion 3 (theta11)",
];

/// Eleven distinct colours, dark enough on white.
const JOINT_COLOURS: [RGBColor; 11] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(0, 0, 0),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(90, 90, 90),
];

fn joints(root: &Area, title: &str, p: &HandProfile) -> Res {
    let (left, legend) = root.split_horizontally(root.dim_in_pixel().0 - 190);
    let t1 = p.times.last().copied().unwrap_or(1.0);
    let yr = range(
        p.joints
            .iter()
            .flat_map(|q| q.iter().map(|a| a.to_degrees())),
    );
    let mut chart = panel(
        &left,
        &format!("{title}: joint trajectories of the moving arm"),
        (0.0, t1),
        yr,
        ("t (s)", "joint angle (deg)"),
    )?;
    for j in 0..11 {
        let colour = JOINT_COLOURS[j];
        let pts: Vec<(f64, f64)> = p
            .times
            .iter()
            .zip(&p.joints)
            .map(|(&t, q)| (t, q[j].to_degrees()))
            .collect();
        let style = if j < 7 {
            colour.stroke_width(2)
        } else {
            colour.stroke_width(1)
        };
        chart.draw_series(LineSeries::new(pts, style))?;
        let y = 60 + 24 * j as i32;
        legend.draw(&PathElement::new(vec![(5, y), (30, y)], style))?;
        legend.draw(&Text::new(JOINT_LABELS[j], (36, y - 7), (FONT, 14)))?;
    }
    Ok(())
}

/// Points of a circle (centre, radius) in data coordinates.
fn circle(c: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    (0..=32)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 32.0;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

/// The outline of a solid's orthogonal projection on the plane of axes `a`, `b`: the exact
/// ellipse of an ellipsoid, the convex hull of a box's corners or of a cylinder's two rims.
fn projected_outline(s: &robot_model::PreparedSolid, a: usize, b: usize) -> Vec<(f64, f64)> {
    let r = s.rotation;
    let world = |q: [f64; 3]| -> (f64, f64) {
        let w = |i: usize| s.centre[i] + r[i][0] * q[0] + r[i][1] * q[1] + r[i][2] * q[2];
        (w(a), w(b))
    };
    let points: Vec<(f64, f64)> = match s.kind {
        SolidKind::Ellipsoid { semi_axes } => {
            return projected_ellipse(s.centre, &r, semi_axes, a, b)
        }
        SolidKind::Box { half } => (0..8)
            .map(|c| {
                world(std::array::from_fn(|i| {
                    if c >> i & 1 == 1 {
                        half[i]
                    } else {
                        -half[i]
                    }
                }))
            })
            .collect(),
        SolidKind::Cylinder {
            radius,
            half_height,
        } => (0..64)
            .flat_map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 64.0;
                let (c, sn) = (radius * t.cos(), radius * t.sin());
                [world([c, sn, half_height]), world([c, sn, -half_height])]
            })
            .collect(),
    };
    convex_hull(points)
}

/// The convex hull of points (Andrew's monotone chain), closed.
fn convex_hull(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.sort_by(|x, y| x.partial_cmp(y).unwrap_or(std::cmp::Ordering::Equal));
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    if let Some(&first) = hull.first() {
        hull.push(first);
    }
    hull
}

/// The outline of an ellipsoid's orthogonal projection on the plane of axes `a`, `b`.
fn projected_ellipse(
    centre: [f64; 3],
    r: &[[f64; 3]; 3],
    semi_axes: [f64; 3],
    a: usize,
    b: usize,
) -> Vec<(f64, f64)> {
    let m = |i: usize, k: usize| {
        (0..3)
            .map(|j| r[i][j] * semi_axes[j].powi(2) * r[k][j])
            .sum()
    };
    let (maa, mab, mbb): (f64, f64, f64) = (m(a, a), m(a, b), m(b, b));
    let l00 = maa.sqrt();
    let l10 = if l00 > 0.0 { mab / l00 } else { 0.0 };
    let l11 = (mbb - l10 * l10).max(0.0).sqrt();
    (0..=64)
        .map(|i| {
            let t = i as f64 * std::f64::consts::TAU / 64.0;
            let (c, s) = (t.cos(), t.sin());
            (centre[a] + l00 * c, centre[b] + l10 * c + l11 * s)
        })
        .collect()
}

/// One arm's circles (centre in W, radius) with its carried object's.
fn arm_circles(
    robot: &Robot,
    arm: Arm,
    q: &[f64; 11],
    carried: Option<&crate::verify::Carried>,
) -> (Circles, Circles) {
    let pose = robot.arm(arm).forward(q);
    let spheres = (0..robot_model::N_SPHERES)
        .map(|k| (pose.spheres[k], pose.radii[k]))
        .collect();
    let obj = carried.map_or(Vec::new(), |c| {
        c.local
            .iter()
            .map(|l| (pose.frames[7].apply_f64(*l), c.radius))
            .collect()
    });
    (spheres, obj)
}

fn scene(root: &Area, title: &str, mov: &Mov, robot: &Robot, table: f64) -> Res {
    let root = root.titled(
        &format!(
            "{title}: robot and scene ({} arm moving: blue; {}: red; carried: green)",
            mov.arm.key(),
            if mov.second.is_some() {
                "the other arm, moving too"
            } else {
                "idle arm"
            }
        ),
        (FONT, 22),
    )?;
    let (t0, dur) = mov.span();
    let second = mov.second_view();
    let idle_arm = if mov.arm == Arm::Left {
        Arm::Right
    } else {
        Arm::Left
    };
    let instants: Vec<f64> = (0..4).map(|i| dur * i as f64 / 3.0).collect();
    // The idle arm, or the second moving arm of a movement of both arms, at each instant.
    let idle: Vec<_> = instants
        .iter()
        .map(|&t| {
            arm_circles(
                robot,
                idle_arm,
                &mov.idle_at(t0 + t),
                mov.idle_carried.as_ref(),
            )
        })
        .collect();
    let moving: Vec<_> = instants
        .iter()
        .map(|&t| {
            arm_circles(
                robot,
                mov.arm,
                &mov.posture_at(t0 + t),
                mov.carried.as_ref(),
            )
        })
        .collect();
    // The moving hand's path, and the second hand's in a movement of both arms.
    let views: Vec<&Mov> = std::iter::once(mov).chain(second.as_ref()).collect();
    let paths: Vec<Vec<[f64; 3]>> = views
        .iter()
        .map(|m| {
            (0..=100)
                .map(|i| {
                    let q = m.posture_at(t0 + dur * i as f64 / 100.0);
                    robot.arm(m.arm).forward(&q).palm()
                })
                .collect()
        })
        .collect();
    let torso = &robot.torso;
    let panels = root.split_evenly((2, 4));
    for (v, (b, view)) in [(1usize, "top view (x-y)"), (2, "side view (x-z)")]
        .into_iter()
        .enumerate()
    {
        // One range for the 4 instants of a view.
        let mut xs = vec![
            torso.centre[0] - torso.semi_axes[0],
            torso.centre[0] + torso.semi_axes[0],
        ];
        let mut ys = if b == 1 {
            vec![
                torso.centre[1] - torso.semi_axes[1],
                torso.centre[1] + torso.semi_axes[1],
            ]
        } else {
            vec![table - 20.0]
        };
        let objects: Vec<(String, Vec<(f64, f64)>)> = mov
            .scene
            .iter()
            .map(|(n, e, _)| (n.clone(), projected_outline(e, 0, b)))
            .collect();
        for (_, o) in &objects {
            xs.extend(o.iter().map(|p| p.0));
            ys.extend(o.iter().map(|p| p.1));
        }
        for (s, o) in moving.iter().chain(&idle) {
            for (c, r) in s.iter().chain(o) {
                xs.extend([c[0] - r, c[0] + r]);
                ys.extend([c[b] - r, c[b] + r]);
            }
        }
        let area0 = &panels[4 * v];
        let (xr, yr) = equal_aspect(
            range(xs.into_iter()),
            range(ys.into_iter()),
            area0.dim_in_pixel(),
        );
        for (i, &t) in instants.iter().enumerate() {
            let area = &panels[4 * v + i];
            let caption = format!("t = {t:.2} s, {view}");
            let mut chart = panel(
                area,
                &caption,
                xr,
                yr,
                ("x (mm)", ["", "y (mm)", "z (mm)"][b]),
            )?;
            let grey = RGBColor(150, 150, 150);
            if b == 1 {
                let pts = projected_ellipse(
                    [torso.centre[0], torso.centre[1], 0.0],
                    &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                    [torso.semi_axes[0], torso.semi_axes[1], 1.0],
                    0,
                    1,
                );
                chart.draw_series([Polygon::new(pts.clone(), grey.mix(0.3).filled())])?;
                chart.draw_series([PathElement::new(pts, grey)])?;
            } else {
                let x0 = torso.centre[0] - torso.semi_axes[0];
                let x1 = torso.centre[0] + torso.semi_axes[0];
                chart.draw_series([Rectangle::new(
                    [(x0, table), (x1, yr.1)],
                    grey.mix(0.3).filled(),
                )])?;
                chart.draw_series([PathElement::new(
                    vec![(xr.0, table), (xr.1, table)],
                    RGBColor(120, 80, 40).stroke_width(3),
                )])?;
            }
            for (_, o) in &objects {
                chart.draw_series([Polygon::new(
                    o.clone(),
                    RGBColor(200, 160, 60).mix(0.35).filled(),
                )])?;
                chart.draw_series([PathElement::new(o.clone(), RGBColor(150, 110, 20))])?;
            }
            let mut draw_set = |set: &[([f64; 3], f64)], colour: RGBColor| -> Res {
                for (c, r) in set {
                    let pts = circle((c[0], c[b]), *r);
                    chart.draw_series([Polygon::new(pts.clone(), colour.mix(0.2).filled())])?;
                    chart.draw_series([PathElement::new(pts, colour.mix(0.8))])?;
                }
                Ok(())
            };
            draw_set(&idle[i].0, RED)?;
            draw_set(&idle[i].1, GREEN)?;
            draw_set(&moving[i].0, BLUE)?;
            draw_set(&moving[i].1, GREEN)?;
            for path in &paths {
                chart.draw_series(LineSeries::new(
                    path.iter().map(|p| (p[0], p[b])),
                    BLACK.mix(0.5).stroke_width(1),
                ))?;
            }
        }
    }
    Ok(())
}
