//! Fixtures shared by the test binaries of `tasks`: the repository's root, planning a scenario
//! with its own solver, a synthetic one-movement plan and its samples as the planner writes
//! them, scratch folders and the `bimanual` binary. Each test binary uses a part of it.
#![allow(dead_code, clippy::unwrap_used)]

use robot_model::{Arm, Robot};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tasks::plan::{MovementOut, Plan, ProblemOut, SegmentOut, SettingsOut, TargetOut, SCHEMA};
use tasks::scenario::Scenario;

/// The repository's root (`scenarios/` is there).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Plans `sc` with the solver its `[solver]` section names.
pub fn plan_own(sc: &Scenario) -> Result<Plan, tasks::PlanError> {
    let s = tasks::scenario::solver::build_solver(&sc.solver, None).unwrap();
    tasks::planner::plan(sc, s.as_ref(), &mut tasks::planner::Quiet)
}

/// An 11-joint posture from a plan's vector.
pub fn joints(v: &[f64]) -> [f64; 11] {
    std::array::from_fn(|j| v[j])
}

/// A known good displacement of the left arm's joints 1 to 4 (rad).
pub const GOOD: [f64; 4] = [-0.3, 0.0, 0.0, -0.3];

/// `base` with `delta` added to its first four joints.
fn moved(base: &[f64], delta: [f64; 4]) -> Vec<f64> {
    let mut v = base.to_vec();
    for j in 0..4 {
        v[j] += delta[j];
    }
    v
}

/// A problem row as the planner records a solved one (`optimal`, nothing violated).
pub fn solved(name: &str, kind: &str) -> ProblemOut {
    ProblemOut {
        name: name.into(),
        kind: kind.into(),
        n: 7,
        m: 0,
        jacobian_nonzeros: 0,
        objective: 0.0,
        status: "optimal".into(),
        native_status: "synthetic".into(),
        iterations: None,
        time_s: 0.0,
        time_eval_s: 0.0,
        max_violation: 0.0,
        kkt_residual: None,
        families: vec![],
        terms: vec![],
        x: vec![],
        working_set: None,
        search: None,
        evaluations: None,
        stages: vec![],
    }
}

/// The left arm from home by `delta` on joints 1 to 4 (direct, or with a bounce posture at
/// home + `thetab`), the right arm idle at home, no objects; the target is the final posture's
/// own pose (d_HO = 100 mm), the problem `P1a` solved, the samples filled in at N_T = 20.
pub fn plan(delta: [f64; 4], thetab: Option<[f64; 4]>) -> Plan {
    let robot = Robot::aros();
    let left = robot.arm(Arm::Left);
    let theta0 = left.home().to_vec();
    let thetaf = moved(&theta0, delta);
    let thetab = thetab.map(|b| moved(&theta0, b));
    let qf: [f64; 11] = thetaf.clone().try_into().unwrap();
    let pose = left.forward(&qf);
    let d_ho = 100.0;
    let x_tar = std::array::from_fn(|i| pose.palm()[i] + d_ho * pose.z7()[i]);
    let mut m = MovementOut {
        index: 1,
        name: "reach".into(),
        kind: "return_home".into(),
        arm: "left".into(),
        object: None,
        exempt: vec![],
        scene: vec![],
        carried: None,
        idle_carried: None,
        idle_posture: robot.arm(Arm::Right).home().to_vec(),
        segments: vec![SegmentOut {
            t_start: 0.0,
            td: 1.0,
            tb: 0.5,
            theta0,
            thetaf,
            thetab,
            target: Some(TargetOut {
                x_tar,
                z_tar: pose.x7(),
                d_ho,
                approach: None,
            }),
        }],
        problems: vec![solved("P1a", "final")],
        times: vec![],
        right: vec![],
        left: vec![],
        hand_path: vec![],
        second: None,
    };
    fill_samples(&mut m, 20);
    Plan {
        schema: SCHEMA.into(),
        scenario: "synthetic".into(),
        // No scenario: `check` refuses it; `check_stated` measures it.
        scenario_file: String::new(),
        scenario_sha256: String::new(),
        robot: "builtin:aros".into(),
        robot_sha256: tasks::files::sha256_hex(robot_model::AROS_TOML.as_bytes()),
        table_height: robot.table_height,
        solver: "none".into(),
        settings: SettingsOut {
            td: 1.0,
            tb: 0.5,
            n_t: 20,
            pose_mode: "equality".into(),
            obstacle_clearance: 5.0,
            target_clearance: vec![(0.8, 50.0)],
            limit_margin: 0.0175,
            sample_margin: 0.5,
        },
        scene: vec![],
        incomplete: None,
        movements: vec![m],
    }
}

/// The samples of a one-segment movement as the planner writes them (from the segment).
pub fn fill_samples(m: &mut MovementOut, n_t: usize) {
    let robot = Robot::aros();
    let arm = if m.arm == "left" {
        Arm::Left
    } else {
        Arm::Right
    };
    let s = &m.segments[0];
    let q0: [f64; 11] = s.theta0.clone().try_into().unwrap();
    let qf: [f64; 11] = s.thetaf.clone().try_into().unwrap();
    let qb: [f64; 11] = s.thetab.clone().map_or(q0, |b| b.try_into().unwrap());
    let taus: Vec<f64> = (0..=n_t).map(|i| i as f64 / n_t as f64).collect();
    let qs = tasks::motion::trajectory::sample_postures(&q0, &qf, &qb, s.tb, &taus);
    m.times = taus.iter().map(|t| s.t_start + t * s.td).collect();
    m.hand_path = qs
        .iter()
        .map(|q| robot.arm(arm).forward(q).frames[7].p)
        .collect();
    let moving: Vec<Vec<f64>> = qs.iter().map(|q| q.to_vec()).collect();
    let idle = vec![m.idle_posture.clone(); taus.len()];
    (m.left, m.right) = if arm == Arm::Left {
        (moving, idle)
    } else {
        (idle, moving)
    };
}

/// A new empty folder under the system's temporary folder, named after the test binary's
/// `group`, the test's `name` and the process.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tasks-{group}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names in folder `d`, sorted.
pub fn entries(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The `bimanual` binary of this build.
pub fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_bimanual")
}

/// Runs `bimanual` with `args`.
pub fn run(args: &[&str]) -> Output {
    Command::new(exe()).args(args).output().unwrap()
}

/// Its standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Its standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Its standard output and standard error, for a failed assertion's message.
pub fn both(o: &Output) -> String {
    format!("{}\n--- stderr ---\n{}", stdout(o), stderr(o))
}
