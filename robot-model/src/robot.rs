//! The whole robot: both arm-hands, the torso and the table, loaded from a description.

use crate::arm::ArmModel;
use crate::error::ModelError;
use crate::geometry::Torso;
use crate::hand::Hand;
use crate::Arm;
use std::path::Path;

/// The description shipped with the crate (`data/aros.toml`).
pub const AROS_TOML: &str = include_str!("../data/aros.toml");

/// ARoS: two arm-hands, the torso and the table. Angles in radians, lengths in mm.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// The right arm-hand (its base is W).
    pub right: ArmModel,
    /// The left arm-hand (its base is the paper's `T`).
    pub left: ArmModel,
    /// The hand parameters (both hands are the same; each [`ArmModel`] holds a copy).
    pub hand: Hand,
    /// The torso's elliptic cylinder.
    pub torso: Torso,
    /// `h_table`: the table top's z in W (mm).
    pub table_height: f64,
}

impl Robot {
    /// The robot of the shipped description `data/aros.toml` (checked by the crate's tests).
    pub fn aros() -> Self {
        Self::from_toml_str(AROS_TOML).expect("the shipped data/aros.toml is valid")
    }

    /// Parses and validates a description (TOML, degrees and millimetres; see the layout of
    /// `data/aros.toml`). Angles are converted to radians.
    ///
    /// ```
    /// use robot_model::{ModelError, Robot};
    /// let bad = robot_model::AROS_TOML.replace("elbow = 70.0", "elbow = -70.0");
    /// assert!(matches!(
    ///     Robot::from_toml_str(&bad),
    ///     Err(ModelError::NegativeRadius { field, .. }) if field == "spheres.elbow"
    /// ));
    /// ```
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        crate::description::parse(text)
    }

    /// Reads, parses and validates a description file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text)
    }

    /// One arm-hand.
    pub fn arm(&self, arm: Arm) -> &ArmModel {
        match arm {
            Arm::Right => &self.right,
            Arm::Left => &self.left,
        }
    }
}
