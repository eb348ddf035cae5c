//! Regression records of optima: a golden file holds, per problem of a scenario, its size,
//! status, optimum, per-term values and answer, with where the record came from (provenance)
//! and the tolerances it is compared under (issue 14).
//!
//! Every problem is compared and reported, one [`RegressionRow`] each, as it is solved
//! ([`Comparer`]); a problem whose inputs changed because an earlier answer moved is marked
//! *inherited* (see [`Comparer::row`]).
//!
//! Comparisons written `!(a <= b)` are deliberate: they fail on NaN, which must count as
//! moved.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::plan::{Plan, ProblemOut, TermOut, UnsolvedOut};
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// Schema name of the golden files written.
pub const GOLDEN_SCHEMA: &str = "bimanual-golden/2";

/// Schema name of the first golden files (no provenance, answers or terms), still read.
pub const GOLDEN_SCHEMA_V1: &str = "bimanual-golden/1";

/// The tolerances of a comparison (issue 10's rule). A problem regresses when its answer
/// - is worse than the record: `f > f_golden + max(objective_abs, objective_rel |f_golden|)`;
/// - is not feasible: the model's largest violation above `feasibility`;
/// - is not a verified local optimum: the model's KKT residual of the whole problem above `kkt`
///   (or unknown, for a solver without multipliers);
/// - or changed status or size;
///
/// and it is *unsolved* (a regression too) when its status is not a success.
/// An objective better than the record by more than the tolerance is an improvement, to be
/// recorded with `--update`; it is not a regression. An answer at the recorded optimum whose
/// posture moved by more than `posture` (rad, largest joint difference) or one of whose terms
/// moved by more than the objective's tolerance is *changed*: reported, not a regression.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance on an optimum.
    pub objective_rel: f64,
    /// Absolute floor (for optima at or near zero).
    pub objective_abs: f64,
    /// The largest violation an answer may have.
    #[serde(default = "default_feasibility")]
    pub feasibility: f64,
    /// The largest KKT residual of a local optimum.
    #[serde(default = "default_kkt")]
    pub kkt: f64,
    /// The largest joint difference (rad) between an answer and the recorded one.
    #[serde(default = "default_posture")]
    pub posture: f64,
}

fn default_feasibility() -> f64 {
    1e-6
}

fn default_kkt() -> f64 {
    1e-6
}

/// Near a minimum the objective is quadratic in the posture, `f - f* ~ |dx|^2` for curvatures
/// of order 1 (the joint displacement terms, rad^2), so answers within the relative objective
/// tolerance 1e-6 of issue 10 may differ by about `sqrt(1e-6) = 1e-3` rad; more than that is
/// another answer.
fn default_posture() -> f64 {
    1e-3
}

impl Default for Tolerances {
    fn default() -> Self {
        // Issue 10: no worse than 1e-6 relative (1e-9 absolute, for the zero optima of bounce
        // problems that need no bounce), feasible to 1e-6, KKT residual at most 1e-6.
        Self {
            objective_rel: 1e-6,
            objective_abs: 1e-9,
            feasibility: default_feasibility(),
            kkt: default_kkt(),
            posture: default_posture(),
        }
    }
}

impl Tolerances {
    /// How far a value may move from the recorded `golden`: `max(objective_abs,
    /// objective_rel |golden|)`.
    pub fn slack(&self, golden: f64) -> f64 {
        self.objective_abs.max(self.objective_rel * golden.abs())
    }
}

/// The fingerprint of TOML text: the SHA-256 of its parsed content as JSON with sorted keys
/// (comments, spacing and the order of tables do not count), or of the bytes when it does not
/// parse.
pub fn toml_hash(text: &str) -> String {
    match text.parse::<toml::Table>() {
        Ok(t) => crate::files::sha256_hex(
            serde_json::to_string(&sorted(serde_json::to_value(t).unwrap_or_default()))
                .unwrap_or_default()
                .as_bytes(),
        ),
        Err(_) => crate::files::sha256_hex(text.as_bytes()),
    }
}

