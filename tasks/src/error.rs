//! Errors of the planner.

use thiserror::Error;

/// What went wrong while planning.
#[derive(Debug, Error)]
pub enum PlanError {
    /// A planner setting out of range, named as the scenario file names it, its value in the
    /// file's unit.
    #[error("setting `{field}` is {value}, expected {expected}")]
    Setting {
        /// The setting (`n_t`, `limit_margin_deg`, `target_clearance[0][1]`).
        field: String,
        /// Its value, in the file's unit.
        value: String,
        /// The range it must be in.
        expected: String,
    },
    /// A cost term name that does not exist.
    #[error("problem `{problem}`: unknown cost term `{cost}` (known: {known})")]
    UnknownCost {
        /// The name.
        cost: String,
        /// The problem.
        problem: String,
        /// The names registered when it was asked for, comma-separated.
        known: String,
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
    /// A cost expression that cannot be evaluated in a problem.
    #[error("{origin}, column {column}: in problem `{problem}`: {message}")]
    CostExpr {
        /// Where the term was written (file, table, name).
        origin: String,
        /// The problem.
        problem: String,
        /// 1-based column in the expression.
        column: usize,
        /// What is wrong.
        message: String,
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
    /// A carried object's spheres cannot be made.
    #[error(transparent)]
    Object(#[from] robot_model::ObjectError),
    /// The solver could not run on a problem.
    #[error("problem `{problem}`: the solver could not run: {message}")]
    Solver {
        /// The problem.
        problem: String,
        /// Why.
        message: String,
    },
    /// A problem was not solved: the target may be out of reach.
    #[error("problem `{problem}` was not solved ({status}); at the best point found, the worst violated row is {family} by {violation:.3e}")]
    Unsolved {
        /// The problem.
        problem: String,
        /// How the solve ended.
        status: String,
        /// The worst violated row (or family).
        family: String,
        /// By how much.
        violation: f64,
    },
    /// An object without a diameter was to be grasped.
    #[error("object `{object}` is neither a cylinder nor a box, or not the shape its grip is for: it cannot be grasped")]
    NotGraspable {
        /// The object.
        object: String,
    },
    /// A movement names an object that does not exist.
    #[error("movement {movement}: unknown object `{object}`")]
    UnknownObject {
        /// 1-based movement.
        movement: usize,
        /// The name.
        object: String,
    },
    /// A movement carries an object the arm does not hold.
    #[error("movement {movement}: the {arm} hand does not hold `{object}`")]
    NotHeld {
        /// 1-based movement.
        movement: usize,
        /// The object.
        object: String,
        /// The arm.
        arm: &'static str,
    },
    /// Returning home would drop an object nobody else holds.
    #[error("movement {movement}: the {arm} hand would drop `{object}` (no other hand holds it)")]
    WouldDrop {
        /// 1-based movement.
        movement: usize,
        /// The object.
        object: String,
        /// The arm.
        arm: &'static str,
    },
    /// The start postures are not acceptable.
    #[error("start posture of the {arm} arm: {message}")]
    StartPosture {
        /// The arm.
        arm: &'static str,
        /// What is wrong.
        message: String,
    },
    /// An arm at rest (the idle arm, or the moving arm at its start) collides with the torso, the
    /// table, an object or the other arm before the movement is solved.
    #[error("movement {movement} (`{name}`): the {arm} arm at rest at its start: sphere `{sphere}` is {depth:.3} mm inside {obstacle}")]
    RestCollision {
        /// 1-based movement.
        movement: usize,
        /// Its name.
        name: String,
        /// The arm.
        arm: &'static str,
        /// The sphere.
        sphere: String,
        /// What it is inside.
        obstacle: String,
        /// How deep (mm).
        depth: f64,
    },
    /// A hand-over of both arms cannot start from the world as it is.
    #[error("movement {movement}: {message}")]
    HandOver {
        /// 1-based movement.
        movement: usize,
        /// What is wrong.
        message: String,
    },
    /// A reach of both hands cannot start from the world as it is (issue 16): a hand that
    /// holds something, or a goal that a hand holds already.
    #[error(
        "movement {movement} (`{name}`): the {hand} hand cannot reach for `{object}`: {message}"
    )]
    ReachBoth {
        /// 1-based movement.
        movement: usize,
        /// The movement's name.
        name: String,
        /// `right` or `left`: the hand whose goal it is.
        hand: &'static str,
        /// The goal's object.
        object: String,
        /// What is wrong.
        message: String,
    },
    /// A segment of a movement that no problem of its own plans (the straight descent of a
    /// `transport_place`, issue 24) does not keep the rows of a bounce problem, and the bounce
    /// posture planned for it (`problem`) was not found.
    #[error("movement {movement} (`{name}`), segment {segment} ({what}): {detail}; its bounce posture, problem `{problem}`, was not found: {cause}")]
    Segment {
        /// 1-based movement.
        movement: usize,
        /// Its name.
        name: String,
        /// 1-based segment.
        segment: usize,
        /// What the segment is.
        what: String,
        /// Where it does not keep its rows: the sphere, the obstacle, how near, when.
        detail: String,
        /// The bounce problem made for it.
        problem: String,
        /// Why that problem has no answer.
        cause: String,
    },
    /// The model could not be built.
    #[error(transparent)]
    Model(#[from] nlp_core::ModelError),
}
