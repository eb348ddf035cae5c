//! Progress reporting: an [`Observer`] fed once per solver iteration, which may stop the solve.

use std::ops::ControlFlow;

/// The state of a solver at one iteration, as the solver reports it.
///
/// The values are the solver's own (for Ipopt: of its possibly scaled and relaxed problem); the
/// final, model-recomputed values are in [`crate::SolveResult::report`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iterate {
    /// Iteration number, from 0. For NLopt, which reports no iterations, the objective-evaluation
    /// number instead (see [`crate::Nlopt`]).
    pub iteration: usize,
    /// Objective value at the iterate.
    pub objective: f64,
    /// Primal infeasibility: the largest constraint violation (for Ipopt, its own measure).
    pub inf_pr: f64,
    /// Dual infeasibility (stationarity error), where the solver reports one; `None` for NLopt.
    pub inf_du: Option<f64>,
    /// `true` while Ipopt is in its feasibility-restoration phase; always `false` elsewhere.
    pub restoration: bool,
}

/// Receives the solver's progress. Every method has a no-op default.
///
/// Return [`ControlFlow::Break`] from [`Observer::iteration`] to stop the solve; the result then
/// has status [`crate::Status::Stopped`] (unless the model finds the last point infeasible or
/// something worse happened first).
///
/// ```
/// use std::ops::ControlFlow;
/// use backends::{Iterate, Observer};
///
/// /// Stops after ten iterations and remembers the objective values.
/// struct FirstTen(Vec<f64>);
/// impl Observer for FirstTen {
///     fn iteration(&mut self, it: &Iterate) -> ControlFlow<()> {
///         self.0.push(it.objective);
///         if self.0.len() >= 10 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
///     }
/// }
/// ```
pub trait Observer {
    /// Called once per iteration. The default does nothing and continues.
    fn iteration(&mut self, _it: &Iterate) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {}

/// An observer that records every iterate (useful in tests and for plotting).
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// The iterates, in order.
    pub iterates: Vec<Iterate>,
    /// When set, stop once this many iterates have been recorded.
    pub stop_after: Option<usize>,
}

impl Observer for Recorder {
    fn iteration(&mut self, it: &Iterate) -> ControlFlow<()> {
        self.iterates.push(*it);
        match self.stop_after {
            Some(k) if self.iterates.len() >= k => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    }
}
