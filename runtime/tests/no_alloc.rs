//! The algorithms allocate nothing per call: all buffers live in `Data`. A counting global
//! allocator (`allocation-counter`) records every allocation made while the algorithms run on a
//! random tree.

use nalgebra::DMatrix;
use resgen_runtime::algorithms::{Data, coriolis, crba, energy, fk, jacobian, rnea};
use resgen_runtime::rng::SplitMix64;
use resgen_runtime::sample_models::{TreeOptions, random_state, random_tree};
use resgen_runtime::spatial::{Force, Vec3};

#[test]
fn algorithms_do_not_allocate() {
    let robot = random_tree(10, 11, TreeOptions::default()).expect("tree");
    let n = robot.dof();
    let mut data = Data::new(&robot);
    let mut rng = SplitMix64::new(3);
    let (q, qd, qdd) = random_state(&robot, &mut rng);
    let fext = vec![Force::new(Vec3::new(0.1, 0.2, 0.3), Vec3::new(1.0, 2.0, 3.0)); n];
    let mut jac = DMatrix::zeros(6, n);
    let frames = robot.frames().len();
    let info = allocation_counter::measure(|| {
        for _ in 0..3 {
            fk::forward_kinematics(&robot, &mut data, &q).unwrap();
            for k in 0..frames {
                let _ = fk::frame_pose(&robot, &data, k);
                let _ = jacobian::frame_jacobian(&robot, &mut data, k);
            }
            jacobian::point_jacobian(&robot, &data, Some(n - 1), &Vec3::new(0.1, 0.0, 0.0), &mut jac).unwrap();
            crba::mass_matrix(&robot, &mut data, &q).unwrap();
            coriolis::coriolis_matrix(&robot, &mut data, &q, &qd).unwrap();
            rnea::rnea(&robot, &mut data, &q, &qd, &qdd).unwrap();
            rnea::rnea_with_external(&robot, &mut data, &q, &qd, &qdd, &fext).unwrap();
            rnea::nonlinear_effects(&robot, &mut data, &q, &qd).unwrap();
            rnea::gravity(&robot, &mut data, &q).unwrap();
            energy::kinetic_energy(&robot, &mut data, &q, &qd).unwrap();
            energy::potential_energy(&robot, &mut data, &q).unwrap();
        }
    });
    assert_eq!(info.count_total, 0, "the algorithms allocated");
    // The counter does see allocations (so the zero above means something).
    let seen = allocation_counter::measure(|| drop(std::hint::black_box(Data::new(&robot))));
    assert!(seen.count_total > 0);
}
