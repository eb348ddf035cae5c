//! Scaling of the first movement's bounce problem (P1b of the toy-vehicle task) with N_T and
//! with the number of obstacles (issue 6). Extra obstacles are balls of radius 30 mm 2 m under
//! the table top, out of reach (the table rows keep every sphere above it): their rows are all
//! inactive but still evaluated, which is the case the issue asks about.
//!
//! `cargo run --release -p tasks --example pb_scaling -- SCENARIO [--screening] [--working-set] [--n-t 10,20,50]
//! [--obstacles 0,8,16,32] [--reps 3]`: prints a markdown table with medians over the reps.

use robot_model::Solid;
use tasks::planner::{plan, Quiet};
use tasks::scenario::solver::build_solver;
use tasks::scenario::{Scenario, SceneObject};

fn list(s: &str) -> Vec<usize> {
    s.split(',').filter_map(|v| v.trim().parse().ok()).collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or_else(|| anyhow::anyhow!("usage: pb_scaling SCENARIO [options]"))?;
    let mut n_ts = vec![10, 20, 50];
    let mut obstacles = vec![0, 8, 16, 32];
    let mut reps = 3;
    let mut screening = false;
    let mut working_set = false;
    let mut it = args.iter().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--screening" => screening = true,
            "--working-set" => working_set = true,
            "--n-t" => n_ts = list(it.next().map_or("", |s| s)),
            "--obstacles" => obstacles = list(it.next().map_or("", |s| s)),
            "--reps" => reps = it.next().and_then(|s| s.parse().ok()).unwrap_or(3),
            other => anyhow::bail!("unknown argument `{other}`"),
        }
    }
    let base = Scenario::from_file(path)?;
    let solver = build_solver(&base.solver, None)?;
    let table_z = base.robot.table_height;
    println!(
        "| N_T | extra obstacles | mode | M (full) | starts | iterations (chosen start) | time_s (median of {reps}) | in evaluations |"
    );
    println!("|---:|---:|:---:|---:|---:|---:|---:|---:|");
    let mut cases: Vec<(usize, usize)> = n_ts.iter().map(|&n| (n, 0)).collect();
    cases.extend(obstacles.iter().filter(|&&o| o > 0).map(|&o| (20, o)));
    for (n_t, extra) in cases {
        let mut sc = base.clone();
        sc.movements.truncate(1);
        sc.settings.n_t = n_t;
        sc.settings.screening = screening;
        sc.settings.working_set = working_set;
        for e in 0..extra {
            let (ix, iy) = (e % 4, e / 4);
            sc.objects.push(SceneObject {
                name: format!("extra{e}"),
                shape: Solid::ellipsoid(
                    [
                        1300.0 + 100.0 * ix as f64,
                        -800.0 + 200.0 * iy as f64,
                        table_z + 30.0,
                    ],
                    [30.0; 3],
                ),
            });
        }
        let (mut t, mut te, mut its, mut m, mut starts) = (Vec::new(), Vec::new(), 0, 0, 1);
        for _ in 0..reps {
            let p = plan(&sc, solver.as_ref(), &mut Quiet)?;
            let pb = p.movements[0]
                .problems
                .iter()
                .find(|r| r.kind == "bounce")
                .ok_or_else(|| anyhow::anyhow!("no bounce problem"))?;
            t.push(pb.time_s);
            te.push(pb.time_eval_s);
            its = pb.iterations.unwrap_or(0);
            m = pb.m;
            starts = pb.search.as_ref().map_or(1, |s| s.starts);
        }
        println!(
            "| {n_t} | {extra} | {} | {m} | {starts} | {its} | {:.3} | {:.3} |",
            match (screening, working_set) {
                (true, true) => "screening + working set",
                (true, false) => "screening",
                (false, true) => "working set",
                (false, false) => "off",
            },
            median(t),
            median(te)
        );
    }
    Ok(())
}
