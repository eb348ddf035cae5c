//! `transport_place`: the held object carried to `approach` mm behind its place along its axis
//! (Pa_1, Pb), then straight to the place (Pa_2, a direct segment) and released there,
//! standing on `support`, whose spheres the carried object is exempt against in Pa_2.
//!
//! The descent, Pa_1's posture to Pa_2's, is planned by no problem of its own: the planner
//! checks it with the rows of a bounce problem from Pa_1's posture to Pa_2's ([`descent`],
//! issue 24), and where they do not hold it gets a bounce posture of its own, `P{k}b_2`.

use super::one_arm::OneArm;
use crate::plan::SegmentOut;
use crate::planner::margins::{sample_margins, WorstPair};
use crate::planner::{bounce_full, bounce_segment, slot, target_out, with_arm, Planner, World};
use crate::scenario::MovementKind;
use crate::terms::setting::ArmSetting;
use crate::PlanError;
use robot_model::N_JOINTS;

one_arm_kind!(
    "transport_place",
    MovementKind::TransportPlace { .. },
    problems
);

fn problems(p: &mut Planner<'_>, m: &mut OneArm<'_>, world: &mut World) -> Result<(), PlanError> {
    let MovementKind::TransportPlace {
        object,
        to,
        approach,
        support,
    } = &m.mv.kind
    else {
        return Err(super::unplanned(m.index, m.mv));
    };
    let sc = p.sc;
    let settings = &sc.settings;
    let (td, tb) = (settings.timing.td, settings.timing.tb);
    let (index, arm, theta0) = (m.index, m.arm, m.theta0);
    m.object = Some(object.clone());
    let oi = world.object(object, index)?;
    let hold = world.held(oi, arm, index)?;
    let obj = world.objects[oi].object.clone();
    let hand = [theta0[7], theta0[8], theta0[9], theta0[10]];
    let axis = obj.axis();
    let behind: [f64; 3] = std::array::from_fn(|k| to[k] + approach * axis[k]);
    let target1 = p.pose_target(&obj, behind, hold.grip, hand)?;
    let target2 = p.pose_target(&obj, *to, hold.grip, hand)?;
    let setting = p.setting(world, arm, &[oi], &sc.costs_final);
    // Pa_1: behind the insertion point.
    let (x1, row) = p.solve_final(&format!("P{index}a_1"), &setting, &target1)?;
    m.problems.push(row);
    let theta1 = with_arm(&x1, &theta0);
    // Pa_2: at the insertion point, from Pa_1; the carried spheres exempt against the support.
    let mut setting2 = ArmSetting {
        theta0: theta1,
        ..setting.clone()
    };
    if let Some(s) = support {
        for o in setting2.obstacles.iter_mut().filter(|o| &o.name == s) {
            o.exempt_carried = true;
        }
        m.exempt.push((s.clone(), "support".into()));
    }
    let (x2, row) = p.solve_final(&format!("P{index}a_2"), &setting2, &target2)?;
    m.problems.push(row);
    let theta2 = with_arm(&x2, &theta0);
    // Pb of the first sub-movement.
    let setting_b = ArmSetting {
        costs: sc.costs_bounce.clone(),
        ..setting
    };
    let (xb, row) = p.solve_bounce(&format!("P{index}b"), &setting_b, &theta1, false, None)?;
    m.problems.push(row);
    m.segments.push(bounce_segment(
        &theta0,
        &theta1,
        &xb,
        td,
        tb,
        Some(&target1),
    ));
    // The descent, checked with the rows of a bounce problem, between samples too; a bounce
    // posture of its own where they do not hold.
    let setting_d = ArmSetting {
        costs: sc.costs_bounce.clone(),
        ..setting2
    };
    let thetab = descent(p, m, &setting_d, &theta2, td)?;
    m.segments.push(SegmentOut {
        t_start: td,
        td,
        tb,
        theta0: theta1.to_vec(),
        thetaf: theta2.to_vec(),
        thetab: thetab.map(|q| q.to_vec()),
        target: Some(target_out(&target2)),
    });
    m.exempt.push((obj.name.clone(), "carried".into()));
    let placed = &mut world.objects[oi];
    placed.object.shape.centre = *to;
    placed.holds.clear();
    placed.placed_by = Some(arm);
    world.posture[slot(arm)] = theta2;
    Ok(())
}

/// The descent's bounce posture (issue 24): `None` when the direct movement from
/// `setting.theta0` (Pa_1's posture) to `thetaf` (Pa_2's) keeps every row that a bounce
/// problem of that movement has, at the samples and between them: the arm's spheres and the
/// carried object's against the torso, the table, the obstacles (the support exempt for the
/// carried object) and the other arm, each with its clearance, measured as
/// [`sample_margins`] measures a bounce problem's answer (exact distances on its grid of
/// `MARGIN_SUBSTEPS` steps per interval, a bound between them). Its joints need no check: each
/// moves monotonically from one end posture to the other (eq. 4), both within the limits (rows
/// of Pa_1 and Pa_2), and so stays within them. Where a row does not hold, the bounce problem
/// `P{k}b_2` of that movement (the same rows, the margins between samples, the bounce costs)
/// gives the descent a bounce posture; should it find none, the error names the segment, the
/// sphere and what it comes near.
fn descent(
    p: &mut Planner<'_>,
    m: &mut OneArm<'_>,
    setting: &ArmSetting,
    thetaf: &[f64; N_JOINTS],
    t_start: f64,
) -> Result<Option<[f64; N_JOINTS]>, PlanError> {
    let (robot, settings) = (&p.sc.robot, &p.sc.settings);
    // The direct movement: the bounce posture at the start posture (n_j = 7).
    let direct = setting.theta0[..7].to_vec();
    let between = sample_margins(robot, setting, thetaf, false, None, settings, Some(&direct));
    let Some(worst) = WorstPair::of(&between, setting, false, settings) else {
        return Ok(None);
    };
    let dt = settings.timing.td / settings.n_t as f64;
    let t = t_start + worst.interval as f64 * dt;
    let detail = format!(
        "the direct movement brings sphere `{}` to {:.3} mm of {} (its rows keep {} mm) \
         between t = {:.3} and {:.3} s",
        worst.sphere,
        worst.clearance,
        match worst.obstacle.as_str() {
            "torso" | "table" => format!("the {}", worst.obstacle),
            o if o.starts_with("the ") => o.to_string(),
            o => format!("`{o}`"),
        },
        worst.keeps,
        t,
        t + dt
    );
    let name = format!("P{}b_2", m.index);
    match p.solve_bounce(&name, setting, thetaf, false, None) {
        Ok((xb, row)) => {
            m.problems.push(row);
            Ok(Some(bounce_full(&xb, &setting.theta0)))
        }
        Err(e) => Err(PlanError::Segment {
            movement: m.index,
            name: m.mv.name.clone(),
            segment: 2,
            what: format!(
                "the straight descent from P{0}a_1's posture to P{0}a_2's",
                m.index
            ),
            detail,
            problem: name,
            cause: e.to_string(),
        }),
    }
}
