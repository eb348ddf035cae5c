//! Movement 1 of the paper (the left hand reaches for the magenta column) as Pa and Pb, solved
//! with Ipopt, against the independent implementation quoted in aros-facts.md.
#![allow(clippy::unwrap_used)]

use backends::{solver_by_name, NoObserver, Start, Status};
use robot_model::{Robot, Solid};
use tasks::planner::problems::{bounce_posture, final_posture, PoseTarget};
use tasks::scenario::semantics::TargetClearance;
use tasks::scenario::settings::PlannerSettings;
use tasks::scenario::settings::PoseMode;
use tasks::terms::setting::ArmSetting;

fn setting(robot: &Robot) -> (ArmSetting, PoseTarget, Solid) {
    tasks::planner::toy_vehicle::movement1(robot).unwrap()
}

#[test]
fn p1a_with_equalities_matches_the_independent_implementation() {
    let robot = Robot::aros();
    let (s, target, _) = setting(&robot);
    let settings = PlannerSettings::default();
    assert_eq!(settings.pose_mode, PoseMode::Equality);
    let p = final_posture("P1a", &robot, &s, &target, &settings)
        .unwrap()
        .compile()
        .unwrap();
    // 7 joints; pose 6 rows, torso 15, table 15, 8 obstacles x 15, other arm 15 x 15.
    assert_eq!((p.n(), p.m()), (7, 6 + 15 + 15 + 120 + 225));
    // Through the relaxation (the inscribed ellipsoids' rows first), as the planner solves it:
    // from the home posture straight into the exact rows Ipopt stops at a worse local
    // optimum (19.95 rad^2) held by wheel1's rim and the torso (issue 11).
    let relaxed = final_posture("P1a", &robot, &s.inscribed(), &target, &settings)
        .unwrap()
        .compile()
        .unwrap();
    let ipopt = solver_by_name("ipopt").unwrap();
    let mut stages = Vec::new();
    let r =
        tasks::planner::solve_through_relaxation(&p, Some(&relaxed), &mut stages, |q, start| {
            ipopt.solve(q, start, &mut NoObserver).map(|r| (r, 1))
        })
        .unwrap();
    assert_eq!(r.status, Status::Optimal, "{}", r.native_status);
    // Its phases are the stages `relaxation` and `exact` (issue 23), whose times are the
    // result's.
    let names: Vec<&str> = stages.iter().map(|s| s.stage.as_str()).collect();
    assert_eq!(names, ["relaxation", "exact"]);
    assert!(stages
        .iter()
        .all(|s| s.outcome == "solved" && s.solves == 1));
    let sum: f64 = stages.iter().map(|s| s.time_s).sum();
    assert!(
        (sum - r.time_total.as_secs_f64()).abs() < 1e-9,
        "{sum} {:?}",
        r.time_total
    );
    assert!(r.max_violation() < 1e-6);
    // aros-facts.md: "true equalities converge to ... P1a 1.6646 (rad^2) in that layout"
    // (CasADi 3.8 + Ipopt 3.14, same scene). Four digits published.
    assert!((r.objective() - 1.6646).abs() < 5e-5, "{}", r.objective());
    assert!(r.kkt_residual().unwrap() < 1e-6);
}

#[test]
fn p1b_is_feasible_with_the_target_clearance_active() {
    let robot = Robot::aros();
    let (s, target, magenta) = setting(&robot);
    let settings = PlannerSettings {
        n_t: 10,
        ..PlannerSettings::default()
    };
    let ipopt = solver_by_name("ipopt").unwrap();
    let pa = final_posture("P1a", &robot, &s, &target, &settings)
        .unwrap()
        .compile()
        .unwrap();
    let ra = ipopt.solve(&pa, &Start::of(&pa), &mut NoObserver).unwrap();
    let mut thetaf = s.theta0;
    thetaf[..7].copy_from_slice(&ra.x);
    thetaf[7..].copy_from_slice(&target.hand);
    let pb = bounce_posture(
        "P1b",
        &robot,
        &s,
        &thetaf,
        true,
        Some(&TargetClearance::grasp(magenta.clone(), &settings)),
        &settings,
    )
    .unwrap()
    .compile()
    .unwrap();
    assert_eq!(pb.n(), 9);
    let rb = ipopt.solve(&pb, &Start::of(&pb), &mut NoObserver).unwrap();
    assert_eq!(rb.status, Status::Optimal, "{}", rb.native_status);
    assert!(rb.max_violation() < 1e-6);
    let rep = rb.report.as_ref().unwrap();
    // The target clearance rows are active: without a bounce the fingers would hit the column.
    let tc = rep
        .families
        .iter()
        .find(|f| f.name == "target_clearance")
        .unwrap();
    assert!(tc.min_slack < 1e-3, "{rep}");
    assert!(rb.objective() > 1e-3 && rb.objective() < ra.objective());
}

