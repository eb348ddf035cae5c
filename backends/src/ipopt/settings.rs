//! Ipopt's settings: the common options typed, any other option by name.

use crate::solver::{check_positive, SettingsError};

/// How Ipopt gets second derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Hessian {
    /// The model's exact Hessian of the Lagrangian (`hessian_approximation exact`).
    #[default]
    Exact,
    /// Ipopt's limited-memory quasi-Newton (L-BFGS) approximation
    /// (`hessian_approximation limited-memory`); the model's Hessian is never evaluated.
    LimitedMemory,
}

/// Ipopt's barrier-parameter update (`mu_strategy`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MuStrategy {
    /// Fiacco–McCormick monotone decrease (Ipopt's default).
    #[default]
    Monotone,
    /// Adaptive update; often fewer iterations on well-scaled problems.
    Adaptive,
}

/// The value of an Ipopt option passed by name.
#[derive(Clone, Debug, PartialEq)]
pub enum OptionValue {
    /// A string option (`AddIpoptStrOption`).
    Str(String),
    /// An integer option (`AddIpoptIntOption`).
    Int(i32),
    /// A number option (`AddIpoptNumOption`).
    Num(f64),
}

impl std::fmt::Display for OptionValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OptionValue::Str(s) => write!(f, "\"{s}\""),
            OptionValue::Int(i) => write!(f, "{i}"),
            OptionValue::Num(x) => write!(f, "{x:e}"),
        }
    }
}

/// Ipopt's settings. Build them with [`IpoptSettings::builder`], which validates; the defaults
/// are Ipopt's own except where noted.
#[derive(Clone, Debug, PartialEq)]
pub struct IpoptSettings {
    /// Relative convergence tolerance (`tol`, default 1e-8).
    pub tol: f64,
    /// "Acceptable" tolerance (`acceptable_tol`, default 1e-6).
    pub acceptable_tol: f64,
    /// Iteration limit (`max_iter`, default 3000).
    pub max_iter: usize,
    /// CPU-time limit in seconds (`max_cpu_time`), `None` for Ipopt's default (1e6).
    pub max_cpu_time: Option<f64>,
    /// Output verbosity 0..=12 (`print_level`); default 0 here (silent), and the banner is
    /// always off (`sb yes`).
    pub print_level: u8,
    /// Exact Hessian (default) or limited-memory quasi-Newton.
    pub hessian: Hessian,
    /// Barrier-parameter strategy (default monotone).
    pub mu_strategy: MuStrategy,
    /// The tolerance on the model's recomputed violation at the returned point above which a
    /// reported success becomes [`crate::Status::ReportedSuccessButInfeasible`] (default 1e-6).
    /// Unless `constr_viol_tol` is given, a tenth of it is passed to Ipopt as `constr_viol_tol`
    /// (Ipopt's own default is 1e-4, looser than this check).
    pub feasibility_tol: f64,
    /// Ipopt's absolute constraint-violation tolerance (`constr_viol_tol`); `None`: a tenth of
    /// `feasibility_tol`. A value above `feasibility_tol` is refused: Ipopt could then succeed
    /// at points the recheck rejects.
    pub constr_viol_tol: Option<f64>,
    /// Ipopt's `bound_relax_factor`: Ipopt relaxes every bound (of the variables and of the
    /// rows) by this factor times `max(1, |bound|)` before solving. Default 0 here (Ipopt's own
    /// default is 1e-8): relaxed, a row `<= 127` may end 1.27e-6 above its bound and fail the
    /// recheck's absolute `feasibility_tol` (hs100, issue 17). With 0, the only violation Ipopt
    /// allows itself is `constr_viol_tol`, a tenth of the recheck's. Values above 0 are
    /// accepted only up to `0.1 feasibility_tol / max(1, largest finite bound)`, which keeps
    /// that rule.
    pub bound_relax_factor: f64,
    /// Wall-clock limit of one solve in seconds, enforced by the model's own callbacks (the
    /// intermediate callback returns false once it is passed); default
    /// [`crate::DEFAULT_TIME_LIMIT`]. Ipopt 3.11 has no wall-clock option of its own.
    pub time_limit: f64,
    /// Limit on the model's objective evaluations in one solve, enforced like `time_limit`;
    /// default [`crate::DEFAULT_EVALUATION_LIMIT`].
    pub max_evaluations: usize,
    /// Any other option, by name, applied after the typed ones (so they win), in order.
    pub options: Vec<(String, OptionValue)>,
}

impl Default for IpoptSettings {
    fn default() -> Self {
        IpoptSettings {
            tol: 1e-8,
            acceptable_tol: 1e-6,
            max_iter: 3000,
            max_cpu_time: None,
            print_level: 0,
            hessian: Hessian::Exact,
            mu_strategy: MuStrategy::Monotone,
            feasibility_tol: 1e-6,
            constr_viol_tol: None,
            bound_relax_factor: 0.0,
            time_limit: crate::DEFAULT_TIME_LIMIT,
            max_evaluations: crate::DEFAULT_EVALUATION_LIMIT,
            options: Vec::new(),
        }
    }
}

impl IpoptSettings {
    /// A builder starting from the defaults.
    pub fn builder() -> IpoptSettingsBuilder {
        IpoptSettingsBuilder(IpoptSettings::default())
    }

