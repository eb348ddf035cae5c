//! The modelling language: structure, derivatives, reports and errors.
#![allow(clippy::unwrap_used)]

use nlp_core::{
    Block, CheckOptions, Class, EvalError, IndexSet, Model, ModelError, Multipliers, Problem,
    Scalar,
};

// ---------------------------------------------------------------- HS071 and Rosenbrock

struct Hs071Obj;
impl Block for Hs071Obj {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    }
}
struct Hs071Cons;
impl Block for Hs071Cons {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[1] * x[2] * x[3];
        out[1] = x.iter().map(|&v| v * v).sum();
    }
}

fn hs071() -> Problem {
    let mut m = Model::new("hs071");
    let x = m
        .variables("x", 4)
        .bounds(1.0, 5.0)
        .start(&[1.0, 5.0, 5.0, 1.0])
        .add()
        .unwrap();
    m.objective("f", Hs071Obj).reads(&[x.all()]).add().unwrap();
    m.constraints(
        "c",
        IndexSet::named("row", &["product", "sphere"]),
        Hs071Cons,
    )
    .block_dims(0)
    .reads(&[x.all()])
    .bounds_with(|i| {
        if i[0] == 0 {
            (25.0, f64::INFINITY)
        } else {
            (40.0, 40.0)
        }
    })
    .add()
    .unwrap();
    m.compile().unwrap()
}

/// Optimum of HS071 and its multipliers as printed by Ipopt's C example (`hs071_c`, in Ipopt's
/// documentation), seven to nine digits, in Ipopt's sign convention.
const HS071_X: [f64; 4] = [1.0, 4.742_999_63, 3.821_149_98, 1.379_408_29];
const HS071_LAMBDA: [f64; 2] = [-0.552_293_7, 0.161_468_6];
const HS071_ZL: [f64; 4] = [1.087_871, 0.0, 0.0, 0.0];

#[test]
fn hs071_structure_values_and_kkt() {
    let p = hs071();
    assert_eq!((p.n(), p.m()), (4, 2));
    let (r, c) = p.jacobian_structure();
    // Both rows read all four variables: a dense 2 x 4 block, row-major.
    let want: Vec<(usize, usize)> = (0..2).flat_map(|i| (0..4).map(move |j| (i, j))).collect();
    assert_eq!(
        r.iter().copied().zip(c.iter().copied()).collect::<Vec<_>>(),
        want
    );
    let (hr, hc) = p.hessian_structure();
    let mut pairs: Vec<_> = hr.iter().copied().zip(hc.iter().copied()).collect();
    pairs.sort();
    let want: Vec<_> = (0..4).flat_map(|i| (0..=i).map(move |j| (i, j))).collect();
    assert_eq!(pairs, want);
    assert_eq!(p.g_lower(), &[25.0, 40.0]);
    assert_eq!(p.g_upper(), &[f64::INFINITY, 40.0]);

    let rep = p
        .report(
            &HS071_X,
            Some(&Multipliers {
                rows: HS071_LAMBDA.to_vec(),
                lower: HS071_ZL.to_vec(),
                upper: vec![0.0; 4],
            }),
        )
        .unwrap();
    assert!((rep.objective - 17.014_017_3).abs() < 1e-6, "{rep}");
    assert!(rep.max_violation < 1e-6, "{rep}");
    let kkt = rep.kkt.unwrap();
    // The published multipliers have seven digits: the residual is at that level.
    assert!(kkt.residual < 1e-5, "{kkt:?}");
    // Wrong multipliers give a large residual.
    let bad = p
        .report(
            &HS071_X,
            Some(&Multipliers {
                rows: vec![0.0, 0.0],
                lower: vec![0.0; 4],
                upper: vec![0.0; 4],
            }),
        )
        .unwrap();
    assert!(bad.kkt.unwrap().stationarity > 1.0);
}

#[test]
fn hs071_derivatives_and_lagrangian_hessian_by_hand() {
    let p = hs071();
    for c in p
        .check_derivatives(p.start(), &CheckOptions::default())
        .unwrap()
    {
        assert!(c.passed, "{c:?}");
    }
    // Hessian of the Lagrangian at x with sigma = 1 and lambda = (l0, l1), by hand.
    let x = [1.2, 3.4, 2.1, 1.7];
    let (l0, l1) = (0.3, -0.7);
    let mut v = vec![0.0; p.hessian_structure().0.len()];
    p.hessian_values(&x, 1.0, &[l0, l1], &mut v).unwrap();
    let hf = |i: usize, j: usize| -> f64 {
        // f = x0 x3 (x0 + x1 + x2) + x2
        match (i, j) {
            (0, 0) => 2.0 * x[3],
            (1, 0) | (2, 0) => x[3],
            (3, 0) => 2.0 * x[0] + x[1] + x[2],
            (3, 1) | (3, 2) => x[0],
            _ => 0.0,
        }
    };
    let hg0 = |i: usize, j: usize| -> f64 {
        if i == j {
            0.0
        } else {
            (0..4).filter(|&k| k != i && k != j).map(|k| x[k]).product()
        }
    };
    let (hr, hc) = p.hessian_structure();
    for ((&i, &j), &val) in hr.iter().zip(hc).zip(&v) {
        let want = hf(i, j) + l0 * hg0(i, j) + l1 * if i == j { 2.0 } else { 0.0 };
        assert!((val - want).abs() < 1e-12, "({i},{j}) {val} {want}");
    }
}

