//! Affine object-to-world transforms in homogeneous notation (SPEC.md §4): points have
//! w = 1, directions w = 0, normals transform by the inverse transpose. The matrices are
//! glam's in every build; vectors cross over to glam's type and back at this boundary.

use super::{Mat4, Vec3, from_glam, to_glam};

use super::Ray;

/// Why a matrix makes no [`Transform`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Unusable {
    /// Singular, or nearly, relative to its scale: it flattens what it transforms.
    Flat { determinant: f32 },
    /// The matrix, its scale or its inverse is beyond f32's range.
    OutOfRange,
}

/// An invertible object-to-world transform with its inverse kept beside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub to_world: Mat4,
    pub to_object: Mat4,
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        to_world: Mat4::IDENTITY,
        to_object: Mat4::IDENTITY,
    };

    /// The transform of `m`, or `None` when `m` is singular or not finite (a zero scale,
    /// for instance): such an object has no inside-out mapping to intersect in.
    /// Singularity is judged relative to scale — `|det|` against the product of the
    /// column lengths (Hadamard's bound), which is 1 for any rotation and uniform scale —
    /// so a tiny but well-shaped object is fine and a flattened one is not.
    pub fn from_matrix(m: Mat4) -> Option<Transform> {
        Transform::try_from_matrix(m).ok()
    }

    /// [`Transform::from_matrix`], saying why not: flat (singular), or beyond f32's
    /// range (the matrix, its scale bound or its inverse overflows).
    pub fn try_from_matrix(m: Mat4) -> Result<Transform, Unusable> {
        if !m.is_finite() {
            return Err(Unusable::OutOfRange);
        }
        let lengths = [m.x_axis, m.y_axis, m.z_axis].map(|a| a.truncate().length());
        let bound = lengths[0] * lengths[1] * lengths[2];
        let det = m.determinant();
        if lengths.contains(&0.0) {
            return Err(Unusable::Flat { determinant: det });
        }
        // Three non-zero axes whose product over- or underflows: a scale f32 cannot
        // hold (1e-15 on every axis, say), not a flattening.
        if !(bound.is_finite() && bound > 0.0 && det.is_finite()) {
            return Err(Unusable::OutOfRange);
        }
        if det.abs() <= 1e-6 * bound {
            return Err(Unusable::Flat { determinant: det });
        }
        let inv = m.inverse();
        match inv.is_finite() {
            true => Ok(Transform {
                to_world: m,
                to_object: inv,
            }),
            false => Err(Unusable::OutOfRange),
        }
    }

    /// `self` followed by `outer` (the matrix `outer · self`), as a group's transform is
    /// applied over the transforms of its children.
    pub fn then(&self, outer: &Transform) -> Transform {
        Transform {
            to_world: outer.to_world * self.to_world,
            to_object: self.to_object * outer.to_object,
        }
    }

    pub fn is_identity(&self) -> bool {
        self.to_world == Mat4::IDENTITY
    }

    /// The ray in object space. The direction is not renormalised, so a hit's `t` is
    /// valid in world space too.
    pub fn ray_to_object(&self, ray: &Ray) -> Ray {
        Ray::new(
            from_glam(self.to_object.transform_point3(to_glam(ray.origin))),
            from_glam(self.to_object.transform_vector3(to_glam(ray.dir))),
        )
    }

    pub fn point_to_world(&self, p: Vec3) -> Vec3 {
        from_glam(self.to_world.transform_point3(to_glam(p)))
    }

    /// A direction (a tangent) in world space.
    pub fn vector_to_world(&self, v: Vec3) -> Vec3 {
        from_glam(self.to_world.transform_vector3(to_glam(v)))
    }

    /// A normal in world space, unit length: the inverse transpose keeps it perpendicular
    /// to the surface under non-uniform scale.
    pub fn normal_to_world(&self, n: Vec3) -> Vec3 {
        from_glam(self.to_object.transpose().transform_vector3(to_glam(n))).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    #[test]
    fn singular_matrices_are_refused() {
        assert!(Transform::from_matrix(Mat4::from_scale(glam::Vec3::new(1.0, 0.0, 1.0))).is_none());
        assert!(Transform::from_matrix(Mat4::from_scale(glam::Vec3::splat(f32::NAN))).is_none());
        assert!(Transform::from_matrix(Mat4::from_scale(glam::Vec3::splat(2.0))).is_some());
        // Two nearly parallel axes flatten space, whatever the scale.
        let sheared = Mat4::from_cols(Vec4::X, Vec4::new(1.0, 1e-9, 0.0, 0.0), Vec4::Z, Vec4::W);
        assert!(Transform::from_matrix(sheared).is_none());
        // Small is not singular: a millimetre-scale object keeps its transform.
        assert!(Transform::from_matrix(Mat4::from_scale(glam::Vec3::splat(1e-4))).is_some());
    }

    #[test]
    fn normals_stay_perpendicular_under_non_uniform_scale() {
        let t = Transform::from_matrix(Mat4::from_scale(glam::Vec3::new(4.0, 1.0, 1.0))).unwrap();
        // Surface of the unit sphere at 45° in x-y; its tangent maps by the matrix itself.
        let p = Vec3::new(1.0, 1.0, 0.0).normalize();
        let tangent = Vec3::new(-1.0, 1.0, 0.0);
        let n_world = t.normal_to_world(p);
        let tangent_world = t.vector_to_world(tangent);
        assert!(n_world.dot(tangent_world).abs() < 1e-6);
    }

    #[test]
    fn composition_applies_the_outer_transform_last() {
        let inner = Transform::from_matrix(Mat4::from_scale(glam::Vec3::splat(2.0))).unwrap();
        let outer = Transform::from_matrix(Mat4::from_translation(glam::Vec3::X)).unwrap();
        let both = inner.then(&outer);
        assert_eq!(both.point_to_world(Vec3::ONE), Vec3::new(3.0, 2.0, 2.0));
        let back = both
            .to_object
            .transform_point3(glam::Vec3::new(3.0, 2.0, 2.0));
        assert!((back - glam::Vec3::ONE).length() < 1e-6);
    }
}