    /// Checks every typed setting; named options are checked by Ipopt at solve time.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_positive("tol", self.tol)?;
        check_positive("acceptable_tol", self.acceptable_tol)?;
        check_positive("feasibility_tol", self.feasibility_tol)?;
        if let Some(t) = self.max_cpu_time {
            check_positive("max_cpu_time", t)?;
        }
        check_positive("time_limit", self.time_limit)?;
        if let Some(t) = self.constr_viol_tol {
            check_positive("constr_viol_tol", t)?;
            if t > self.feasibility_tol {
                return Err(SettingsError {
                    name: "constr_viol_tol",
                    value: t.to_string(),
                    requirement: "must not exceed feasibility_tol (Ipopt would succeed at \
                                  points the model's recheck rejects)",
                });
            }
        }
        if !(self.bound_relax_factor >= 0.0 && self.bound_relax_factor.is_finite()) {
            return Err(SettingsError {
                name: "bound_relax_factor",
                value: self.bound_relax_factor.to_string(),
                requirement: "must be finite and >= 0 (0 keeps Ipopt's bounds the model's)",
            });
        }
        if self.max_evaluations == 0 {
            return Err(SettingsError {
                name: "max_evaluations",
                value: "0".into(),
                requirement: "must be positive",
            });
        }
        if i32::try_from(self.max_iter).is_err() {
            return Err(SettingsError {
                name: "max_iter",
                value: self.max_iter.to_string(),
                requirement: "must fit a C int",
            });
        }
        if self.print_level > 12 {
            return Err(SettingsError {
                name: "print_level",
                value: self.print_level.to_string(),
                requirement: "must be in 0..=12",
            });
        }
        for (name, _) in &self.options {
            if name.is_empty() || name.contains('\0') || name.contains(char::is_whitespace) {
                return Err(SettingsError {
                    name: "options",
                    value: format!("{name:?}"),
                    requirement: "option names are non-empty, without spaces or NUL",
                });
            }
        }
        Ok(())
    }
}

/// Builds [`IpoptSettings`]; [`IpoptSettingsBuilder::build`] validates.
///
/// ```
/// use backends::{Hessian, IpoptSettings};
/// let s = IpoptSettings::builder()
///     .tol(1e-10)
///     .hessian(Hessian::LimitedMemory)
///     .option_int("limited_memory_max_history", 10)
///     .build()
///     .unwrap();
/// assert_eq!(s.hessian, Hessian::LimitedMemory);
/// assert!(IpoptSettings::builder().tol(-1.0).build().is_err());
/// ```
#[derive(Clone, Debug)]
pub struct IpoptSettingsBuilder(IpoptSettings);

impl IpoptSettingsBuilder {
    /// Sets `tol`.
    pub fn tol(mut self, v: f64) -> Self {
        self.0.tol = v;
        self
    }
    /// Sets `acceptable_tol`.
    pub fn acceptable_tol(mut self, v: f64) -> Self {
        self.0.acceptable_tol = v;
        self
    }
    /// Sets `max_iter`.
    pub fn max_iter(mut self, v: usize) -> Self {
        self.0.max_iter = v;
        self
    }
    /// Sets `max_cpu_time` in seconds.
    pub fn max_cpu_time(mut self, seconds: f64) -> Self {
        self.0.max_cpu_time = Some(seconds);
        self
    }
    /// Sets `print_level` (0..=12).
    pub fn print_level(mut self, v: u8) -> Self {
        self.0.print_level = v;
        self
    }
    /// Chooses exact or limited-memory Hessians.
    pub fn hessian(mut self, v: Hessian) -> Self {
        self.0.hessian = v;
        self
    }
    /// Chooses the barrier-parameter strategy.
    pub fn mu_strategy(mut self, v: MuStrategy) -> Self {
        self.0.mu_strategy = v;
        self
    }
    /// Sets the model-side feasibility tolerance (see [`IpoptSettings::feasibility_tol`]).
    pub fn feasibility_tol(mut self, v: f64) -> Self {
        self.0.feasibility_tol = v;
        self
    }
    /// Sets Ipopt's `bound_relax_factor` (see [`IpoptSettings::bound_relax_factor`]).
    pub fn bound_relax_factor(mut self, v: f64) -> Self {
        self.0.bound_relax_factor = v;
        self
    }
    /// Sets the wall-clock limit of one solve in seconds.
    pub fn time_limit(mut self, seconds: f64) -> Self {
        self.0.time_limit = seconds;
        self
    }
    /// Sets the limit on objective evaluations of one solve.
    pub fn max_evaluations(mut self, v: usize) -> Self {
        self.0.max_evaluations = v;
        self
    }
    /// Sets Ipopt's `constr_viol_tol`.
    pub fn constr_viol_tol(mut self, v: f64) -> Self {
        self.0.constr_viol_tol = Some(v);
        self
    }
    /// Any string option by name (e.g. `("linear_solver", "mumps")`).
    pub fn option_str(mut self, name: &str, value: &str) -> Self {
        self.0
            .options
            .push((name.to_string(), OptionValue::Str(value.to_string())));
        self
    }
    /// Any integer option by name.
    pub fn option_int(mut self, name: &str, value: i32) -> Self {
        self.0
            .options
            .push((name.to_string(), OptionValue::Int(value)));
        self
    }
    /// Any number option by name.
    pub fn option_num(mut self, name: &str, value: f64) -> Self {
        self.0
            .options
            .push((name.to_string(), OptionValue::Num(value)));
        self
    }
    /// Validates and returns the settings.
    pub fn build(self) -> Result<IpoptSettings, SettingsError> {
        self.0.validate()?;
        Ok(self.0)
    }
}