struct Rosenbrock;
impl Block for Rosenbrock {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let a = x[1] - x[0] * x[0];
        let b = -x[0] + 1.0;
        out[0] = a * a * 100.0 + b * b;
    }
}

#[test]
fn rosenbrock_gradient_and_hessian_by_hand() {
    let mut m = Model::new("rosenbrock");
    let x = m.variables("x", 2).start(&[-1.2, 1.0]).add().unwrap();
    m.objective("f", Rosenbrock)
        .reads(&[x.all()])
        .add()
        .unwrap();
    let p = m.compile().unwrap();
    assert_eq!(p.m(), 0);
    let z = [-1.2, 1.0];
    assert!((p.objective(&z).unwrap() - 24.2).abs() < 1e-12);
    let mut g = [0.0; 2];
    p.gradient(&z, &mut g).unwrap();
    // df/dx0 = -400 x0 (x1 - x0^2) - 2 (1 - x0); df/dx1 = 200 (x1 - x0^2)
    assert!((g[0] - (-215.6)).abs() < 1e-10, "{g:?}");
    assert!((g[1] - (-88.0)).abs() < 1e-10, "{g:?}");
    let mut h = vec![0.0; 3];
    p.hessian_values(&z, 2.0, &[], &mut h).unwrap();
    let (hr, hc) = p.hessian_structure();
    for ((&i, &j), &v) in hr.iter().zip(hc).zip(&h) {
        let want = match (i, j) {
            (0, 0) => 1200.0 * z[0] * z[0] - 400.0 * z[1] + 2.0,
            (1, 0) => -400.0 * z[0],
            (1, 1) => 200.0,
            _ => unreachable!(),
        };
        assert!((v - 2.0 * want).abs() < 1e-9, "({i},{j}) {v}");
    }
    assert_eq!(p.objective(&[1.0, 1.0]).unwrap(), 0.0);
}

// ---------------------------------------------------------------- structure

/// Rows (x_i - x_{i+1}, x_i * x_{i+1}) for each link i: two rows per block.
struct Link;
impl Block for Link {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] - x[1];
        out[1] = x[0] * x[1];
    }
}
struct Product;
impl Block for Product {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[1];
    }
}
struct SumSq;
impl Block for SumSq {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0] * x[0];
    }
}

#[test]
fn chain_structure_with_a_fixed_variable() {
    let mut m = Model::new("chain");
    let x = m
        .variables("x", 5)
        .start_all(1.0)
        .fix(2, 0.5)
        .add()
        .unwrap();
    m.objective("sq", SumSq)
        .over(IndexSet::range("i", 0..5))
        .reads_with(move |i| vec![x.at(i[0])])
        .class(Class::Quadratic)
        .add()
        .unwrap();
    m.constraints(
        "link",
        IndexSet::range("i", 0..4).times_named("r", &["diff", "prod"]),
        Link,
    )
    .block_dims(1)
    .reads_with(move |i| vec![x.at(i[0]), x.at(i[0] + 1)])
    .equal(0.0)
    .add()
    .unwrap();
    let p = m.compile().unwrap();
    // x[2] is fixed: free variables are x0, x1, x3, x4 -> columns 0, 1, 2, 3.
    assert_eq!(p.n(), 4);
    assert_eq!(p.m(), 8);
    let col = |full: usize| match full {
        0 => Some(0),
        1 => Some(1),
        2 => None,
        3 => Some(2),
        4 => Some(3),
        _ => unreachable!(),
    };
    let mut want = Vec::new();
    for i in 0..4 {
        for r in 0..2 {
            for v in [i, i + 1] {
                if let Some(c) = col(v) {
                    want.push((2 * i + r, c));
                }
            }
        }
    }
    let (jr, jc) = p.jacobian_structure();
    assert_eq!(
        jr.iter()
            .copied()
            .zip(jc.iter().copied())
            .collect::<Vec<_>>(),
        want
    );
    // Hessian: diagonal from the objective and the product rows; off-diagonals (i+1, i) from
    // the product rows of links whose two ends are free: (1,0) and (3,2) in free numbering.
    let (hr, hc) = p.hessian_structure();
    let mut pairs: Vec<_> = hr.iter().copied().zip(hc.iter().copied()).collect();
    pairs.sort();
    assert_eq!(pairs, vec![(0, 0), (1, 0), (1, 1), (2, 2), (3, 2), (3, 3)]);
    assert_eq!(p.row_label(3), "link[i=1,r=prod]");
    assert_eq!(p.var_label(2), "x[3]");
    // The fixed value is used: row link[i=1,r=diff] = x1 - 0.5.
    let mut g = vec![0.0; 8];
    p.constraints(&[1.0, 2.0, 3.0, 4.0], &mut g).unwrap();
    assert_eq!(&g[2..6], &[1.5, 1.0, 0.5 - 3.0, 1.5]);
    let st = p.statistics();
    assert_eq!(
        (st.variables, st.fixed, st.rows, st.equality_rows),
        (5, 1, 8, 8)
    );
    assert_eq!(st.jacobian_nonzeros, 12);
    assert_eq!(st.hessian_nonzeros, 6);
    let text = st.to_string();
    assert!(text.contains("link"), "{text}");
    for c in p
        .check_derivatives(&[0.3, -0.2, 1.1, 0.7], &CheckOptions::default())
        .unwrap()
    {
        assert!(c.passed, "{c:?}");
    }
}

