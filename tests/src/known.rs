//! The (problem, solver) pairs that do not meet the suite's criteria with the suite's settings
//! ([`crate::run::suite_solver`]), measured, with the reason. The suite checks that each still
//! fails the same way, so that a fix (or a change of behaviour) is noticed and the entry
//! removed.

/// One known failure.
#[derive(Clone, Copy, Debug)]
pub struct KnownFailure {
    /// The problem (`hs002`, ...).
    pub problem: &'static str,
    /// The solver (`ipopt`, `ipopt-lbfgs`, `slsqp`, `clarabel`, `sqp`).
    pub solver: &'static str,
    /// The status it ends with ([`backends::Status::short`]).
    pub status: &'static str,
    /// The objective it returns (the model's), as measured.
    pub f: f64,
    /// The model's largest violation at the returned point, as measured.
    pub violation: f64,
    /// Why.
    pub reason: &'static str,
}

impl KnownFailure {
    /// Whether a measured objective is the recorded one: within `1e-4 max(1, |f|)`, enough to
    /// tell local minima apart and to survive round-off across library versions.
    pub fn same_f(&self, f: f64) -> bool {
        (f - self.f).abs() <= 1e-4 * self.f.abs().max(1.0)
    }
}

/// Every known failure.
pub const KNOWN_FAILURES: &[KnownFailure] = &[
    KnownFailure {
        problem: "hs002",
        solver: "ipopt",
        status: "optimal",
        f: 4.941229317989,
        violation: 0.0,
        reason: "converges to the other local minimum (-1.2210262, 1.5) of Rosenbrock's function \
                 on the bound x2 = 1.5; the published optimum is at x1 = 1.2243707",
    },
    KnownFailure {
        problem: "hs002",
        solver: "slsqp",
        status: "optimal",
        f: 4.941229317989,
        violation: 0.0,
        reason: "converges to the other local minimum (-1.2210262, 1.5), like Ipopt",
    },
    KnownFailure {
        problem: "hs002",
        solver: "sqp",
        status: "optimal",
        f: 4.941229317989,
        violation: 0.0,
        reason: "converges to the other local minimum (-1.2210262, 1.5), like Ipopt",
    },
    KnownFailure {
        problem: "hs044",
        solver: "ipopt",
        status: "optimal",
        f: -13.0,
        violation: 2.0e-8,
        reason: "the bilinear objective is nonconvex: converges to the local minimum \
                 (3, 0, 4, 0) with f = -13 instead of (0, 3, 0, 4) with f = -15",
    },
    KnownFailure {
        problem: "hs061",
        solver: "slsqp",
        status: "numerical-trouble",
        f: 0.0,
        violation: 11.0,
        reason: "at the start point (0, 0, 0) both constraint gradients are multiples of e1 \
                 (rank-deficient Jacobian): SLSQP stops at once with NLOPT_ROUNDOFF_LIMITED",
    },
    KnownFailure {
        problem: "hs073",
        solver: "slsqp",
        status: "numerical-trouble",
        f: 29.89434221283,
        violation: 8.76e-5,
        reason: "stops after 4 evaluations with NLOPT_ROUNDOFF_LIMITED at a point 1.2e-6 \
                 (relative) from the optimum that violates the chance constraint by 8.8e-5 \
                 (with default and with tightened tolerances alike)",
    },
    KnownFailure {
        problem: "hs108",
        solver: "ipopt",
        status: "optimal",
        f: -0.6749814496254,
        violation: 9.95e-9,
        reason: "converges to a local minimum, f = -0.6749814 (a smaller hexagon), from the \
                 start (1, ..., 1); the published optimum is -sqrt(3)/2",
    },
    KnownFailure {
        problem: "hs108",
        solver: "ipopt-lbfgs",
        status: "optimal",
        f: -0.6749814496254,
        violation: 9.95e-9,
        reason: "converges to the same local minimum as Ipopt, f = -0.6749814",
    },
    KnownFailure {
        problem: "hs116",
        solver: "slsqp",
        status: "optimal",
        f: 97.59103443591,
        violation: 1.55e-7,
        reason: "converges to the other stationary point, f = 97.5910344, 3.6e-5 above the \
                 optimum Ipopt reaches",
    },
    KnownFailure {
        problem: "hs116",
        solver: "sqp",
        status: "optimal",
        f: 97.5910346637,
        violation: 3.18e-14,
        reason: "converges to the other stationary point, f = 97.5910347, like SLSQP",
    },
    KnownFailure {
        problem: "hs037",
        solver: "slsqp",
        status: "not-verified",
        f: -3455.999907825,
        violation: 0.0,
        reason:
            "reaches the optimum's value, but stops on NLOPT_XTOL_REACHED (a test on the change \
                 of f or x, not on stationarity) where the model's KKT residual with its estimated \
                 multipliers is 1.5e-3, above the verification tolerance (issue 17)",
    },
    KnownFailure {
        problem: "hs039",
        solver: "slsqp",
        status: "not-verified",
        f: -1.000000003234,
        violation: 1.7e-09,
        reason:
            "reaches the optimum's value, but stops on NLOPT_FTOL_REACHED (a test on the change \
                 of f or x, not on stationarity) where the model's KKT residual with its estimated \
                 multipliers is 6.8e-6, above the verification tolerance (issue 17)",
    },
    KnownFailure {
        problem: "hs040",
        solver: "slsqp",
        status: "not-verified",
        f: -0.2500000002323,
        violation: 4.3e-10,
        reason:
            "reaches the optimum's value, but stops on NLOPT_FTOL_REACHED (a test on the change \
                 of f or x, not on stationarity) where the model's KKT residual with its estimated \
                 multipliers is 5.5e-6, above the verification tolerance (issue 17)",
    },
    KnownFailure {
        problem: "hs065",
        solver: "slsqp",
        status: "not-verified",
        f: 0.9535288566596,
        violation: 1.81e-09,
        reason:
            "reaches the optimum's value, but stops on NLOPT_FTOL_REACHED (a test on the change \
                 of f or x, not on stationarity) where the model's KKT residual with its estimated \
                 multipliers is 2.6e-6, above the verification tolerance (issue 17)",
    },
    KnownFailure {
        problem: "hs100",
        solver: "slsqp",
        status: "not-verified",
        f: 680.6300574226,
        violation: 6.44e-09,
        reason:
            "reaches the optimum's value, but stops on NLOPT_FTOL_REACHED (a test on the change \
                 of f or x, not on stationarity) where the model's KKT residual with its estimated \
                 multipliers is 1.1e-3, above the verification tolerance (issue 17)",
    },
];

/// The known failure of `solver` on `problem`, if listed.
pub fn known_failure(problem: &str, solver: &str) -> Option<&'static KnownFailure> {
    KNOWN_FAILURES
        .iter()
        .find(|k| k.problem == problem && k.solver == solver)
}
