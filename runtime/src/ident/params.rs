//! The standard parameter vector `π`: its layout and names ([`ParameterLayout`]), the vector of a
//! robot ([`standard_parameters`]), a robot with a given vector ([`robot_with_parameters`]) and the
//! physical-consistency check ([`physical_consistency`]).
//!
//! The layout is the one of the [module docs](super): 10 inertial entries per moving body in
//! openSYMORO's order `XX XY XZ YY YZ ZZ MX MY MZ M` (Khalil & Dombre, *Modeling, Identification
//! and Control of Robots*, 2002, ch. 9), then `IA`, `FV`, `FS` per joint.
//!
//! # Example
//!
//! ```
//! use resgen_runtime::ident::{ParameterLayout, physical_consistency, robot_with_parameters, standard_parameters};
//! use resgen_runtime::sample_models::{TreeOptions, random_tree};
//!
//! let robot = random_tree(3, 1, TreeOptions::default()).unwrap();
//! let layout = ParameterLayout::new(&robot);
//! assert_eq!(layout.len(), 10 * 3 + 3 * 3);
//! assert_eq!(layout.name(layout.inertial(1).start + 9), "M2");
//! let mut pi = standard_parameters(&robot);
//! pi[layout.inertial(0).start + 9] = -1.0; // a negative mass: usable, but not physical
//! let twin = robot_with_parameters(&robot, pi.as_slice()).unwrap();
//! assert_eq!(standard_parameters(&twin), pi);
//! assert_eq!(physical_consistency(&twin).len(), 1);
//! ```

use std::fmt;
use std::ops::Range;

use nalgebra::DVector;

use super::IdentError;
use crate::Robot;
use crate::dynamics::DimensionError;
use crate::model::Drive;
use crate::spatial::{Inertia, Mat3, Real, Vec3};

/// The names of a body's 10 inertial parameters, in their order in `π` (openSYMORO's).
pub const INERTIAL_NAMES: [&str; 10] = ["XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M"];

/// Number of inertial parameters per body.
pub const PER_BODY: usize = 10;

/// What one entry of `π` is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterKind {
    /// Inertial parameter `component` (index into [`INERTIAL_NAMES`]) of body `body`.
    Inertial {
        /// The body (0-based).
        body: usize,
        /// `0..10`: `XX XY XZ YY YZ ZZ MX MY MZ M`.
        component: usize,
    },
    /// Rotor inertia `IA` of joint `joint`.
    RotorInertia {
        /// The joint (0-based).
        joint: usize,
    },
    /// Viscous friction `FV` of joint `joint`.
    Viscous {
        /// The joint (0-based).
        joint: usize,
    },
    /// Coulomb friction `FS` of joint `joint`.
    Coulomb {
        /// The joint (0-based).
        joint: usize,
    },
}

impl ParameterKind {
    /// Whether the entry is one of the rigid-body inertial parameters (not a drive parameter).
    pub fn is_inertial(self) -> bool {
        matches!(self, ParameterKind::Inertial { .. })
    }
}

/// The layout of `π` for a robot with `n` joints and `n_b` moving bodies: `P = 10 n_b + 3 n`
/// entries (see the [module docs](super)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParameterLayout {
    dof: usize,
    bodies: usize,
}

impl ParameterLayout {
    /// The layout of `robot`'s parameters.
    pub fn new(robot: &Robot) -> Self {
        ParameterLayout { dof: robot.dof(), bodies: robot.bodies().len() }
    }

    /// `P`, the length of `π`.
    pub fn len(&self) -> usize {
        PER_BODY * self.bodies + 3 * self.dof
    }

    /// Whether `π` is empty (a robot without moving joints).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of moving bodies `n_b`.
    pub fn bodies(&self) -> usize {
        self.bodies
    }

    /// Number of inertial parameters, `10 n_b` (they come first in `π`).
    pub fn inertial_len(&self) -> usize {
        PER_BODY * self.bodies
    }

    /// The entries of the inertial parameters, `0..10 n_b`.
    pub fn inertial_range(&self) -> Range<usize> {
        0..self.inertial_len()
    }

    /// The entries of the drive parameters (`IA`, `FV`, `FS`), `10 n_b..P`.
    pub fn drive_range(&self) -> Range<usize> {
        self.inertial_len()..self.len()
    }