#[test]
fn linear_family_contributes_no_hessian_and_a_false_declaration_is_refused() {
    let declare = |class: Class| {
        let mut m = Model::new("lin");
        let x = m.variables("x", 2).add().unwrap();
        m.objective("f", SumSq)
            .reads(&[x.at(0)])
            .class(Class::Quadratic)
            .add()
            .unwrap();
        m.constraints("liar", IndexSet::scalar(), Product)
            .reads(&[x.all()])
            .class(class)
            .add()
            .unwrap();
        m
    };
    // Declared linear but x0 * x1 is not: nlp-core would skip its Hessian, so compile refuses
    // it (issue 17), naming the family, both classes and the block.
    match declare(Class::Linear).compile() {
        Err(ModelError::WrongClass {
            name,
            declared,
            measured,
            block,
            ..
        }) => {
            assert_eq!(name, "liar");
            assert_eq!((declared, measured), (Class::Linear, Class::Quadratic));
            assert_eq!(block, "liar");
        }
        other => panic!("{:?}", other.map(|p| p.m())),
    }
    // Declared as measured, it contributes its Hessian entry; a truly linear family adds none.
    let p = declare(Class::Auto).compile().unwrap();
    assert_eq!(p.families()[0].class, Class::Quadratic);
    assert!(p.hessian_structure().0.len() > 1);
    let mut m = Model::new("lin");
    let x = m.variables("x", 2).add().unwrap();
    m.objective("f", SumSq)
        .reads(&[x.at(0)])
        .class(Class::Quadratic)
        .add()
        .unwrap();
    m.constraints("identity", IndexSet::scalar(), Identity)
        .reads(&[x.at(1)])
        .class(Class::Linear)
        .add()
        .unwrap();
    let p = m.compile().unwrap();
    // Only the objective's (0, 0).
    assert_eq!(p.hessian_structure().0.len(), 1);
    for c in p
        .check_derivatives(&[1.0, 2.0], &CheckOptions::default())
        .unwrap()
    {
        assert!(c.passed, "{c:?}");
    }
}

// ---------------------------------------------------------------- reports

struct Identity;
impl Block for Identity {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        out[0] = x[0];
    }
}

#[test]
fn report_names_the_worst_row_of_each_family() {
    let mut m = Model::new("viol");
    let x = m.variables("x", 4).bounds(0.0, 1.0).add().unwrap();
    m.objective("lin", Identity)
        .reads(&[x.at(0)])
        .class(Class::Linear)
        .add()
        .unwrap();
    m.constraints("cap", IndexSet::range("i", 0..4), Identity)
        .reads_with(move |i| vec![x.at(i[0])])
        .upper(0.5)
        .class(Class::Linear)
        .add()
        .unwrap();
    m.constraints("floor", IndexSet::range("i", 0..4), Identity)
        .reads_with(move |i| vec![x.at(i[0])])
        .lower(0.2)
        .class(Class::Linear)
        .add()
        .unwrap();
    let p = m.compile().unwrap();
    let r = p.report(&[0.3, 0.9, 1.25, 0.0], None).unwrap();
    assert_eq!(r.objective, 0.3);
    let cap = &r.families[0];
    assert_eq!(cap.label.as_deref(), Some("cap[i=2]"));
    assert!((cap.worst - 0.75).abs() < 1e-15);
    let floor = &r.families[1];
    assert_eq!(floor.label.as_deref(), Some("floor[i=3]"));
    assert!((floor.worst - 0.2).abs() < 1e-15);
    assert!((r.bound_violation - 0.25).abs() < 1e-15);
    assert!((r.max_violation - 0.75).abs() < 1e-15);
    assert_eq!(r.worst_family().unwrap().name, "cap");
    let ok = p.report(&[0.3, 0.3, 0.3, 0.3], None).unwrap();
    assert_eq!(ok.max_violation, 0.0);
    assert!(ok.families.iter().all(|f| f.label.is_none()));
    assert!((ok.families[0].min_slack - 0.2).abs() < 1e-15);
}

// ---------------------------------------------------------------- parameters

/// (x - target)^2 with the target as a parameter.
struct Target {
    target: f64,
}
impl Block for Target {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        let d = x[0] - self.target;
        out[0] = d * d;
    }
}

#[test]
fn parameters_change_without_rebuilding() {
    let mut m = Model::new("param");
    let x = m.variables("x", 1).add().unwrap();
    m.objective("dist", Target { target: 1.0 })
        .reads(&[x.all()])
        .add()
        .unwrap();
    let mut p = m.compile().unwrap();
    let before = p.jacobian_structure().0.as_ptr();
    assert_eq!(p.objective(&[3.0]).unwrap(), 4.0);
    p.block_mut::<Target>("dist").unwrap().target = 2.5;
    assert_eq!(p.objective(&[3.0]).unwrap(), 0.25);
    assert_eq!(p.jacobian_structure().0.as_ptr(), before);
    assert!(matches!(
        p.block_mut::<Identity>("dist"),
        Err(ModelError::WrongType { .. })
    ));
    assert!(matches!(
        p.block_mut::<Target>("nope"),
        Err(ModelError::UnknownName { .. })
    ));
}