/// A JSON value with its object keys sorted at every level.
fn sorted(v: serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::Object(m) => {
            let mut kv: Vec<(String, serde_json::Value)> = m.into_iter().collect();
            kv.sort_by(|a, b| a.0.cmp(&b.0));
            serde_json::Value::Object(kv.into_iter().map(|(k, v)| (k, sorted(v))).collect())
        }
        serde_json::Value::Array(a) => {
            serde_json::Value::Array(a.into_iter().map(sorted).collect())
        }
        v => v,
    }
}

/// Where a record came from: enough to tell whether a difference may come from the inputs.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// [`toml_hash`] of the scenario file.
    pub scenario_hash: String,
    /// The robot (`builtin:aros` or its file).
    pub robot: String,
    /// SHA-256 of the robot file's text (the built-in one's for `builtin:aros`), as
    /// `plan.json`'s `robot_sha256`.
    pub robot_hash: String,
    /// The solver's name.
    pub solver: String,
    /// The solver's version: its library's where it has one, with this program's.
    pub solver_version: String,
    /// The solver's options, as the scenario gives them (`[solver.NAME]`).
    pub solver_options: serde_json::Value,
    /// The planner's settings.
    pub settings: serde_json::Value,
}

/// The version of a solver by name: its library's (from pkg-config at build time) and this
/// program's.
pub fn solver_version(name: &str) -> String {
    let lib = match name {
        "ipopt" | "ipopt-lbfgs" => backends::Ipopt::library_version().map(|v| format!("Ipopt {v}")),
        "slsqp" | "mma" | "ccsaq" => {
            backends::Nlopt::library_version().map(|v| format!("NLopt {v}"))
        }
        _ => None,
    };
    let own = format!("bimanual-nlp {}", env!("CARGO_PKG_VERSION"));
    lib.map_or(own.clone(), |l| format!("{l}, {own}"))
}

impl Provenance {
    /// The provenance of a run of `sc` (read from `scenario_text`) with the solver `solver`.
    pub fn of(sc: &Scenario, scenario_text: &str, solver: &str) -> Self {
        let options = sc
            .solver
            .sections
            .get(solver)
            .cloned()
            .or_else(|| (solver == sc.solver.name).then(|| sc.solver.options.clone()))
            .unwrap_or_default();
        let s = &sc.settings;
        let settings = serde_json::json!({
            "td": s.timing.td,
            "tb": s.timing.tb,
            "n_t": s.n_t,
            "pose_mode": format!("{:?}", s.pose_mode).to_lowercase(),
            "obstacle_clearance": s.obstacle_clearance,
            "target_clearance": s.target_clearance,
            "limit_margin": s.limit_margin,
            "sample_margin": s.sample_margin,
            "bounce_starts": s.bounce_starts,
            "start_spread": s.start_spread,
            "screening": s.screening,
            "working_set": s.working_set,
            "costs_final": sc.costs_final.iter().map(|c| (c.name.clone(), c.weight)).collect::<Vec<_>>(),
            "costs_bounce": sc.costs_bounce.iter().map(|c| (c.name.clone(), c.weight)).collect::<Vec<_>>(),
        });
        Self {
            scenario_hash: toml_hash(scenario_text),
            robot: sc.robot_source.clone(),
            robot_hash: sc.robot_sha256.clone(),
            solver: solver.to_string(),
            solver_version: solver_version(solver),
            solver_options: sorted(serde_json::to_value(options).unwrap_or_default()),
            settings: sorted(settings),
        }
    }

