//! Validation of a plan before checking, plotting or measuring it: every vector has its length
//! and every number is finite; the validated movement can be sampled at any time.

use crate::motion::trajectory::{bounce, direct, joint_at};
use crate::plan::{CarriedOut, MovementOut, Plan, SegmentOut};
use robot_model::{Arm, PreparedSolid, Solid, SolidKind, N_JOINTS};

/// A plan that cannot be checked: the field at fault and what is wrong with it, e.g.
/// `movements[2].segments[0].thetaf has 9 values, expected 11`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field} {problem}")]
pub struct MalformedPlan {
    /// The field's path in the plan, e.g. `movements[2].segments[0].thetaf`.
    pub field: String,
    /// What is wrong.
    pub problem: String,
}

fn bad(field: impl Into<String>, problem: impl Into<String>) -> MalformedPlan {
    MalformedPlan {
        field: field.into(),
        problem: problem.into(),
    }
}

fn finite(field: &str, x: f64) -> Result<f64, MalformedPlan> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(bad(field, format!("is {x}, expected a finite number")))
    }
}

fn finite3(field: &str, v: [f64; 3]) -> Result<[f64; 3], MalformedPlan> {
    for (i, &x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), x)?;
    }
    Ok(v)
}

fn posture(field: &str, v: &[f64]) -> Result<[f64; N_JOINTS], MalformedPlan> {
    if v.len() != N_JOINTS {
        return Err(bad(
            field,
            format!("has {} values, expected {N_JOINTS}", v.len()),
        ));
    }
    let mut q = [0.0; N_JOINTS];
    for (i, &x) in v.iter().enumerate() {
        q[i] = finite(&format!("{field}[{i}]"), x)?;
    }
    Ok(q)
}

/// A validated target pose.
#[derive(Clone, Debug)]
pub struct Target {
    pub x_tar: [f64; 3],
    /// Unit.
    pub z_tar: [f64; 3],
    pub d_ho: f64,
    /// Unit, where the grip fixes z7.
    pub approach: Option<[f64; 3]>,
}

/// A validated segment.
#[derive(Clone, Debug)]
pub struct Seg {
    pub t_start: f64,
    pub td: f64,
    pub tb: f64,
    pub theta0: [f64; N_JOINTS],
    pub thetaf: [f64; N_JOINTS],
    pub thetab: Option<[f64; N_JOINTS]>,
    pub target: Option<Target>,
}

impl Seg {
    fn parse(f: &str, s: &SegmentOut) -> Result<Self, MalformedPlan> {
        let td = finite(&format!("{f}.td"), s.td)?;
        let (lo, hi) = crate::scenario::settings::TD_RANGE;
        if !(lo..=hi).contains(&td) {
            return Err(bad(
                format!("{f}.td"),
                format!("is {td} s, expected {lo} s to {hi} s"),
            ));
        }
        let tb = finite(&format!("{f}.tb"), s.tb)?;
        if !(tb > 0.0 && tb < 1.0) {
            return Err(bad(
                format!("{f}.tb"),
                format!("is {tb}, expected in (0, 1)"),
            ));
        }
        let target = match &s.target {
            None => None,
            Some(t) => {
                let z = finite3(&format!("{f}.target.z_tar"), t.z_tar)?;
                let n = (z[0] * z[0] + z[1] * z[1] + z[2] * z[2]).sqrt();
                if n < 1e-12 {
                    return Err(bad(format!("{f}.target.z_tar"), "is the zero vector"));
                }
                let approach = match t.approach {
                    None => None,
                    Some(a) => {
                        let a = finite3(&format!("{f}.target.approach"), a)?;
                        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                        if n < 1e-12 {
                            return Err(bad(format!("{f}.target.approach"), "is the zero vector"));
                        }
                        Some(a.map(|v| v / n))
                    }
                };
                Some(Target {
                    x_tar: finite3(&format!("{f}.target.x_tar"), t.x_tar)?,
                    z_tar: [z[0] / n, z[1] / n, z[2] / n],
                    d_ho: finite(&format!("{f}.target.d_ho"), t.d_ho)?,
                    approach,
                })
            }
        };
        Ok(Self {
            t_start: finite(&format!("{f}.t_start"), s.t_start)?,
            td,
            tb,
            theta0: posture(&format!("{f}.theta0"), &s.theta0)?,
            thetaf: posture(&format!("{f}.thetaf"), &s.thetaf)?,
            thetab: match &s.thetab {
                Some(b) => Some(posture(&format!("{f}.thetab"), b)?),
                None => None,
            },
            target,
        })
    }