// ---------------------------------------------------------------- errors

#[test]
fn declaration_errors_name_what_is_wrong() {
    let mut m = Model::new("bad");
    let x = m.variables("x", 3).add().unwrap();
    let e = m.variables("x", 2).add().unwrap_err();
    assert_eq!(
        e,
        ModelError::DuplicateName {
            kind: "variable group",
            name: "x".into()
        }
    );
    let e = m
        .variables("y", 2)
        .lower(&[0.0, 2.0])
        .upper(&[1.0, 1.0])
        .add()
        .unwrap_err();
    assert!(e.to_string().contains("y[1]"), "{e}");
    let e = m.variables("z", 2).start(&[1.0]).add().unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::DimensionMismatch {
                expected: 2,
                got: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = m.variables("w", 1).bounds(f64::NAN, 1.0).add().unwrap_err();
    assert!(matches!(e, ModelError::InvalidBounds { .. }), "{e}");
    let e = m.variables("bad name", 1).add().unwrap_err();
    assert!(matches!(e, ModelError::InvalidName { .. }), "{e}");
    let e = m
        .constraints("c", IndexSet::range("i", 0..3), Identity)
        .reads(&[x.at(5)])
        .add()
        .unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::VariableOutOfRange {
                index: 6,
                len: 3,
                ..
            }
        ),
        "{e}"
    );
    let e = m
        .constraints("c", IndexSet::range("i", 0..3), Identity)
        .bounds_with(|i| if i[0] == 2 { (1.0, 0.0) } else { (0.0, 1.0) })
        .add()
        .unwrap_err();
    assert!(e.to_string().contains("c[i=2]"), "{e}");
    let e = m
        .constraints("c", IndexSet::range("i", 0..3), Identity)
        .block_dims(2)
        .add()
        .unwrap_err();
    assert!(matches!(e, ModelError::BlockDims { .. }), "{e}");
    let e = m
        .constraints("c", IndexSet::range("i", 0..3).times("i", 0..2), Identity)
        .add()
        .unwrap_err();
    assert!(matches!(e, ModelError::IndexSet { .. }), "{e}");
    m.constraints("twice", IndexSet::scalar(), Identity)
        .reads(&[x.at(1), x.at(1)])
        .add()
        .unwrap();
    let e = m.compile().err().unwrap();
    assert!(matches!(e, ModelError::NoObjective), "{e}");
}

#[test]
fn duplicate_reads_are_rejected_at_compile() {
    let mut m = Model::new("dup");
    let x = m.variables("x", 3).add().unwrap();
    m.objective("f", Identity).reads(&[x.at(0)]).add().unwrap();
    m.constraints("twice", IndexSet::range("i", 0..2), Identity)
        .reads_with(move |i| vec![x.at(1), x.at(i[0])])
        .add()
        .unwrap();
    let e = m.compile().err().unwrap();
    assert_eq!(
        e,
        ModelError::DuplicateRead {
            family: "twice".into(),
            block: "i=1".into(),
            variable: "x[1]".into()
        }
    );
}

/// sqrt(x - 1): NaN below 1; panics above 100.
struct Fragile;
impl Block for Fragile {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        if x[0].value() > 100.0 {
            panic!("too far: {}", x[0].value());
        }
        out[0] = (x[0] - 1.0).sqrt();
    }
}

#[test]
fn evaluation_errors_name_family_index_and_point() {
    let mut m = Model::new("fragile");
    let x = m.variables("x", 2).add().unwrap();
    m.objective("f", Identity).reads(&[x.at(0)]).add().unwrap();
    m.constraints("root", IndexSet::range("k", 0..2), Fragile)
        .reads_with(move |i| vec![x.at(i[0])])
        .add()
        .unwrap();
    let p = m.compile().unwrap();
    let mut g = [0.0; 2];
    let e = p.constraints(&[2.0, 0.5], &mut g).unwrap_err();
    assert_eq!(
        e,
        EvalError::NonFinite {
            family: "root".into(),
            label: "root[k=1]".into(),
            what: "value",
            point: vec![0.5]
        }
    );
    let mut j = [0.0; 2];
    let e = p.jacobian_values(&[0.5, 2.0], &mut j).unwrap_err();
    assert!(
        matches!(&e, EvalError::NonFinite { label, .. } if label == "root[k=0]"),
        "{e}"
    );
    let e = p.constraints(&[2.0, 200.0], &mut g).unwrap_err();
    match e {
        EvalError::Panicked {
            family,
            label,
            message,
        } => {
            assert_eq!((family.as_str(), label.as_str()), ("root", "root[k=1]"));
            assert!(message.contains("too far"), "{message}");
        }
        other => panic!("{other}"),
    }
    let e = p.constraints(&[2.0], &mut g).unwrap_err();
    assert!(matches!(
        e,
        EvalError::Length {
            expected: 2,
            got: 1,
            ..
        }
    ));
    let r = p.report(&[2.0, 0.5], None).unwrap_err();
    assert_eq!(r.family(), Some("root"));
}

#[test]
fn counters_count_evaluations() {
    let p = hs071();
    let x = p.start().to_vec();
    let before = p.eval_stats();
    p.objective(&x).unwrap();
    p.objective(&x).unwrap();
    let mut g = vec![0.0; 2];
    p.constraints(&x, &mut g).unwrap();
    let d = p.eval_stats().since(&before);
    assert_eq!((d.f.calls, d.g.calls, d.jac.calls), (2, 1, 0));
    assert_eq!(d.calls(), 3);
}

