//! Cost terms: each is an objective term of the modelling language, chosen by name in the
//! scenario, with a weight. The objective of a problem is the sum of its weighted terms.
//!
//! | name | problems | term |
//! |---|---|---|
//! | `joint_displacement` | Pa, Pb | `sum_k (theta_0,k - theta_k)^2` (rad^2), the paper's eqs. (6) and (11) |
//! | `weighted_joint_displacement` | Pa, Pb | `sum_k w_k (theta_0,k - theta_k)^2`, shoulder joints heavier |
//! | `hand_path` | Pb | `sum_i |H(t_i) - H(t_(i-1))|` (m): length of the sampled hand path |
//!
//! Terms are found by name in a process-wide registry: each built-in term registers itself
//! below, where it is defined ([`BUILTINS`]), and a user's crate adds its own with
//! [`register`] before loading a scenario (`tasks/examples/custom_cost.rs`). Terms written as
//! expressions in the scenario ([`crate::terms::expr`]) need no registration.
//!
//! The scenario's extra constraint rows (`[[rows.final]]`, `[[rows.bounce]]`) travel with the
//! terms: a [`CostUse`] with [`CostUse::row`] set is a constraint family of the problem, named
//! after the row, `min <= expr <= max`, one row or one per sample.

use crate::error::PlanError;
use crate::motion::kin::ArmKin;
use crate::terms::expr::{EvalCtx, ExprError, ExprTerm, ProblemKind};
use crate::terms::setting::ArmSetting;
use autodiff::Scalar;
use nlp_core::{Block, Class, IndexSet, Model, Sel};
use std::sync::{Arc, OnceLock, RwLock};

pub mod load;

/// Which problems a term applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Applies {
    /// Final and bounce posture problems.
    Both,
    /// Final posture problems (Pa) only.
    Final,
    /// Bounce posture problems (Pb) only.
    Bounce,
}

impl Applies {
    /// Whether a problem of `kind` may use the term.
    pub fn allows(self, kind: ProblemKind) -> bool {
        matches!(
            (self, kind),
            (Applies::Both, _)
                | (Applies::Final, ProblemKind::Final)
                | (Applies::Bounce, ProblemKind::Bounce)
        )
    }
}

/// What a term sees of the problem it is added to.
pub struct CostContext<'a> {
    /// The problem's name (`P1b`).
    pub problem: &'a str,
    /// Pa or Pb.
    pub kind: ProblemKind,
    /// The arm and how the variables map to postures ([`ArmKin::posture`] at each sample).
    pub kin: &'a Arc<ArmKin>,
    /// The arm's setting: start posture, obstacles, the other arm.
    pub setting: &'a ArmSetting,
    /// The problem's variables (the final posture in Pa, the bounce posture in Pb).
    pub x: Sel,
    /// The variables' values at the start posture (the reference of the displacement terms).
    pub x0: &'a [f64],
    /// The problem's start point.
    pub start: &'a [f64],
    /// The final posture (Pb; the start posture in Pa).
    pub thetaf: [f64; robot_model::N_JOINTS],
    /// N_T: samples `0..=n_t` of the trajectory (Pb).
    pub n_t: usize,
    /// T_d / N_T (s).
    pub dt: f64,
}

/// A cost term written in Rust: a name, the problems it applies to, and how it adds itself to
/// a problem's model. Register it with [`register`]; the scenario then chooses it by name.
pub trait CostTerm: Send + Sync + 'static {
    /// The name the scenario uses.
    fn name(&self) -> &str;
    /// Which problems may use it.
    fn applies_to(&self) -> Applies {
        Applies::Both
    }
    /// Whether its value is never negative (for a non-negative weight). The bounce search
    /// stops at a start whose objective is 0 only when every term of the problem says so.
    fn nonnegative(&self) -> bool {
        false
    }
    /// Adds the term, named `term`, times `weight`, to `m`.
    fn add(
        &self,
        m: &mut Model,
        term: &str,
        weight: f64,
        ctx: &CostContext,
    ) -> Result<(), PlanError>;
}

