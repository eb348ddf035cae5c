//! A solver built from a scenario's `[solver]` table (or the CLI's `--solver`).

use crate::scenario::SolverSpec;
use backends::{
    Algorithm, Clarabel, Hessian, Ipopt, IpoptSettings, Nlopt, NloptSettings, Solver, Sqp,
    SqpSettings,
};
use thiserror::Error;

/// A solver that cannot be set up as asked.
#[derive(Debug, Error)]
pub enum SetupError {
    /// Unknown solver name.
    #[error("unknown solver `{name}` (known: {})", backends::SOLVER_NAMES.join(", "))]
    UnknownSolver {
        /// The name given.
        name: String,
    },
    /// An option the solver does not take, or a value of the wrong type.
    #[error("solver `{solver}`: option `{option}`: {message}")]
    Option {
        /// The solver.
        solver: String,
        /// The option.
        option: String,
        /// What is wrong.
        message: String,
    },
    /// The settings do not validate.
    #[error("solver `{solver}`: {message}")]
    Settings {
        /// The solver.
        solver: String,
        /// What is wrong.
        message: String,
    },
}

/// Builds the solver named `name` (the spec's unless overridden) with that solver's section
/// of the spec (`[solver.NAME]`, or `[solver.options]` for the named solver), or its defaults
/// when it has none (issue 12, item 8).
///
/// Ipopt takes any Ipopt option by name (a TOML float is a numeric option, an integer an
/// integer option, a string a string option); Ipopt itself rejects an unknown one when the
/// solve starts, naming it. NLopt takes `xtol_rel`, `xtol_abs`, `ftol_rel`, `ftol_abs`,
/// `maxeval`, `maxtime`; SQP `tol`, `feasibility_tol`, `max_iter`; Clarabel none.
pub fn build_solver(spec: &SolverSpec, name: Option<&str>) -> Result<Box<dyn Solver>, SetupError> {
    let name = name.unwrap_or(&spec.name);
    let empty = toml::Table::new();
    let options = match spec.sections.get(name) {
        Some(o) => o,
        // A spec made in code with `options` only: they are the named solver's.
        None if name == spec.name => &spec.options,
        None => &empty,
    };
    let opt_err = |option: &str, message: &str| SetupError::Option {
        solver: name.to_string(),
        option: option.to_string(),
        message: message.to_string(),
    };
    let num = |k: &str, v: &toml::Value| -> Result<f64, SetupError> {
        match v {
            toml::Value::Float(x) => Ok(*x),
            toml::Value::Integer(i) => Ok(*i as f64),
            _ => Err(opt_err(k, "expects a number")),
        }
    };
    match name {
        "ipopt" | "ipopt-lbfgs" => {
            let mut b = IpoptSettings::builder();
            if name == "ipopt-lbfgs" {
                b = b.hessian(Hessian::LimitedMemory);
            }
            for (k, v) in options {
                b = match (k.as_str(), v) {
                    ("tol", v) => b.tol(num(k, v)?),
                    ("max_iter", toml::Value::Integer(i)) if *i > 0 => b.max_iter(*i as usize),
                    ("max_iter", _) => return Err(opt_err(k, "expects a positive integer")),
                    (_, toml::Value::Float(x)) => b.option_num(k, *x),
                    (_, toml::Value::Integer(i)) => {
                        let i =
                            i32::try_from(*i).map_err(|_| opt_err(k, "integer out of range"))?;
                        b.option_int(k, i)
                    }
                    (_, toml::Value::String(s)) => b.option_str(k, s),
                    _ => return Err(opt_err(k, "expects a number or a string")),
                };
            }
            let s = b.build().map_err(|e| SetupError::Settings {
                solver: name.to_string(),
                message: e.to_string(),
            })?;
            Ok(Box::new(Ipopt::new(s)))
        }
        "slsqp" | "mma" | "ccsaq" => {
            let alg = match name {
                "slsqp" => Algorithm::Slsqp,
                "mma" => Algorithm::Mma,
                _ => Algorithm::Ccsaq,
            };
            let mut b = NloptSettings::builder().algorithm(alg);
            for (k, v) in options {
                b = match k.as_str() {
                    "xtol_rel" => b.xtol_rel(num(k, v)?),
                    "xtol_abs" => b.xtol_abs(num(k, v)?),
                    "ftol_rel" => b.ftol_rel(num(k, v)?),
                    "ftol_abs" => b.ftol_abs(num(k, v)?),
                    "maxtime" => b.maxtime(num(k, v)?),
                    "maxeval" => match v {
                        toml::Value::Integer(i) if *i > 0 => b.maxeval(*i as usize),
                        _ => return Err(opt_err(k, "expects a positive integer")),
                    },
                    _ => {
                        return Err(opt_err(
                            k,
                            "not an NLopt setting (xtol_rel, xtol_abs, ftol_rel, ftol_abs, maxeval, maxtime)",
                        ))
                    }
                };
            }
            let s = b.build().map_err(|e| SetupError::Settings {
                solver: name.to_string(),
                message: e.to_string(),
            })?;
            Ok(Box::new(Nlopt::with_settings(s)))
        }
        "clarabel" => {
            if let Some(k) = options.keys().next() {
                return Err(opt_err(k, "Clarabel takes no options here"));
            }
            Ok(Box::new(Clarabel::default()))
        }
        "sqp" => {
            let mut st = SqpSettings::default();
            for (k, v) in options {
                match k.as_str() {
                    "tol" => st.tol = num(k, v)?,
                    "feasibility_tol" => st.feasibility_tol = num(k, v)?,
                    "max_iter" => match v {
                        toml::Value::Integer(i) if *i > 0 => st.max_iter = *i as usize,
                        _ => return Err(opt_err(k, "expects a positive integer")),
                    },
                    _ => {
                        return Err(opt_err(
                            k,
                            "not an SQP setting (tol, feasibility_tol, max_iter)",
                        ))
                    }
                }
            }
            st.validate().map_err(|e| SetupError::Settings {
                solver: name.to_string(),
                message: e.to_string(),
            })?;
            Ok(Box::new(Sqp::new(st)))
        }
        other => Err(SetupError::UnknownSolver {
            name: other.to_string(),
        }),
    }
}