#[test]
fn constraints_and_jacobian_in_one_pass_agree() {
    let p = hs071();
    let x = [1.3, 4.0, 3.5, 1.1];
    let (mut g1, mut g2) = (vec![0.0; 2], vec![0.0; 2]);
    let (mut j1, mut j2) = (vec![0.0; 8], vec![0.0; 8]);
    p.constraints(&x, &mut g1).unwrap();
    p.jacobian_values(&x, &mut j1).unwrap();
    p.constraints_and_jacobian(&x, &mut g2, &mut j2).unwrap();
    assert_eq!((g1, j1), (g2, j2));
}

// ---------------------------------------------------------------- restricted problems

/// A chain with a fixed variable: `link` (4 blocks of 2 rows) and `cube` (5 one-row blocks).
fn chain_with_cubes() -> Problem {
    struct Cube;
    impl Block for Cube {
        fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
            out[0] = x[0] * x[0] * x[0];
        }
    }
    let mut m = Model::new("chain");
    let x = m
        .variables("x", 5)
        .start_all(1.0)
        .fix(2, 0.5)
        .add()
        .unwrap();
    m.objective("sq", SumSq)
        .over(IndexSet::range("i", 0..5))
        .reads_with(move |i| vec![x.at(i[0])])
        .add()
        .unwrap();
    m.constraints(
        "link",
        IndexSet::range("i", 0..4).times_named("r", &["diff", "prod"]),
        Link,
    )
    .block_dims(1)
    .reads_with(move |i| vec![x.at(i[0]), x.at(i[0] + 1)])
    .bounds_with(|i| (-1.0 - i[0] as f64, 2.0 + i[1] as f64))
    .add()
    .unwrap();
    m.constraints("cube", IndexSet::range("i", 0..5), Cube)
        .reads_with(move |i| vec![x.at(i[0])])
        .upper(8.0)
        .add()
        .unwrap();
    m.compile().unwrap()
}

fn dense_jacobian(p: &Problem, x: &[f64]) -> Vec<Vec<f64>> {
    let (r, c) = p.jacobian_structure();
    let mut vals = vec![0.0; r.len()];
    p.jacobian_values(x, &mut vals).unwrap();
    let mut d = vec![vec![0.0; p.n()]; p.m()];
    for ((&i, &j), v) in r.iter().zip(c).zip(vals) {
        d[i][j] += v;
    }
    d
}

#[test]
fn a_restricted_problem_is_the_full_one_on_its_rows() {
    let full = chain_with_cubes();
    assert_eq!(full.m(), 13);
    // Unsorted, with a repeat: rows link[i=0,r=diff], link[i=1,r=prod], cube[i=1], cube[i=4].
    let keep = [12, 3, 0, 3, 9];
    let kept = [0, 3, 9, 12];
    let sub = full.restrict(&keep).unwrap();
    assert_eq!((sub.n(), sub.m()), (full.n(), 4));
    for (i, &r) in kept.iter().enumerate() {
        assert_eq!(sub.origin_row(i), r);
        assert_eq!(sub.row_label(i), full.row_label(r));
        assert_eq!(sub.g_lower()[i], full.g_lower()[r]);
        assert_eq!(sub.g_upper()[i], full.g_upper()[r]);
    }
    assert_eq!(sub.row_label(1), "link[i=1,r=prod]");
    let fams = sub.families();
    assert_eq!((fams[0].rows.clone(), fams[0].blocks), (0..2, 2));
    assert_eq!((fams[1].rows.clone(), fams[1].blocks), (2..4, 2));

    let x = [0.3, -1.2, 2.5, 0.7];
    let (mut g, mut gs) = (vec![0.0; 13], vec![0.0; 4]);
    full.constraints(&x, &mut g).unwrap();
    sub.constraints(&x, &mut gs).unwrap();
    let (dj, djs) = (dense_jacobian(&full, &x), dense_jacobian(&sub, &x));
    let mut gs2 = vec![0.0; 4];
    let mut vals = vec![0.0; sub.jacobian_structure().0.len()];
    sub.constraints_and_jacobian(&x, &mut gs2, &mut vals)
        .unwrap();
    for (i, &r) in kept.iter().enumerate() {
        assert_eq!(gs[i], g[r], "row {r}");
        assert_eq!(gs2[i], g[r], "row {r}");
        assert_eq!(djs[i], dj[r], "row {r}");
    }
    // Only the kept rows' entries are in the Jacobian: 2 + 1 + 1 + 1 (x[2] is fixed, so
    // link[i=1] reads one free variable).
    assert_eq!(sub.jacobian_structure().0.len(), 2 + 1 + 1 + 1);

    // The Hessian with the restricted multipliers is the full one with zeros elsewhere.
    let lam_sub = [0.7, -1.3, 0.4, 2.1];
    let mut lam = vec![0.0; 13];
    for (i, &r) in kept.iter().enumerate() {
        lam[r] = lam_sub[i];
    }
    assert_eq!(sub.hessian_structure(), full.hessian_structure());
    let nh = full.hessian_structure().0.len();
    let (mut h, mut hs) = (vec![0.0; nh], vec![0.0; nh]);
    full.hessian_values(&x, 0.5, &lam, &mut h).unwrap();
    sub.hessian_values(&x, 0.5, &lam_sub, &mut hs).unwrap();
    assert_eq!(h, hs);

    // Reports speak of the restricted rows, labelled as in the full problem.
    let rep = sub.report(&[0.3, -1.2, 2.5, 2.1], None).unwrap();
    let cube = rep.families.iter().find(|f| f.name == "cube").unwrap();
    assert!((cube.worst - (2.1f64.powi(3) - 8.0)).abs() < 1e-12);
    assert_eq!(cube.label.as_deref(), Some("cube[i=4]"));

    // A restriction of a restriction maps back to the original rows.
    let sub2 = sub.restrict(&[1, 3]).unwrap();
    assert_eq!((sub2.origin_row(0), sub2.origin_row(1)), (3, 12));
    assert_eq!(sub2.row_label(0), "link[i=1,r=prod]");
    // Every row kept: the same problem.
    let all: Vec<usize> = (0..13).collect();
    let same = full.restrict(&all).unwrap();
    let mut g3 = vec![0.0; 13];
    same.constraints(&x, &mut g3).unwrap();
    assert_eq!(g3, g);
    assert_eq!(same.jacobian_structure(), full.jacobian_structure());
    // No row kept: only the objective.
    let none = full.restrict(&[]).unwrap();
    assert_eq!(none.m(), 0);
    assert!((none.objective(&x).unwrap() - full.objective(&x).unwrap()).abs() < 1e-15);
}

