//! Cost terms and constraint rows written as expressions in the scenario (issue 13): parsed
//! and checked when the scenario is loaded, interpreted generically over [`Scalar`] (so that
//! their derivatives are as exact as those of any other block), one objective term or one
//! constraint family each. A row's expression may leave the sample `t` free: it is then one row
//! per sample `t = 1..n_t` ([`ExprTerm::row`]).
//!
//! The vocabulary (README, "Adding a cost term to the planner"):
//!
//! | form | value |
//! |---|---|
//! | `q(j)` | joint `j` (1..11) of the problem's posture: the final posture in Pa, the bounce posture in Pb (rad) |
//! | `q(j, t)` | joint `j` on the trajectory at sample `t` (0..n_t; Pb only) |
//! | `q0(j)`, `qf(j)` | the start and the final posture (constants in Pb; `qf` is `q` in Pa) |
//! | `elbow`, `elbow(t)` | a point (mm, in W) at the problem's posture or at sample `t`: `shoulder`, `elbow`, `wrist`, `palm`, `tip1`..`tip3`, every collision sphere by its name (`upper_arm`, `forearm`, `palm_low`, ..., `f3_tip`, `object1`.. while carrying) |
//! | `x(p)`, `y(p)`, `z(p)`, `x(p, t)` | a coordinate of a point (`x(p, t)` is `x(p(t))`) |
//! | object name | the object's centre (a constant point) |
//! | `dist(a, b)`, `norm(v)`, `norm2(v)`, `dot(u, v)` | `sqrt(|a - b|^2 + 1e-6)`, the same of `v`, `|v|^2`, `u . v` (points subtract and scale) |
//! | `vel(e, t)`, `acc(e, t)`, `jerk(e, t)` | backward, central and third differences of `e` (a number or a point) over sample `t`, divided by `dt`, `dt^2`, `dt^3` |
//! | `sum(t, e)`, `mean(t, e)` | over samples `t = 1..n_t` (Pb only) |
//! | `sum(i = a..b, e)`, `mean(...)` | over integers `a..b` (joints, samples) |
//! | `sum(p in [elbow, wrist], e)` | over a list of points |
//! | `+ - * / ^`, `sqrt exp log sin cos sq`, `abs(x)`, `abs(x, eps)` | arithmetic; `abs` is smooth: `sqrt(x^2 + eps^2)`, `eps = 1e-6` unless given |
//! | `pi`, `n_t`, `td`, `dt`, parameters | constants: `dt = td / n_t` (s), parameters from `[parameters]` |

pub mod parse;

use crate::motion::kin::{ArmKin, Layout, SPHERE_NAMES};
use autodiff::Scalar;
use nlp_core::Block;
use parse::{Ast, AstKind};
pub use parse::{ExprError, Op};
use robot_model::{ArmPose, Vec3, N_JOINTS};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Smoothing of `abs` (the default `eps`), of `dist` and `norm` (`+ 1e-6 mm^2` under the root,
/// as `hand_path`): keeps the derivatives finite where the argument vanishes.
pub const ABS_EPS: f64 = 1e-6;
const NORM_EPS2: f64 = 1e-6;

/// The most spheres a carried object has (`sequence::CARRIED_SPHERES`).
pub const MAX_OBJECT_SPHERES: usize = 5;

/// Which kind of problem a term is written for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProblemKind {
    /// A final posture problem Pa: no trajectory.
    Final,
    /// A bounce posture problem Pb.
    Bounce,
}

/// A point of the arm-hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointId {
    /// Origin of frame 1.
    Shoulder,
    /// Origin of frame 3.
    Elbow,
    /// Origin of frame 5.
    Wrist,
    /// Origin of frame 7 (H).
    Palm,
    /// Fingertip of finger k (0-based).
    Tip(usize),
    /// Collision sphere k of the arm-hand (0..15).
    Sphere(usize),
    /// Sphere k of the carried object.
    Object(usize),
}

fn point_by_name(name: &str) -> Option<PointId> {
    Some(match name {
        "shoulder" => PointId::Shoulder,
        "elbow" => PointId::Elbow,
        "wrist" => PointId::Wrist,
        "palm" => PointId::Palm,
        "tip1" => PointId::Tip(0),
        "tip2" => PointId::Tip(1),
        "tip3" => PointId::Tip(2),
        _ => {
            if let Some(k) = SPHERE_NAMES.iter().position(|s| *s == name) {
                PointId::Sphere(k)
            } else if let Some(k) = name
                .strip_prefix("object")
                .and_then(|n| n.parse::<usize>().ok())
                .filter(|&k| (1..=MAX_OBJECT_SPHERES).contains(&k))
            {
                PointId::Object(k - 1)
            } else {
                return None;
            }
        }
    })
}

/// Whether `name` names a point of the arm-hand in an expression.
pub fn is_point_name(name: &str) -> bool {
    point_by_name(name).is_some()
}