#[test]
fn every_family_and_cost_term_has_exact_derivatives() {
    let robot = Robot::aros();
    let (mut s, target, magenta) = setting(&robot);
    s.costs = vec![
        "joint_displacement".into(),
        "weighted_joint_displacement".into(),
    ];
    for mode in [PoseMode::Equality, PoseMode::Squared] {
        let settings = PlannerSettings {
            n_t: 6,
            pose_mode: mode,
            ..PlannerSettings::default()
        };
        let pa = final_posture("P1a", &robot, &s, &target, &settings)
            .unwrap()
            .compile()
            .unwrap();
        // At the start posture and at a posture halfway to a plausible grasp.
        let mid: Vec<f64> = pa.start().iter().map(|v| v * 0.8 + 0.1).collect();
        for x in [pa.start().to_vec(), mid] {
            for c in pa
                .check_derivatives(&x, &nlp_core::CheckOptions::default())
                .unwrap()
            {
                assert!(c.passed, "{mode:?} {c:?}");
            }
        }
        let mut thetaf = s.theta0;
        thetaf[..7].iter_mut().for_each(|v| *v += 0.2);
        thetaf[7..].copy_from_slice(&target.hand);
        let sb = ArmSetting {
            costs: vec!["joint_displacement".into(), "hand_path".into()],
            ..s.clone()
        };
        let tc = TargetClearance::grasp(magenta.clone(), &settings);
        let pb = bounce_posture("P1b", &robot, &sb, &thetaf, true, Some(&tc), &settings)
            .unwrap()
            .compile()
            .unwrap();
        let xb: Vec<f64> = pb.start().iter().map(|v| v - 0.15).collect();
        let checks = pb
            .check_derivatives(&xb, &nlp_core::CheckOptions::default())
            .unwrap();
        let names: Vec<&str> = checks.iter().map(|c| c.name.as_str()).collect();
        // The torso, table, obstacle and other-arm families are one group, `collisions`.
        for want in [
            "hand_path",
            "joint_limits",
            "collisions",
            "target_clearance",
        ] {
            assert!(names.contains(&want), "{names:?}");
        }
        for c in checks {
            assert!(c.passed, "{c:?}");
        }
        // The relaxation the planner solves first (issue 11) too.
        let pr = bounce_posture(
            "P1b",
            &robot,
            &sb.inscribed(),
            &thetaf,
            true,
            Some(&tc),
            &settings,
        )
        .unwrap()
        .compile()
        .unwrap();
        for c in pr
            .check_derivatives(&xb, &nlp_core::CheckOptions::default())
            .unwrap()
        {
            assert!(c.passed, "relaxed: {c:?}");
        }
        let families: Vec<&str> = pb.families().iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            families,
            [
                "joint_limits",
                "torso",
                "table",
                "obstacles",
                "other_arm",
                "target_clearance"
            ]
        );
        restricted_rows_are_the_full_ones(&pb, &xb);
    }
}

/// A working set of every seventh row computes exactly the full problem's rows, Jacobian rows
/// and (with the multipliers of the other rows zero) Hessian: the blocks that evaluate only
/// the rows they are asked for (`Block::eval_rows`) agree with their full evaluation.
fn restricted_rows_are_the_full_ones(p: &nlp_core::Problem, x: &[f64]) {
    let keep: Vec<usize> = (0..p.m()).step_by(7).collect();
    let sub = p.restrict(&keep).unwrap();
    let (mut g, mut gs) = (vec![0.0; p.m()], vec![0.0; sub.m()]);
    p.constraints(x, &mut g).unwrap();
    sub.constraints(x, &mut gs).unwrap();
    let dense = |q: &nlp_core::Problem| {
        let (r, c) = q.jacobian_structure();
        let mut v = vec![0.0; r.len()];
        q.jacobian_values(x, &mut v).unwrap();
        let mut d = vec![vec![0.0; q.n()]; q.m()];
        for ((&i, &j), v) in r.iter().zip(c).zip(v) {
            d[i][j] += v;
        }
        d
    };
    let (dj, djs) = (dense(p), dense(&sub));
    for (i, &r) in keep.iter().enumerate() {
        assert_eq!(gs[i], g[r], "{}", p.row_label(r));
        assert_eq!(djs[i], dj[r], "{}", p.row_label(r));
        assert_eq!(sub.row_label(i), p.row_label(r));
    }
    let lam_sub: Vec<f64> = (0..sub.m())
        .map(|i| 0.01 * (i % 13) as f64 - 0.05)
        .collect();
    let mut lam = vec![0.0; p.m()];
    for (i, &r) in keep.iter().enumerate() {
        lam[r] = lam_sub[i];
    }
    let nh = p.hessian_structure().0.len();
    let (mut h, mut hs) = (vec![0.0; nh], vec![0.0; nh]);
    p.hessian_values(x, 1.0, &lam, &mut h).unwrap();
    sub.hessian_values(x, 1.0, &lam_sub, &mut hs).unwrap();
    for (a, b) in h.iter().zip(&hs) {
        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
    }
}
