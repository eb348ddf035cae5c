//! Errors of model building and of evaluation.

use thiserror::Error;

/// What is wrong with a model while it is being declared or compiled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A name is used twice among the variable groups, the objective terms or the families.
    #[error("duplicate name `{name}`: a {kind} of that name already exists")]
    DuplicateName {
        /// What kind of entity the name was given to ("variable group", "objective term", "constraint family").
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A name that the model does not know.
    #[error("unknown {kind} `{name}`")]
    UnknownName {
        /// What kind of entity was looked up.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A name that is empty or holds characters that would make reports ambiguous.
    #[error("invalid {kind} name `{name}`: use letters, digits, `_`, `-` or `.`")]
    InvalidName {
        /// What kind of entity was named.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A vector given with the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    DimensionMismatch {
        /// Which argument (e.g. "start of variable group `x`").
        what: String,
        /// The length that was expected.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
    /// A lower bound above the upper bound, or a NaN bound.
    #[error("invalid bounds for {what}: lower {lower} and upper {upper}")]
    InvalidBounds {
        /// Where (e.g. `x[2]` or `row c1[i=3]`).
        what: String,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
    /// A value that must be finite (a start value, a fixed value) is not.
    #[error("non-finite value {value} for {what}")]
    NonFiniteValue {
        /// Where.
        what: String,
        /// The value.
        value: f64,
    },
    /// A variable reference outside the model or outside its group.
    #[error("{what}: variable index {index} is out of range (the model has {len})")]
    VariableOutOfRange {
        /// Who made the reference.
        what: String,
        /// The index.
        index: usize,
        /// How many there are.
        len: usize,
    },
    /// A block's parameters cannot change while a restricted copy of the problem
    /// ([`crate::Problem::restrict`]) shares it.
    #[error(
        "the parameters of `{name}` cannot change while a restricted problem shares its block"
    )]
    SharedBlock {
        /// The term or family.
        name: String,
    },
    /// A row index outside the problem.
    #[error("{what}: row {row} is out of range (the problem has {m} rows)")]
    RowOutOfRange {
        /// Who gave it.
        what: String,
        /// The row.
        row: usize,
        /// How many rows there are.
        m: usize,
    },
    /// The same variable is read twice by one block.
    #[error("{family}[{block}] reads variable {variable} twice")]
    DuplicateRead {
        /// The family or term.
        family: String,
        /// The label of the block.
        block: String,
        /// The label of the variable.
        variable: String,
    },
    /// A family's index set cannot be split as asked.
    #[error("family `{family}`: block_dims {block_dims} is larger than the index set's {dims} dimensions")]
    BlockDims {
        /// The family.
        family: String,
        /// The number of leading dimensions asked for.
        block_dims: usize,
        /// The number of dimensions of its index set.
        dims: usize,
    },
    /// An index dimension is declared twice or with an unusable definition.
    #[error("index set: {message}")]
    IndexSet {
        /// What is wrong.
        message: String,
    },
    /// A parameter lookup with the wrong type.
    #[error("{kind} `{name}` is not of type {expected}")]
    WrongType {
        /// Term or family.
        kind: &'static str,
        /// The name.
        name: String,
        /// The type asked for.
        expected: &'static str,
    },
    /// The model has no objective term.
    #[error("the model has no objective term; add one (a constant zero term is fine)")]
    NoObjective,
    /// A term or family declared linear or quadratic whose exact second derivatives say
    /// otherwise ([`crate::Problem::measured_classes`]): backends would drop or freeze its
    /// curvature. Declare its class as measured, or [`crate::Class::Auto`].
    #[error(
        "{kind} `{name}` is declared {declared}, but its exact second derivatives make it \
             {measured} (block `{block}`, at {at}); declare it {measured} or auto"
    )]
    WrongClass {
        /// "objective term" or "constraint family".
        kind: &'static str,
        /// The term or family (for a group, its first member).
        name: String,
        /// The class declared.
        declared: crate::Class,
        /// The class measured.
        measured: crate::Class,
        /// The label of the first block found above the declared class.
        block: String,
        /// Where it was found: "the start" or "a point near the start".
        at: &'static str,
    },
}

/// An evaluation of the model that could not be completed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvalError {
    /// A value or a derivative came out as NaN or infinite.
    #[error("non-finite {what} in `{family}` at {label}, inputs {point:?}")]
    NonFinite {
        /// The family or objective term.
        family: String,
        /// The row (or block) label, e.g. `table[i=3,k=7]`.
        label: String,
        /// Value, Jacobian or Hessian.
        what: &'static str,
        /// The inputs of the block, in the order the block reads them.
        point: Vec<f64>,
    },
    /// The user function panicked; the panic was caught.
    #[error("`{family}` panicked at {label}: {message}")]
    Panicked {
        /// The family or objective term.
        family: String,
        /// The block label.
        label: String,
        /// The panic message.
        message: String,
    },
    /// A vector passed to an evaluation has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
}

impl EvalError {
    /// The family or term at fault, where there is one.
    pub fn family(&self) -> Option<&str> {
        match self {
            Self::NonFinite { family, .. } | Self::Panicked { family, .. } => Some(family),
            Self::Length { .. } => None,
        }
    }
}