    /// The 10 entries of body `body`'s inertial parameters.
    pub fn inertial(&self, body: usize) -> Range<usize> {
        PER_BODY * body..PER_BODY * (body + 1)
    }

    /// The entry of joint `joint`'s rotor inertia `IA`.
    pub fn rotor_inertia(&self, joint: usize) -> usize {
        self.inertial_len() + joint
    }

    /// The entry of joint `joint`'s viscous friction `FV`.
    pub fn viscous(&self, joint: usize) -> usize {
        self.inertial_len() + self.dof + joint
    }

    /// The entry of joint `joint`'s Coulomb friction `FS`.
    pub fn coulomb(&self, joint: usize) -> usize {
        self.inertial_len() + 2 * self.dof + joint
    }

    /// What entry `k` (`< P`) is.
    ///
    /// # Panics
    /// When `k ≥ P`.
    pub fn kind(&self, k: usize) -> ParameterKind {
        assert!(k < self.len(), "parameter index {k} out of range (P = {})", self.len());
        let nb = self.inertial_len();
        if k < nb {
            ParameterKind::Inertial { body: k / PER_BODY, component: k % PER_BODY }
        } else if k < nb + self.dof {
            ParameterKind::RotorInertia { joint: k - nb }
        } else if k < nb + 2 * self.dof {
            ParameterKind::Viscous { joint: k - nb - self.dof }
        } else {
            ParameterKind::Coulomb { joint: k - nb - 2 * self.dof }
        }
    }

    /// Whether entry `k` is an inertial parameter.
    pub fn is_inertial(&self, k: usize) -> bool {
        k < self.inertial_len()
    }

    /// The name of entry `k` split into its letters and its 1-based number (`("XX", 2)` for `XX2`).
    pub fn name_parts(&self, k: usize) -> (&'static str, usize) {
        match self.kind(k) {
            ParameterKind::Inertial { body, component } => (INERTIAL_NAMES[component], body + 1),
            ParameterKind::RotorInertia { joint } => ("IA", joint + 1),
            ParameterKind::Viscous { joint } => ("FV", joint + 1),
            ParameterKind::Coulomb { joint } => ("FS", joint + 1),
        }
    }

    /// The name of entry `k`, e.g. `XX2`, `M7`, `IA3`, `FS1`.
    pub fn name(&self, k: usize) -> String {
        let (letters, number) = self.name_parts(k);
        format!("{letters}{number}")
    }

    /// Every name, in the order of `π`.
    pub fn names(&self) -> Vec<String> {
        (0..self.len()).map(|k| self.name(k)).collect()
    }

    /// The entry called `name` (as [`name`](Self::name) writes it), if any.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        let split = name.find(|c: char| c.is_ascii_digit())?;
        let (letters, digits) = name.split_at(split);
        let number: usize = digits.parse().ok().filter(|&v| v >= 1)?;
        let i = number - 1;
        if let Some(c) = INERTIAL_NAMES.iter().position(|&l| l == letters) {
            return (i < self.bodies).then(|| PER_BODY * i + c);
        }
        if i >= self.dof {
            return None;
        }
        match letters {
            "IA" => Some(self.rotor_inertia(i)),
            "FV" => Some(self.viscous(i)),
            "FS" => Some(self.coulomb(i)),
            _ => None,
        }
    }

    /// Checks that `pi` has `P` entries.
    ///
    /// # Errors
    /// A [`DimensionError`] naming `pi`.
    pub fn check(&self, pi: &[Real]) -> Result<(), DimensionError> {
        crate::dynamics::check_len("pi", pi.len(), self.len())
    }
}

/// A body's 10 inertial parameters `[XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M]` (inertia about the
/// frame origin, first moment, mass).
pub fn inertia_parameters(inertia: &Inertia) -> [Real; PER_BODY] {
    let i = &inertia.i_o;
    let h = &inertia.h;
    [i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)], h.x, h.y, h.z, inertia.mass]
}

/// The inertia with the 10 parameters `[XX, XY, XZ, YY, YZ, ZZ, MX, MY, MZ, M]` (the inverse of
/// [`inertia_parameters`]); the rotational inertia is symmetric by construction.
pub fn inertia_from_parameters(p: &[Real; PER_BODY]) -> Inertia {
    Inertia {
        mass: p[9],
        h: Vec3::new(p[6], p[7], p[8]),
        i_o: Mat3::new(p[0], p[1], p[2], p[1], p[3], p[4], p[2], p[4], p[5]),
    }
}