    /// How `now` differs from this record, one line per field.
    pub fn differences(&self, now: &Provenance) -> Vec<String> {
        let mut out = Vec::new();
        let mut diff = |what: &str, a: String, b: String| {
            if a != b {
                out.push(format!("{what}: recorded {a}, now {b}"));
            }
        };
        diff(
            "scenario file (hash of its content)",
            self.scenario_hash.clone(),
            now.scenario_hash.clone(),
        );
        diff("robot", self.robot.clone(), now.robot.clone());
        diff(
            "robot file (hash of its content)",
            self.robot_hash.clone(),
            now.robot_hash.clone(),
        );
        diff("solver", self.solver.clone(), now.solver.clone());
        diff(
            "solver version",
            self.solver_version.clone(),
            now.solver_version.clone(),
        );
        diff(
            "solver options",
            self.solver_options.to_string(),
            now.solver_options.to_string(),
        );
        if self.settings != now.settings {
            let (a, b) = (&self.settings, &now.settings);
            let keys: std::collections::BTreeSet<&String> = a
                .as_object()
                .into_iter()
                .chain(b.as_object())
                .flat_map(|m| m.keys())
                .collect();
            for k in keys {
                let (x, y) = (a.get(k), b.get(k));
                if x != y {
                    let show = |v: Option<&serde_json::Value>| {
                        v.map_or_else(|| "nothing".to_string(), |v| v.to_string())
                    };
                    out.push(format!(
                        "setting `{k}`: recorded {}, now {}",
                        show(x),
                        show(y)
                    ));
                }
            }
        }
        out
    }
}

/// One problem's record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GoldenProblem {
    /// Problem name (`P1a`, ...).
    pub name: String,
    /// Variables.
    pub n: usize,
    /// Rows.
    pub m: usize,
    /// Status after the model's recheck.
    pub status: String,
    /// The optimum.
    pub objective: f64,
    /// The model's largest violation at the recorded answer.
    #[serde(default)]
    pub max_violation: f64,
    /// The model's KKT residual at the recorded answer, where known.
    #[serde(default)]
    pub kkt_residual: Option<f64>,
    /// Each term's value at the recorded answer (absent in `bimanual-golden/1` records).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub terms: Vec<TermOut>,
    /// The recorded answer (rad; absent in `bimanual-golden/1` records).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub x: Vec<f64>,
}

/// A golden file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Golden {
    /// [`GOLDEN_SCHEMA`] (or [`GOLDEN_SCHEMA_V1`] for a record of the first form).
    pub schema: String,
    /// The scenario's name.
    pub scenario: String,
    /// The solver the record was made with.
    pub solver: String,
    /// Where the record came from (absent in `bimanual-golden/1` records).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<Provenance>,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// Every problem, in solve order.
    pub problems: Vec<GoldenProblem>,
}

impl Golden {
    /// The record of a plan, with the given tolerances and no provenance.
    pub fn of(plan: &Plan, tolerances: Tolerances) -> Self {
        Self {
            schema: GOLDEN_SCHEMA.into(),
            scenario: plan.scenario.clone(),
            solver: plan.solver.clone(),
            provenance: None,
            tolerances,
            problems: plan
                .movements
                .iter()
                .flat_map(|m| &m.problems)
                .map(|p| GoldenProblem {
                    name: p.name.clone(),
                    n: p.n,
                    m: p.m,
                    status: p.status.clone(),
                    objective: p.objective,
                    max_violation: p.max_violation,
                    kkt_residual: p.kkt_residual,
                    terms: p.terms.clone(),
                    x: p.x.clone(),
                })
                .collect(),
        }
    }

    /// The same record with its provenance.
    pub fn with_provenance(mut self, p: Provenance) -> Self {
        self.provenance = Some(p);
        self
    }
}

/// How one problem compares with its record.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Within the tolerances of the record in objective, answer and terms; feasible, a
    /// verified local optimum.
    Unchanged,
    /// Better than the record: to be recorded anew with `--update`.
    Improved,
    /// At the recorded optimum, but the answer or a term moved beyond the tolerances.
    Changed,
    /// A regression (see [`Tolerances`]).
    Regressed,
    /// Not solved (its status is not a success): a regression.
    Unsolved,
}

impl Verdict {
    /// The word printed.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Unchanged => "unchanged",
            Verdict::Improved => "IMPROVED",
            Verdict::Changed => "changed",
            Verdict::Regressed => "REGRESSED",
            Verdict::Unsolved => "UNSOLVED",
        }
    }
}

/// A term's value then and now.
#[derive(Clone, Debug, PartialEq)]
pub struct TermChange {
    /// The term.
    pub name: String,
    /// Its recorded value, if recorded.
    pub golden: Option<f64>,
    /// Its value now, if the problem has it.
    pub now: Option<f64>,
    /// Whether it moved beyond the tolerance.
    pub moved: bool,
}