/// Why a term cannot be registered.
#[derive(Debug, thiserror::Error)]
pub enum RegisterError {
    /// The name is taken.
    #[error("a cost term named `{0}` is already registered")]
    Duplicate(String),
    /// The name is not usable as a term name.
    #[error("`{0}` is not a valid cost term name (letters, digits, `_`, `-`, `.`)")]
    InvalidName(String),
}

/// The built-in terms, each registered next to its definition below.
pub const BUILTINS: [fn() -> Arc<dyn CostTerm>; 3] = [
    || Arc::new(JointDisplacementTerm { weighted: false }),
    || Arc::new(JointDisplacementTerm { weighted: true }),
    || Arc::new(HandPathTerm),
];

type Registry = RwLock<Vec<Arc<dyn CostTerm>>>;

fn registry() -> &'static Registry {
    static R: OnceLock<Registry> = OnceLock::new();
    R.get_or_init(|| RwLock::new(BUILTINS.iter().map(|f| f()).collect()))
}

/// Whether `name` can name a term (and an objective term of the model).
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// Registers a term written in Rust, so that scenarios loaded afterwards can name it.
pub fn register(term: impl CostTerm) -> Result<(), RegisterError> {
    let name = term.name().to_string();
    if !valid_name(&name) {
        return Err(RegisterError::InvalidName(name));
    }
    let mut r = registry().write().unwrap_or_else(|p| p.into_inner());
    if r.iter().any(|t| t.name() == name) {
        return Err(RegisterError::Duplicate(name));
    }
    r.push(Arc::new(term));
    Ok(())
}

/// The registered term called `name`.
pub fn lookup(name: &str) -> Option<Arc<dyn CostTerm>> {
    let r = registry().read().unwrap_or_else(|p| p.into_inner());
    r.iter().find(|t| t.name() == name).cloned()
}

/// Names of the registered terms, the built-ins first.
pub fn names() -> Vec<String> {
    let r = registry().read().unwrap_or_else(|p| p.into_inner());
    r.iter().map(|t| t.name().to_string()).collect()
}

/// One term of a problem's objective as the scenario chooses it: a name, a weight, and either
/// an expression or (without one) the registered term of that name.
#[derive(Clone, Debug)]
pub struct CostUse {
    /// The term's name in the model and in reports.
    pub name: String,
    /// Its weight (finite, >= 0).
    pub weight: f64,
    /// The expression, for a term written in the scenario.
    pub expr: Option<Arc<ExprTerm>>,
    /// For an extra constraint row (`[[rows.*]]`, always with an expression): its bounds. Such
    /// a use adds a constraint family, not an objective term; `weight` is 1 and unused.
    pub row: Option<RowBounds>,
}

/// The bounds `min <= expr <= max` of an extra constraint row (either may be infinite, not
/// both).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowBounds {
    /// `min` (`-inf` when not given).
    pub lower: f64,
    /// `max` (`+inf` when not given).
    pub upper: f64,
}

impl CostUse {
    /// The registered term `name` with weight 1.
    pub fn named(name: &str) -> Self {
        Self {
            name: name.to_string(),
            weight: 1.0,
            expr: None,
            row: None,
        }
    }

    /// Whether the term is never negative (its weight >= 0 and the term non-negative). An
    /// unregistered name is not (its problem will fail to build anyway). A row adds nothing to
    /// the objective: it is.
    pub fn nonnegative(&self) -> bool {
        if self.row.is_some() {
            return true;
        }
        self.weight >= 0.0
            && match &self.expr {
                Some(e) => e.nonnegative(),
                None => lookup(&self.name).is_some_and(|t| t.nonnegative()),
            }
    }
}

impl From<&str> for CostUse {
    fn from(name: &str) -> Self {
        Self::named(name)
    }
}

impl From<String> for CostUse {
    fn from(name: String) -> Self {
        Self::named(&name)
    }
}

/// Whether every term of `costs` is non-negative, so that 0 bounds the objective below.
pub fn all_nonnegative(costs: &[CostUse]) -> bool {
    costs.iter().all(CostUse::nonnegative)
}

