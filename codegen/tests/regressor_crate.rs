//! End to end: a crate generated with the identification regressors (and base columns found
//! numerically here, as Gautier's method does: the first independent columns of the regressor
//! stacked over random states) is built with cargo and its functions, called on two states, agree
//! with the numeric runtime: `regressor · π = τ`, `base_regressor · π_b = τ` with the base
//! parameters `π_b = π_independent + K π_dependent`, `momentum_regressor · π = (M + diag IA) q̇`,
//! `beta_regressor · π = β`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::{DMatrix, DVector};
use resgen_codegen::model::regressor::{RegressorDerivation, derive_regressor, standard_parameters};
use resgen_codegen::{CrateOptions, RegressorOptions, generate_regressor};
use resgen_runtime::algorithms::{Data, crba, rnea};
use resgen_runtime::model::JointKind;
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_state, random_tree};
use resgen_runtime::{Dynamics, Robot, RuntimeDynamics};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the workspace").to_path_buf()
}

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `Y` evaluated on the graph, as an `n × P` matrix.
fn regressor_at(d: &RegressorDerivation, q: &[f64], qd: &[f64], qdd: &[f64]) -> DMatrix<f64> {
    let mut x = vec![0.0; d.graph.var_count()];
    for i in 0..d.n {
        x[d.q[i].0 as usize] = q[i];
        x[d.qd[i].0 as usize] = qd[i];
        x[d.qdd[i].0 as usize] = qdd[i];
        x[d.qd_sign[i].0 as usize] = sign(qd[i]);
    }
    DMatrix::from_row_slice(d.n, d.params, &d.graph.eval(&d.regressor, &x))
}

/// The first independent columns of `w` in order (Gram–Schmidt with reorthogonalization; a column
/// is dependent when its residual is below `1e-8` of its norm), and `K` with `W_dep = W_ind K`.
fn base_columns(w: &DMatrix<f64>) -> (Vec<usize>, DMatrix<f64>) {
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut cols = Vec::new();
    for c in 0..w.ncols() {
        let col = w.column(c).into_owned();
        let norm = col.norm();
        if norm < 1e-12 {
            continue;
        }
        let mut r = col.clone();
        for _ in 0..2 {
            for b in &basis {
                r -= b * b.dot(&r);
            }
        }
        if r.norm() > 1e-8 * norm {
            basis.push(&r / r.norm());
            cols.push(c);
        }
    }
    let dependent: Vec<usize> = (0..w.ncols()).filter(|c| !cols.contains(c)).collect();
    let ind = w.select_columns(&cols);
    let dep = w.select_columns(&dependent);
    let k = ind.clone().svd(true, true).solve(&dep, 1e-12).expect("least squares");
    let fit = (&ind * &k - &dep).amax();
    assert!(fit <= 1e-8 * w.amax(), "the dependent columns are combinations of the independent ones ({fit:e})");
    (cols, k)
}

/// The values printed by the probe program: `name v0 v1 …` per line.
fn parse(stdout: &str) -> HashMap<String, Vec<f64>> {
    stdout
        .lines()
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            let name = it.next()?.to_string();
            Some((name, it.map(|v| v.parse().expect("a number")).collect()))
        })
        .collect()
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-10 * scale, "{what}[{i}]: generated {x} vs runtime {y}");
    }
}

fn robot() -> Robot {
    let r = random_tree(3, 16, TreeOptions { prismatic: 0.4, fixed: 0.5, ..TreeOptions::default() }).unwrap();
    assert!(r.joints().iter().any(|j| j.kind == JointKind::Prismatic), "a prismatic joint");
    assert!(r.description().links.len() > r.dof() + 1, "a fixed link merged");
    assert!(r.joints().iter().enumerate().any(|(i, j)| i > 0 && j.parent != Some(i - 1)), "a branch");
    r
}