fn point_names() -> String {
    let mut v = vec!["shoulder", "elbow", "wrist", "palm", "tip1", "tip2", "tip3"];
    v.extend(
        SPHERE_NAMES
            .iter()
            .filter(|s| !matches!(**s, "elbow" | "wrist")),
    );
    format!("{}, object1..object{MAX_OBJECT_SPHERES}", v.join(", "))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    Int,
    Num,
    Vec,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Joint {
    Q,
    Q0,
    Qf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum F1 {
    Sqrt,
    Exp,
    Log,
    Sin,
    Cos,
    Sq,
    X,
    Y,
    Z,
    Norm,
    Norm2,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PRef {
    Fixed(PointId),
    Var(usize),
}

#[derive(Clone, Debug)]
enum Over {
    Range(Box<Node>, Box<Node>),
    Points(Vec<PointId>),
}

#[derive(Clone, Debug)]
enum K {
    Cst(f64),
    /// N_T of the problem (an integer).
    NT,
    /// T_d / N_T of the problem.
    Dt,
    IVar(usize),
    Joint(Joint, Box<Node>, Option<Box<Node>>),
    Point(PRef, Option<Box<Node>>),
    Object(usize),
    Neg(Box<Node>),
    /// `a ^ b` (the only operator kept as a binary node).
    Bin(Op, Box<Node>, Box<Node>),
    /// A chain `a op1 b op2 c ...` of `+ - * /`, evaluated left to right as the left-deep tree
    /// the parser makes (`(a op1 b) op2 c`), in a loop: a chain of any length is one level of
    /// recursion (issue 25, item 6).
    Chain(Box<Node>, Vec<(Op, Node)>),
    PowI(Box<Node>, i32),
    F1(F1, Box<Node>),
    Abs(Box<Node>, f64),
    Dist(Box<Node>, Box<Node>),
    Dot(Box<Node>, Box<Node>),
    Sum {
        slot: usize,
        over: Over,
        body: Box<Node>,
        mean: bool,
    },
    Diff {
        order: u8,
        slot: usize,
        body: Box<Node>,
    },
}

#[derive(Clone, Debug)]
struct Node {
    col: usize,
    ty: Ty,
    /// The levels of this node and below it (1 for a leaf).
    depth: usize,
    k: K,
}

/// The children of a node.
fn kids(k: &K) -> Vec<&Node> {
    match k {
        K::Cst(_) | K::NT | K::Dt | K::IVar(_) | K::Object(_) => vec![],
        K::Joint(_, a, b) => std::iter::once(&**a).chain(b.as_deref()).collect(),
        K::Point(_, t) => t.as_deref().into_iter().collect(),
        K::Neg(a) | K::PowI(a, _) | K::F1(_, a) | K::Abs(a, _) | K::Diff { body: a, .. } => {
            vec![a]
        }
        K::Bin(_, a, b) | K::Dist(a, b) | K::Dot(a, b) => vec![a, b],
        K::Chain(a, rest) => std::iter::once(&**a)
            .chain(rest.iter().map(|(_, r)| r))
            .collect(),
        K::Sum { over, body, .. } => match over {
            Over::Range(a, b) => vec![a, b, body],
            Over::Points(_) => vec![body],
        },
    }
}

/// The most steps one evaluation of an expression may take (issue 25, item 7): the nodes
/// evaluated, each `sum` or `mean` counting its body once per index of its range (the range's
/// largest extent over the enclosing indices), each difference (`vel`, `acc`, `jerk`) its body
/// once per sample it reads; a row per sample counts once per sample. 8.4 million steps took
/// 0.17 s in `f64` (the load's one evaluation, dev profile); the shipped term
/// (`toy-vehicle-low-elbows.toml`) takes about 150 at N_T = 20 (7,000 at the largest N_T, 1000).
pub const MAX_WORK: u64 = 10_000_000;

/// What a term may name when it is checked: the problem kind, the parameters, the scene's
/// objects, the number of samples and the duration.
#[derive(Clone, Debug)]
pub struct CheckEnv<'a> {
    /// Pa or Pb.
    pub kind: ProblemKind,
    /// `[parameters]`.
    pub parameters: &'a BTreeMap<String, f64>,
    /// Names of the scene's objects.
    pub objects: &'a [String],
    /// N_T.
    pub n_t: usize,
    /// T_d (s).
    pub td: f64,
    /// t_b.
    pub tb: f64,
}

#[derive(Clone, Copy)]
enum Scope {
    Int(usize),
    Point(usize),
}

struct Checker<'a> {
    env: &'a CheckEnv<'a>,
    scope: Vec<(String, Scope)>,
    slots: usize,
    objects: Vec<(String, usize)>,
}

fn e<T>(col: usize, m: impl Into<String>) -> Result<T, ExprError> {
    Err(ExprError {
        column: col,
        message: m.into(),
    })
}

fn node(col: usize, ty: Ty, k: K) -> Node {
    let depth = 1 + kids(&k).iter().map(|n| n.depth).max().unwrap_or(0);
    Node { col, ty, depth, k }
}

/// The column's error when an integer overflows.
fn overflow<T>(col: usize) -> Result<T, ExprError> {
    e(
        col,
        "this integer expression overflows 64-bit integers (from -9223372036854775808 to \
         9223372036854775807)",
    )
}

/// Checked integer arithmetic (issue 25, item 11): `None` on an overflow.
fn int_op(op: Op, a: i64, b: i64) -> Option<i64> {
    match op {
        Op::Add => a.checked_add(b),
        Op::Sub => a.checked_sub(b),
        Op::Mul => a.checked_mul(b),
        Op::Div | Op::Pow => None,
    }
}

/// The range of values an integer node can take, the indices bound by `sum` over their whole
/// ranges (`iv`, by slot): the ends of a sum's range bound how many times its body runs.
fn int_range(n: &Node, iv: &[Option<(i64, i64)>], n_t: i64) -> Result<(i64, i64), ExprError> {
    Ok(match &n.k {
        K::Cst(v) => (*v as i64, *v as i64),
        K::NT => (n_t, n_t),
        K::IVar(s) => match iv.get(*s).copied().flatten() {
            Some(r) => r,
            None => return internal(n.col),
        },
        K::Neg(a) => {
            let (lo, hi) = int_range(a, iv, n_t)?;
            match (hi.checked_neg(), lo.checked_neg()) {
                (Some(l), Some(h)) => (l, h),
                _ => return overflow(n.col),
            }
        }
        K::Chain(a, rest) => {
            let mut acc = int_range(a, iv, n_t)?;
            for (op, r) in rest {
                let b = int_range(r, iv, n_t)?;
                acc = match op {
                    Op::Add => match (acc.0.checked_add(b.0), acc.1.checked_add(b.1)) {
                        (Some(l), Some(h)) => (l, h),
                        _ => return overflow(n.col),
                    },
                    Op::Sub => match (acc.0.checked_sub(b.1), acc.1.checked_sub(b.0)) {
                        (Some(l), Some(h)) => (l, h),
                        _ => return overflow(n.col),
                    },
                    Op::Mul => {
                        let p = [
                            acc.0.checked_mul(b.0),
                            acc.0.checked_mul(b.1),
                            acc.1.checked_mul(b.0),
                            acc.1.checked_mul(b.1),
                        ];
                        if p.iter().any(Option::is_none) {
                            return overflow(n.col);
                        }
                        let p = p.map(|v| v.unwrap_or_default());
                        (
                            p.iter().copied().min().unwrap_or_default(),
                            p.iter().copied().max().unwrap_or_default(),
                        )
                    }
                    Op::Div | Op::Pow => return internal(n.col),
                };
            }
            acc
        }
        _ => return internal(n.col),
    })
}

/// The steps of one evaluation of `n` (see [`MAX_WORK`]), refused at the first node above the
/// limit, at its column.
fn work(n: &Node, iv: &mut Vec<Option<(i64, i64)>>, n_t: i64) -> Result<u64, ExprError> {
    let w = match &n.k {
        K::Sum {
            slot,
            over: Over::Range(a, b),
            body,
            ..
        } => {
            let (ra, rb) = (int_range(a, iv, n_t)?, int_range(b, iv, n_t)?);
            let count = (i128::from(rb.1) - i128::from(ra.0) + 1).max(0);
            let ends = work(a, iv, n_t)?.saturating_add(work(b, iv, n_t)?);
            let saved = iv[*slot];
            iv[*slot] = Some((ra.0, rb.1));
            let body = work(body, iv, n_t);
            iv[*slot] = saved;
            u64::try_from(count)
                .unwrap_or(u64::MAX)
                .saturating_mul(body?)
                .saturating_add(ends)
        }
        K::Sum {
            over: Over::Points(ps),
            body,
            ..
        } => (ps.len() as u64).saturating_mul(work(body, iv, n_t)?),
        K::Diff { order, slot, body } => {
            // The body is read at t - 1 .. t + 2.
            let saved = iv[*slot];
            iv[*slot] = saved.map(|(lo, hi)| (lo.saturating_sub(1), hi.saturating_add(2)));
            let body = work(body, iv, n_t);
            iv[*slot] = saved;
            (u64::from(*order) + 1).saturating_mul(body?)
        }
        k => {
            let mut w = 0u64;
            for c in kids(k) {
                w = w.saturating_add(work(c, iv, n_t)?);
            }
            w
        }
    }
    .saturating_add(1);
    if w > MAX_WORK {
        return e(
            n.col,
            format!(
                "evaluating this takes more than {MAX_WORK} steps ({}), the limit of an \
                 expression: each `sum` and `mean` counts its body once per index of its range",
                if w == u64::MAX {
                    "beyond 1.8e19".to_string()
                } else {
                    format!("{w:.1e}", w = w as f64)
                }
            ),
        );
    }
    Ok(w)
}

const TRAJ: &str = "needs the trajectory: it can only be used in a bounce posture problem \
                    (`[[costs.bounce]]`), not in a final posture problem";

impl Checker<'_> {
    fn lookup(&self, name: &str) -> Option<Scope> {
        self.scope
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, s)| *s)
    }

    fn want(&self, n: &Node, ty: Ty, what: &str) -> Result<(), ExprError> {
        let ok = match ty {
            Ty::Int => n.ty == Ty::Int,
            Ty::Num => n.ty != Ty::Vec,
            Ty::Vec => n.ty == Ty::Vec,
        };
        if ok {
            Ok(())
        } else {
            let have = match n.ty {
                Ty::Int => "an integer",
                Ty::Num => "a number",
                Ty::Vec => "a point",
            };
            e(n.col, format!("{what}, not {have}"))
        }
    }

    fn index(&mut self, a: &Ast, what: &str) -> Result<Node, ExprError> {
        let n = self.check(a)?;
        self.want(&n, Ty::Int, &format!("{what} must be an integer expression (literals, `n_t`, indices bound by `sum`, `+ - *`)"))?;
        Ok(n)
    }

    fn sample(&mut self, a: &Ast, col: usize) -> Result<Node, ExprError> {
        if self.env.kind == ProblemKind::Final {
            return e(col, format!("a sample index {TRAJ}"));
        }
        self.index(a, "a sample index")
    }

    fn point_ref(&self, name: &str, col: usize) -> Result<Option<PRef>, ExprError> {
        if let Some(s) = self.lookup(name) {
            return match s {
                Scope::Point(slot) => Ok(Some(PRef::Var(slot))),
                Scope::Int(_) => e(col, format!("`{name}` is an index, not a point")),
            };
        }
        Ok(point_by_name(name).map(PRef::Fixed))
    }

    fn object(&mut self, name: &str, col: usize) -> Option<Node> {
        if !self.env.objects.iter().any(|o| o == name) {
            return None;
        }
        let i = match self.objects.iter().position(|(o, _)| o == name) {
            Some(i) => i,
            None => {
                self.objects.push((name.to_string(), col));
                self.objects.len() - 1
            }
        };
        Some(node(col, Ty::Vec, K::Object(i)))
    }

    fn bind(&mut self, name: &str, s: Scope) {
        self.scope.push((name.to_string(), s));
    }

    fn new_slot(&mut self) -> usize {
        self.slots += 1;
        self.slots - 1
    }

    /// The checked node of `a`, refused deeper than [`parse::MAX_DEPTH`] levels (a chain of
    /// `+ -` or `* /` is one level).
    fn check(&mut self, a: &Ast) -> Result<Node, ExprError> {
        let n = self.check_inner(a)?;
        if n.depth > parse::MAX_DEPTH {
            return e(n.col, parse::too_deep());
        }
        Ok(n)
    }

    /// A chain of `+ - * /` (the parser's left-deep tree) as one node, its operands checked
    /// left to right; its column is the first operand's, as the parser's tree's.
    fn chain(&mut self, a: &Ast) -> Result<Node, ExprError> {
        let mut rights: Vec<(Op, &Ast)> = Vec::new();
        let mut at = a;
        while let AstKind::Bin(op, l, r) = &at.kind {
            if *op == Op::Pow {
                break;
            }
            rights.push((*op, r));
            at = l;
        }
        rights.reverse();
        let first = self.check(at)?;
        let mut ty = first.ty;
        let mut rest = Vec::with_capacity(rights.len());
        for (op, r) in rights {
            let r = self.check(r)?;
            ty = Self::bin_type(op, ty, r.ty, a.column)?;
            rest.push((op, r));
        }
        Ok(node(a.column, ty, K::Chain(Box::new(first), rest)))
    }

    fn check_inner(&mut self, a: &Ast) -> Result<Node, ExprError> {
        let col = a.column;
        match &a.kind {
            AstKind::Num(v) => Ok(node(
                col,
                if v.fract() == 0.0 && v.abs() < 1e9 {
                    Ty::Int
                } else {
                    Ty::Num
                },
                K::Cst(*v),
            )),
            AstKind::Name(n) => self.name(n, col),
            AstKind::Neg(x) => {
                let x = self.check(x)?;
                Ok(match x.k {
                    K::Cst(v) => node(col, x.ty, K::Cst(-v)),
                    _ => node(col, x.ty, K::Neg(Box::new(x))),
                })
            }
            AstKind::Bin(Op::Pow, l, r) => {
                let (l, r) = (self.check(l)?, self.check(r)?);
                self.power(l, r, col)
            }
            AstKind::Bin(..) => self.chain(a),
            AstKind::Range(..) | AstKind::List(..) => e(
                col,
                "a range (`i = a..b`) or a list (`p in [...]`) can only be the first argument of sum or mean",
            ),
            AstKind::Call(f, args) => self.call(f, args, col),
        }
    }

    fn name(&mut self, n: &str, col: usize) -> Result<Node, ExprError> {
        if let Some(s) = self.lookup(n) {
            return Ok(match s {
                Scope::Int(slot) => node(col, Ty::Int, K::IVar(slot)),
                Scope::Point(slot) => node(col, Ty::Vec, K::Point(PRef::Var(slot), None)),
            });
        }
        let env = self.env;
        let cst = match n {
            "pi" => Some(std::f64::consts::PI),
            "td" => Some(env.td),
            "tb" => Some(env.tb),
            _ => None,
        };
        if let Some(v) = cst {
            return Ok(node(col, Ty::Num, K::Cst(v)));
        }
        if n == "n_t" {
            return Ok(node(col, Ty::Int, K::NT));
        }
        if n == "dt" {
            return Ok(node(col, Ty::Num, K::Dt));
        }
        if let Some(&v) = env.parameters.get(n) {
            return Ok(node(col, Ty::Num, K::Cst(v)));
        }
        if let Some(p) = point_by_name(n) {
            return Ok(node(col, Ty::Vec, K::Point(PRef::Fixed(p), None)));
        }
        if let Some(o) = self.object(n, col) {
            return Ok(o);
        }
        let params: Vec<&str> = env.parameters.keys().map(|s| s.as_str()).collect();
        e(
            col,
            format!(
                "unknown name `{n}`: not a point ({}), an object of the scene ({}), a parameter ({}) or a constant (pi, n_t, td, tb, dt)",
                point_names(),
                if env.objects.is_empty() { "none".into() } else { env.objects.join(", ") },
                if params.is_empty() { "none declared".into() } else { params.join(", ") }
            ),
        )
    }

    fn power(&mut self, l: Node, r: Node, col: usize) -> Result<Node, ExprError> {
        use Ty::*;
        self.want(&l, Num, "the base of `^` must be a number")?;
        self.want(&r, Num, "the exponent of `^` must be a number")?;
        if let K::Cst(v) = r.k {
            if v.fract() == 0.0 && v.abs() <= 64.0 {
                return Ok(node(col, Num, K::PowI(Box::new(l), v as i32)));
            }
        }
        Ok(node(col, Num, K::Bin(Op::Pow, Box::new(l), Box::new(r))))
    }

    /// The type of `l op r` for `+ - * /`.
    fn bin_type(op: Op, l: Ty, r: Ty, col: usize) -> Result<Ty, ExprError> {
        use Ty::*;
        Ok(match (op, l, r) {
            (Op::Add | Op::Sub | Op::Mul, Int, Int) => Int,
            (_, Int | Num, Int | Num) => Num,
            (Op::Add | Op::Sub, Vec, Vec) => Vec,
            (Op::Mul, Int | Num, Vec) | (Op::Mul | Op::Div, Vec, Int | Num) => Vec,
            _ => {
                let sym = match op {
                    Op::Add => "+",
                    Op::Sub => "-",
                    Op::Mul => "*",
                    Op::Div => "/",
                    Op::Pow => "^",
                };
                return e(
                    col,
                    format!(
                        "`{sym}` cannot combine {l:?} and {r:?} (points add, subtract and scale by numbers; use x(), dot(), norm())"
                    ),
                );
            }
        })
    }

    fn call(&mut self, f: &str, args: &[Ast], col: usize) -> Result<Node, ExprError> {
        let arity = |n: &[usize]| -> Result<(), ExprError> {
            if n.contains(&args.len()) {
                Ok(())
            } else {
                let want: Vec<String> = n.iter().map(|k| k.to_string()).collect();
                e(
                    col,
                    format!(
                        "`{f}` takes {} argument(s), not {}",
                        want.join(" or "),
                        args.len()
                    ),
                )
            }
        };
        let f1 = match f {
            "sqrt" => Some(F1::Sqrt),
            "exp" => Some(F1::Exp),
            "log" => Some(F1::Log),
            "sin" => Some(F1::Sin),
            "cos" => Some(F1::Cos),
            "sq" => Some(F1::Sq),
            _ => None,
        };
        if let Some(g) = f1 {
            arity(&[1])?;
            let x = self.check(&args[0])?;
            self.want(
                &x,
                Ty::Num,
                &format!("the argument of `{f}` must be a number"),
            )?;
            return Ok(node(col, Ty::Num, K::F1(g, Box::new(x))));
        }
        match f {
            "q" | "q0" | "qf" => {
                let which = match f {
                    "q" => Joint::Q,
                    "q0" => Joint::Q0,
                    _ => Joint::Qf,
                };
                arity(if which == Joint::Q { &[1, 2] } else { &[1] })?;
                let j = self.index(&args[0], "a joint number")?;
                let t = match args.get(1) {
                    Some(a) => Some(Box::new(self.sample(a, a.column)?)),
                    None => None,
                };
                Ok(node(col, Ty::Num, K::Joint(which, Box::new(j), t)))
            }
            "x" | "y" | "z" | "norm" | "norm2" => {
                let g = match f {
                    "x" => F1::X,
                    "y" => F1::Y,
                    "z" => F1::Z,
                    "norm" => F1::Norm,
                    _ => F1::Norm2,
                };
                let coord = matches!(g, F1::X | F1::Y | F1::Z);
                arity(if coord { &[1, 2] } else { &[1] })?;
                let p = if args.len() == 2 {
                    // x(p, t) is x(p(t)).
                    let AstKind::Name(pn) = &args[0].kind else {
                        return e(
                            args[0].column,
                            format!("`{f}(p, t)` needs a point name as p"),
                        );
                    };
                    let Some(pr) = self.point_ref(pn, args[0].column)? else {
                        return e(
                            args[0].column,
                            format!("unknown point `{pn}` (points: {})", point_names()),
                        );
                    };
                    let t = self.sample(&args[1], args[1].column)?;
                    node(args[0].column, Ty::Vec, K::Point(pr, Some(Box::new(t))))
                } else {
                    self.check(&args[0])?
                };
                self.want(
                    &p,
                    Ty::Vec,
                    &format!("the argument of `{f}` must be a point"),
                )?;
                Ok(node(col, Ty::Num, K::F1(g, Box::new(p))))
            }
            "abs" => {
                arity(&[1, 2])?;
                let x = self.check(&args[0])?;
                self.want(&x, Ty::Num, "the argument of `abs` must be a number")?;
                let eps = match args.get(1) {
                    None => ABS_EPS,
                    Some(a) => match self.check(a)?.k {
                        K::Cst(v) if v > 0.0 && v.is_finite() => v,
                        _ => {
                            return e(
                                a.column,
                                "the `eps` of `abs(x, eps)` must be a positive constant",
                            )
                        }
                    },
                };
                Ok(node(col, Ty::Num, K::Abs(Box::new(x), eps)))
            }
            "dist" | "dot" => {
                arity(&[2])?;
                let a = self.check(&args[0])?;
                let b = self.check(&args[1])?;
                self.want(
                    &a,
                    Ty::Vec,
                    &format!("the arguments of `{f}` must be points"),
                )?;
                self.want(
                    &b,
                    Ty::Vec,
                    &format!("the arguments of `{f}` must be points"),
                )?;
                let k = if f == "dist" {
                    K::Dist(Box::new(a), Box::new(b))
                } else {
                    K::Dot(Box::new(a), Box::new(b))
                };
                Ok(node(col, Ty::Num, k))
            }
            "sum" | "mean" => {
                arity(&[2])?;
                let slot = self.new_slot();
                let (over, name, scope) = match &args[0].kind {
                    AstKind::Name(n) => {
                        if self.env.kind == ProblemKind::Final {
                            return e(args[0].column, format!("`{f}({n}, ...)` runs over the samples: it {TRAJ}; over joints write `{f}({n} = 1..7, ...)`"));
                        }
                        let a = node(col, Ty::Int, K::Cst(1.0));
                        let b = node(col, Ty::Int, K::NT);
                        (Over::Range(Box::new(a), Box::new(b)), n.clone(), Scope::Int(slot))
                    }
                    AstKind::Range(n, a, b) => {
                        let a = self.index(a, "the start of a range")?;
                        let b = self.index(b, "the end of a range")?;
                        (Over::Range(Box::new(a), Box::new(b)), n.clone(), Scope::Int(slot))
                    }
                    AstKind::List(n, items) => {
                        let mut ps = Vec::new();
                        for (p, c) in items {
                            match self.point_ref(p, *c)? {
                                Some(PRef::Fixed(id)) => ps.push(id),
                                _ => return e(*c, format!("unknown point `{p}` (points: {})", point_names())),
                            }
                        }
                        (Over::Points(ps), n.clone(), Scope::Point(slot))
                    }
                    _ => return e(args[0].column, format!("the first argument of `{f}` must be a sample index (`t`), a range (`j = 1..7`) or a list of points (`p in [elbow, wrist]`)")),
                };
                self.bind(&name, scope);
                let body = self.check(&args[1]);
                self.scope.pop();
                let body = body?;
                self.want(
                    &body,
                    Ty::Num,
                    &format!("the body of `{f}` must be a number"),
                )?;
                Ok(node(
                    col,
                    Ty::Num,
                    K::Sum {
                        slot,
                        over,
                        body: Box::new(body),
                        mean: f == "mean",
                    },
                ))
            }
            "vel" | "acc" | "jerk" => {
                arity(&[2])?;
                if self.env.kind == ProblemKind::Final {
                    return e(col, format!("`{f}` {TRAJ}"));
                }
                let AstKind::Name(t) = &args[1].kind else {
                    return e(args[1].column, format!("the second argument of `{f}` must be a sample index bound by sum or mean"));
                };
                let Some(Scope::Int(slot)) = self.lookup(t) else {
                    return e(
                        args[1].column,
                        format!("`{t}` is not an index bound by sum or mean"),
                    );
                };
                let body = self.check(&args[0])?;
                let order = match f {
                    "vel" => 1,
                    "acc" => 2,
                    _ => 3,
                };
                Ok(node(
                    col,
                    if body.ty == Ty::Vec { Ty::Vec } else { Ty::Num },
                    K::Diff {
                        order,
                        slot,
                        body: Box::new(body),
                    },
                ))
            }
            _ => {
                if let Some(pr) = self.point_ref(f, col)? {
                    arity(&[1])?;
                    let t = self.sample(&args[0], args[0].column)?;
                    return Ok(node(col, Ty::Vec, K::Point(pr, Some(Box::new(t)))));
                }
                e(col, format!("unknown function `{f}` (functions: q q0 qf x y z dist norm norm2 dot vel acc jerk sum mean sqrt exp log sin cos sq abs; a point with a sample: `elbow(t)`)"))
            }
        }
    }
}

