//! What one arm's problem is about, as a cost term sees it ([`crate::terms::costs::CostContext`]):
//! the arm, its start posture, what it holds, the obstacles and the other arm at rest.

use crate::terms::costs::CostUse;
use robot_model::{ArmModel, CarriedObject, Solid, N_JOINTS};

/// An obstacle of a problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// The scene object's name (row labels use it).
    pub name: String,
    /// Its solid, as declared.
    pub shape: Solid,
    /// The carried object's spheres are exempt against it (the support an object is placed on).
    pub exempt_carried: bool,
    /// The carried object rests on it at the start (issue 16: the base lifted from its
    /// stand): its spheres are exempt against it, and its lowest point keeps above the
    /// obstacle's top instead (the table row's floor, [`held_floor`](crate::planner::problems::held_floor)), which keeps it clear
    /// of the whole obstacle.
    pub carried_rests: bool,
}

impl Obstacle {
    /// Whether the carried object's spheres are exempt against it.
    pub fn carried_exempt(&self) -> bool {
        self.exempt_carried || self.carried_rests
    }
}

/// The other arm, at rest during this arm's movement.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OtherArm {
    /// Its sphere centres in W (mm), its carried object's included.
    pub spheres: Vec<[f64; 3]>,
    /// Their radii (mm).
    pub radii: Vec<f64>,
}

/// What one arm's problem is about.
#[derive(Clone, Debug)]
pub struct ArmSetting {
    /// The arm's model.
    pub arm: ArmModel,
    /// The start posture theta_0 (rad).
    pub theta0: [f64; N_JOINTS],
    /// What the hand holds.
    pub carried: Option<CarriedObject>,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
    /// The other arm.
    pub other: OtherArm,
    /// Cost terms with their weights.
    pub costs: Vec<CostUse>,
    /// Rows of the obstacles and the target as the smooth relaxation
    /// ([`ArmSetting::inscribed`]) rather than exact distances to the declared solids.
    pub relaxed: bool,
}

impl ArmSetting {
    /// The smooth relaxation of the setting (issue 11): the obstacle and target rows of the
    /// ellipsoids inscribed in the declared solids ([`robot_model::PreparedSolid::relaxed_row`],
    /// the model before issue 11). Its rows are smooth everywhere and weaker than the declared
    /// solids'; the planner solves it first and then the true problem from its
    /// answer, which is already feasible and optimal when no row of a declared rim, edge or
    /// corner binds (then in 0 iterations). Solvers started at the home posture get lost in
    /// the kinks of the exact distances (P1a: 19.95 rad^2 with Ipopt, no answer with the SQP,
    /// against 1.6646 through the relaxation).
    pub fn inscribed(&self) -> Self {
        Self {
            relaxed: true,
            ..self.clone()
        }
    }
}
