//! The per-solve cost of Ipopt on the Hock-Schittkowski catalogue (issue 17, item 4; findings
//! in `docs/ipopt-profile.md`).
//!
//! `cargo run --release -p nlp-tests --example ipopt_profile -- [--reps N] [--variant NAME=OPTIONS]...`
//!
//! Every catalogue problem is compiled once and solved `N` times (default 5) by Ipopt with its
//! default settings (`backends::solver_by_name("ipopt")`), once per variant: `base` (the
//! defaults) and each `--variant NAME=opt:value,opt:value` (Ipopt options by name added to the
//! defaults; a value that parses as an integer is an integer option, as a number a number
//! option, else a string option; the special value `qp` for `hessian_constant`,
//! `jac_c_constant` or `jac_d_constant` sets `yes` only on problems where it holds: a
//! quadratic objective with every family linear, every equality row linear, every inequality
//! row linear). Variants run interleaved, problem by problem, so that the machine's load
//! falls on all of them alike. Printed: per variant, the median wall time of one solve over
//! all solves, its split between the model's evaluations and Ipopt, and whether every solve
//! ended exactly as the base did (status, iterations and the bits of x).

use std::time::Instant;

use backends::{Ipopt, IpoptSettings, NoObserver, Solver, Start};
use nlp_core::{Class, Problem};
use nlp_tests::CATALOGUE;

struct Variant {
    name: String,
    options: Vec<(String, String)>,
    times: Vec<f64>,
    eval_times: Vec<f64>,
    differs: Vec<String>,
}

fn settings_for(v: &Variant, p: &Problem) -> IpoptSettings {
    let mut b = IpoptSettings::builder();
    let linear = |eq: bool| {
        p.families()
            .iter()
            .filter(|f| {
                if eq {
                    f.equality_rows > 0
                } else {
                    f.equality_rows < f.rows.len()
                }
            })
            .all(|f| f.class == Class::Linear)
    };
    for (k, val) in &v.options {
        if val == "qp" {
            let holds = match k.as_str() {
                "hessian_constant" => {
                    p.objective_class() <= Class::Quadratic && linear(true) && linear(false)
                }
                "jac_c_constant" => linear(true),
                "jac_d_constant" => linear(false),
                _ => panic!("`qp` is for hessian_constant, jac_c_constant, jac_d_constant"),
            };
            b = b.option_str(k, if holds { "yes" } else { "no" });
        } else if let Ok(i) = val.parse::<i32>() {
            b = b.option_int(k, i);
        } else if let Ok(x) = val.parse::<f64>() {
            b = b.option_num(k, x);
        } else {
            b = b.option_str(k, val);
        }
    }
    b.build().expect("valid settings")
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut reps = 5usize;
    let mut variants = vec![Variant {
        name: "base".into(),
        options: Vec::new(),
        times: Vec::new(),
        eval_times: Vec::new(),
        differs: Vec::new(),
    }];
    while let Some(a) = args.next() {
        match a.as_str() {
            "--reps" => reps = args.next().and_then(|v| v.parse().ok()).expect("--reps N"),
            "--variant" => {
                let spec = args.next().expect("--variant NAME=opt:value,...");
                let (name, opts) = spec.split_once('=').expect("NAME=opt:value,...");
                let options = opts
                    .split(',')
                    .map(|o| {
                        let (k, v) = o.split_once(':').expect("opt:value");
                        (k.to_string(), v.to_string())
                    })
                    .collect();
                variants.push(Variant {
                    name: name.into(),
                    options,
                    times: Vec::new(),
                    eval_times: Vec::new(),
                    differs: Vec::new(),
                });
            }
            other => panic!("unknown argument {other}"),
        }
    }
    let mut solves = 0;
    for (name, build) in CATALOGUE {
        let p = build().expect("model").model.compile().expect("compiles");
        let mut base: Option<(String, Option<usize>, Vec<u64>)> = None;
        for _ in 0..reps {
            for v in variants.iter_mut() {
                let solver = Ipopt::new(settings_for(v, &p));
                let t0 = Instant::now();
                let r = solver
                    .solve(&p, &Start::of(&p), &mut NoObserver)
                    .expect("solves");
                v.times.push(t0.elapsed().as_secs_f64() * 1e3);
                v.eval_times.push(r.time_in_evaluations.as_secs_f64() * 1e3);
                let got = (
                    r.status.short().to_string(),
                    r.iterations,
                    r.x.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                );
                match &base {
                    None => base = Some(got),
                    Some(b) if *b != got && !v.differs.iter().any(|d| d == name) => {
                        v.differs.push(name.to_string())
                    }
                    Some(_) => {}
                }
            }
        }
        solves += reps;
    }
    println!(
        "{} problems x {reps} solves per variant ({solves} solves), Ipopt {}",
        CATALOGUE.len(),
        Ipopt::library_version().unwrap_or("?")
    );
    println!("| variant | options | median ms per solve | median ms in evaluations | mean ms per solve | results as base |");
    println!("|---|---|---|---|---|---|");
    for v in variants.iter_mut() {
        let mean = v.times.iter().sum::<f64>() / v.times.len() as f64;
        let opts: Vec<String> = v.options.iter().map(|(k, x)| format!("{k} {x}")).collect();
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {} |",
            v.name,
            if opts.is_empty() {
                "defaults".into()
            } else {
                opts.join(", ")
            },
            median(&mut v.times),
            median(&mut v.eval_times),
            mean,
            if v.differs.is_empty() {
                "identical".to_string()
            } else {
                format!("differ on {}", v.differs.join(" "))
            }
        );
    }
}