fn nonneg(n: &Node) -> bool {
    match &n.k {
        K::Cst(v) => *v >= 0.0,
        K::NT | K::Dt => true,
        K::PowI(a, k) => k % 2 == 0 || nonneg(a),
        K::Bin(Op::Pow, a, _) => nonneg(a),
        K::Chain(a, rest) => nonneg(a) && rest.iter().all(|(op, r)| *op != Op::Sub && nonneg(r)),
        K::F1(F1::Sqrt | F1::Exp | F1::Sq | F1::Norm | F1::Norm2, _) => true,
        K::Abs(..) | K::Dist(..) => true,
        K::Sum { body, .. } => nonneg(body),
        _ => false,
    }
}

/// A cost expression, parsed and checked.
#[derive(Clone, Debug)]
pub struct ExprTerm {
    /// The text as written.
    pub text: String,
    /// The problem kind it was checked for.
    pub kind: ProblemKind,
    /// Where it was written, for messages: `file: costs.bounce[0] \`low elbows\``.
    pub origin: String,
    root: Node,
    slots: usize,
    /// Objects it names, with the column of the first use.
    objects: Vec<(String, usize)>,
    uses_objects_spheres: bool,
    /// A row whose expression reads the free sample `t` (slot 0): one row per sample.
    per_sample: bool,
}

