//! Pieces the parsers share: the default robot name and the check of 4×4 homogeneous transforms.

/// The robot's name when the file gives none: the file's stem (`robot` if it has none).
pub(crate) fn default_name(file: &str) -> String {
    std::path::Path::new(file).file_stem().and_then(|s| s.to_str()).unwrap_or("robot").to_string()
}

#[cfg(any(feature = "dh", feature = "par"))]
/// A 4×4 row-major homogeneous transform with an orthonormal rotation and last row `0 0 0 1`.
///
/// # Errors
/// [`ModelError::Invalid`] on `key` when an entry is not finite or the matrix is not a rigid
/// transform.
pub(crate) fn homogeneous(
    file: &str,
    key: &str,
    m: &[[crate::spatial::Real; 4]; 4],
) -> Result<crate::spatial::Transform, crate::ModelError> {
    use crate::ModelError;
    use crate::spatial::{Mat3, Transform};
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(ModelError::invalid(file, key, "the matrix has a non-finite entry", "give finite numbers"));
    }
    let t = Transform::from_homogeneous_rows(m);
    let ortho = (t.rot * t.rot.transpose() - Mat3::identity()).abs().max();
    if ortho > 1e-6 || t.rot.determinant() < 0.0 || m[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(ModelError::invalid(
            file,
            key,
            "the 4×4 matrix is not a rigid transform (rotation part not orthonormal with determinant +1, or last row not 0 0 0 1)",
            "give a homogeneous transform, row-major",
        ));
    }
    Ok(t)
}
