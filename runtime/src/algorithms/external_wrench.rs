//! Joint torque of the links' known external wrenches (openSYMORO's `FX … CZ`).
//!
//! Source: Khalil & Dombre, *Modeling, Identification and Control of Robots* (2002), §9.3, the
//! Newton–Euler inverse dynamic model, where `f_ej` and `m_ej` are the force and moment **exerted
//! by link `j` on the environment**, expressed in frame `j` with the moment about its origin `O_j`;
//! they enter the link's equilibrium beside its inertial wrench. openSYMORO implements it so
//! (github.com/symoro/symoro): `Robot.put_val` in `pysymoro/robot.py` stores `FX FY FZ` in `Fex[j]`
//! and `CX CY CZ` in `Nex[j]`; `fixed_inverse_dynmodel` in `pysymoro/nealgos.py` starts the
//! backward recursion of `compute_joint_wrench` from them, `Fjnt_j = F_j + Fex_j`,
//! `Njnt_j = N_j + Nex_j + MS_j × V̇_j`, and `compute_joint_torque` takes `Γ_j` as the `z` component
//! of `Njnt_j` (revolute) or `Fjnt_j` (prismatic). So the motor torque is the rigid-body torque plus
//!
//! `τ_e(q) = Σ_j J_j(q)ᵀ w_j`,
//!
//! with `w_j = [m_j; f_j]` the wrench of body `j` ([`Body::external_wrench`](crate::model::Body))
//! and `J_j` the Jacobian of body `j`'s frame origin, both in the same axes. It is computed by the
//! backward recursion of the RNEA (Featherstone, RBDA 2008, §5.3, Table 5.1) with the wrenches as
//! the only body forces: `f_i = w_i + Σ_c ^iX*_c f_c`, `τ_i = S_iᵀ f_i`, in `O(n)`.
//!
//! Sign: `τ_e` is what the motors supply to hold the wrenches (`τ_m = M q̈ + C q̇ + g + τ_e`). The
//! environment acts on the robot with `−w_j`, so the external joint torque a residual observer
//! sees is `τ_ext = −τ_e`: the observers take `−τ_e` as their known torque input.

use nalgebra::DVector;

use super::rnea::backward_pass;
use super::{Data, fk};
use crate::Robot;
use crate::dynamics::{DimensionError, check_len};
use crate::spatial::Real;

/// The joint torque `τ_e(q) = Σ_j J_jᵀ w_j` (length `n`, N·m or N) that holds the links' external
/// wrenches at the joint positions `q` (length `n`), into `data.wrench_torque` (see the [module
/// docs](self) for the source and the sign). Zero for a robot without external wrenches.
///
/// # Errors
/// When `q` does not have length `n`.
///
/// # Example
/// A force `f` along the world `x` axis exerted by the tip of a one-link pendulum at distance `l`
/// along its `x` axis: at `q = π/2` the link points along `y`, and `τ_e = −l f`.
/// ```
/// use resgen_runtime::algorithms::{Data, external_wrench};
/// use resgen_runtime::model::{JointKind, JointSpec, JointSpecKind, LinkSpec, RobotBuilder};
/// use resgen_runtime::spatial::{Force, Inertia, Mat3, Vec3};
///
/// let (l, f) = (0.5, 3.0);
/// let mut b = RobotBuilder::new("pendulum", "<doc>");
/// b.link(LinkSpec::new("base", Inertia::zero()));
/// let mut link = LinkSpec::new("link", Inertia::from_com(1.0, &Vec3::new(0.25, 0.0, 0.0), &(Mat3::identity() * 0.01)));
/// // The force along the link frame's x axis at the point (l, 0, 0): moment (l, 0, 0) × f.
/// link.external_wrench = Force::at_point(&Vec3::new(0.0, -f, 0.0), &Vec3::new(l, 0.0, 0.0));
/// b.link(link);
/// b.joint(JointSpec::new("q1", JointSpecKind::Moving(JointKind::Revolute), "base", "link"));
/// let robot = b.build()?;
/// let mut data = Data::new(&robot);
/// // At q = π/2 the link frame's −y axis is the world x axis.
/// let tau = external_wrench::external_wrench_torque(&robot, &mut data, &[std::f64::consts::FRAC_PI_2])?;
/// assert!((tau[0] - (-l * f)).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn external_wrench_torque<'d>(
    robot: &Robot,
    data: &'d mut Data,
    q: &[Real],
) -> Result<&'d DVector<Real>, DimensionError> {
    check_len("q", q.len(), robot.dof())?;
    let mut tau = std::mem::replace(&mut data.wrench_torque, DVector::zeros(0));
    if robot.has_external_wrenches() {
        fk::forward_kinematics(robot, data, q)?;
        for (f, body) in data.f.iter_mut().zip(robot.bodies()) {
            *f = body.external_wrench;
        }
        backward_pass(robot, data, &mut tau);
    } else {
        tau.fill(0.0);
    }
    data.wrench_torque = tau;
    Ok(&data.wrench_torque)
}