/// The slot of the free sample `t` of a row (bound before anything else).
const FREE_T: usize = 0;

fn reads_slot(n: &Node, slot: usize) -> bool {
    let kids: Vec<&Node> = match &n.k {
        K::IVar(s) => return *s == slot,
        K::Diff { slot: s, body, .. } => {
            if *s == slot {
                return true;
            }
            vec![body]
        }
        k => kids(k),
    };
    kids.into_iter().any(|k| reads_slot(k, slot))
}

fn uses_object_spheres(n: &Node) -> bool {
    let kids: Vec<&Node> = match &n.k {
        K::Point(PRef::Fixed(PointId::Object(_)), _) => return true,
        K::Sum {
            over: Over::Points(ps),
            body,
            ..
        } => {
            if ps.iter().any(|p| matches!(p, PointId::Object(_))) {
                return true;
            }
            vec![body]
        }
        k => kids(k),
    };
    kids.into_iter().any(uses_object_spheres)
}

impl ExprTerm {
    /// Parses and checks `text` for a problem of `env.kind`; `origin` names it in messages.
    pub fn new(text: &str, origin: &str, env: &CheckEnv) -> Result<Self, ExprError> {
        Self::checked(text, origin, env, false)
    }

    /// Parses and checks `text` as a constraint row for a problem of `env.kind`. In a bounce
    /// problem the sample `t` may be left free (`z(wrist, t)`, `vel(q(1, t), t)`): the row is
    /// then one row per sample `t = 1..n_t` ([`ExprTerm::per_sample`]).
    pub fn row(text: &str, origin: &str, env: &CheckEnv) -> Result<Self, ExprError> {
        Self::checked(text, origin, env, true)
    }