/// The standard parameters `π` of `robot` (length `P`, see [`ParameterLayout`]): each body's
/// inertia as the robot holds it, then each joint's `IA`, `FV`, `FS` from its drive.
pub fn standard_parameters(robot: &Robot) -> DVector<Real> {
    let layout = ParameterLayout::new(robot);
    let mut pi = DVector::zeros(layout.len());
    for (j, body) in robot.bodies().iter().enumerate() {
        pi.rows_mut(layout.inertial(j).start, PER_BODY).copy_from_slice(&inertia_parameters(&body.inertia));
    }
    for (i, joint) in robot.joints().iter().enumerate() {
        pi[layout.rotor_inertia(i)] = joint.drive.rotor_inertia;
        pi[layout.viscous(i)] = joint.drive.viscous_friction;
        pi[layout.coulomb(i)] = joint.drive.coulomb_friction;
    }
    pi
}

/// `robot` with the standard parameters `pi` (length `P`): every body's inertia and every
/// joint's `IA`, `FV`, `FS` replaced, the rest (kinematics, gear ratios, actuation, geometry) kept,
/// through [`Robot::with_dynamic_parameters`].
///
/// The values need not be physically consistent (see [`physical_consistency`]): the recursive
/// algorithms are linear in them and accept any finite numbers, so a model from identification
/// runs as it is; callers that need a physical body check first.
///
/// # Errors
/// When `pi` does not have `P` entries or an entry is not finite.
pub fn robot_with_parameters(robot: &Robot, pi: &[Real]) -> Result<Robot, IdentError> {
    let layout = ParameterLayout::new(robot);
    layout.check(pi)?;
    if let Some(k) = pi.iter().position(|v| !v.is_finite()) {
        return Err(IdentError::NonFinite { name: layout.name(k), index: k, value: pi[k] });
    }
    let inertias: Vec<Inertia> = (0..layout.bodies())
        .map(|j| {
            let mut p = [0.0; PER_BODY];
            p.copy_from_slice(&pi[layout.inertial(j)]);
            inertia_from_parameters(&p)
        })
        .collect();
    let drives: Vec<Drive> = robot
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| Drive {
            rotor_inertia: pi[layout.rotor_inertia(i)],
            viscous_friction: pi[layout.viscous(i)],
            coulomb_friction: pi[layout.coulomb(i)],
            ..j.drive
        })
        .collect();
    Ok(robot.with_dynamic_parameters(&inertias, &drives)?)
}

/// A way in which a robot's parameters are not those of physical bodies and drives.
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// The body's mass is negative.
    NegativeMass {
        /// The body (0-based).
        body: usize,
        /// Its name.
        name: String,
        /// The mass (kg).
        mass: Real,
    },
    /// The body has no mass but a non-zero first moment `h = m c` (its centre of mass would be
    /// at infinity).
    FirstMomentWithoutMass {
        /// The body (0-based).
        body: usize,
        /// Its name.
        name: String,
        /// The first moment (kg·m).
        h: Vec3,
    },
    /// The rotational inertia about the centre of mass (about the origin for a massless body) has
    /// a negative principal moment.
    InertiaNotPositiveSemidefinite {
        /// The body (0-based).
        body: usize,
        /// Its name.
        name: String,
        /// The principal moments, ascending (kg·m²).
        principal: [Real; 3],
    },
    /// The principal moments about the centre of mass break the triangle inequality
    /// `I₁ + I₂ ≥ I₃` (no mass distribution has them).
    TriangleInequality {
        /// The body (0-based).
        body: usize,
        /// Its name.
        name: String,
        /// The principal moments, ascending (kg·m²).
        principal: [Real; 3],
    },
    /// A drive parameter (`IA`, `FV` or `FS`) is negative.
    NegativeDrive {
        /// The joint (0-based).
        joint: usize,
        /// Its name.
        name: String,
        /// `IA`, `FV` or `FS`.
        parameter: &'static str,
        /// The value.
        value: Real,
    },
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Violation::NegativeMass { name, mass, .. } => write!(f, "body \"{name}\": negative mass {mass} kg"),
            Violation::FirstMomentWithoutMass { name, h, .. } => {
                write!(f, "body \"{name}\": zero mass with a non-zero first moment ({}, {}, {}) kg·m", h.x, h.y, h.z)
            }
            Violation::InertiaNotPositiveSemidefinite { name, principal: p, .. } => write!(
                f,
                "body \"{name}\": the inertia about the centre of mass is not positive semi-definite (principal moments {:e}, {:e}, {:e} kg·m²)",
                p[0], p[1], p[2]
            ),
            Violation::TriangleInequality { name, principal: p, .. } => write!(
                f,
                "body \"{name}\": principal moments {:e}, {:e}, {:e} kg·m² break the triangle inequality I1 + I2 ≥ I3",
                p[0], p[1], p[2]
            ),
            Violation::NegativeDrive { name, parameter, value, .. } => {
                write!(f, "joint \"{name}\": negative {parameter} {value}")
            }
        }
    }
}