/// Adds the terms `costs` (and the rows among them) to the problem of `ctx`.
pub fn add_terms(m: &mut Model, costs: &[CostUse], ctx: &CostContext) -> Result<(), PlanError> {
    if costs.iter().all(|c| c.row.is_some()) {
        return Err(PlanError::NoCost {
            problem: ctx.problem.to_string(),
        });
    }
    for c in costs {
        match (&c.expr, c.row) {
            (Some(e), Some(b)) => add_row(m, c, e, b, ctx)?,
            (Some(e), None) => add_expr(m, c, e, ctx)?,
            (None, Some(_)) => {
                return Err(PlanError::UnknownCost {
                    cost: c.name.clone(),
                    problem: ctx.problem.to_string(),
                    known: names().join(", "),
                })
            }
            (None, None) => {
                let t = lookup(&c.name).ok_or_else(|| PlanError::UnknownCost {
                    cost: c.name.clone(),
                    problem: ctx.problem.to_string(),
                    known: names().join(", "),
                })?;
                if !t.applies_to().allows(ctx.kind) {
                    return Err(PlanError::CostNotApplicable {
                        cost: c.name.clone(),
                        problem: ctx.problem.to_string(),
                        why: match t.applies_to() {
                            Applies::Bounce => "it applies to bounce posture problems only".into(),
                            _ => "it applies to final posture problems only".into(),
                        },
                    });
                }
                t.add(m, &c.name, c.weight, ctx)?;
            }
        }
    }
    Ok(())
}

/// The context the expression `e` is evaluated in, in the problem of `ctx`: its objects
/// found among the problem's obstacles.
fn expr_ctx(e: &ExprTerm, ctx: &CostContext) -> Result<EvalCtx, PlanError> {
    let fail = |column: usize, message: String| PlanError::CostExpr {
        origin: e.origin.clone(),
        problem: ctx.problem.to_string(),
        column,
        message,
    };
    if e.kind != ctx.kind {
        return Err(fail(
            1,
            "the expression was checked for another kind of problem".into(),
        ));
    }
    let mut objects = Vec::new();
    for (name, col) in e.objects() {
        match ctx.setting.obstacles.iter().find(|o| &o.name == name) {
            Some(o) => objects.push(o.shape.centre),
            None => {
                return Err(fail(
                    *col,
                    format!("object `{name}` is not in the scene of this problem (it is held, or being grasped)"),
                ))
            }
        }
    }
    Ok(EvalCtx {
        kin: ctx.kin.clone(),
        theta0: ctx.setting.theta0,
        thetaf: ctx.thetaf,
        n_t: ctx.n_t,
        dt: ctx.dt,
        objects,
    })
}

fn add_expr(
    m: &mut Model,
    c: &CostUse,
    e: &Arc<ExprTerm>,
    ctx: &CostContext,
) -> Result<(), PlanError> {
    let fail = |column: usize, message: String| PlanError::CostExpr {
        origin: e.origin.clone(),
        problem: ctx.problem.to_string(),
        column,
        message,
    };
    let ectx = expr_ctx(e, ctx)?;
    // Every index, every point and every intermediate value at the start: the checks that
    // the interpreter does not repeat in the solve.
    let v = e
        .value_checked(&ectx, ctx.start)
        .map_err(|er| fail(er.column, format!("at the start: {}", er.message)))?;
    if !(v * c.weight).is_finite() {
        return Err(fail(
            1,
            format!("the weighted value at the start is {}", v * c.weight),
        ));
    }
    m.objective(&c.name, e.block(ectx, c.weight))
        .reads(&[ctx.x])
        .add()?;
    Ok(())
}

