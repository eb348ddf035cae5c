//! Evaluation counters: how often, and how long, the model was evaluated.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

#[derive(Clone, Copy)]
pub(crate) enum Counter {
    F = 0,
    Grad = 1,
    G = 2,
    Jac = 3,
    Hess = 4,
}

/// Atomic counters, so that a `Problem` stays `Sync`.
#[derive(Default)]
pub(crate) struct Counters {
    count: [AtomicU64; 5],
    nanos: [AtomicU64; 5],
}

impl Counters {
    pub fn add(&self, c: Counter, since: Instant) {
        let ns = since.elapsed().as_nanos().min(u64::MAX as u128) as u64;
        self.count[c as usize].fetch_add(1, Ordering::Relaxed);
        self.nanos[c as usize].fetch_add(ns, Ordering::Relaxed);
    }
    pub fn snapshot(&self) -> EvalStats {
        let get = |i: usize| EvalCount {
            calls: self.count[i].load(Ordering::Relaxed),
            nanos: self.nanos[i].load(Ordering::Relaxed),
        };
        EvalStats {
            f: get(0),
            grad: get(1),
            g: get(2),
            jac: get(3),
            hess: get(4),
        }
    }
}

/// Calls and time of one kind of evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvalCount {
    /// Number of calls.
    pub calls: u64,
    /// Total time in nanoseconds.
    pub nanos: u64,
}

/// Counts and times of the evaluations of a problem: objective, gradient, constraints,
/// Jacobian and Hessian.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvalStats {
    /// Objective values.
    pub f: EvalCount,
    /// Objective gradients.
    pub grad: EvalCount,
    /// Constraint values.
    pub g: EvalCount,
    /// Jacobians (with or without the values).
    pub jac: EvalCount,
    /// Hessians of the Lagrangian.
    pub hess: EvalCount,
}

impl EvalStats {
    fn all(&self) -> [EvalCount; 5] {
        [self.f, self.grad, self.g, self.jac, self.hess]
    }
    /// Total time in evaluations, in seconds.
    pub fn seconds(&self) -> f64 {
        self.all().iter().map(|c| c.nanos).sum::<u64>() as f64 * 1e-9
    }
    /// Total number of evaluation calls.
    pub fn calls(&self) -> u64 {
        self.all().iter().map(|c| c.calls).sum()
    }
    /// The counts and times of `self` and `other` together (e.g. of several problems).
    pub fn plus(&self, other: &EvalStats) -> EvalStats {
        let s = |a: EvalCount, b: EvalCount| EvalCount {
            calls: a.calls + b.calls,
            nanos: a.nanos + b.nanos,
        };
        EvalStats {
            f: s(self.f, other.f),
            grad: s(self.grad, other.grad),
            g: s(self.g, other.g),
            jac: s(self.jac, other.jac),
            hess: s(self.hess, other.hess),
        }
    }
    /// What happened between `earlier` and `self`.
    pub fn since(&self, earlier: &EvalStats) -> EvalStats {
        let d = |a: EvalCount, b: EvalCount| EvalCount {
            calls: a.calls.saturating_sub(b.calls),
            nanos: a.nanos.saturating_sub(b.nanos),
        };
        EvalStats {
            f: d(self.f, earlier.f),
            grad: d(self.grad, earlier.grad),
            g: d(self.g, earlier.g),
            jac: d(self.jac, earlier.jac),
            hess: d(self.hess, earlier.hess),
        }
    }
}
