//! Checks of single elements of a description (axes, placements, limits and drive parameters, link
//! inertias), shared by [`RobotBuilder::build`] and [`RobotBuilder::lock`].

use super::{JointSpec, LinkSpec, RobotBuilder};
use crate::error::{ModelError, Warning};
use crate::spatial::{Mat3, Transform, Vec3};

/// The joint's axis, normalized; an error for a non-finite or zero axis.
pub(super) fn normalized_axis(source: &str, j: &JointSpec) -> Result<Vec3, ModelError> {
    let n = j.axis.norm();
    if !n.is_finite() || !j.axis.iter().all(|v| v.is_finite()) {
        return Err(ModelError::invalid(
            source,
            format!("joint \"{}\" axis", j.name),
            "the axis has a non-finite component",
            "give three finite numbers",
        ));
    }
    if n < 1e-12 {
        return Err(ModelError::invalid(
            source,
            format!("joint \"{}\" axis", j.name),
            "the axis is the zero vector",
            "give a non-zero axis direction, e.g. xyz=\"0 0 1\"",
        ));
    }
    Ok(j.axis / n)
}

/// Checks that a placement is finite.
pub(super) fn check_transform(b: &RobotBuilder, element: &str, t: &Transform) -> Result<(), ModelError> {
    if !t.rot.iter().chain(t.trans.iter()).all(|v| v.is_finite()) {
        return Err(b.err(
            format!("{element} origin"),
            "the placement has a non-finite number (NaN or infinity)",
            "give finite xyz and rpy values",
        ));
    }
    Ok(())
}

/// Checks a joint's limits (numbers, lower ≤ upper) and drive parameters (finite; friction and
/// rotor inertia ≥ 0).
pub(super) fn check_joint_numbers(b: &RobotBuilder, j: &JointSpec) -> Result<(), ModelError> {
    let element = format!("joint \"{}\"", j.name);
    if let Some(l) = &j.limits {
        if l.lower.is_nan()
            || l.upper.is_nan()
            || l.velocity.is_some_and(|v| !v.is_finite())
            || l.effort.is_some_and(|v| !v.is_finite())
        {
            return Err(b.err(format!("{element} limit"), "a limit is not a number", "give finite limits"));
        }
        if l.lower > l.upper {
            return Err(b.err(
                format!("{element} limit"),
                format!("lower limit {} is above upper limit {}", l.lower, l.upper),
                "swap or correct the limits",
            ));
        }
    }
    let d = &j.drive;
    for (what, v) in [
        ("viscous friction", d.viscous_friction),
        ("Coulomb friction", d.coulomb_friction),
        ("rotor inertia", d.rotor_inertia),
        ("gear ratio", d.gear_ratio),
    ] {
        if !v.is_finite() {
            return Err(b.err(&element, format!("its {what} is not finite"), "give a finite number"));
        }
    }
    for (what, v) in [
        ("viscous friction", d.viscous_friction),
        ("Coulomb friction", d.coulomb_friction),
        ("rotor inertia", d.rotor_inertia),
    ] {
        if v < 0.0 {
            return Err(b.err(&element, format!("its {what} {v} is negative"), "give a value ≥ 0"));
        }
    }
    Ok(())
}

/// Checks a link's inertia and external wrench: finite, non-negative mass, rotational inertia about the CoM positive
/// semi-definite (error) and satisfying the triangle inequality (warning: the model is still usable).
pub(super) fn check_link(b: &RobotBuilder, l: &LinkSpec, warnings: &mut Vec<Warning>) -> Result<(), ModelError> {
    let element = format!("link \"{}\" inertial", l.name);
    if !l.inertia.is_finite() {
        return Err(b.err(
            element,
            "the mass, CoM or inertia has a non-finite number (NaN or infinity)",
            "give finite values",
        ));
    }
    let w = &l.external_wrench;
    if !w.ang.iter().chain(w.lin.iter()).all(|v| v.is_finite()) {
        return Err(b.err(
            format!("link \"{}\" external wrench", l.name),
            "a force or moment component is not finite (NaN or infinity)",
            "give finite values (N, N·m)",
        ));
    }
    let m = l.inertia.mass;
    if m < 0.0 {
        return Err(b.err(element, format!("the mass {m} is negative"), "give a mass ≥ 0 (kg)"));
    }
    let ic: Mat3 = l.inertia.i_com();
    let scale = ic.abs().max().max(1e-300);
    let asym = (ic - ic.transpose()).abs().max();
    if asym > 1e-9 * scale {
        return Err(b.err(
            element,
            "the inertia tensor is not symmetric",
            "give ixx, iyy, izz, ixy, ixz, iyz of a symmetric tensor",
        ));
    }
    let eig = nalgebra::SymmetricEigen::new(ic).eigenvalues;
    if !eig.iter().all(|v| v.is_finite()) {
        return Err(b.err(
            element,
            "the inertia tensor is too large to analyse (its principal moments overflow)",
            "check the units: inertias are in kg·m²",
        ));
    }
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(|a, b| a.total_cmp(b));
    let tol = 1e-12 * scale.max(1.0e-12);
    if p[0] < -tol.max(1e-9 * scale) {
        return Err(b.err(
            element,
            format!(
                "the inertia tensor about the centre of mass is not positive semi-definite (principal moments {:.6e}, {:.6e}, {:.6e})",
                p[0], p[1], p[2]
            ),
            "check the signs of the products of inertia and the units; every principal moment must be ≥ 0",
        ));
    }
    if p[0] + p[1] < p[2] - 1e-9 * scale {
        warnings.push(Warning {
            element,
            message: format!(
                "principal moments {:.6e}, {:.6e}, {:.6e} break the triangle inequality (I1 + I2 ≥ I3): no physical body has this inertia; the model is used as given",
                p[0], p[1], p[2]
            ),
        });
    }
    if m == 0.0 && p[2] > 0.0 {
        warnings.push(Warning {
            element: format!("link \"{}\" inertial", l.name),
            message: "zero mass but non-zero rotational inertia; the model is used as given".into(),
        });
    }
    Ok(())
}