    fn checked(text: &str, origin: &str, env: &CheckEnv, row: bool) -> Result<Self, ExprError> {
        let ast = parse::parse(text)?;
        let mut c = Checker {
            env,
            scope: Vec::new(),
            slots: 0,
            objects: Vec::new(),
        };
        let free_t = row && env.kind == ProblemKind::Bounce;
        if free_t {
            let slot = c.new_slot();
            debug_assert_eq!(slot, FREE_T);
            c.bind("t", Scope::Int(slot));
        }
        let root = c.check(&ast)?;
        c.want(
            &root,
            Ty::Num,
            if row {
                "a row must be a number"
            } else {
                "a cost term must be a number"
            },
        )?;
        // The total work of one evaluation, bounded (issue 25, item 7), and every range's ends
        // within 64-bit integers (item 11).
        let per_sample = free_t && reads_slot(&root, FREE_T);
        let n_t = i64::try_from(env.n_t).unwrap_or(i64::MAX);
        let mut iv = vec![None; c.slots];
        if free_t {
            iv[FREE_T] = Some((1, n_t));
        }
        let w = work(&root, &mut iv, n_t)?;
        if per_sample && w.saturating_mul(env.n_t as u64) > MAX_WORK {
            return e(
                root.col,
                format!(
                    "evaluating this row at every sample takes more than {MAX_WORK} steps \
                     ({w} per sample, N_T = {} samples), the limit of an expression",
                    env.n_t
                ),
            );
        }
        Ok(Self {
            text: text.to_string(),
            kind: env.kind,
            origin: origin.to_string(),
            uses_objects_spheres: uses_object_spheres(&root),
            per_sample,
            root,
            slots: c.slots,
            objects: c.objects,
        })
    }

    /// Whether this row reads the free sample `t`: one row per sample `t = 1..n_t`.
    pub fn per_sample(&self) -> bool {
        self.per_sample
    }

    /// Whether the term is provably non-negative (squares, norms, distances, `abs`, `exp`,
    /// `sqrt` and non-negative constants, combined by `+ * /`, sums and means).
    pub fn nonnegative(&self) -> bool {
        nonneg(&self.root)
    }

    /// The objects it names, each with the column of its first use.
    pub fn objects(&self) -> &[(String, usize)] {
        &self.objects
    }

    /// Whether it names a sphere of a carried object (`object1`...).
    pub fn uses_carried(&self) -> bool {
        self.uses_objects_spheres
    }

    /// Its value at `x` in `ctx`, with every sample and joint index checked and every
    /// non-finite intermediate value reported at its column.
    pub fn value_checked(&self, ctx: &EvalCtx, x: &[f64]) -> Result<f64, ExprError> {
        self.value_at(ctx, x, true)
    }

    /// Its value at `x` in `ctx`, with every sample and joint index checked; with `strict`,
    /// also every intermediate value.
    pub fn value_at(&self, ctx: &EvalCtx, x: &[f64], strict: bool) -> Result<f64, ExprError> {
        Eval::new(ctx, x, self.slots, strict).num(&self.root)
    }

    /// The value of a row at `x`, at sample `t` when it is [per sample](Self::per_sample);
    /// checks as [`Self::value_at`].
    pub fn row_value_at(
        &self,
        ctx: &EvalCtx,
        x: &[f64],
        t: Option<usize>,
        strict: bool,
    ) -> Result<f64, ExprError> {
        self.row_eval(ctx, x, t, strict)
    }

