//! Cost terms as the scenario writes them: the lists `settings.costs_final` and
//! `settings.costs_bounce` (names, weight 1), the tables `[[costs.final]]` and
//! `[[costs.bounce]]` (a name, a weight, and an expression or a registered term), and the
//! `[parameters]` the expressions may name. Everything is checked here, when the scenario is
//! loaded: names, weights, and each expression (parsed, typed, then evaluated once on a
//! stand-in problem so that a sample or joint index out of range is found now). The extra
//! constraint rows `[[rows.final]]` and `[[rows.bounce]]` (a name, an expression, `min` and/or
//! `max`) are checked the same way ([`resolve_rows`]).

use super::{lookup, names, valid_name, CostUse, RowBounds};
use crate::motion::kin::{ArmKin, Layout};
use crate::motion::trajectory::{bounce, direct, samples};
use crate::terms::expr::{CheckEnv, EvalCtx, ExprTerm, ProblemKind, MAX_OBJECT_SPHERES};
use robot_model::{Arm, CarriedObject, Robot};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::Arc;

/// `[[costs.final]]` and `[[costs.bounce]]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCosts {
    /// Terms of the final posture problems.
    #[serde(default, rename = "final")]
    pub final_terms: Vec<RawCostTerm>,
    /// Terms of the bounce posture problems.
    #[serde(default)]
    pub bounce: Vec<RawCostTerm>,
}

/// One `[[costs.*]]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCostTerm {
    /// The term's name (a registered term's name when there is no `expr`).
    pub name: String,
    /// Its weight (1 unless given).
    #[serde(default = "one")]
    pub weight: f64,
    /// The expression.
    #[serde(default)]
    pub expr: Option<String>,
}

fn one() -> f64 {
    1.0
}

/// `[[rows.final]]` and `[[rows.bounce]]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRows {
    /// Rows of the final posture problems.
    #[serde(default, rename = "final")]
    pub final_rows: Vec<RawRow>,
    /// Rows of the bounce posture problems.
    #[serde(default)]
    pub bounce: Vec<RawRow>,
}

/// One `[[rows.*]]` table: `min <= expr <= max`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRow {
    /// The row's name: its constraint family in the model and in reports.
    pub name: String,
    /// The expression; with the sample `t` left free (bounce rows), one row per sample.
    pub expr: String,
    /// The lower bound (none unless given).
    #[serde(default)]
    pub min: Option<f64>,
    /// The upper bound (none unless given).
    #[serde(default)]
    pub max: Option<f64>,
}

/// What the expressions of a scenario are checked against.
pub struct LoadEnv<'a> {
    /// The scenario file (for messages).
    pub path: &'a str,
    /// The robot.
    pub robot: &'a Robot,
    /// `[parameters]`.
    pub parameters: &'a BTreeMap<String, f64>,
    /// The scene's object names and centres.
    pub objects: Vec<(String, [f64; 3])>,
    /// N_T, T_d, t_b.
    pub n_t: usize,
    /// T_d (s).
    pub td: f64,
    /// t_b.
    pub tb: f64,
}

/// Names an expression reserves: a parameter cannot take them.
const RESERVED: [&str; 5] = ["pi", "n_t", "td", "tb", "dt"];

/// Checks `[parameters]`: names usable in an expression, finite values.
pub fn check_parameters(p: &BTreeMap<String, f64>) -> Result<(), (String, String)> {
    for (k, v) in p {
        let field = format!("parameters.{k}");
        let ident = k
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ident {
            return Err((
                field,
                "a parameter name is letters, digits and `_`, not starting with a digit".into(),
            ));
        }
        if RESERVED.contains(&k.as_str()) || crate::terms::expr::is_point_name(k) {
            return Err((field, format!("`{k}` is the name of a constant or a point")));
        }
        if !v.is_finite() {
            return Err((field, format!("must be finite, not {v}")));
        }
    }
    Ok(())
}

