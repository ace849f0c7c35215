//! The `resgen_runtime::Dynamics` implementation of a generated crate: `Model`, which checks the
//! slice lengths (`resgen_runtime::dynamics::check_*`) and forwards to the fixed-size functions.

use proc_macro2::TokenStream;
use quote::quote;

use super::Mode;

/// The attribute of items that need `resgen-runtime`: the `runtime` feature of a crate, nothing in
/// a module with `runtime: true`, compiled out (`#[cfg(any())]`) in a module without it.
pub(super) fn runtime_cfg(mode: &Mode) -> TokenStream {
    match mode {
        Mode::Crate => quote!(#[cfg(feature = "runtime")]),
        Mode::Module { runtime: true, .. } => quote!(),
        Mode::Module { runtime: false, .. } => quote!(#[cfg(any())]),
    }
}

/// The `runtime_impl` module and the re-export of its `Model`, behind the `runtime` feature of a
/// crate, always present in a module with `runtime: true`, and compiled out (`#[cfg(any())]`) in a
/// module without it.
pub(super) fn tokens(mode: &Mode) -> TokenStream {
    let runtime_cfg = runtime_cfg(mode);
    quote! {
        #runtime_cfg
        mod runtime_impl {
            use super::*;
            use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
            use resgen_runtime::algorithms::DimensionError;
            use resgen_runtime::dynamics::{check_body, check_matrix, check_vector};
            use resgen_runtime::spatial::{Transform, Vec3};

            /// This robot's generated functions as a [`resgen_runtime::Dynamics`].
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Model;

            fn arr<'a>(input: &'static str, x: &'a [f64]) -> Result<&'a [f64; DOF], DimensionError> {
                x.try_into().map_err(|_| DimensionError { input, expected: DOF, got: x.len() })
            }

            fn transform(m: &Matrix4<f64>) -> Transform {
                Transform::new(Matrix3::from(m.fixed_view::<3, 3>(0, 0)), Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]))
            }

            impl resgen_runtime::Dynamics for Model {
                fn dof(&self) -> usize { DOF }
                fn mass_matrix(&mut self, q: &[f64], m: &mut DMatrix<f64>) -> Result<(), DimensionError> {
                    check_matrix("m", m, DOF, DOF)?;
                    m.copy_from(&mass_matrix(arr("q", q)?));
                    Ok(())
                }
                fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], s: &mut DMatrix<f64>) -> Result<(), DimensionError> {
                    check_matrix("s", s, DOF, DOF)?;
                    s.copy_from(&coriolis_matrix(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn coriolis_vector(&mut self, q: &[f64], qd: &[f64], c: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("c", c, DOF)?;
                    c.copy_from(&coriolis_vector(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn coriolis_transpose_qd(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("out", out, DOF)?;
                    out.copy_from(&coriolis_transpose_qd(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn gravity(&mut self, q: &[f64], g: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("g", g, DOF)?;
                    g.copy_from(&gravity(arr("q", q)?));
                    Ok(())
                }
                fn beta(&mut self, q: &[f64], qd: &[f64], out: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("out", out, DOF)?;
                    out.copy_from(&beta(arr("q", q)?, arr("qd", qd)?));
                    Ok(())
                }
                fn inverse_dynamics(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut DVector<f64>) -> Result<(), DimensionError> {
                    check_vector("tau", tau, DOF)?;
                    tau.copy_from(&inverse_dynamics(arr("q", q)?, arr("qd", qd)?, arr("qdd", qdd)?));
                    Ok(())
                }
                fn kinetic_energy(&mut self, q: &[f64], qd: &[f64]) -> Result<f64, DimensionError> {
                    Ok(kinetic_energy(arr("q", q)?, arr("qd", qd)?))
                }
                fn potential_energy(&mut self, q: &[f64]) -> Result<f64, DimensionError> {
                    Ok(potential_energy(arr("q", q)?))
                }
                fn residual_terms(&mut self, q: &[f64], qd: &[f64], p: &mut DVector<f64>, b: &mut DVector<f64>) -> Result<f64, DimensionError> {
                    check_vector("p", p, DOF)?;
                    check_vector("beta", b, DOF)?;
                    let r = residual_terms(arr("q", q)?, arr("qd", qd)?);
                    p.copy_from(&r.p);
                    b.copy_from(&r.beta);
                    Ok(r.kinetic_energy)
                }
                fn body_pose(&mut self, body: usize, q: &[f64]) -> Result<Transform, DimensionError> {
                    check_body(body, DOF)?;
                    let q = arr("q", q)?;
                    body_pose(body, q).map(|m| transform(&m)).ok_or(DimensionError { input: "body", expected: DOF, got: body })
                }
                fn point_jacobian(&mut self, body: usize, point: &Vec3, q: &[f64], jac: &mut DMatrix<f64>) -> Result<(), DimensionError> {
                    check_body(body, DOF)?;
                    check_matrix("jac", jac, 6, DOF)?;
                    let j = point_jacobian(body, &[point.x, point.y, point.z], arr("q", q)?)
                        .ok_or(DimensionError { input: "body", expected: DOF, got: body })?;
                    jac.copy_from(&j);
                    Ok(())
                }
            }
        }
        #runtime_cfg
        pub use runtime_impl::Model;
    }
}