#[test]
fn restriction_errors_and_shared_blocks() {
    let mut full = chain_with_cubes();
    match full.restrict(&[2, 13]) {
        Err(ModelError::RowOutOfRange { row: 13, m: 13, .. }) => {}
        other => panic!("{:?}", other.map(|p| p.m())),
    }
    let sub = full.restrict(&[1]).unwrap();
    let e = full.block_mut::<Link>("link").map(|_| ()).unwrap_err();
    assert!(e.to_string().contains("`link`"), "{e}");
    drop(sub);
    assert!(full.block_mut::<Link>("link").is_ok());
}

// ---------------------------------------------------------------- groups of families

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// Per block `i`: a shared "kinematics" `s = x_i + x_{i+1}^2`, then the rows of `circle`
/// (`s^2`, `s x_i`) and of `line` (`s - x_i`), counting its calls.
struct Shared {
    calls: Arc<AtomicUsize>,
    which: Option<usize>,
}
impl Shared {
    fn rows<S: Scalar>(x: &[S]) -> [S; 3] {
        let s = x[0] + x[1] * x[1];
        [s * s, s * x[0], s - x[0]]
    }
}
impl Block for Shared {
    fn eval<S: Scalar>(&self, _: &[usize], x: &[S], out: &mut [S]) {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let rows = Self::rows(x);
        match self.which {
            None => out.copy_from_slice(&rows),
            Some(0) => out.copy_from_slice(&rows[..2]),
            Some(_) => out[0] = rows[2],
        }
    }
    /// Only the rows asked for; counted apart (1000 per call).
    fn eval_rows<S: Scalar>(&self, i: &[usize], x: &[S], wanted: &[usize], out: &mut [S]) {
        if self.which.is_some() {
            return self.eval(i, x, out);
        }
        self.calls.fetch_add(1000, Ordering::Relaxed);
        let rows = Self::rows(x);
        for &w in wanted {
            out[w] = rows[w];
        }
    }
}

fn chain_model(group: bool, calls: &Arc<AtomicUsize>) -> Problem {
    let mut m = Model::new("chain");
    let x = m.variables("x", 4).start_all(0.5).add().unwrap();
    m.objective("sq", SumSq)
        .over(IndexSet::range("i", 0..4))
        .reads_with(move |i| vec![x.at(i[0])])
        .add()
        .unwrap();
    let blocks = IndexSet::range("i", 0..3);
    let reads = move |i: &[usize]| vec![x.at(i[0]), x.at(i[0] + 1)];
    if group {
        let shared = Shared {
            calls: calls.clone(),
            which: None,
        };
        m.constraint_group("links", blocks, shared)
            .member_with("circle", IndexSet::named("r", &["sq", "prod"]), |t| {
                (-1.0 - t[0] as f64, 4.0 + t[1] as f64)
            })
            .member("line", IndexSet::scalar(), f64::NEG_INFINITY, 1.0)
            .reads_with(reads)
            .add()
            .unwrap();
    } else {
        for (name, which, rows) in [
            ("circle", 0, IndexSet::named("r", &["sq", "prod"])),
            ("line", 1, IndexSet::scalar()),
        ] {
            let block = Shared {
                calls: calls.clone(),
                which: Some(which),
            };
            let b = m
                .constraints(name, blocks.clone().product(&rows), block)
                .block_dims(1)
                .reads_with(reads);
            if which == 0 {
                b.bounds_with(|t| (-1.0 - t[0] as f64, 4.0 + t[1] as f64))
                    .add()
                    .unwrap();
            } else {
                b.upper(1.0).add().unwrap();
            }
        }
    }
    m.compile().unwrap()
}