/// One problem's line of a [`Regression`].
#[derive(Clone, Debug, PartialEq)]
pub struct RegressionRow {
    /// Problem name.
    pub name: String,
    /// The recorded optimum.
    pub golden: f64,
    /// The new objective.
    pub now: f64,
    /// The new status.
    pub status: String,
    /// The new answer's largest violation.
    pub violation: f64,
    /// The new answer's KKT residual, where known.
    pub kkt: Option<f64>,
    /// The largest joint difference (rad) from the recorded answer, where one is recorded.
    pub dx: Option<f64>,
    /// Every term, then and now.
    pub terms: Vec<TermChange>,
    /// `Some(P)` when the problem's inputs changed because the answer of the earlier final
    /// posture problem `P` moved (or was not solved).
    pub inherited: Option<String>,
    /// Whether `inherited` is known: false after an earlier problem whose record has no
    /// answer (`bimanual-golden/1`).
    pub inputs_known: bool,
    /// For an unsolved problem: its worst row at the best point found, and by how much.
    pub worst_row: Option<(String, f64)>,
    /// The verdict.
    pub verdict: Verdict,
    /// Why, in words (empty when unchanged).
    pub reasons: Vec<String>,
}

impl RegressionRow {
    /// `(now - golden) / |golden|`, or `None` for a record at zero (below the absolute
    /// tolerance), where a relative change means nothing.
    pub fn relative_change(&self, abs_tol: f64) -> Option<f64> {
        (self.golden.abs() > abs_tol).then(|| (self.now - self.golden) / self.golden.abs())
    }

    /// The change as printed: relative where the record is not at zero, absolute (`abs`)
    /// where it is.
    pub fn change(&self, abs_tol: f64) -> String {
        if self.now.is_nan() {
            return "-".into();
        }
        match self.relative_change(abs_tol) {
            Some(r) => format!("{r:+.2e}"),
            None => format!("{:+.1e} abs", self.now - self.golden),
        }
    }

    /// The table's line (see [`Regression::header`]).
    pub fn line(&self, abs_tol: f64) -> String {
        let kkt = self
            .kkt
            .map_or_else(|| "-".to_string(), |v| format!("{v:.1e}"));
        let dx = self
            .dx
            .map_or_else(|| "-".to_string(), |v| format!("{v:.1e}"));
        let inputs = match &self.inherited {
            Some(p) => format!("after {p}"),
            None if self.inputs_known => "same".to_string(),
            None => "?".to_string(),
        };
        format!(
            "{:<8} {:>16.10} {:>16.10} {:>12} {:>9.1e} {kkt:>9} {dx:>9} {inputs:<11} {}",
            self.name,
            self.golden,
            self.now,
            self.change(abs_tol),
            self.violation,
            self.verdict.word()
        )
    }

    /// The lines under the table's line: the terms of a problem with several or with one that
    /// moved, the worst row of an unsolved problem, the reasons.
    pub fn details(&self) -> Vec<String> {
        let mut out = Vec::new();
        let changed = self.verdict == Verdict::Changed && self.terms.iter().any(|t| t.moved);
        if self.terms.len() > 1 || changed {
            for t in &self.terms {
                let v = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |x| format!("{x:.10}"));
                out.push(format!(
                    "  term {:<22} {:>16} {:>16}{}",
                    t.name,
                    v(t.golden),
                    v(t.now),
                    if t.moved { "  moved" } else { "" }
                ));
            }
        }
        if let Some((row, v)) = &self.worst_row {
            out.push(format!(
                "  worst row at the best point found: {row} by {v:.3e}"
            ));
        }
        for r in &self.reasons {
            out.push(format!("  {r}"));
        }
        out
    }
}

/// What moved between a golden record and a new plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Regression {
    /// Per problem, in solve order.
    pub rows: Vec<RegressionRow>,
    /// Every difference that is a regression, in words (those of the rows, problems missing or
    /// new, another scenario or solver).
    pub failures: Vec<String>,
    /// Every better optimum, in words (to record with `--update`).
    pub improvements: Vec<String>,
    /// How the provenance differs from the record's (not regressions by themselves; they say
    /// where a difference may come from).
    pub provenance: Vec<String>,
    /// The absolute tolerance, for printing relative changes.
    abs_tol: f64,
}