    fn row_eval<S: Scalar>(
        &self,
        ctx: &EvalCtx,
        x: &[S],
        t: Option<usize>,
        strict: bool,
    ) -> Result<S, ExprError> {
        let mut ev = Eval::new(ctx, x, self.slots, strict);
        if let (true, Some(t)) = (self.per_sample, t) {
            ev.env[FREE_T] = Bind::Int(t as i64);
        }
        ev.num(&self.root)
    }

    /// The block of this row in a problem: one row, or one per sample (index `i = t`).
    pub fn row_block(self: &Arc<Self>, ctx: EvalCtx) -> ExprRowBlock {
        ExprRowBlock {
            term: self.clone(),
            ctx,
        }
    }

    /// The block of this term in a problem: `weight` times the expression.
    pub fn block(self: &Arc<Self>, ctx: EvalCtx, weight: f64) -> ExprBlock {
        ExprBlock {
            term: self.clone(),
            ctx,
            weight,
        }
    }
}

/// What an expression is evaluated against: the arm, the start and final postures, the
/// samples and the objects it names.
#[derive(Clone, Debug)]
pub struct EvalCtx {
    /// The arm and its layout of the variables.
    pub kin: Arc<ArmKin>,
    /// Start posture.
    pub theta0: [f64; N_JOINTS],
    /// Final posture (Pb; unused in Pa).
    pub thetaf: [f64; N_JOINTS],
    /// N_T.
    pub n_t: usize,
    /// T_d / N_T (s).
    pub dt: f64,
    /// The centres of the objects the term names, in the order of [`ExprTerm::objects`].
    pub objects: Vec<[f64; 3]>,
}

struct Pose<S> {
    arm: ArmPose<S>,
    carried: Vec<Vec3<S>>,
}

#[derive(Clone, Copy)]
enum Bind {
    Int(i64),
    Point(PointId),
    None,
}

enum V<S> {
    N(S),
    P(Vec3<S>),
}

struct Eval<'a, S: Scalar> {
    c: &'a EvalCtx,
    x: &'a [S],
    env: Vec<Bind>,
    poses: Vec<Option<Pose<S>>>,
    strict: bool,
}

fn internal<T>(col: usize) -> Result<T, ExprError> {
    e(col, "internal error: ill-typed expression")
}

/// `a op b` of two values (`None` for types the checker does not let through).
fn combine<S: Scalar>(op: Op, a: V<S>, b: V<S>) -> Option<V<S>> {
    Some(match (op, a, b) {
        (Op::Add, V::N(a), V::N(b)) => V::N(a + b),
        (Op::Sub, V::N(a), V::N(b)) => V::N(a - b),
        (Op::Mul, V::N(a), V::N(b)) => V::N(a * b),
        (Op::Div, V::N(a), V::N(b)) => V::N(a / b),
        (Op::Pow, V::N(a), V::N(b)) => V::N(a.powd(b)),
        (Op::Add, V::P(a), V::P(b)) => V::P([a[0] + b[0], a[1] + b[1], a[2] + b[2]]),
        (Op::Sub, V::P(a), V::P(b)) => V::P([a[0] - b[0], a[1] - b[1], a[2] - b[2]]),
        (Op::Mul, V::N(s), V::P(p)) | (Op::Mul, V::P(p), V::N(s)) => V::P(p.map(|v| v * s)),
        (Op::Div, V::P(p), V::N(s)) => V::P(p.map(|v| v / s)),
        _ => return None,
    })
}

impl<'a, S: Scalar> Eval<'a, S> {
    fn new(c: &'a EvalCtx, x: &'a [S], slots: usize, strict: bool) -> Self {
        Self {
            c,
            x,
            env: vec![Bind::None; slots],
            poses: (0..c.n_t + 2).map(|_| None).collect(),
            strict,
        }
    }

    fn int(&mut self, n: &Node) -> Result<i64, ExprError> {
        Ok(match &n.k {
            K::Cst(v) => *v as i64,
            K::NT => self.c.n_t as i64,
            K::IVar(s) => match self.env[*s] {
                Bind::Int(i) => i,
                _ => return internal(n.col),
            },
            K::Chain(a, rest) => {
                let mut acc = self.int(a)?;
                for (op, r) in rest {
                    let b = self.int(r)?;
                    acc = match int_op(*op, acc, b) {
                        Some(v) => v,
                        None => return overflow(n.col),
                    };
                }
                acc
            }
            K::Neg(a) => match self.int(a)?.checked_neg() {
                Some(v) => v,
                None => return overflow(n.col),
            },
            _ => return internal(n.col),
        })
    }

    fn posture(&self, t: Option<usize>) -> [S; N_JOINTS] {
        let kin = &self.c.kin;
        match (t, &kin.layout) {
            (Some(t), _) => kin.posture(t, self.x),
            (None, Layout::Final { .. }) => kin.posture(0, self.x),
            (None, Layout::Bounce { free_hand, .. }) => std::array::from_fn(|j| {
                if j < 7 {
                    self.x[j]
                } else if *free_hand {
                    self.x[if j == 7 { 7 } else { 8 }]
                } else {
                    S::cst(self.c.theta0[j])
                }
            }),
        }
    }

    fn sample(&mut self, t: &Option<Box<Node>>) -> Result<Option<usize>, ExprError> {
        match t {
            None => Ok(None),
            Some(tn) => {
                let v = self.int(tn)?;
                if v < 0 || v > self.c.n_t as i64 {
                    return e(
                        tn.col,
                        format!(
                            "sample {v} is out of range: samples are 0..n_t = 0..{} (a difference reads the samples around t)",
                            self.c.n_t
                        ),
                    );
                }
                Ok(Some(v as usize))
            }
        }
    }

    fn point(&mut self, p: PointId, t: Option<usize>, col: usize) -> Result<Vec3<S>, ExprError> {
        let slot = t.unwrap_or(self.c.n_t + 1);
        if self.poses[slot].is_none() {
            let q = self.posture(t);
            let kin = &self.c.kin;
            let arm = kin.model.forward(&q);
            let carried = kin
                .carried
                .as_ref()
                .map(|o| o.sphere_centres(&arm.frames[7]))
                .unwrap_or_default();
            self.poses[slot] = Some(Pose { arm, carried });
        }
        let Some(pose) = self.poses[slot].as_ref() else {
            return internal(col);
        };
        Ok(match p {
            PointId::Shoulder => pose.arm.shoulder(),
            PointId::Elbow => pose.arm.elbow(),
            PointId::Wrist => pose.arm.wrist(),
            PointId::Palm => pose.arm.palm(),
            PointId::Tip(k) => pose.arm.fingertip(k),
            PointId::Sphere(k) => pose.arm.spheres[k],
            PointId::Object(k) => match pose.carried.get(k) {
                Some(c) => *c,
                None => {
                    return e(
                        col,
                        format!(
                            "point `object{}` does not exist here: the hand carries {}",
                            k + 1,
                            if pose.carried.is_empty() {
                                "nothing".to_string()
                            } else {
                                format!("an object of {} spheres", pose.carried.len())
                            }
                        ),
                    )
                }
            },
        })
    }

    fn num(&mut self, n: &Node) -> Result<S, ExprError> {
        match self.eval(n)? {
            V::N(v) => Ok(v),
            V::P(_) => internal(n.col),
        }
    }

