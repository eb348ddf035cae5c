//! The ARoS robot of Costa e Silva et al. (2015): the kinematics of section 2.1 and the
//! collision geometry of section 2.3, generic over the scalar ([`autodiff::Scalar`]) so that a
//! planner gets exact derivatives through it. It knows nothing about optimisation.
//!
//! Units: lengths in millimetres; every angle of the API in **radians** (the data file
//! `data/aros.toml` is in degrees and is converted on load).
//!
//! * [`Robot`] (from [`Robot::aros`], [`Robot::from_toml_str`] or [`Robot::from_file`]) holds
//!   both [`ArmModel`]s (`robot.arm(Arm::Right)`), the [`Hand`], the [`Torso`] and the table
//!   height.
//! * [`ArmModel::forward`] gives an [`ArmPose`]: the frames 0..7 in W, the finger frames k,8..k,11,
//!   the points S, E, W, H, the axes x7, y7, z7 and the 15 sphere centres and radii.
//!   [`ArmModel::sphere_centres`] computes only the centres; [`ArmModel::sphere_radii`],
//!   [`ArmModel::lower`], [`ArmModel::upper`] and [`ArmModel::home`] give the rest.
//!   Joint order: `theta_1..theta_7` the arm, `theta_8` the spread, `theta_9..theta_11` the
//!   flexions of fingers 1..3.
//! * The grip: [`Hand::grip_theta_from_diameter`], [`Hand::aperture_from_theta`],
//!   [`Hand::d_ho`].
//! * The rows (`h <= 0` is free): [`Torso::row`], [`table_row`], [`Ellipsoid::row`],
//!   [`sphere_pair_row`]; the exact [`Ellipsoid::exact_clearance`] for checking plans;
//!   [`euler_rotation`] and [`z_axis_from_euler`]; a carried object's spheres,
//!   [`CarriedObject`].
//!
//! ```
//! use robot_model::{Arm, Robot, Ellipsoid};
//! let robot = Robot::aros();
//! let right = robot.arm(Arm::Right);
//! let pose = right.forward(&right.home());
//! let h = pose.palm();
//! assert!((h[0] - 221.926).abs() < 1e-3);
//! // A column on the table, and the wrist sphere's row against it.
//! let column = Ellipsoid::upright([430.0, -620.0, -430.0], [45.0, 45.0, 170.0]);
//! let row = column.row(&pose.wrist(), pose.radii[3], 5.0);
//! assert!(row < 0.0); // clear of the column
//! ```

mod arm;
pub mod convex;
mod description;
pub mod distance;
mod error;
pub mod frame;
mod geometry;
mod hand;
mod object;
pub mod rest;
mod robot;
pub mod solid;

pub use arm::{ArmModel, ArmPose, SphereRadii, N_JOINTS, N_SPHERES, SPHERE_NAMES};
pub use error::{GripError, ModelError, ObjectError};
pub use frame::{DhLink, Frame, Vec3};
pub use geometry::{
    euler_rotation, sphere_pair_row, sphere_pair_row_squared, table_row, z_axis_from_euler,
    Ellipsoid, PreparedEllipsoid, Torso,
};
pub use hand::Hand;
pub use object::{held_cylinder, CarriedObject, HeldShape};
pub use robot::{Robot, AROS_TOML};
pub use solid::{PreparedSolid, Solid, SolidKind};

/// Which arm-hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arm {
    /// The right arm; its reference frame is W.
    Right,
    /// The left arm; `W_T_L = T * 0_7T`.
    Left,
}

impl Arm {
    /// Both arms, right first.
    pub const BOTH: [Arm; 2] = [Arm::Right, Arm::Left];

    /// The arm's table name in the data file (`right`, `left`).
    pub fn key(self) -> &'static str {
        match self {
            Arm::Right => "right",
            Arm::Left => "left",
        }
    }
}