impl Regression {
    /// Whether nothing regressed (improvements and changes are not regressions).
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// The table's header line.
    pub fn header() -> String {
        format!(
            "{:<8} {:>16} {:>16} {:>12} {:>9} {:>9} {:>9} {:<11} verdict",
            "problem", "golden", "now", "change", "max_viol", "kkt", "max|dx|", "inputs"
        )
    }

    /// How many rows have each verdict, and how many are inherited, in words.
    pub fn summary(&self) -> String {
        let count = |v: Verdict| self.rows.iter().filter(|r| r.verdict == v).count();
        format!(
            "{} problems: {} unchanged, {} improved, {} changed, {} regressed, {} unsolved; {} inherited (inputs changed by an earlier answer)",
            self.rows.len(),
            count(Verdict::Unchanged),
            count(Verdict::Improved),
            count(Verdict::Changed),
            count(Verdict::Regressed),
            count(Verdict::Unsolved),
            self.rows.iter().filter(|r| r.inherited.is_some()).count()
        )
    }

    /// The lines after the table: provenance, improvements, regressions, the summary.
    pub fn footer(&self) -> Vec<String> {
        let mut out = Vec::new();
        for p in &self.provenance {
            out.push(format!("provenance: {p}"));
        }
        for imp in &self.improvements {
            out.push(format!("improvement: {imp}"));
        }
        for fail in &self.failures {
            out.push(format!("regression: {fail}"));
        }
        out.push(self.summary());
        out
    }
}

impl fmt::Display for Regression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", Self::header())?;
        for r in &self.rows {
            writeln!(f, "{}", r.line(self.abs_tol))?;
            for d in r.details() {
                writeln!(f, "{d}")?;
            }
        }
        for l in self.footer() {
            writeln!(f, "{l}")?;
        }
        Ok(())
    }
}

/// Compares the problems of a run with a record one by one, as they are solved: feed it each
/// problem with [`Comparer::row`], then [`Comparer::finish`].
#[derive(Clone, Debug)]
pub struct Comparer<'a> {
    golden: &'a Golden,
    /// The first earlier final posture problem whose answer moved (or was not solved).
    moved: Option<String>,
    /// Whether an earlier answer's move is unknown (a record without answers).
    unknown: bool,
    regression: Regression,
}

impl<'a> Comparer<'a> {
    /// A comparison with `golden`; `provenance` is the run's, compared with the record's.
    pub fn new(
        golden: &'a Golden,
        scenario: &str,
        solver: &str,
        provenance: Option<&Provenance>,
    ) -> Self {
        let mut failures = Vec::new();
        if golden.scenario != scenario {
            failures.push(format!(
                "scenario `{scenario}` against a record of `{}`",
                golden.scenario
            ));
        }
        if golden.solver != solver {
            failures.push(format!(
                "solver `{solver}` against a record made with `{}`",
                golden.solver
            ));
        }
        let mut prov = Vec::new();
        match (&golden.provenance, provenance) {
            (Some(g), Some(p)) => prov = g.differences(p),
            (None, Some(_)) => prov.push(format!(
                "the record has none (schema `{}`): differences cannot be traced to the inputs",
                golden.schema
            )),
            _ => {}
        }
        Self {
            golden,
            moved: None,
            unknown: false,
            regression: Regression {
                rows: Vec::new(),
                failures,
                improvements: Vec::new(),
                provenance: prov,
                abs_tol: golden.tolerances.objective_abs,
            },
        }
    }

    /// How the run's provenance differs from the record's, known before anything is solved.
    pub fn provenance(&self) -> &[String] {
        &self.regression.provenance
    }

    /// The absolute tolerance on objectives (for [`RegressionRow::line`]).
    pub fn abs_tol(&self) -> f64 {
        self.golden.tolerances.objective_abs
    }