    fn vec(&mut self, n: &Node) -> Result<Vec3<S>, ExprError> {
        match self.eval(n)? {
            V::P(v) => Ok(v),
            V::N(_) => internal(n.col),
        }
    }

    fn eval(&mut self, n: &Node) -> Result<V<S>, ExprError> {
        let v = self.eval_inner(n)?;
        if self.strict {
            self.finite(&v, n.col)?;
        }
        Ok(v)
    }

    /// An error at `col` unless `v` is finite.
    fn finite(&self, v: &V<S>, col: usize) -> Result<(), ExprError> {
        let bad = match v {
            V::N(s) => !s.value().is_finite(),
            V::P(p) => p.iter().any(|s| !s.value().is_finite()),
        };
        if bad {
            let shown = match v {
                V::N(s) => format!("{}", s.value()),
                V::P(p) => format!("{:?}", p.map(|s| s.value())),
            };
            return e(col, format!("the value here is not finite ({shown})"));
        }
        Ok(())
    }

    fn eval_inner(&mut self, n: &Node) -> Result<V<S>, ExprError> {
        let norm2 = |v: &Vec3<S>| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        Ok(match &n.k {
            K::Cst(v) => V::N(S::cst(*v)),
            K::NT => V::N(S::cst(self.c.n_t as f64)),
            K::Dt => V::N(S::cst(self.c.dt)),
            K::IVar(_) => V::N(S::cst(self.int(n)? as f64)),
            K::Joint(which, j, t) => {
                let jv = self.int(j)?;
                if !(1..=N_JOINTS as i64).contains(&jv) {
                    return e(
                        j.col,
                        format!("joint {jv} is out of range: joints are 1..{N_JOINTS}"),
                    );
                }
                let jj = (jv - 1) as usize;
                let t = self.sample(t)?;
                V::N(match which {
                    Joint::Q0 => S::cst(self.c.theta0[jj]),
                    Joint::Qf => match self.c.kin.layout {
                        Layout::Final { .. } => self.posture(None)[jj],
                        Layout::Bounce { .. } => S::cst(self.c.thetaf[jj]),
                    },
                    Joint::Q => self.posture(t)[jj],
                })
            }
            K::Point(p, t) => {
                let id = match p {
                    PRef::Fixed(id) => *id,
                    PRef::Var(s) => match self.env[*s] {
                        Bind::Point(id) => id,
                        _ => return internal(n.col),
                    },
                };
                let t = self.sample(t)?;
                V::P(self.point(id, t, n.col)?)
            }
            K::Object(i) => match self.c.objects.get(*i) {
                Some(c) => V::P(c.map(S::cst)),
                None => return internal(n.col),
            },
            K::Neg(a) => match self.eval(a)? {
                V::N(v) => V::N(-v),
                V::P(p) => V::P(p.map(|v| -v)),
            },
            K::PowI(a, k) => V::N(self.num(a)?.powi(*k)),
            K::Bin(op, a, b) => {
                let (a, b) = (self.eval(a)?, self.eval(b)?);
                match combine(*op, a, b) {
                    Some(v) => v,
                    None => return internal(n.col),
                }
            }
            K::Chain(a, rest) => {
                // The parser's left-deep tree, in a loop; each partial result is checked as
                // that tree's node was (they all start at the chain's column).
                let mut acc = self.eval(a)?;
                for (op, r) in rest {
                    let b = self.eval(r)?;
                    acc = match combine(*op, acc, b) {
                        Some(v) => v,
                        None => return internal(n.col),
                    };
                    if self.strict {
                        self.finite(&acc, n.col)?;
                    }
                }
                acc
            }
            K::F1(f, a) => match f {
                F1::Sqrt => V::N(self.num(a)?.sqrt()),
                F1::Exp => V::N(self.num(a)?.exp()),
                F1::Log => V::N(self.num(a)?.ln()),
                F1::Sin => V::N(self.num(a)?.sin()),
                F1::Cos => V::N(self.num(a)?.cos()),
                F1::Sq => {
                    let v = self.num(a)?;
                    V::N(v * v)
                }
                F1::X => V::N(self.vec(a)?[0]),
                F1::Y => V::N(self.vec(a)?[1]),
                F1::Z => V::N(self.vec(a)?[2]),
                F1::Norm => V::N((norm2(&self.vec(a)?) + NORM_EPS2).sqrt()),
                F1::Norm2 => V::N(norm2(&self.vec(a)?)),
            },
            K::Abs(a, eps) => {
                let v = self.num(a)?;
                V::N((v * v + eps * eps).sqrt())
            }
            K::Dist(a, b) => {
                let (a, b) = (self.vec(a)?, self.vec(b)?);
                let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
                V::N((norm2(&d) + NORM_EPS2).sqrt())
            }
            K::Dot(a, b) => {
                let (a, b) = (self.vec(a)?, self.vec(b)?);
                V::N(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            }
            K::Sum {
                slot,
                over,
                body,
                mean,
            } => {
                // The indices one by one: nothing is allocated per index.
                let (ints, points) = match over {
                    Over::Range(a, b) => {
                        let (a, b) = (self.int(a)?, self.int(b)?);
                        if b.checked_sub(a)
                            .is_none_or(|d| !(0..=1_000_000).contains(&d))
                        {
                            return e(n.col, format!("the range {a}..{b} is empty or too long"));
                        }
                        (Some(a..=b), &[][..])
                    }
                    Over::Points(ps) => (None, &ps[..]),
                };
                let binds = ints
                    .into_iter()
                    .flatten()
                    .map(Bind::Int)
                    .chain(points.iter().map(|&p| Bind::Point(p)));
                let saved = self.env[*slot];
                let mut s = S::cst(0.0);
                let mut count = 0usize;
                for b in binds {
                    self.env[*slot] = b;
                    let v = self.num(body);
                    self.env[*slot] = saved;
                    s += v?;
                    count += 1;
                }
                V::N(if *mean { s / count as f64 } else { s })
            }
            K::Diff { order, slot, body } => {
                let Bind::Int(t) = self.env[*slot] else {
                    return internal(n.col);
                };
                // Backward (vel), central (acc) and third (jerk) differences.
                let (offsets, coef): (&[i64], &[f64]) = match order {
                    1 => (&[0, -1], &[1.0, -1.0]),
                    2 => (&[1, 0, -1], &[1.0, -2.0, 1.0]),
                    _ => (&[2, 1, 0, -1], &[1.0, -3.0, 3.0, -1.0]),
                };
                let scale = 1.0 / self.c.dt.powi(*order as i32);
                let mut acc: Option<V<S>> = None;
                for (&o, &c) in offsets.iter().zip(coef) {
                    self.env[*slot] = Bind::Int(t + o);
                    let v = self.eval(body);
                    self.env[*slot] = Bind::Int(t);
                    let w = c * scale;
                    acc = Some(match (acc, v?) {
                        (None, V::N(v)) => V::N(v * w),
                        (None, V::P(p)) => V::P(p.map(|v| v * w)),
                        (Some(V::N(a)), V::N(v)) => V::N(a + v * w),
                        (Some(V::P(a)), V::P(p)) => {
                            V::P([a[0] + p[0] * w, a[1] + p[1] * w, a[2] + p[2] * w])
                        }
                        _ => return internal(n.col),
                    });
                }
                match acc {
                    Some(v) => v,
                    None => return internal(n.col),
                }
            }
        })
    }
}

/// An expression term in a problem: `weight * expr`, one block reading every variable.
pub struct ExprBlock {
    term: Arc<ExprTerm>,
    ctx: EvalCtx,
    weight: f64,
}

impl Block for ExprBlock {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        // The term was evaluated with every check at the problem's start (`costs`), and its
        // indices do not depend on x: an error here cannot happen; NaN would be reported by
        // the model as a non-finite value of this term.
        out[0] = match Eval::new(&self.ctx, x, self.term.slots, false).num(&self.term.root) {
            Ok(v) => v * self.weight,
            Err(_) => S::cst(f64::NAN),
        };
    }
}