/// Adds the row `c` (`b.lower <= e <= b.upper`) as the constraint family `c.name`: one row, or
/// one per sample `i = t = 1..n_t` when it reads the free sample `t`. Every sample is evaluated
/// with every check at the problem's start first.
fn add_row(
    m: &mut Model,
    c: &CostUse,
    e: &Arc<ExprTerm>,
    b: RowBounds,
    ctx: &CostContext,
) -> Result<(), PlanError> {
    let fail = |column: usize, message: String| PlanError::CostExpr {
        origin: e.origin.clone(),
        problem: ctx.problem.to_string(),
        column,
        message,
    };
    let ectx = expr_ctx(e, ctx)?;
    let samples: Vec<Option<usize>> = if e.per_sample() {
        (1..=ctx.n_t).map(Some).collect()
    } else {
        vec![None]
    };
    for &t in &samples {
        let at = |er: ExprError| {
            let sample = t.map(|t| format!(" (t = {t})")).unwrap_or_default();
            fail(er.column, format!("at the start{sample}: {}", er.message))
        };
        e.row_value_at(&ectx, ctx.start, t, true).map_err(at)?;
    }
    let index = if e.per_sample() {
        IndexSet::range("t", 1..=ctx.n_t)
    } else {
        IndexSet::scalar()
    };
    m.constraints(&c.name, index, e.row_block(ectx))
        .reads(&[ctx.x])
        .bounds(b.lower, b.upper)
        .add()
        .map_err(|er| fail(1, format!("the row cannot be added to the model: {er}")))?;
    Ok(())
}

/// Default weights of `weighted_joint_displacement`, per arm joint (then spread and flexion):
/// a choice of this project (the paper has none): moving the shoulder (joints 1, 2) moves the
/// whole arm and costs twice as much as the elbow and the upper-arm rotation, which cost twice as
/// much as the wrist; the hand joints cost as the wrist.
pub const DEFAULT_WEIGHTS: [f64; 9] = [4.0, 4.0, 2.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0];

/// `sum_k w_k (x_k - x0_k)^2`.
pub struct JointDisplacement {
    /// Reference (start) values of the variables.
    pub x0: Vec<f64>,
    /// Weights, one per variable.
    pub weights: Vec<f64>,
}

impl Block for JointDisplacement {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let mut s = S::cst(0.0);
        for ((&xi, &x0), &w) in x.iter().zip(&self.x0).zip(&self.weights) {
            let d = xi - x0;
            s += d * d * w;
        }
        out[0] = s;
    }
}

/// `joint_displacement` and `weighted_joint_displacement` (registered in [`BUILTINS`]).
struct JointDisplacementTerm {
    weighted: bool,
}

impl CostTerm for JointDisplacementTerm {
    fn name(&self) -> &str {
        if self.weighted {
            "weighted_joint_displacement"
        } else {
            "joint_displacement"
        }
    }
    fn nonnegative(&self) -> bool {
        true
    }
    fn add(
        &self,
        m: &mut Model,
        term: &str,
        weight: f64,
        ctx: &CostContext,
    ) -> Result<(), PlanError> {
        let n = ctx.x0.len();
        let weights = if self.weighted {
            DEFAULT_WEIGHTS[..n].iter().map(|w| w * weight).collect()
        } else {
            vec![weight; n]
        };
        m.objective(
            term,
            JointDisplacement {
                x0: ctx.x0.to_vec(),
                weights,
            },
        )
        .reads(&[ctx.x])
        .class(Class::Quadratic)
        .add()?;
        Ok(())
    }
}

/// One segment `|H(t_i) - H(t_(i-1))|` of the hand's path (in metres, so that its size is
/// comparable with the joint displacement in rad^2); the term sums the blocks `i = 1..=n_t`.
pub struct HandPathSegment {
    /// The arm (a bounce layout).
    pub kin: Arc<ArmKin>,
    /// The term's weight.
    pub weight: f64,
}

impl Block for HandPathSegment {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        let i = index[0];
        let a = self.kin.model.arm_frames(&self.kin.posture(i - 1, x))[7].p;
        let b = self.kin.model.arm_frames(&self.kin.posture(i, x))[7].p;
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        // A tiny offset keeps the square root differentiable where the hand stands still.
        out[0] = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 1e-6).sqrt() * (1e-3 * self.weight);
    }
}

/// `hand_path` (registered in [`BUILTINS`]).
struct HandPathTerm;

impl CostTerm for HandPathTerm {
    fn name(&self) -> &str {
        "hand_path"
    }
    fn applies_to(&self) -> Applies {
        Applies::Bounce
    }
    fn nonnegative(&self) -> bool {
        true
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
            HandPathSegment {
                kin: ctx.kin.clone(),
                weight,
            },
        )
        .over(IndexSet::range("i", 1..=ctx.n_t))
        .reads(&[ctx.x])
        .add()?;
        Ok(())
    }
}
