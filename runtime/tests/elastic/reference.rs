//! The runtime's complete elastic model reproduces Pinocchio's (`tests/reference/elastic/`) to 1e-9.

use nalgebra::{DMatrix, DVector};
use resgen_runtime::algorithms::elastic::{self, ElasticData};
use resgen_runtime::model::elastic::ElasticModel;
use serde_json::Value;

use super::elastic_robot;

const TOL: f64 = 1e-9;

fn reference(name: &str) -> Value {
    let path = format!("{}/../tests/reference/elastic/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).expect("reference file")).expect("JSON")
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(vector).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
}

/// Largest `|got − want| / (1 + |want|)` over the entries.
fn error(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    got.iter().zip(want).map(|(a, b)| (a - b).abs() / (1.0 + b.abs())).fold(0.0, f64::max)
}

fn check(name: &str) {
    let robot = elastic_robot(name);
    let r = reference(name);
    let names: Vec<&str> = robot.robot().joints().iter().map(|j| j.name.as_str()).collect();
    let want: Vec<&str> = r["joint_order"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert_eq!(names, want, "{name}: joint order");
    let n = robot.dof();
    let mut d = ElasticData::new(&robot);
    let m = ElasticModel::Complete;
    let samples = r["samples"].as_array().unwrap();
    assert!(samples.len() >= 5, "{name}: few samples");
    for (k, (s, e)) in samples.iter().zip(r["expected"].as_array().unwrap()).enumerate() {
        let [q, qd, qdd, th, thd, thdd] = ["q", "qd", "qdd", "theta", "thetad", "thetadd"].map(|key| vector(&s[key]));
        let mm = elastic::mass_matrix(&robot, m, &mut d, &q).unwrap().clone();
        let want = matrix(&e["M_full"]);
        assert!(error(mm.as_slice(), want.as_slice()) < TOL, "{name} sample {k}: M_full\n{mm}\n{want}");
        let nn = mm.view((0, n), (n, n)).clone_owned();
        assert!(error(nn.as_slice(), matrix(&e["N"]).as_slice()) < TOL, "{name} sample {k}: N");
        let s_full = elastic::coriolis_matrix(&robot, m, &mut d, &q, &qd, &thd).unwrap().clone();
        assert!(error(s_full.as_slice(), matrix(&e["S_full"]).as_slice()) < TOL, "{name} sample {k}: S_full");
        let xd = DVector::from_iterator(2 * n, qd.iter().chain(&thd).copied());
        let c = &s_full * &xd;
        assert!(error(c.as_slice(), &vector(&e["c_full"])) < TOL, "{name} sample {k}: c_full");
        let mdot = &s_full + s_full.transpose();
        assert!(error(mdot.as_slice(), matrix(&e["Mdot_full"]).as_slice()) < TOL, "{name} sample {k}: Mdot_full");
        let g = elastic::gravity(&robot, &mut d, &q).unwrap().clone();
        assert!(error(g.as_slice(), &vector(&e["g_full"])) < TOL, "{name} sample {k}: g_full");
        let t = elastic::kinetic_energy(&robot, m, &mut d, &q, &qd, &thd).unwrap();
        let want_t = e["kinetic_energy_full"].as_f64().unwrap();
        assert!((t - want_t).abs() / (1.0 + want_t.abs()) < TOL, "{name} sample {k}: kinetic energy {t} vs {want_t}");
        let tau = elastic::inverse_dynamics(&robot, m, &mut d, &q, &qd, &qdd, &th, &thd, &thdd).unwrap();
        assert!(error(tau.as_slice(), &vector(&e["tau_full"])) < TOL, "{name} sample {k}: tau_full\n{tau}");
    }
}

#[test]
fn panda_matches_pinocchio() {
    check("panda");
}

#[test]
fn ur5_matches_pinocchio() {
    check("ur5");
}