/// Relative tolerance of [`physical_consistency`]'s eigenvalue and triangle tests (a fraction of
/// the largest principal moment), the builder's.
pub const CONSISTENCY_TOLERANCE: Real = 1e-9;

/// The physical-consistency violations of `robot`'s parameters, body by body then joint by joint
/// (empty: every body and drive is physical).
///
/// A body is physical when its mass is ≥ 0, a massless body has no first moment, and its
/// rotational inertia about the centre of mass is positive semi-definite with principal moments
/// satisfying the triangle inequalities `I_a + I_b ≥ I_c` — together the conditions under which
/// some mass distribution has these parameters (Traversaro, Brossette, Escande & Nori,
/// "Identification of fully physical consistent inertial parameters using optimization on
/// manifolds", IROS 2016, §III; Wensing, Kim & Slotine, "Linear matrix inequalities for physically
/// consistent inertial parameter identification", RA-L 2(1), 2017, Thm. 1). A negative mass is
/// reported alone (the other tests assume `m ≥ 0`). Eigenvalue and triangle tests allow
/// [`CONSISTENCY_TOLERANCE`] times the largest principal moment. Drives are physical when `IA`,
/// `FV`, `FS` are ≥ 0.
pub fn physical_consistency(robot: &Robot) -> Vec<Violation> {
    let mut out = Vec::new();
    for (j, b) in robot.bodies().iter().enumerate() {
        let name = b.name.clone();
        let m = b.inertia.mass;
        if m < 0.0 {
            out.push(Violation::NegativeMass { body: j, name, mass: m });
            continue;
        }
        if m == 0.0 && b.inertia.h != Vec3::zeros() {
            out.push(Violation::FirstMomentWithoutMass { body: j, name: name.clone(), h: b.inertia.h });
        }
        let ic = b.inertia.i_com();
        let sym = (ic + ic.transpose()) * 0.5;
        let mut p: Vec<Real> = nalgebra::SymmetricEigen::new(sym).eigenvalues.iter().copied().collect();
        p.sort_by(|a, b| a.total_cmp(b));
        let principal = [p[0], p[1], p[2]];
        let scale = p.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        let tol = CONSISTENCY_TOLERANCE * scale;
        if p[0] < -tol {
            out.push(Violation::InertiaNotPositiveSemidefinite { body: j, name, principal });
        } else if p[0] + p[1] < p[2] - tol {
            out.push(Violation::TriangleInequality { body: j, name, principal });
        }
    }
    for (i, joint) in robot.joints().iter().enumerate() {
        let d = &joint.drive;
        for (parameter, value) in [("IA", d.rotor_inertia), ("FV", d.viscous_friction), ("FS", d.coulomb_friction)] {
            if value < 0.0 {
                out.push(Violation::NegativeDrive { joint: i, name: joint.name.clone(), parameter, value });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_models::{TreeOptions, random_tree};

    #[test]
    fn names_and_indices_round_trip() {
        let robot = random_tree(4, 3, TreeOptions::default()).unwrap();
        let layout = ParameterLayout::new(&robot);
        assert_eq!(layout.len(), 52);
        for (k, name) in layout.names().iter().enumerate() {
            assert_eq!(layout.index_of(name), Some(k), "{name}");
            assert_eq!(layout.is_inertial(k), layout.kind(k).is_inertial());
        }
        assert_eq!(layout.name(layout.inertial(2).start + 5), "ZZ3");
        assert_eq!(layout.name(layout.rotor_inertia(0)), "IA1");
        assert_eq!(layout.name(layout.viscous(3)), "FV4");
        assert_eq!(layout.name(layout.coulomb(1)), "FS2");
        for bad in ["XX0", "XX5", "IA5", "QQ1", "XX", "M1x"] {
            assert_eq!(layout.index_of(bad), None, "{bad}");
        }
    }

    #[test]
    fn parameters_round_trip_through_a_robot() {
        let robot = random_tree(5, 8, TreeOptions::default()).unwrap();
        let pi = standard_parameters(&robot);
        for (b, body) in robot.bodies().iter().enumerate() {
            let mut p = [0.0; PER_BODY];
            p.copy_from_slice(&pi.as_slice()[PER_BODY * b..PER_BODY * (b + 1)]);
            // π holds the upper triangle; the robot's tensor is symmetric up to rounding.
            let back = inertia_from_parameters(&p);
            assert_eq!((back.mass, back.h), (body.inertia.mass, body.inertia.h));
            assert!((back.i_o - body.inertia.i_o).amax() < 1e-15 * (1.0 + body.inertia.i_o.amax()));
        }
        // Scaling a body's 10 parameters keeps it physical; the drives get other positive values.
        let layout = ParameterLayout::new(&robot);
        let mut other = pi.clone();
        for (k, v) in other.iter_mut().enumerate() {
            *v = if layout.is_inertial(k) { *v * (1.1 + 0.1 * (k / PER_BODY) as Real) } else { 0.01 * k as Real };
        }
        let twin = robot_with_parameters(&robot, other.as_slice()).unwrap();
        assert_eq!(standard_parameters(&twin), other);
        // Locking a joint of the twin keeps its parameters: the merged body's mass is the sum.
        let child = (0..robot.dof()).rev().find(|&i| robot.parent(i).is_some()).expect("a joint on a body");
        let parent = robot.parent(child).unwrap_or(0);
        let name = robot.joints()[child].name.clone();
        let locked = twin.lock(&name, 0.2).unwrap();
        let want = other[layout.inertial(parent).end - 1] + other[layout.inertial(child).end - 1];
        let mass = locked.bodies()[parent].inertia.mass;
        assert!((mass - want).abs() < 1e-12, "{mass} vs {want}");
        assert!(physical_consistency(&robot).is_empty());
    }

    #[test]
    fn inconsistent_parameters_are_accepted_and_reported() {
        let robot = random_tree(3, 2, TreeOptions::default()).unwrap();
        let layout = ParameterLayout::new(&robot);
        let mut pi = standard_parameters(&robot);
        pi[layout.inertial(0).start + 9] = -0.5; // negative mass
        let r = layout.inertial(1).start;
        pi[r] = -1.0; // XX2 < 0 makes the tensor indefinite
        let r = layout.inertial(2).start;
        // A body with the moments (1, 1, 3) about its CoM breaks the triangle inequality.
        let inertia =
            Inertia::from_com(2.0, &Vec3::new(0.1, 0.0, 0.0), &Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 3.0)));
        pi.rows_mut(r, PER_BODY).copy_from_slice(&inertia_parameters(&inertia));
        pi[layout.viscous(2)] = -0.1;
        let twin = robot_with_parameters(&robot, pi.as_slice()).unwrap();
        let v = physical_consistency(&twin);
        assert_eq!(v.len(), 4, "{v:?}");
        assert!(matches!(v[0], Violation::NegativeMass { body: 0, .. }));
        assert!(matches!(v[1], Violation::InertiaNotPositiveSemidefinite { body: 1, .. }));
        assert!(matches!(v[2], Violation::TriangleInequality { body: 2, .. }));
        assert!(matches!(v[3], Violation::NegativeDrive { joint: 2, parameter: "FV", .. }));
        assert!(v[0].to_string().contains(&robot.bodies()[0].name), "{}", v[0]);
        // Locking rebuilds through the builder, which refuses the negative mass by name.
        let e = twin.lock(&robot.joints()[1].name, 0.0).unwrap_err().to_string();
        assert!(e.contains("negative"), "{e}");
        // Wrong length and non-finite values are errors.
        assert!(robot_with_parameters(&robot, &pi.as_slice()[1..]).is_err());
        pi[3] = Real::NAN;
        let e = robot_with_parameters(&robot, pi.as_slice()).unwrap_err().to_string();
        assert!(e.contains("YY1"), "{e}");
    }
}
