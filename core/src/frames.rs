//! Coordinate frames: sensor → vehicle ([`Extrinsics`]) and vehicle → map ([`Pose`]).
//!
//! Both are rigid transforms (`glam::Affine3A`). The vehicle frame is x forward,
//! y left, z up; the map frame's z is the elevation that roughness is computed on.
//! Rotations are built as R = Rz(yaw) · Ry(pitch) · Rx(roll) (intrinsic Z-Y-X, the
//! aerospace convention), angles in radians.

use core::fmt;
use glam::{Affine3A, Mat3A, Vec3A};

/// Why a transform was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// A translation, angle or matrix entry is NaN or infinite.
    NonFinite,
    /// The bottom row of a 4 × 4 matrix is not `[0, 0, 0, 1]`.
    NotAffine,
    /// The 3 × 3 part is not a rotation (orthonormal, determinant +1, within 1e-4).
    /// Scale or shear would silently rescale every elevation and so every RI.
    NotRigid,
}

impl FrameError {
    /// A message a person can act on.
    pub const fn message(&self) -> &'static str {
        match self {
            FrameError::NonFinite => "transform entries must all be finite",
            FrameError::NotAffine => "the bottom row of a 4x4 transform must be [0, 0, 0, 1]",
            FrameError::NotRigid => {
                "the rotation part must be orthonormal with determinant +1 (no scale or shear)"
            }
        }
    }
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl core::error::Error for FrameError {}

/// Builds a checked rigid transform from translation (m) and roll/pitch/yaw (rad).
fn rigid_from_translation_rpy(
    translation_m: [f32; 3],
    roll_rad: f32,
    pitch_rad: f32,
    yaw_rad: f32,
) -> Result<Affine3A, FrameError> {
    let all_finite = translation_m.iter().all(|v| v.is_finite())
        && roll_rad.is_finite()
        && pitch_rad.is_finite()
        && yaw_rad.is_finite();
    if !all_finite {
        return Err(FrameError::NonFinite);
    }
    let rotation = Mat3A::from_rotation_z(yaw_rad)
        * Mat3A::from_rotation_y(pitch_rad)
        * Mat3A::from_rotation_x(roll_rad);
    Ok(Affine3A::from_mat3_translation(
        rotation.into(),
        translation_m.into(),
    ))
}

/// Builds a checked rigid transform from a row-major 4 × 4 matrix.
fn rigid_from_row_major(m: &[f32; 16]) -> Result<Affine3A, FrameError> {
    if !m.iter().all(|v| v.is_finite()) {
        return Err(FrameError::NonFinite);
    }
    if m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0 {
        return Err(FrameError::NotAffine);
    }
    let x_axis = Vec3A::new(m[0], m[4], m[8]);
    let y_axis = Vec3A::new(m[1], m[5], m[9]);
    let z_axis = Vec3A::new(m[2], m[6], m[10]);
    let rotation = Mat3A::from_cols(x_axis, y_axis, z_axis);
    const TOL: f32 = 1e-4;
    let gram = rotation.transpose() * rotation;
    let identity_error = (gram - Mat3A::IDENTITY)
        .to_cols_array()
        .iter()
        .fold(0.0_f32, |acc, v| acc.max(v.abs()));
    if identity_error > TOL || (rotation.determinant() - 1.0).abs() > TOL {
        return Err(FrameError::NotRigid);
    }
    Ok(Affine3A::from_mat3_translation(
        rotation.into(),
        Vec3A::new(m[3], m[7], m[11]).into(),
    ))
}

macro_rules! rigid_transform {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name(Affine3A);

        impl $name {
            /// No rotation, no translation.
            pub const IDENTITY: Self = Self(Affine3A::IDENTITY);

            /// From a translation (metres) and roll, pitch, yaw (radians),
            /// R = Rz(yaw) · Ry(pitch) · Rx(roll).
            pub fn from_translation_rpy(
                translation_m: [f32; 3],
                roll_rad: f32,
                pitch_rad: f32,
                yaw_rad: f32,
            ) -> Result<Self, FrameError> {
                rigid_from_translation_rpy(translation_m, roll_rad, pitch_rad, yaw_rad).map(Self)
            }

            /// From a row-major 4 × 4 homogeneous matrix (translation in entries 3, 7,
            /// 11). Must be rigid: see [`FrameError`].
            pub fn from_row_major(matrix: &[f32; 16]) -> Result<Self, FrameError> {
                rigid_from_row_major(matrix).map(Self)
            }

            /// From an `Affine3A` that must be rigid: see [`FrameError`].
            pub fn from_affine(affine: Affine3A) -> Result<Self, FrameError> {
                let c = affine.to_cols_array();
                let m = [
                    c[0], c[3], c[6], c[9], //
                    c[1], c[4], c[7], c[10], //
                    c[2], c[5], c[8], c[11], //
                    0.0, 0.0, 0.0, 1.0,
                ];
                Self::from_row_major(&m)
            }

            /// The transform.
            pub const fn affine(&self) -> &Affine3A {
                &self.0
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::IDENTITY
            }
        }
    };
}