    /// Compares problem `p` of the run (with `unsolved` when it was not solved) with its
    /// record, records the row and returns it (`None` for a problem the record lacks: a
    /// failure). A problem is *inherited* when an earlier final posture problem's answer moved
    /// beyond the posture tolerance or was not solved: the inputs of every later problem (the
    /// arms' postures, the objects' places, a bounce problem's final posture) are made from
    /// those answers; a bounce posture is the input of nothing.
    pub fn row(
        &mut self,
        p: &ProblemOut,
        unsolved: Option<&UnsolvedOut>,
    ) -> Option<&RegressionRow> {
        let tol = &self.golden.tolerances;
        let Some(g) = self.golden.problems.iter().find(|g| g.name == p.name) else {
            self.regression
                .failures
                .push(format!("{}: new problem, not in the record", p.name));
            return None;
        };
        let success = ["optimal", "acceptable", "feasible"].contains(&p.status.as_str());
        let slack = tol.slack(g.objective);
        let inherited = self.moved.clone();
        let inputs_known = !self.unknown;
        let mut reasons = Vec::new();
        let mut regressed = Vec::new();
        if p.objective > g.objective + slack || p.objective.is_nan() {
            regressed.push(format!(
                "objective {} -> {} (worse by {:.3e}; tolerance {:.1e} relative, {:.1e} absolute)",
                g.objective,
                p.objective,
                p.objective - g.objective,
                tol.objective_rel,
                tol.objective_abs
            ));
        }
        if p.max_violation > tol.feasibility || p.max_violation.is_nan() {
            regressed.push(format!(
                "not feasible: largest violation {:.3e} > {:.1e}",
                p.max_violation, tol.feasibility
            ));
        }
        match p.kkt_residual {
            Some(k) if k <= tol.kkt => {}
            Some(k) => regressed.push(format!(
                "not a verified local optimum: KKT residual {k:.3e} > {:.1e}",
                tol.kkt
            )),
            None => regressed
                .push("not a verified local optimum: the solver gave no multipliers".to_string()),
        }
        if (p.n, p.m) != (g.n, g.m) {
            regressed.push(format!("size {} x {} -> {} x {}", g.n, g.m, p.n, p.m));
        }
        if p.status != g.status {
            regressed.push(format!("status {} -> {}", g.status, p.status));
        }
        let dx = (!g.x.is_empty() && g.x.len() == p.x.len()).then(|| {
            g.x.iter()
                .zip(&p.x)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, |w: f64, d| if d > w || d.is_nan() { d } else { w })
        });
        let mut names: Vec<&str> = g.terms.iter().map(|t| t.name.as_str()).collect();
        for t in &p.terms {
            if !names.contains(&t.name.as_str()) {
                names.push(&t.name);
            }
        }
        let terms: Vec<TermChange> = names
            .iter()
            .map(|&n| {
                let golden = g.terms.iter().find(|t| t.name == n).map(|t| t.value);
                let now = p.terms.iter().find(|t| t.name == n).map(|t| t.value);
                let moved = match (golden, now) {
                    (Some(a), Some(b)) => !((b - a).abs() <= tol.slack(a)),
                    // A record without terms says nothing about them.
                    (None, _) => false,
                    (Some(_), None) => true,
                };
                TermChange {
                    name: n.to_string(),
                    golden,
                    now,
                    moved,
                }
            })
            .collect();
        let verdict = if !success {
            Verdict::Unsolved
        } else if !regressed.is_empty() {
            Verdict::Regressed
        } else if p.objective < g.objective - slack {
            Verdict::Improved
        } else if dx.is_some_and(|d| !(d <= tol.posture)) || terms.iter().any(|t| t.moved) {
            Verdict::Changed
        } else {
            Verdict::Unchanged
        };
        let cause = inherited.as_ref().map_or_else(String::new, |q| {
            format!(" (inherited: the answer of {q} moved)")
        });
        match verdict {
            Verdict::Unsolved => {
                // Worse, infeasible, not verified and another status all follow from it.
                let mut s = format!(
                    "not solved ({})",
                    unsolved.map_or(p.status.as_str(), |u| u.status.as_str())
                );
                if let Some(u) = unsolved {
                    s.push_str(&format!(
                        "; worst row at the best point found {} by {:.3e}",
                        u.worst_row, u.violation
                    ));
                }
                self.regression
                    .failures
                    .push(format!("{}: {s}{cause}", p.name));
                reasons.push(format!(
                    "not solved ({})",
                    unsolved.map_or(p.status.as_str(), |u| u.status.as_str())
                ));
            }
            Verdict::Regressed => {
                for r in &regressed {
                    self.regression
                        .failures
                        .push(format!("{}: {r}{cause}", p.name));
                }
                reasons = regressed;
            }
            Verdict::Improved => {
                let s = format!(
                    "objective {} -> {} (better by {:.3e}): record it with --update",
                    g.objective,
                    p.objective,
                    g.objective - p.objective
                );
                self.regression
                    .improvements
                    .push(format!("{}: {s}{cause}", p.name));
                reasons.push(s);
            }
            Verdict::Changed => {
                if let Some(d) = dx.filter(|&d| !(d <= tol.posture)) {
                    reasons.push(format!(
                        "answer moved: largest joint difference {d:.3e} rad > {:.1e} at the same optimum",
                        tol.posture
                    ));
                }
                for t in terms.iter().filter(|t| t.moved) {
                    reasons.push(format!("term `{}` moved at the same optimum", t.name));
                }
            }
            Verdict::Unchanged => {}
        }
        if g.x.is_empty() {
            self.unknown = true;
        }
        let moved = !success || dx.is_some_and(|d| !(d <= tol.posture));
        if p.kind == "final" && moved && self.moved.is_none() {
            self.moved = Some(p.name.clone());
        }
        self.regression.rows.push(RegressionRow {
            name: p.name.clone(),
            golden: g.objective,
            now: p.objective,
            status: p.status.clone(),
            violation: p.max_violation,
            kkt: p.kkt_residual,
            dx,
            terms,
            inherited,
            inputs_known,
            worst_row: unsolved.map(|u| (u.worst_row.clone(), u.violation)),
            verdict,
            reasons,
        });
        self.regression.rows.last()
    }

    /// The whole comparison: problems of the record that the run did not reach are failures.
    pub fn finish(mut self) -> Regression {
        for g in &self.golden.problems {
            if !self.regression.rows.iter().any(|r| r.name == g.name) {
                self.regression
                    .failures
                    .push(format!("{}: missing from the new plan", g.name));
            }
        }
        if self.unknown {
            self.regression.provenance.push(
                "the record has no answers: `inherited` cannot be told (record it anew with --update)"
                    .into(),
            );
        }
        self.regression
    }
}