#[test]
fn a_group_is_its_families_computed_once_per_block() {
    let (cg, cs) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let (g, s) = (chain_model(true, &cg), chain_model(false, &cs));
    assert_eq!((g.n(), g.m()), (s.n(), s.m()));
    assert_eq!(g.m(), 9);
    assert_eq!(g.g_lower(), s.g_lower());
    assert_eq!(g.g_upper(), s.g_upper());
    for r in 0..9 {
        assert_eq!(g.row_label(r), s.row_label(r));
    }
    assert_eq!(g.row_label(5), "circle[i=2,r=prod]");
    assert_eq!(g.row_label(6), "line[i=0]");
    let names: Vec<_> = g.families().iter().map(|f| f.name.clone()).collect();
    assert_eq!(names, ["circle", "line"]);
    assert_eq!(g.families(), s.families());

    let x = [0.3, -1.2, 0.8, 1.7];
    let (mut gg, mut gs) = (vec![0.0; 9], vec![0.0; 9]);
    cg.store(0, Ordering::Relaxed);
    cs.store(0, Ordering::Relaxed);
    g.constraints(&x, &mut gg).unwrap();
    s.constraints(&x, &mut gs).unwrap();
    assert_eq!(gg, gs);
    // One call per block for the group, one per block and family apart.
    assert_eq!(cg.load(Ordering::Relaxed), 3);
    assert_eq!(cs.load(Ordering::Relaxed), 6);
    let dj = dense_jacobian(&g, &x);
    assert_eq!(dj, dense_jacobian(&s, &x));
    let lam: Vec<f64> = (0..9).map(|i| 0.3 * i as f64 - 1.0).collect();
    let mut hg = vec![0.0; g.hessian_structure().0.len()];
    let mut hs = vec![0.0; s.hessian_structure().0.len()];
    g.hessian_values(&x, 0.7, &lam, &mut hg).unwrap();
    s.hessian_values(&x, 0.7, &lam, &mut hs).unwrap();
    assert_eq!(g.hessian_structure(), s.hessian_structure());
    for (a, b) in hg.iter().zip(&hs) {
        assert!((a - b).abs() < 1e-12, "{hg:?} vs {hs:?}");
    }
    let st = g.statistics();
    assert_eq!(st.families.len(), 2);
    assert_eq!(st.jacobian_nonzeros, s.statistics().jacobian_nonzeros);
    assert_eq!(
        st.families
            .iter()
            .map(|f| f.jacobian_nonzeros)
            .collect::<Vec<_>>(),
        [12, 6]
    );
    let rep = g.report(&x, None).unwrap();
    let rep_s = s.report(&x, None).unwrap();
    assert_eq!(rep.families, rep_s.families);
    for c in g.check_derivatives(&x, &CheckOptions::default()).unwrap() {
        assert!(c.passed, "{c:?}");
    }
    // A restriction keeps member rows of the group, labelled as before.
    let sub = g.restrict(&[7, 1]).unwrap();
    assert_eq!(sub.row_label(0), "circle[i=0,r=prod]");
    assert_eq!(sub.row_label(1), "line[i=1]");
    assert_eq!(
        (
            sub.families()[0].rows.clone(),
            sub.families()[1].rows.clone()
        ),
        (0..1, 1..2)
    );
    let mut g2 = vec![0.0; 2];
    cg.store(0, Ordering::Relaxed);
    sub.constraints(&x, &mut g2).unwrap();
    assert_eq!(g2, [gg[1], gg[7]]);
    // Blocks 0 and 1 each hold one kept row: both are asked for just that row.
    assert_eq!(cg.load(Ordering::Relaxed), 2000);
    assert_eq!(dense_jacobian(&sub, &x), [dj[1].clone(), dj[7].clone()]);
    let mut h_sub = vec![0.0; sub.hessian_structure().0.len()];
    sub.hessian_values(&x, 0.7, &[lam[1], lam[7]], &mut h_sub)
        .unwrap();
    let mut lam_full = vec![0.0; 9];
    (lam_full[1], lam_full[7]) = (lam[1], lam[7]);
    let mut h_full = vec![0.0; hg.len()];
    g.hessian_values(&x, 0.7, &lam_full, &mut h_full).unwrap();
    for (a, b) in h_sub.iter().zip(&h_full) {
        assert!((a - b).abs() < 1e-12, "{h_sub:?} vs {h_full:?}");
    }
}

#[test]
fn group_members_need_names_of_their_own() {
    let calls = Arc::new(AtomicUsize::new(0));
    let mut m = Model::new("g");
    let x = m.variables("x", 2).add().unwrap();
    let shared = |c: &Arc<AtomicUsize>| Shared {
        calls: c.clone(),
        which: None,
    };
    m.constraints("circle", IndexSet::scalar(), Product)
        .reads(&[x.all()])
        .add()
        .unwrap();
    let e = m
        .constraint_group("links", IndexSet::scalar(), shared(&calls))
        .member("circle", IndexSet::range("r", 0..2), 0.0, 1.0)
        .member("line", IndexSet::scalar(), 0.0, 1.0)
        .reads(&[x.all()])
        .add()
        .unwrap_err();
    assert!(e.to_string().contains("`circle`"), "{e}");
    let e = m
        .constraint_group("links", IndexSet::scalar(), shared(&calls))
        .member("line", IndexSet::range("r", 0..2), 0.0, 1.0)
        .member("line", IndexSet::scalar(), 0.0, 1.0)
        .reads(&[x.all()])
        .add()
        .unwrap_err();
    assert!(e.to_string().contains("`line`"), "{e}");
    let e = m
        .constraint_group("links", IndexSet::scalar(), shared(&calls))
        .member_with("ok", IndexSet::range("r", 0..3), |t| (t[0] as f64, 0.0))
        .reads(&[x.all()])
        .add()
        .unwrap_err();
    assert!(e.to_string().contains("ok[r=1]"), "{e}");
}