    /// The posture at normalised time `tau` (eqs. 3 to 5).
    pub fn posture(&self, tau: f64) -> [f64; N_JOINTS] {
        let g = direct(tau);
        let (b, thetab) = match &self.thetab {
            Some(b) => (bounce(tau, self.tb), *b),
            None => (0.0, self.theta0),
        };
        std::array::from_fn(|j| joint_at(self.theta0[j], self.thetaf[j], thetab[j], g, b))
    }
}

/// A validated carried object.
#[derive(Clone, Debug)]
pub struct Carried {
    pub name: String,
    pub local: Vec<[f64; 3]>,
    pub radius: f64,
    /// The object itself in frame 7 (a cylinder or a box).
    pub solid: PreparedSolid,
}

impl Carried {
    /// The object in W where the hand frame 7 is `palm`.
    pub fn placed(&self, palm: &robot_model::Frame<f64>) -> PreparedSolid {
        let l = &self.solid;
        let cols: [[f64; 3]; 3] = std::array::from_fn(|j| {
            palm.rotate_f64([l.rotation[0][j], l.rotation[1][j], l.rotation[2][j]])
        });
        PreparedSolid {
            kind: l.kind,
            centre: palm.apply_f64(l.centre),
            rotation: std::array::from_fn(|i| [cols[0][i], cols[1][i], cols[2][i]]),
        }
    }

    /// The axes that fix the object's orientation in frame 7
    /// ([`robot_model::convex::orientation_axes`]).
    pub fn orientation_axes(&self) -> Vec<[f64; 3]> {
        robot_model::convex::orientation_axes(&self.solid)
    }
}

fn parse_carried(f: &str, c: &CarriedOut, arm: &str) -> Result<Carried, MalformedPlan> {
    if c.arm != arm {
        return Err(bad(
            format!("{f}.arm"),
            format!("is `{}`, expected `{arm}`", c.arm),
        ));
    }
    let radius = finite(&format!("{f}.radius"), c.radius)?;
    if radius < 0.0 {
        return Err(bad(
            format!("{f}.radius"),
            format!("is {radius}, expected >= 0"),
        ));
    }
    let mut local = Vec::with_capacity(c.local_centres.len());
    for (i, p) in c.local_centres.iter().enumerate() {
        local.push(finite3(&format!("{f}.local_centres[{i}]"), *p)?);
    }
    let unit = |g: &str, v: [f64; 3]| -> Result<[f64; 3], MalformedPlan> {
        let v = finite3(g, v)?;
        let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if !((len - 1.0).abs() <= 1e-9) {
            return Err(bad(g, format!("has length {len}, expected 1")));
        }
        Ok(v)
    };
    let positive = |g: &str, v: f64| -> Result<f64, MalformedPlan> {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(bad(g, format!("is {v}, expected a positive length")))
        }
    };
    let solid = match (&c.cylinder, &c.held_box) {
        (Some(cyl), None) => {
            let g = format!("{f}.cylinder");
            let centre = finite3(&format!("{g}.centre"), cyl.centre)?;
            let axis = unit(&format!("{g}.axis"), cyl.axis)?;
            let radius = positive(&format!("{g}.radius"), cyl.radius)?;
            let half_height = positive(&format!("{g}.half_height"), cyl.half_height)?;
            robot_model::CarriedObject::cylinder(2.0 * radius, 2.0 * half_height, 1, centre, axis)
                .map_err(|e| bad(g, e.to_string()))?
                .local_solid()
        }
        (None, Some(bx)) => {
            let g = format!("{f}.box");
            let centre = finite3(&format!("{g}.centre"), bx.centre)?;
            let axes: Vec<[f64; 3]> = (0..3)
                .map(|j| unit(&format!("{g}.axes[{j}]"), bx.axes[j]))
                .collect::<Result<_, _>>()?;
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let z = robot_model::frame::cross(axes[0], axes[1]);
            if dot(axes[0], axes[1]).abs() > 1e-9 || dot(z, axes[2]) < 1.0 - 1e-9 {
                return Err(bad(
                    format!("{g}.axes"),
                    "are not a right-handed orthonormal frame".to_string(),
                ));
            }
            for j in 0..3 {
                positive(&format!("{g}.half[{j}]"), bx.half[j])?;
            }
            PreparedSolid {
                kind: SolidKind::Box { half: bx.half },
                centre,
                rotation: std::array::from_fn(|i| [axes[0][i], axes[1][i], axes[2][i]]),
            }
        }
        _ => {
            return Err(bad(
                f,
                "needs one of `cylinder` and `box` (the held object itself)".to_string(),
            ))
        }
    };
    Ok(Carried {
        name: c.object.clone(),
        local,
        radius,
        solid,
    })
}