/// Compares a new plan (complete, or what a run that kept going knows) with a golden record
/// under the record's [`Tolerances`], with the run's provenance where known.
pub fn compare_with(golden: &Golden, plan: &Plan, provenance: Option<&Provenance>) -> Regression {
    let mut c = Comparer::new(golden, &plan.scenario, &plan.solver, provenance);
    let unsolved = plan
        .incomplete
        .as_ref()
        .map(|i| i.unsolved.as_slice())
        .unwrap_or_default();
    let rows = plan
        .movements
        .iter()
        .flat_map(|m| &m.problems)
        .chain(plan.incomplete.iter().flat_map(|i| &i.unfinished));
    for p in rows {
        let u = unsolved.iter().find(|u| u.problem == p.name);
        c.row(p, u);
    }
    c.finish()
}

/// [`compare_with`] without provenance.
pub fn compare(golden: &Golden, plan: &Plan) -> Regression {
    compare_with(golden, plan, None)
}

/// Why a golden file cannot be used (issue 12, item 10): the file and the field at fault.
#[derive(Debug, thiserror::Error)]
#[error("golden file `{path}`: {field}{message}")]
pub struct GoldenFileError {
    /// The file.
    pub path: PathBuf,
    /// The field's path (`tolerances.kkt`, `problems[3].name`) followed by `: `, or empty.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// Reads a golden file and validates it: its schema, JSON with no unknown or repeated field,
/// every tolerance finite and non-negative, every problem named once with a finite objective.
pub fn read_golden(path: impl AsRef<Path>) -> Result<Golden, GoldenFileError> {
    let path = path.as_ref();
    // Schema 2 (issue 14) adds provenance, answers and terms; schema 1 is still read.
    let schema_ok = |s: &str| s == GOLDEN_SCHEMA || s == GOLDEN_SCHEMA_V1;
    let err = |field: &str, message: String| GoldenFileError {
        path: path.to_path_buf(),
        field: if field.is_empty() {
            String::new()
        } else {
            format!("`{field}`: ")
        },
        message,
    };
    let text = crate::files::read_bounded(path, crate::files::GOLDEN_FILE_LIMIT, "a golden file")
        .map_err(|e| err("", format!("cannot read it: {e}")))?;
    let json =
        |e: serde_json::Error| err("", format!("line {}, column {}: {e}", e.line(), e.column()));
    let v: serde_json::Value = serde_json::from_str(&text).map_err(json)?;
    if let Some(s) = v.get("schema").and_then(|s| s.as_str()) {
        if !schema_ok(s) {
            return Err(err(
                "schema",
                format!("is `{s}`, expected `{GOLDEN_SCHEMA}` (or `{GOLDEN_SCHEMA_V1}`)"),
            ));
        }
    }
    // Unknown fields: the record's types accept extra fields, a golden file must not have any.
    let known = |value: &serde_json::Value, field: &str, keys: &[&str]| {
        if let Some(o) = value.as_object() {
            if let Some(k) = o.keys().find(|k| !keys.contains(&k.as_str())) {
                return Err(err(
                    field,
                    format!("unknown field `{k}` (known: {})", keys.join(", ")),
                ));
            }
        }
        Ok(())
    };
    known(
        &v,
        "",
        &[
            "schema",
            "scenario",
            "solver",
            "provenance",
            "tolerances",
            "problems",
        ],
    )?;
    known(
        &v["tolerances"],
        "tolerances",
        &[
            "objective_rel",
            "objective_abs",
            "feasibility",
            "kkt",
            "posture",
        ],
    )?;
    if let Some(ps) = v["problems"].as_array() {
        for (i, p) in ps.iter().enumerate() {
            known(
                p,
                &format!("problems[{i}]"),
                &[
                    "name",
                    "n",
                    "m",
                    "status",
                    "objective",
                    "max_violation",
                    "kkt_residual",
                    "terms",
                    "x",
                ],
            )?;
        }
    }
    // serde_json keeps the last of a repeated key in a `Value`; the typed parse refuses it.
    let g: Golden = serde_json::from_str(&text).map_err(json)?;
    if !schema_ok(&g.schema) {
        return Err(err(
            "schema",
            format!(
                "is `{}`, expected `{GOLDEN_SCHEMA}` (or `{GOLDEN_SCHEMA_V1}`)",
                g.schema
            ),
        ));
    }
    let t = &g.tolerances;
    for (f, x) in [
        ("objective_rel", t.objective_rel),
        ("objective_abs", t.objective_abs),
        ("feasibility", t.feasibility),
        ("kkt", t.kkt),
        ("posture", t.posture),
    ] {
        if !(x >= 0.0 && x.is_finite()) {
            return Err(err(
                &format!("tolerances.{f}"),
                format!("is {x}, expected a finite number >= 0"),
            ));
        }
    }
    if g.problems.is_empty() {
        return Err(err(
            "problems",
            "is empty: a record has at least one problem".into(),
        ));
    }
    for (i, p) in g.problems.iter().enumerate() {
        if let Some(j) = g.problems[..i].iter().position(|q| q.name == p.name) {
            return Err(err(
                &format!("problems[{i}].name"),
                format!("`{}` is recorded twice (also problems[{j}])", p.name),
            ));
        }
        if !p.objective.is_finite() {
            return Err(err(
                &format!("problems[{i}].objective"),
                format!("is {}, expected a finite number", p.objective),
            ));
        }
        if !(p.max_violation >= 0.0 && p.max_violation.is_finite()) {
            return Err(err(
                &format!("problems[{i}].max_violation"),
                format!("is {}, expected a finite number >= 0", p.max_violation),
            ));
        }
    }
    Ok(g)
}