/// `(x - 1)^2`, the objective of [`probe_options`].
struct ProbeObjective;

impl nlp_core::Block for ProbeObjective {
    fn eval<S: nlp_core::Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = (x[0] - 1.0) * (x[0] - 1.0);
    }
}

/// Runs `solver` once on a one-variable problem (`min (x - 1)^2`, `0 <= x <= 2`) to find out
/// whether it takes its options, before any problem of the plan is built (issue 12, item 10):
/// Ipopt checks its options by name only when a solve starts. Returns the option it rejects
/// (`None` when the whole set is rejected) and why; `Ok` when the solve ran, whatever its
/// status otherwise.
pub fn probe_options(solver: &dyn Solver) -> Result<(), (Option<String>, String)> {
    let build = || -> Result<nlp_core::Problem, nlp_core::ModelError> {
        let mut m = nlp_core::Model::new("option-probe");
        let x = m.variables("x", 1).bounds(0.0, 2.0).start(&[0.5]).add()?;
        m.objective("f", ProbeObjective).reads(&[x.all()]).add()?;
        m.compile()
    };
    let p = build().map_err(|e| (None, format!("cannot build the probe problem: {e}")))?;
    match solver.solve(&p, &backends::Start::of(&p), &mut backends::NoObserver) {
        Err(e) => {
            let name = match &e {
                backends::SolverError::InvalidOption { name, .. } => Some(name.clone()),
                _ => None,
            };
            Err((name, e.to_string()))
        }
        Ok(r) if r.native_status.contains("Invalid_Option") => Err((
            None,
            format!(
                "{} refuses its options ({})",
                solver.name(),
                r.native_status
            ),
        )),
        Ok(_) => Ok(()),
    }
}