#[test]
fn a_generated_crate_with_the_regressors_builds_and_agrees_with_the_runtime() {
    let robot = robot();
    let n = robot.dof();
    let d = derive_regressor(&robot);
    let mut rng = SplitMix64::new(21);
    let stacked: Vec<DMatrix<f64>> = (0..40)
        .map(|_| {
            let (q, qd, qdd) = random_state(&robot, &mut rng);
            regressor_at(&d, &q, &qd, &qdd)
        })
        .collect();
    let mut w = DMatrix::zeros(stacked.len() * n, d.params);
    for (k, y) in stacked.iter().enumerate() {
        w.view_mut((k * n, 0), (n, d.params)).copy_from(y);
    }
    let (cols, k) = base_columns(&w);
    assert!(cols.len() < d.params, "some standard parameters are not identifiable");
    let pi = DVector::from_vec(standard_parameters(&robot));
    let dependent: Vec<usize> = (0..d.params).filter(|c| !cols.contains(c)).collect();
    let pi_b = pi.select_rows(&cols) + &k * pi.select_rows(&dependent);

    // The crate and a probe program that prints its functions' values on two states.
    let dir = tempfile::tempdir().unwrap();
    let options = CrateOptions {
        source_label: "<test>".into(),
        runtime_path: workspace().join("runtime").display().to_string().replace('\\', "/"),
        package: Some("resgen-regressor-probe-robot".into()),
        standalone: true,
    };
    let regressor = RegressorOptions { base_columns: Some(cols.clone()), base_values: Some(pi_b.as_slice().to_vec()) };
    let krate = generate_regressor(&robot, &regressor, &options).unwrap();
    let names: Vec<&str> = krate.ops.iter().map(|(f, _)| f.as_str()).collect();
    assert!(names.ends_with(&[
        "regressor",
        "momentum_regressor",
        "beta_regressor",
        "base_regressor",
        "base_momentum_regressor",
        "base_beta_regressor"
    ]));
    // Dead-code elimination: the base regressor computes only the kept columns.
    let ops = |f: &str| krate.ops.iter().find(|(g, _)| g == f).unwrap().1.total();
    assert!(ops("base_regressor") < ops("regressor"), "{} vs {}", ops("base_regressor"), ops("regressor"));
    krate.write_to(&dir.path().join("robot")).unwrap();

    let states: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = (0..2)
        .map(|s| {
            let (q, mut qd, qdd) = random_state(&robot, &mut rng);
            if s == 1 {
                qd[0] = 0.0; // sign(0) = 0
            }
            (q, qd, qdd)
        })
        .collect();
    let arr = |v: &[f64]| format!("[{}]", v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "));
    let mut body = String::new();
    for (s, (q, qd, qdd)) in states.iter().enumerate() {
        body.push_str(&format!(
            "    let (q, qd, qdd) = ({}, {}, {});\n    \
             show(\"Y{s}\", robot::regressor(&q, &qd, &qdd).transpose().as_slice());\n    \
             show(\"Yb{s}\", robot::base_regressor(&q, &qd, &qdd).transpose().as_slice());\n    \
             show(\"Yp{s}\", robot::momentum_regressor(&q, &qd).transpose().as_slice());\n    \
             show(\"Ybeta{s}\", robot::beta_regressor(&q, &qd).transpose().as_slice());\n    \
             show(\"Ypb{s}\", robot::base_momentum_regressor(&q, &qd).transpose().as_slice());\n    \
             show(\"Ybetab{s}\", robot::base_beta_regressor(&q, &qd).transpose().as_slice());\n",
            arr(q),
            arr(qd),
            arr(qdd)
        ));
    }
    let main_rs = format!(
        "fn show(name: &str, v: &[f64]) {{\n    \
         let s: Vec<String> = v.iter().map(|x| format!(\"{{x:?}}\")).collect();\n    \
         println!(\"{{name}} {{}}\", s.join(\" \"));\n}}\n\n\
         fn main() {{\n    \
         show(\"pi\", &robot::STANDARD_PARAMETERS);\n    \
         let cols: Vec<f64> = robot::BASE_COLUMNS.iter().map(|&c| c as f64).collect();\n    \
         show(\"cols\", &cols);\n    \
         show(\"pib\", &robot::BASE_PARAMETERS);\n{body}}}\n"
    );
    let probe = dir.path().join("probe");
    std::fs::create_dir_all(probe.join("src")).unwrap();
    std::fs::write(probe.join("src/main.rs"), main_rs).unwrap();
    // The dependencies of the program `resgen eval --backend generated` builds, with the same features,
    // so that both share their compiled artifacts in one target directory.
    let runtime = workspace().join("runtime").display().to_string().replace('\\', "/");
    let shared = format!(
        "resgen-runtime = {{ path = \"{runtime}\", features = [\"io\"] }}\nnalgebra = \"0.35\"\nserde_json = \"1\"\n"
    );
    std::fs::write(
        probe.join("Cargo.toml"),
        format!("[package]\nname = \"resgen-regressor-probe\"\nversion = \"0.1.0\"\nedition = \"2024\"\npublish = false\n\n\
         [dependencies]\nrobot = {{ package = \"resgen-regressor-probe-robot\", path = \"../robot\" }}\n{shared}\n[workspace]\n"),
    )
    .unwrap();
    // The workspace's resolution (the same versions, already downloaded), and the target directory
    // of the generated crates that `resgen eval --backend generated` builds, where nalgebra is compiled.
    std::fs::copy(workspace().join("Cargo.lock"), probe.join("Cargo.lock")).unwrap();
    let target = workspace().join("target").join("resgen-eval").join("target");
    let out = Command::new(env!("CARGO"))
        .args(["run", "--release", "--quiet", "--offline", "--manifest-path"])
        .arg(probe.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "the probe failed: {}", String::from_utf8_lossy(&out.stderr));
    let v = parse(&stdout);

    close(&v["pi"], pi.as_slice(), "STANDARD_PARAMETERS");
    let got_cols: Vec<usize> = v["cols"].iter().map(|&c| c as usize).collect();
    assert_eq!(got_cols, cols);
    close(&v["pib"], pi_b.as_slice(), "BASE_PARAMETERS");
    let mut data = Data::new(&robot);
    let mut dynamics = RuntimeDynamics::new(robot.clone());
    let b = cols.len();
    for (s, (q, qd, qdd)) in states.iter().enumerate() {
        let y = DMatrix::from_row_slice(n, d.params, &v[&format!("Y{s}")]);
        let yb = DMatrix::from_row_slice(n, b, &v[&format!("Yb{s}")]);
        let yp = DMatrix::from_row_slice(n, d.params, &v[&format!("Yp{s}")]);
        let ybeta = DMatrix::from_row_slice(n, d.params, &v[&format!("Ybeta{s}")]);
        let ypb = DMatrix::from_row_slice(n, b, &v[&format!("Ypb{s}")]);
        let ybetab = DMatrix::from_row_slice(n, b, &v[&format!("Ybetab{s}")]);
        let mut tau = rnea::rnea(&robot, &mut data, q, qd, qdd).unwrap().clone();
        // RNEA and CRBA include the rotor inertias IA; the friction is added here.
        let p = crba::mass_matrix(&robot, &mut data, q).unwrap().clone() * DVector::from_column_slice(qd);
        for (i, j) in robot.joints().iter().enumerate() {
            tau[i] += j.drive.viscous_friction * qd[i] + j.drive.coulomb_friction * sign(qd[i]);
        }
        let mut beta = DVector::zeros(n);
        dynamics.beta(q, qd, &mut beta).unwrap();
        close((&y * &pi).as_slice(), tau.as_slice(), &format!("state {s}: regressor · π"));
        close((&yb * &pi_b).as_slice(), tau.as_slice(), &format!("state {s}: base_regressor · π_b"));
        close((&yp * &pi).as_slice(), p.as_slice(), &format!("state {s}: momentum_regressor · π"));
        close((&ypb * &pi_b).as_slice(), p.as_slice(), &format!("state {s}: base_momentum_regressor · π_b"));
        close((&ybeta * &pi).as_slice(), beta.as_slice(), &format!("state {s}: beta_regressor · π"));
        close((&ybetab * &pi_b).as_slice(), beta.as_slice(), &format!("state {s}: base_beta_regressor · π_b"));
        close(yb.as_slice(), y.select_columns(&cols).as_slice(), &format!("state {s}: base columns"));
    }
}