/// The terms of one kind of problem: `list` (names, weight 1; `None` when not written) and
/// then `tables`; `["joint_displacement"]` when neither is given. Errors are
/// `(field, message)`.
pub fn resolve(
    env: &LoadEnv,
    kind: ProblemKind,
    list: Option<&[String]>,
    tables: &[RawCostTerm],
) -> Result<Vec<CostUse>, (String, String)> {
    let (list_field, table_field) = match kind {
        ProblemKind::Final => ("settings.costs_final", "costs.final"),
        ProblemKind::Bounce => ("settings.costs_bounce", "costs.bounce"),
    };
    let mut out: Vec<CostUse> = Vec::new();
    let known = || names().join(", ");
    let registered = |name: &str, field: &str| -> Result<(), (String, String)> {
        let t = lookup(name).ok_or_else(|| {
            (
                field.to_string(),
                format!(
                    "unknown cost term `{name}` (known: {}; or give an `expr`)",
                    known()
                ),
            )
        })?;
        if !t.applies_to().allows(kind) {
            return Err((
                field.to_string(),
                format!(
                    "cost term `{name}` does not apply to {} problems",
                    match kind {
                        ProblemKind::Final => "final posture",
                        ProblemKind::Bounce => "bounce posture",
                    }
                ),
            ));
        }
        Ok(())
    };
    let push = |out: &mut Vec<CostUse>, c: CostUse, field: &str| {
        if out.iter().any(|o| o.name == c.name) {
            return Err((
                field.to_string(),
                format!("cost term `{}` is given twice", c.name),
            ));
        }
        out.push(c);
        Ok(())
    };
    if list.is_none() && tables.is_empty() {
        return Ok(vec![CostUse::named("joint_displacement")]);
    }
    for name in list.unwrap_or_default() {
        registered(name, list_field)?;
        push(&mut out, CostUse::named(name), list_field)?;
    }
    let object_names: Vec<String> = env.objects.iter().map(|(n, _)| n.clone()).collect();
    for (i, t) in tables.iter().enumerate() {
        let field = format!("{table_field}[{i}]");
        // A name with spaces (`low elbows`) is the model's `low_elbows`.
        let model_name = t.name.trim().replace(' ', "_");
        if !valid_name(&model_name) {
            return Err((
                format!("{field}.name"),
                format!(
                    "`{}` is not a valid term name (letters, digits, spaces, `_`, `-`, `.`)",
                    t.name
                ),
            ));
        }
        if !(t.weight.is_finite() && t.weight >= 0.0) {
            return Err((
                format!("{field}.weight"),
                format!(
                    "term `{}`: the weight must be finite and >= 0, not {}",
                    t.name, t.weight
                ),
            ));
        }
        let expr = match &t.expr {
            None => {
                registered(&model_name, &format!("{field}.name"))?;
                None
            }
            Some(text) => {
                if lookup(&model_name).is_some() {
                    return Err((
                        format!("{field}.name"),
                        format!("`{model_name}` is a registered term: an expression term needs a name of its own"),
                    ));
                }
                let origin = format!("{}: {field} `{}`", env.path, t.name);
                let cenv = CheckEnv {
                    kind,
                    parameters: env.parameters,
                    objects: &object_names,
                    n_t: env.n_t,
                    td: env.td,
                    tb: env.tb,
                };
                let msg = |e: crate::terms::expr::ExprError| {
                    (
                        format!("{field}.expr"),
                        format!("term `{}`, column {}: {}", t.name, e.column, e.message),
                    )
                };
                let term = ExprTerm::new(text, &origin, &cenv).map_err(msg)?;
                dry_run(env, kind, &term).map_err(msg)?;
                Some(Arc::new(term))
            }
        };
        push(
            &mut out,
            CostUse {
                name: model_name,
                weight: t.weight,
                expr,
                row: None,
            },
            &format!("{field}.name"),
        )?;
    }
    if out.is_empty() {
        return Err((list_field.to_string(), "no cost term".into()));
    }
    Ok(out)
}