fn parse_arm(f: &str, s: &str) -> Result<Arm, MalformedPlan> {
    match s {
        "left" => Ok(Arm::Left),
        "right" => Ok(Arm::Right),
        other => Err(bad(f, format!("is `{other}`, expected `left` or `right`"))),
    }
}

/// A validated movement.
#[derive(Clone, Debug)]
pub struct Mov {
    pub index: usize,
    pub name: String,
    pub arm: Arm,
    pub idle: [f64; N_JOINTS],
    pub segs: Vec<Seg>,
    pub carried: Option<Carried>,
    pub idle_carried: Option<Carried>,
    /// The exemption of the idle arm's carried object, if any (`grasped`: the moving hand
    /// takes it over; `released`: the moving hand has just let go of it).
    pub idle_carried_reason: Option<String>,
    /// Scene objects with their exemption (`grasped`, `support`) if any; `carried` ones are
    /// left out.
    pub scene: Vec<(String, PreparedSolid, Option<String>)>,
    /// A movement of both arms (issue 16): the segments of the second moving arm (the
    /// "idle" one of the fields above, whose `idle` posture is then its start).
    pub second: Option<Vec<Seg>>,
    /// The object the movement is about (`object`): in a grasp, the moving hand's.
    pub object: Option<String>,
    /// In a reach of both hands, the object the second hand grasps (`second.object`).
    pub second_object: Option<String>,
}

impl Mov {
    /// Validates movement `k` (0-based position in the plan).
    pub fn parse(k: usize, m: &MovementOut) -> Result<Self, MalformedPlan> {
        let f = format!("movements[{k}]");
        let arm = parse_arm(&format!("{f}.arm"), &m.arm)?;
        let other = match arm {
            Arm::Left => "right",
            Arm::Right => "left",
        };
        if m.segments.is_empty() {
            return Err(bad(format!("{f}.segments"), "is empty"));
        }
        let parse_segs = |field: &str, list: &[SegmentOut]| -> Result<Vec<Seg>, MalformedPlan> {
            let mut segs: Vec<Seg> = Vec::with_capacity(list.len());
            for (s, seg) in list.iter().enumerate() {
                let seg = Seg::parse(&format!("{field}[{s}]"), seg)?;
                if let Some(prev) = segs.last() {
                    if seg.t_start < prev.t_start {
                        return Err(bad(
                            format!("{field}[{s}].t_start"),
                            "is before the previous segment's",
                        ));
                    }
                }
                segs.push(seg);
            }
            Ok(segs)
        };
        let segs = parse_segs(&format!("{f}.segments"), &m.segments)?;
        let second = match &m.second {
            None => None,
            Some(sec) => {
                if sec.arm != other {
                    return Err(bad(
                        format!("{f}.second.arm"),
                        format!(
                            "is `{}`, expected `{other}` (the arm that is not `arm`)",
                            sec.arm
                        ),
                    ));
                }
                if sec.segments.is_empty() {
                    return Err(bad(format!("{f}.second.segments"), "is empty"));
                }
                Some(parse_segs(&format!("{f}.second.segments"), &sec.segments)?)
            }
        };
        for (e, (name, reason)) in m.exempt.iter().enumerate() {
            if !matches!(
                reason.as_str(),
                "grasped" | "carried" | "support" | "released" | "placed"
            ) {
                return Err(bad(
                    format!("{f}.exempt[{e}]"),
                    format!("has the reason `{reason}` of `{name}`, expected `grasped`, `carried`, `support`, `released` or `placed`"),
                ));
            }
        }
        let mut scene = Vec::new();
        for (o, obj) in m.scene.iter().enumerate() {
            let g = format!("{f}.scene[{o}]");
            let centre = finite3(&format!("{g}.centre"), obj.centre)?;
            let half = finite3(&format!("{g}.half_extents"), obj.half_extents)?;
            if half.iter().any(|&s| s <= 0.0) {
                return Err(bad(format!("{g}.half_extents"), "has a value <= 0"));
            }
            let kind = SolidKind::from_name(&obj.shape, half).ok_or_else(|| {
                bad(
                    format!("{g}.shape"),
                    format!(
                        "is `{}`: expected `cylinder` (with equal first two half-extents), `box` or `ellipsoid`",
                        obj.shape
                    ),
                )
            })?;
            let euler = finite3(&format!("{g}.euler"), obj.euler)?;
            let reason = m
                .exempt
                .iter()
                .find(|(n, _)| *n == obj.name)
                .map(|(_, r)| r.clone());
            if reason.as_deref() == Some("carried") {
                continue;
            }
            let shape = Solid {
                kind,
                centre,
                euler,
            };
            scene.push((obj.name.clone(), shape.prepared(), reason));
        }
        Ok(Self {
            index: m.index,
            name: m.name.clone(),
            arm,
            idle: posture(&format!("{f}.idle_posture"), &m.idle_posture)?,
            segs,
            carried: match &m.carried {
                Some(c) => Some(parse_carried(&format!("{f}.carried"), c, &m.arm)?),
                None => None,
            },
            idle_carried_reason: m.idle_carried.as_ref().and_then(|c| {
                m.exempt
                    .iter()
                    .find(|(n, _)| *n == c.object)
                    .map(|(_, r)| r.clone())
            }),
            idle_carried: match &m.idle_carried {
                Some(c) => Some(parse_carried(&format!("{f}.idle_carried"), c, other)?),
                None => None,
            },
            scene,
            second,
            object: m.object.clone(),
            second_object: m.second.as_ref().and_then(|s| s.object.clone()),
        })
    }

