//! A cost term written in Rust outside `tasks`, registered, and chosen by name in a scenario
//! (issue 13): `elbow_clearance`, the squared height of the elbow above the table top at
//! every sample of a bounce movement (m^2, mean over the samples), for what an expression
//! would also say but a user may prefer to write, test and reuse as code.
//!
//! `cargo run --release -p tasks --example custom_cost -- [SCENARIO] [WEIGHT]` plans the
//! scenario (the toy-vehicle task by default) with the term added to every bounce problem and
//! prints each problem's terms.

use nlp_core::{Block, IndexSet, Model, Scalar};
use std::sync::Arc;
use tasks::motion::kin::ArmKin;
use tasks::planner::{plan, Quiet};
use tasks::scenario::solver::build_solver;
use tasks::scenario::Scenario;
use tasks::terms::costs::{self, Applies, CostContext, CostTerm};
use tasks::PlanError;

/// `((z_elbow(t_i) - h_table) / 1000)^2 / n_t`, one block per sample `i`.
struct ElbowClearance {
    kin: Arc<ArmKin>,
    table: f64,
    scale: f64,
}

impl Block for ElbowClearance {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let q = self.kin.posture(index[0], x);
        let h = (self.kin.model.forward(&q).elbow()[2] - self.table) * 1e-3;
        out[0] = h * h * self.scale;
    }
}

/// The term as the registry sees it.
struct ElbowClearanceTerm {
    table: f64,
}

impl CostTerm for ElbowClearanceTerm {
    fn name(&self) -> &str {
        "elbow_clearance"
    }
    fn applies_to(&self) -> Applies {
        Applies::Bounce
    }
    fn nonnegative(&self) -> bool {
        true // a square, times a weight >= 0
    }
    fn add(
        &self,
        m: &mut Model,
        term: &str,
        weight: f64,
        ctx: &CostContext,
    ) -> Result<(), PlanError> {
        m.objective(
            term,
            ElbowClearance {
                kin: ctx.kin.clone(),
                table: self.table,
                scale: weight / ctx.n_t as f64,
            },
        )
        .over(IndexSet::range("i", 1..=ctx.n_t))
        .reads(&[ctx.x])
        .add()?;
        Ok(())
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .map_or("scenarios/toy-vehicle.toml", |s| s.as_str());
    let weight: f64 = args.get(1).map_or(Ok(0.1), |w| w.parse())?;
    // The table top of the shipped robot (robot-model/data/aros.toml).
    let table = robot_model::Robot::aros().table_height;
    costs::register(ElbowClearanceTerm { table })?;
    // The scenario names it in a table; here the table is added to the given scenario.
    let text = format!(
        "{}\n[[costs.bounce]]\nname = \"elbow_clearance\"\nweight = {weight:?}\n",
        std::fs::read_to_string(path)?
    );
    let by_name = Scenario::from_str_at(&text, path, std::path::Path::new(path).parent())?;
    let solver = build_solver(&by_name.solver, None)?;
    let p = plan(&by_name, solver.as_ref(), &mut Quiet)?;
    for mv in &p.movements {
        for pr in &mv.problems {
            let terms: Vec<String> = pr
                .terms
                .iter()
                .map(|t| format!("{} {:.6}", t.name, t.value))
                .collect();
            println!("{:8} {:12.8}  {}", pr.name, pr.objective, terms.join(", "));
        }
    }
    Ok(())
}