/// The extra constraint rows of one kind of problem (`[[rows.final]]` or `[[rows.bounce]]`),
/// each checked as an expression term is, its name not one of `terms` nor another row's.
/// Errors are `(field, message)`.
pub fn resolve_rows(
    env: &LoadEnv,
    kind: ProblemKind,
    rows: &[RawRow],
    terms: &[CostUse],
) -> Result<Vec<CostUse>, (String, String)> {
    let table_field = match kind {
        ProblemKind::Final => "rows.final",
        ProblemKind::Bounce => "rows.bounce",
    };
    let object_names: Vec<String> = env.objects.iter().map(|(n, _)| n.clone()).collect();
    let mut out: Vec<CostUse> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let field = format!("{table_field}[{i}]");
        let model_name = r.name.trim().replace(' ', "_");
        if !valid_name(&model_name) {
            return Err((
                format!("{field}.name"),
                format!(
                    "`{}` is not a valid row name (letters, digits, spaces, `_`, `-`, `.`)",
                    r.name
                ),
            ));
        }
        if terms.iter().chain(&out).any(|c| c.name == model_name) {
            return Err((
                format!("{field}.name"),
                format!("`{model_name}` is given twice (a term or a row of these problems has that name)"),
            ));
        }
        let bound = |v: Option<f64>, which: &str, inf: f64| match v {
            None => Ok(inf),
            Some(v) if v.is_finite() => Ok(v),
            Some(v) => Err((
                format!("{field}.{which}"),
                format!(
                    "row `{}`: `{which}` must be finite, not {v} (leave it out for no bound)",
                    r.name
                ),
            )),
        };
        let lower = bound(r.min, "min", f64::NEG_INFINITY)?;
        let upper = bound(r.max, "max", f64::INFINITY)?;
        if r.min.is_none() && r.max.is_none() {
            return Err((
                field.clone(),
                format!("row `{}` needs `min`, `max` or both", r.name),
            ));
        }
        if lower > upper {
            return Err((
                format!("{field}.min"),
                format!("row `{}`: min {lower} is above max {upper}", r.name),
            ));
        }
        let origin = format!("{}: {field} `{}`", env.path, r.name);
        let cenv = CheckEnv {
            kind,
            parameters: env.parameters,
            objects: &object_names,
            n_t: env.n_t,
            td: env.td,
            tb: env.tb,
        };
        let msg = |e: crate::terms::expr::ExprError| {
            (
                format!("{field}.expr"),
                format!("row `{}`, column {}: {}", r.name, e.column, e.message),
            )
        };
        let row = ExprTerm::row(&r.expr, &origin, &cenv).map_err(msg)?;
        dry_run(env, kind, &row).map_err(msg)?;
        out.push(CostUse {
            name: model_name,
            weight: 1.0,
            expr: Some(Arc::new(row)),
            row: Some(RowBounds { lower, upper }),
        });
    }
    Ok(out)
}

/// Evaluates `term` once on a stand-in problem (the right arm at home, a bounce movement from
/// home to home, a carried object when it names one), a row that reads the free sample `t` at
/// every sample: sample and joint indices out of range are errors now. Non-finite values are
/// checked later, at each problem's own start.
fn dry_run(
    env: &LoadEnv,
    kind: ProblemKind,
    term: &ExprTerm,
) -> Result<(), crate::terms::expr::ExprError> {
    let arm = env.robot.arm(Arm::Right);
    let home = arm.home();
    let taus = samples(env.n_t);
    let layout = match kind {
        ProblemKind::Final => Layout::Final {
            hand: [home[7], home[8], home[9], home[10]],
        },
        ProblemKind::Bounce => Layout::Bounce {
            theta0: home,
            thetaf: home,
            free_hand: true,
            direct: taus.iter().map(|&t| direct(t)).collect(),
            bounce: taus.iter().map(|&t| bounce(t, env.tb)).collect(),
        },
    };
    let carried = if term.uses_carried() {
        CarriedObject::cylinder(
            50.0,
            100.0,
            MAX_OBJECT_SPHERES,
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        )
        .ok()
    } else {
        None
    };
    let kin = Arc::new(ArmKin {
        model: arm.clone(),
        carried,
        layout,
    });
    let x = kin.vars_of(&home);
    let objects = term
        .objects()
        .iter()
        .map(|(n, _)| {
            env.objects
                .iter()
                .find(|(o, _)| o == n)
                .map_or([0.0; 3], |o| o.1)
        })
        .collect();
    let ctx = EvalCtx {
        kin,
        theta0: home,
        thetaf: home,
        n_t: env.n_t,
        dt: env.td / env.n_t as f64,
        objects,
    };
    if term.per_sample() {
        for t in 1..=env.n_t {
            term.row_value_at(&ctx, &x, Some(t), false)?;
        }
        return Ok(());
    }
    term.value_at(&ctx, &x, false).map(|_| ())
}