#[test]
fn a_prefix_lets_one_part_be_declared_twice_under_two_names() {
    // The same declaring code run for two parts (two arms of one problem): without a prefix
    // the second run's names are taken, with one they are distinct, and the prefix ends where
    // it is reset.
    fn part(m: &mut Model) -> Result<(), ModelError> {
        let x = m.variables("x", 1).start(&[3.0]).add()?;
        m.objective("dist", Target { target: 1.0 })
            .reads(&[x.all()])
            .add()?;
        m.constraints("upper", IndexSet::scalar(), Identity)
            .reads(&[x.all()])
            .upper(5.0)
            .add()
    }
    let mut m = Model::new("two");
    part(&mut m).unwrap();
    assert!(matches!(
        part(&mut m),
        Err(ModelError::DuplicateName { .. })
    ));
    let mut m = Model::new("two");
    m.set_prefix("right.");
    part(&mut m).unwrap();
    m.set_prefix("left.");
    part(&mut m).unwrap();
    m.set_prefix("");
    let y = m.variables("y", 1).add().unwrap();
    m.constraints("upper", IndexSet::scalar(), Identity)
        .reads(&[y.all()])
        .upper(1.0)
        .add()
        .unwrap();
    let names = m.entry_names();
    for n in [
        "right.dist",
        "left.dist",
        "right.upper",
        "left.upper",
        "upper",
    ] {
        assert!(names.iter().any(|e| e == n), "{n} not in {names:?}");
    }
    let p = m.compile().unwrap();
    assert_eq!(p.n(), 3);
    // Each part's objective term is its own: (3 - 1)^2 twice.
    assert_eq!(p.objective(&[3.0, 3.0, 0.0]).unwrap(), 8.0);
}

/// The Hessian of the Lagrangian asks a block only for its rows with a nonzero multiplier
/// (`Block::eval_rows`), and gives the same values as when every row is computed: the group's
/// block with `eval_rows` against the same rows in families without it, at multipliers with
/// zeros.
#[test]
fn the_hessian_evaluates_only_the_rows_with_a_multiplier() {
    let (cg, cs) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
    let (g, s) = (chain_model(true, &cg), chain_model(false, &cs));
    let x = [0.3, -0.7, 1.1, 0.4];
    let nh = g.hessian_structure().0.len();
    assert_eq!(nh, s.hessian_structure().0.len());
    // The two problems order their rows differently: match them by label.
    let label_of = |p: &Problem| (0..p.m()).map(|r| p.row_label(r)).collect::<Vec<_>>();
    let (lg, ls) = (label_of(&g), label_of(&s));
    for lam_of in [
        |r: usize| if r % 4 == 1 { 0.7 + r as f64 } else { 0.0 },
        |r: usize| if r < 2 { 1.0 } else { 0.0 },
        |_r: usize| 0.0,
        |r: usize| 1.0 + r as f64,
    ] {
        let lam_g: Vec<f64> = (0..g.m()).map(lam_of).collect();
        let lam_s: Vec<f64> = ls
            .iter()
            .map(|l| lam_g[lg.iter().position(|m| m == l).unwrap()])
            .collect();
        cg.store(0, Ordering::Relaxed);
        let (mut hg, mut hs) = (vec![0.0; nh], vec![0.0; nh]);
        g.hessian_values(&x, 0.5, &lam_g, &mut hg).unwrap();
        let calls = cg.load(Ordering::Relaxed);
        s.hessian_values(&x, 0.5, &lam_s, &mut hs).unwrap();
        let (rg, cg_) = g.hessian_structure();
        let (rs, cs_) = s.hessian_structure();
        for k in 0..nh {
            let j = (0..nh)
                .find(|&j| rs[j] == rg[k] && cs_[j] == cg_[k])
                .unwrap();
            assert!((hg[k] - hs[j]).abs() <= 1e-12 * (1.0 + hs[j].abs()), "{k}");
        }
        // Blocks whose rows all have zero multipliers are skipped; a block with some rows at
        // zero is asked for its nonzero rows only (eval_rows, counted 1000 a call), one with
        // every row nonzero for all of them (eval).
        let block_of = |l: &str| {
            l.split("i=")
                .nth(1)
                .and_then(|t| t[..1].parse::<usize>().ok())
                .unwrap()
        };
        let nonzero_in = |b: usize| {
            (0..g.m())
                .filter(|&r| block_of(&lg[r]) == b && lam_g[r] != 0.0)
                .count()
        };
        let partial = (0..3).filter(|&b| (1..3).contains(&nonzero_in(b))).count();
        let full = (0..3).filter(|&b| nonzero_in(b) == 3).count();
        assert_eq!(partial > 0, calls >= 1000, "{calls}");
        assert_eq!(full > 0, calls % 1000 > 0, "{calls}");
        assert_eq!(partial + full == 0, calls == 0, "{calls}");
    }
}
