//! Elastic joints in DH tables: the rows' fields give the same robot as a sidecar file, the planar
//! 2R arm's coupling is the seed's `N = [[0, I_m2 n_2], [0, 0]]`, and a table that is half elastic
//! is an error naming the row.

use resgen_runtime::algorithms::elastic::{self, ElasticData};
use resgen_runtime::model::elastic::{ElasticModel, ElasticRobot};
use resgen_runtime::parse::{dh, elastic as sidecar};

fn table(convention: &str, extra: [&str; 2]) -> String {
    let mut s = format!("convention = \"{convention}\"\ngravity = [0, -9.81, 0]\n");
    for (i, e) in extra.iter().enumerate() {
        s.push_str(&format!(
            "[[link]]\njoint = \"revolute\"\na = 0.5\nalpha = 0\nd = 0\nmass = {}\ncom = [-0.2, 0, 0]\n\
             inertia = [0.01, 0.02, 0.03, 0, 0, 0]\n{e}\n",
            1.0 + i as f64
        ));
    }
    s
}

#[test]
fn planar_2r_coupling_is_the_seeds() {
    let rows = [
        "stiffness = 800\ngear_ratio = 100\nrotor_inertia = 2e-5\nrotor_mass = 0.4",
        "stiffness = 500\ndamping = 2\ngear_ratio = 50\nrotor_inertia = 3e-5\nrotor_mass = 0.3\nrotor_transverse_inertia = 1e-5",
    ];
    for convention in ["standard", "modified"] {
        let robot = dh::from_str(&table(convention, rows), "2r.toml").unwrap();
        let e = ElasticRobot::from_robot(&robot).unwrap().expect("elastic");
        assert_eq!((e.joints()[1].damping, e.joints()[1].gear_ratio), (2.0, 50.0));
        let mut d = ElasticData::new(&e);
        for q in [[0.0, 0.0], [0.7, -1.2], [2.0, 0.3]] {
            let m = elastic::mass_matrix(&e, ElasticModel::Complete, &mut d, &q).unwrap();
            assert!((m[(0, 3)] - 3e-5 * 50.0).abs() < 1e-15, "{convention}: N_12 = {}", m[(0, 3)]);
            assert_eq!((m[(0, 2)], m[(1, 2)], m[(1, 3)]), (0.0, 0.0, 0.0), "{convention}: N");
            assert!((m[(2, 2)] - 2e-5 * 1e4).abs() < 1e-15 && (m[(3, 3)] - 3e-5 * 2500.0).abs() < 1e-15);
        }
    }
}

#[test]
fn rows_and_sidecar_give_the_same_robot() {
    let rows = [
        "stiffness = 800\ngear_ratio = 100\nrotor_inertia = 2e-5\nrotor_mass = 0.4\nrotor_xyz = [0.1, 0, 0.02]",
        "stiffness = 500\nrotor_inertia = 3e-5",
    ];
    let robot = dh::from_str(&table("standard", rows), "2r.toml").unwrap();
    let from_rows = ElasticRobot::from_robot(&robot).unwrap().unwrap();
    let rigid = dh::from_str(&table("standard", ["", ""]), "2r.toml").unwrap();
    assert!(ElasticRobot::from_robot(&rigid).unwrap().is_none());
    let text = "[joint.q1]\nstiffness = 800\ngear_ratio = 100\nrotor_inertia = 2e-5\nrotor_mass = 0.4\nrotor_xyz = [0.1, 0, 0.02]\n\
                [joint.q2]\nstiffness = 500\nrotor_inertia = 3e-5\n";
    let params = sidecar::params_from_str(text, "e.toml", &rigid).unwrap();
    let from_file = ElasticRobot::new(rigid, &params, "e.toml").unwrap();
    let (mut a, mut b) = (ElasticData::new(&from_rows), ElasticData::new(&from_file));
    let q = [0.4, 1.1];
    let x = elastic::mass_matrix(&from_rows, ElasticModel::Complete, &mut a, &q).unwrap();
    let y = elastic::mass_matrix(&from_file, ElasticModel::Complete, &mut b, &q).unwrap();
    assert_eq!(x, y);
    let gx = elastic::gravity(&from_rows, &mut a, &q).unwrap();
    let gy = elastic::gravity(&from_file, &mut b, &q).unwrap();
    assert_eq!(gx, gy);
}

#[test]
fn a_half_elastic_table_is_an_error_naming_the_row() {
    let e = dh::from_str(&table("modified", ["stiffness = 800", ""]), "2r.toml").unwrap_err().to_string();
    assert!(e.contains("2r.toml: [[link]] 2") && e.contains("stiffness"), "{e}");
    let e = dh::from_str(&table("modified", ["damping = 1", ""]), "2r.toml").unwrap_err().to_string();
    assert!(e.contains("[[link]] 1") && e.contains("damping"), "{e}");
    let e = dh::from_str(&table("modified", ["stiffness = -3", "stiffness = 1"]), "2r.toml").unwrap_err().to_string();
    assert!(e.contains("[[link]] 1: stiffness"), "{e}");
}