rigid_transform!(
    /// Sensor frame → vehicle frame (x forward, y left, z up): where the sensor is
    /// mounted and how it is tilted.
    Extrinsics
);

rigid_transform!(
    /// Vehicle frame → map frame: where the vehicle is. Keep map coordinates local
    /// (metres from a nearby origin): in `f32`, 300 km from the origin is resolved to
    /// only ~3 cm.
    Pose
);

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3A, b: [f32; 3]) -> bool {
        (a - Vec3A::from(b)).abs().max_element() < 1e-6
    }

    #[test]
    fn yaw_then_pitch_then_roll() {
        let quarter = core::f32::consts::FRAC_PI_2;
        let yaw = Pose::from_translation_rpy([1.0, 2.0, 3.0], 0.0, 0.0, quarter).unwrap();
        // Yaw 90°: forward (x) turns to the left (y).
        assert!(close(
            yaw.affine().transform_point3a(Vec3A::X),
            [1.0, 3.0, 3.0]
        ));
        // Pitch +90° about y sends x to −z (nose down).
        let pitch = Pose::from_translation_rpy([0.0; 3], 0.0, quarter, 0.0).unwrap();
        assert!(close(
            pitch.affine().transform_point3a(Vec3A::X),
            [0.0, 0.0, -1.0]
        ));
        // Roll +90° about x sends y to z.
        let roll = Pose::from_translation_rpy([0.0; 3], quarter, 0.0, 0.0).unwrap();
        assert!(close(
            roll.affine().transform_point3a(Vec3A::Y),
            [0.0, 0.0, 1.0]
        ));
    }

    #[test]
    fn row_major_matches_rpy() {
        let e = Extrinsics::from_translation_rpy([0.1, -0.2, 0.6], 0.1, -0.3, 0.7).unwrap();
        let c = e.affine().to_cols_array();
        let m = [
            c[0], c[3], c[6], c[9], c[1], c[4], c[7], c[10], c[2], c[5], c[8], c[11], 0.0, 0.0,
            0.0, 1.0,
        ];
        let back = Extrinsics::from_row_major(&m).unwrap();
        assert_eq!(back, e);
        assert_eq!(Extrinsics::from_affine(*e.affine()), Ok(e));
    }

    #[test]
    fn bad_transforms_are_refused() {
        assert_eq!(
            Pose::from_translation_rpy([f32::NAN, 0.0, 0.0], 0.0, 0.0, 0.0),
            Err(FrameError::NonFinite)
        );
        assert_eq!(
            Pose::from_translation_rpy([0.0; 3], f32::INFINITY, 0.0, 0.0),
            Err(FrameError::NonFinite)
        );
        let mut m = [0.0_f32; 16];
        m[0] = 1.0;
        m[5] = 1.0;
        m[10] = 1.0;
        m[15] = 1.0;
        assert!(Pose::from_row_major(&m).is_ok());
        let mut scaled = m;
        scaled[10] = 2.0;
        assert_eq!(Pose::from_row_major(&scaled), Err(FrameError::NotRigid));
        let mut mirrored = m;
        mirrored[10] = -1.0;
        assert_eq!(Pose::from_row_major(&mirrored), Err(FrameError::NotRigid));
        let mut projective = m;
        projective[14] = 0.5;
        assert_eq!(
            Pose::from_row_major(&projective),
            Err(FrameError::NotAffine)
        );
        let mut nan = m;
        nan[3] = f32::NAN;
        assert_eq!(Pose::from_row_major(&nan), Err(FrameError::NonFinite));
    }
}