    /// A movement of both arms seen from its second arm (issue 16): that arm's segments as
    /// the movement's, the first arm's as `second`, the carried objects swapped; `None` for a
    /// movement of one arm.
    pub fn second_view(&self) -> Option<Mov> {
        let second = self.second.as_ref()?;
        Some(Mov {
            index: self.index,
            name: self.name.clone(),
            arm: match self.arm {
                Arm::Left => Arm::Right,
                Arm::Right => Arm::Left,
            },
            idle: self.segs[0].theta0,
            segs: second.clone(),
            carried: self.idle_carried.clone(),
            idle_carried: self.carried.clone(),
            idle_carried_reason: None,
            scene: self.scene.clone(),
            second: Some(self.segs.clone()),
            object: self.second_object.clone(),
            second_object: self.object.clone(),
        })
    }

    /// The other arm's posture at time `t` (s): its segments' for a movement of both arms,
    /// else the idle posture.
    pub fn idle_at(&self, t: f64) -> [f64; N_JOINTS] {
        match &self.second {
            Some(segs) => posture_in(segs, t),
            None => self.idle,
        }
    }

    /// Start time and duration of the movement (s).
    pub fn span(&self) -> (f64, f64) {
        let t0 = self.segs[0].t_start;
        let t1 = self
            .segs
            .iter()
            .map(|s| s.t_start + s.td)
            .fold(f64::NEG_INFINITY, f64::max);
        (t0, t1 - t0)
    }

    /// The moving arm's posture at time `t` (s): the last segment started by `t`, its
    /// normalised time clamped to [0, 1].
    pub fn posture_at(&self, t: f64) -> [f64; N_JOINTS] {
        posture_in(&self.segs, t)
    }
}

/// The posture at time `t` (s) of an arm moving along `segs` (not empty): the last segment
/// started by `t`, its normalised time clamped to [0, 1].
fn posture_in(segs: &[Seg], t: f64) -> [f64; N_JOINTS] {
    let seg = segs
        .iter()
        .rev()
        .find(|s| s.t_start <= t + 1e-12)
        .unwrap_or(&segs[0]);
    seg.posture(((t - seg.t_start) / seg.td).clamp(0.0, 1.0))
}

/// Validates the whole plan (schema aside) and returns its movements.
pub(crate) fn parse_plan(plan: &Plan) -> Result<Vec<Mov>, MalformedPlan> {
    finite("table_height", plan.table_height)?;
    // The planner's bounds (issue 12, item 9): `check` samples ten times N_T per segment.
    use crate::scenario::settings::{N_T_MAX, N_T_MIN};
    if !(N_T_MIN..=N_T_MAX).contains(&plan.settings.n_t) {
        return Err(bad(
            "settings.n_t",
            format!("is {}, expected {N_T_MIN} to {N_T_MAX}", plan.settings.n_t),
        ));
    }
    plan.movements
        .iter()
        .enumerate()
        .map(|(k, m)| Mov::parse(k, m))
        .collect()
}
