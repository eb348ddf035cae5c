//! Errors of the planner.

use thiserror::Error;

/// What went wrong while planning.
#[derive(Debug, Error)]
pub enum PlanError {
    /// A planner setting out of range.
    #[error("setting `{field}` has the invalid value {value}")]
    Setting {
        /// The setting.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A cost term name that does not exist.
    #[error("problem `{problem}`: unknown cost term `{cost}` (known: {})", crate::costs::COST_NAMES.join(", "))]
    UnknownCost {
        /// The name.
        cost: String,
        /// The problem.
        problem: String,
    },
    /// A cost term that does not apply to this kind of problem.
    #[error("problem `{problem}`: cost term `{cost}` does not apply: {why}")]
    CostNotApplicable {
        /// The name.
        cost: String,
        /// The problem.
        problem: String,
        /// Why.
        why: String,
    },
    /// No cost term.
    #[error("problem `{problem}` has no cost term")]
    NoCost {
        /// The problem.
        problem: String,
    },
    /// The grip cannot be formed.
    #[error(transparent)]
    Grip(#[from] robot_model::GripError),
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] nlp_core::ModelError),
}
