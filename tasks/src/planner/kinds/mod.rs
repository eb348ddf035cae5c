//! Movement kinds (issue 23): each kind is a module of this folder that turns a movement of the
//! scenario into its problems and its record, and registers itself where it is defined with
//! [`inventory::submit!`]. [`Planner::movement`](super::Planner) asks the registry which kind
//! plans a movement; no central match names them.
//!
//! | module | plans | arms |
//! |---|---|---|
//! | [`reach`] | `reach_to_grasp`: Pa at the grasp, Pb with the contact schedule | one |
//! | [`transport`] | `transport`: Pa at the new place, Pb carrying | one |
//! | [`transport_place`] | `transport_place`: Pa behind and at the place, Pb, a straight descent | one |
//! | [`return_home`] | `return_home`: release into the other hand, Pb home | one |
//! | [`hand_over`] | `hand_over`: joint Pa and Pb of giver and receiver | both |
//! | [`carry_both`] | `transport` of an object both hands hold | both |
//! | [`reach_both`] | `reach_to_grasp` with a goal per hand | both |
//!
//! A new kind: a variant of [`crate::scenario::MovementKind`] and its reading in the scenario,
//! then a module here that registers itself with one line. A kind of one arm writes
//! `one_arm_kind!("name", MovementKind::Variant { .. }, problems)` and only its problems and
//! segments ([`one_arm::OneArm`]); the shared prologue and the samples come from
//! [`one_arm::movement`]. A kind of both arms writes `both_arms_kind!("name",
//! MovementKind::Variant { .. }, plan)` with its own [`PlanFn`].

use super::{Planner, World};
use crate::plan::MovementOut;
use crate::scenario::MovementSpec;
use crate::PlanError;

/// How a kind plans a movement: the planner, the movement's index (1-based) and spec, the
/// world before it (changed to the world after).
pub(crate) type PlanFn =
    fn(&mut Planner<'_>, usize, &MovementSpec, &mut World) -> Result<MovementOut, PlanError>;

/// A movement kind as the planner knows it.
pub(crate) struct Kind {
    /// Its name in the scenario and the plan file (`reach_to_grasp`).
    pub name: &'static str,
    /// Whether it moves both arms at once (`arm = "both"`).
    pub both: bool,
    /// Whether it plans `mv` (its variant of [`crate::scenario::MovementKind`], and one arm or
    /// both as [`Kind::both`] says).
    pub accepts: fn(&MovementSpec) -> bool,
    /// Plans it.
    pub plan: PlanFn,
}

inventory::collect!(Kind);

/// Registers a movement kind of one arm where it is defined: its name, the
/// [`MovementKind`](crate::scenario::MovementKind) pattern it plans, and the function that
/// solves its problems ([`one_arm::ProblemsFn`]); the prologue and the samples are
/// [`one_arm::movement`]'s.
macro_rules! one_arm_kind {
    ($name:literal, $pattern:pat, $problems:path) => {
        inventory::submit! {
            $crate::planner::kinds::Kind {
                name: $name,
                both: false,
                accepts: |mv| matches!(mv.kind, $pattern),
                plan: |p, index, mv, world| {
                    $crate::planner::kinds::one_arm::movement(p, index, mv, world, $name, $problems)
                },
            }
        }
    };
}

/// Registers a movement kind of both arms where it is defined: its name, the
/// [`MovementKind`](crate::scenario::MovementKind) pattern it plans, and its [`PlanFn`].
macro_rules! both_arms_kind {
    ($name:literal, $pattern:pat, $plan:path) => {
        inventory::submit! {
            $crate::planner::kinds::Kind {
                name: $name,
                both: true,
                accepts: |mv| matches!(mv.kind, $pattern),
                plan: $plan,
            }
        }
    };
}

pub(super) mod carry_both;
pub(super) mod hand_over;
pub(super) mod one_arm;
pub(super) mod reach;
pub(super) mod reach_both;
pub(super) mod return_home;
pub(super) mod transport;
pub(super) mod transport_place;

/// The registered kind that plans `mv`, if any.
pub(super) fn kind_of(mv: &MovementSpec) -> Option<&'static Kind> {
    inventory::iter::<Kind>
        .into_iter()
        .find(|k| k.both == mv.arm.is_none() && (k.accepts)(mv))
}

/// The names of the registered kinds of one arm (`both = false`) or of both, sorted.
pub fn names(both: bool) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = inventory::iter::<Kind>
        .into_iter()
        .filter(|k| k.both == both)
        .map(|k| k.name)
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The error of a movement no registered kind plans (the scenario's reader refuses these
/// already; a scenario built in code may still ask).
pub(super) fn unplanned(index: usize, mv: &MovementSpec) -> PlanError {
    let both = mv.arm.is_none();
    let other = inventory::iter::<Kind>
        .into_iter()
        .find(|k| k.both != both && (k.accepts)(mv));
    let message = match (both, other) {
        (false, Some(k)) => format!(
            "a `{}` of this kind moves both arms (`arm = \"both\"`)",
            k.name
        ),
        (true, Some(k)) => format!("a `{}` of this kind moves one arm", k.name),
        (true, None) => format!(
            "a movement of both arms is one of: {}",
            names(true).join(", ")
        ),
        (false, None) => format!(
            "a movement of one arm is one of: {}",
            names(false).join(", ")
        ),
    };
    PlanError::HandOver {
        movement: index,
        message,
    }
}
