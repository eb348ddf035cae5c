//! The errors of this crate: loading a robot description, and solving the grip equation.

use crate::Arm;

/// What can go wrong when a robot description is read and validated.
///
/// Each variant names the field at fault. Numbers are in the units of the data file
/// (millimetres and degrees).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not valid TOML, or a value has the wrong type or an unknown key.
    #[error("line {line}, column {column}: {message}")]
    Parse {
        /// 1-based line of the offending text (0 when unknown).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A required field is absent.
    #[error("missing field `{field}` (in the table at line {line}, column {column})")]
    MissingField {
        /// The name of the missing key.
        field: String,
        /// 1-based line of the table that lacks it (0 when unknown).
        line: usize,
        /// 1-based column (0 when unknown).
        column: usize,
    },
    /// A list has the wrong number of rows (e.g. six DH rows instead of seven).
    #[error("{what}: expected {expected} rows, got {got}")]
    WrongRowCount {
        /// The field, as a path (`right.dh`).
        what: String,
        /// How many it must have.
        expected: usize,
        /// How many it has.
        got: usize,
    },
    /// A joint limit whose minimum is above its maximum, or that is not finite.
    #[error("{field}, joint {joint}: limit [{min}, {max}] has min above max or is not finite")]
    InvalidLimit {
        /// The field, as a path (`left.limits`, `hand.flexion_limits`).
        field: String,
        /// 1-based joint number (8 is the spread, 9..11 the flexions).
        joint: usize,
        /// Lower limit (degrees).
        min: f64,
        /// Upper limit (degrees).
        max: f64,
    },
    /// A home posture outside the joint limits.
    #[error("{arm:?} arm, joint {joint}: home {value} outside [{min}, {max}]")]
    HomeOutOfLimit {
        /// The arm.
        arm: Arm,
        /// 1-based joint number.
        joint: usize,
        /// The home value (degrees).
        value: f64,
        /// Lower limit (degrees).
        min: f64,
        /// Upper limit (degrees).
        max: f64,
    },
    /// A radius below zero.
    #[error("{field}: negative radius {value}")]
    NegativeRadius {
        /// The field, as a path (`spheres.elbow`).
        field: String,
        /// Its value.
        value: f64,
    },
    /// A length or semi-axis that must be positive (or a fraction outside [0, 1]), or a value
    /// that is not finite.
    #[error("{field}: {value} is out of range ({expected})")]
    OutOfRange {
        /// The field, as a path.
        field: String,
        /// Its value.
        value: f64,
        /// What it must be, in words.
        expected: &'static str,
    },
    /// A base transform whose 3x3 part is not a rotation.
    #[error("{arm:?} arm: base is not a rotation (|R^T R - I| = {deviation:e})")]
    NotARotation {
        /// The arm.
        arm: Arm,
        /// Largest entry of `R^T R - I`, or `1 - det R` if larger.
        deviation: f64,
    },
}

/// Why the grip equation of section 2.2 has no usable solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GripError {
    /// The object is wider than the hand opens (flexion at its lower limit).
    #[error("object of diameter {d_obj} mm is wider than the hand opens ({max_aperture} mm)")]
    TooWide {
        /// The object's diameter (mm).
        d_obj: f64,
        /// The widest aperture of the model (mm).
        max_aperture: f64,
    },
    /// The object is narrower than the hand closes within its flexion limits.
    #[error("object of diameter {d_obj} mm is narrower than the hand closes ({min_aperture} mm)")]
    TooNarrow {
        /// The object's diameter (mm).
        d_obj: f64,
        /// The narrowest aperture of the model within the flexion limits (mm).
        min_aperture: f64,
    },
    /// The diameter is not positive and finite.
    #[error("object diameter {d_obj} must be positive and finite")]
    InvalidDiameter {
        /// The value given.
        d_obj: f64,
    },
    /// Newton-Raphson did not reach the tolerance.
    #[error("grip equation for d_obj = {d_obj} mm did not converge in {iterations} iterations (residual {residual:e} mm)")]
    NotConverged {
        /// The object's diameter (mm).
        d_obj: f64,
        /// Iterations made.
        iterations: usize,
        /// `|aperture / 2 - d_obj / 2|` at the last iterate (mm).
        residual: f64,
    },
}

/// Errors of [`crate::CarriedObject`]'s constructor.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjectError {
    /// A diameter, height or radius that is not positive and finite.
    #[error("{field}: {value} must be positive and finite")]
    NotPositive {
        /// Which argument.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// Zero spheres asked for.
    #[error("a carried object needs at least one sphere")]
    NoSpheres,
    /// The axis has zero (or non-finite) length.
    #[error("the object's axis has length {length}")]
    BadAxis {
        /// Its Euclidean length.
        length: f64,
    },
}