/// A row written as an expression: one block per sample (index `i = t`) when the row reads
/// the free sample `t`, else one block; one row each, reading every variable.
pub struct ExprRowBlock {
    term: Arc<ExprTerm>,
    ctx: EvalCtx,
}

impl Block for ExprRowBlock {
    fn eval<S: Scalar>(&self, index: &[usize], x: &[S], out: &mut [S]) {
        // Checked at every sample at the problem's start (`costs`), as a term is.
        out[0] = self
            .term
            .row_eval(&self.ctx, x, index.first().copied(), false)
            .unwrap_or(S::cst(f64::NAN));
    }
}

#[cfg(test)]
mod tests {
    use super::parse::parse;
    use super::*;

    #[test]
    fn precedence_and_columns() {
        let a = parse("1 + 2 * x ^ 2").unwrap();
        let AstKind::Bin(Op::Add, _, r) = &a.kind else {
            panic!("{a:?}")
        };
        let AstKind::Bin(Op::Mul, _, p) = &r.kind else {
            panic!()
        };
        assert_eq!(p.column, 9);
        assert!(matches!(p.kind, AstKind::Bin(Op::Pow, ..)));
        assert!(parse("sum(j = 1..7, q(j))").is_ok());
        assert!(parse("sum(p in [elbow, wrist], z(p))").is_ok());
        assert!(parse("1.5e-3 * .5").is_ok());
        let e = parse("2 * (3 + ").unwrap_err();
        assert_eq!(e.column, 10, "{e}");
        let e = parse("2 $ 3").unwrap_err();
        assert_eq!(e.column, 3);
        let e = parse("q(1) q(2)").unwrap_err();
        assert_eq!(e.column, 6);
    }

    fn bounce(text: &str) -> Result<ExprTerm, ExprError> {
        let parameters = BTreeMap::new();
        let env = CheckEnv {
            kind: ProblemKind::Bounce,
            parameters: &parameters,
            objects: &[],
            n_t: 20,
            td: 1.0,
            tb: 0.5,
        };
        ExprTerm::new(text, "test", &env)
    }

    fn row(text: &str) -> Result<ExprTerm, ExprError> {
        let parameters = BTreeMap::new();
        let env = CheckEnv {
            kind: ProblemKind::Bounce,
            parameters: &parameters,
            objects: &[],
            n_t: 1000,
            td: 1.0,
            tb: 0.5,
        };
        ExprTerm::row(text, "test", &env)
    }

    // Issue 25, item 6: nesting is counted, not recursed into without bound.
    #[test]
    fn nesting_and_size_are_bounded() {
        let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
        let e = parse(&deep).unwrap_err();
        assert_eq!(e.column, 33, "{e}");
        assert!(e.message.contains("nested more than 32 levels deep"), "{e}");
        for deep in [
            format!("{}q(1)", "-".repeat(100_000)),
            format!("2{}", "^2".repeat(100_000)),
            format!("{}q(1){}", "sqrt(".repeat(100_000), ")".repeat(100_000)),
        ] {
            let e = parse(&deep).unwrap_err();
            assert!(e.message.contains("nested more than 32 levels deep"), "{e}");
        }
        // 32 levels parse and check; the checked tree counts its levels too.
        let ok = format!("{}q(1){}", "sqrt(".repeat(30), ")".repeat(30));
        assert!(bounce(&ok).is_ok());
        let e = bounce(&format!("{}q(1){}", "sqrt(1 + ".repeat(20), ")".repeat(20))).unwrap_err();
        assert!(e.message.contains("nested more than 32 levels deep"), "{e}");
        // A chain of + is one level, however long.
        let chain = vec!["q(1)"; 1500].join(" + ");
        let t = bounce(&chain).unwrap();
        assert_eq!(t.root.depth, 3, "{:?}", t.root.depth);
        let e = parse(&vec!["q(1)"; 40_000].join(" + ")).unwrap_err();
        assert!(e.message.contains("more than 100000 nodes"), "{e}");
        let e = parse(&"()".repeat(300_000)).unwrap_err();
        assert!(e.message.contains("more than 400000 tokens"), "{e}");
        // The longest chain there can be is dropped without a recursion per term.
        let longest = vec!["1"; 50_000].join(" + ");
        let t = std::thread::Builder::new()
            .stack_size(256 << 10)
            .spawn(move || parse(&longest).is_ok())
            .unwrap();
        assert!(t.join().unwrap());
    }

    // Issue 25, items 7 and 11: the work of an expression and its integers are bounded.
    #[test]
    fn work_and_integers_are_bounded() {
        let e = bounce("sum(i = 1..1000000, sum(j = 1..1000000, q(1)))").unwrap_err();
        assert_eq!(e.column, 1);
        assert!(e.message.contains("more than 10000000 steps"), "{e}");
        assert!(e.message.contains("(2.0e12)"), "{e}");
        // One range of a million passes; inner ranges that depend on the outer index count
        // with their largest extent.
        assert!(bounce("sum(i = 1..1000000, q(1))").is_ok());
        assert!(bounce("sum(i = 1..7, sum(j = 1..i, q(j)))").is_ok());
        let e = bounce("sum(i = 1..100000, sum(j = 1..i, q(1)))").unwrap_err();
        assert!(e.message.contains("more than 10000000 steps"), "{e}");
        // Nested differences read their bodies 4 times each.
        let jerks = format!("sum(t, {}q(1, t){})", "jerk(".repeat(12), ", t)".repeat(12));
        let e = bounce(&jerks).unwrap_err();
        assert!(e.message.contains("more than 10000000 steps"), "{e}");
        // A row per sample counts once per sample.
        assert!(row("z(palm, t) + sum(i = 1..4000, q(1))").is_ok());
        let e = row("z(palm, t) + sum(i = 1..90000, q(1))").unwrap_err();
        assert!(e.message.contains("per sample, N_T = 1000 samples"), "{e}");
        // Range ends beyond 64-bit integers: an error at their column, at load.
        let e = bounce("sum(i = 999999999 * 999999999 * 999999999..1, q(1))").unwrap_err();
        assert_eq!(e.column, 9, "{e}");
        assert!(e.message.contains("overflows 64-bit integers"), "{e}");
        let big = "999999999 * 999999999 * 9";
        let e = bounce(&format!("sum(i = -{big}..{big}, q(1))")).unwrap_err();
        assert!(e.message.contains("more than 10000000 steps"), "{e}");
        let e = bounce(&format!("sum(i = -{big} - {big}..1, q(1))")).unwrap_err();
        assert!(e.message.contains("overflows 64-bit integers"), "{e}");
    }
}
