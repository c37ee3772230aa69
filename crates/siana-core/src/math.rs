//! Small fixed-size linear algebra: 3-vectors, 3×3 matrices and Hamilton
//! quaternions (SPEC §2).
//!
//! Written by hand rather than taken from `nalgebra`: the core needs a dozen
//! operations on `[f64; 3]`, must build for `thumbv7em-none-eabihf` without
//! `std`, and the quaternion convention (scalar first, Hamilton, passive,
//! `x_G = q ⊗ x_L ⊗ q*`) is easiest to audit when it is spelt out here.

use core::ops::{Add, AddAssign, Index, Mul, Neg, Sub};

/// Standard gravity, m/s² (SPEC §1: 1 g = 9.80665 m/s²).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// A 3-vector. Units are given by the name of the variable holding it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Vec3(pub [f64; 3]);

impl Vec3 {
    pub const ZERO: Vec3 = Vec3([0.0, 0.0, 0.0]);
    /// Unit vector along +Z (up), ĝ in SPEC §3.
    pub const Z: Vec3 = Vec3([0.0, 0.0, 1.0]);
    /// Unit vector along +Y (forward), h in SPEC eq. 34.
    pub const Y: Vec3 = Vec3([0.0, 1.0, 0.0]);

    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3([x, y, z])
    }
    pub fn x(self) -> f64 {
        self.0[0]
    }
    pub fn y(self) -> f64 {
        self.0[1]
    }
    pub fn z(self) -> f64 {
        self.0[2]
    }
    pub fn dot(self, o: Vec3) -> f64 {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    pub fn cross(self, o: Vec3) -> Vec3 {
        let [a1, a2, a3] = self.0;
        let [b1, b2, b3] = o.0;
        Vec3([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])
    }
    pub fn norm_squared(self) -> f64 {
        self.dot(self)
    }
    pub fn norm(self) -> f64 {
        libm::sqrt(self.norm_squared())
    }
    /// The unit vector along `self`, or `None` for a (near-)zero vector.
    pub fn normalized(self) -> Option<Vec3> {
        let n = self.norm();
        (n > f64::MIN_POSITIVE && n.is_finite()).then(|| self * (1.0 / n))
    }
    pub fn scale(self, s: f64) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// Mean of a slice of vectors; `None` when empty.
    pub fn mean(values: &[Vec3]) -> Option<Vec3> {
        if values.is_empty() {
            return None;
        }
        let sum = values.iter().fold(Vec3::ZERO, |acc, &v| acc + v);
        Some(sum * (1.0 / values.len() as f64))
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl AddAssign for Vec3 {
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, s: f64) -> Vec3 {
        self.scale(s)
    }
}
impl Index<usize> for Vec3 {
    type Output = f64;
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}

/// A 3×3 matrix, row-major: `m.0[row][col]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Mat3(pub [[f64; 3]; 3]);

impl Default for Mat3 {
    fn default() -> Self {
        Mat3::IDENTITY
    }
}

impl Mat3 {
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    pub const ZERO: Mat3 = Mat3([[0.0; 3]; 3]);

    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3([
            m[0][0] * v.0[0] + m[0][1] * v.0[1] + m[0][2] * v.0[2],
            m[1][0] * v.0[0] + m[1][1] * v.0[1] + m[1][2] * v.0[2],
            m[2][0] * v.0[0] + m[2][1] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    pub fn mul_mat(&self, o: &Mat3) -> Mat3 {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = (0..3).map(|k| self.0[i][k] * o.0[k][j]).sum();
            }
        }
        Mat3(r)
    }
    pub fn transpose(&self) -> Mat3 {
        let m = &self.0;
        Mat3([
            [m[0][0], m[1][0], m[2][0]],
            [m[0][1], m[1][1], m[2][1]],
            [m[0][2], m[1][2], m[2][2]],
        ])
    }
    pub fn determinant(&self) -> f64 {
        let m = &self.0;
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }
    pub fn scale(&self, s: f64) -> Mat3 {
        let mut r = self.0;
        r.iter_mut().flatten().for_each(|x| *x *= s);
        Mat3(r)
    }
    /// Frobenius distance ‖self − o‖_F.
    pub fn frobenius_distance(&self, o: &Mat3) -> f64 {
        let mut s = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let d = self.0[i][j] - o.0[i][j];
                s += d * d;
            }
        }
        libm::sqrt(s)
    }
    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|x| x.is_finite())
    }
}

/// A Hamilton quaternion `[w, x, y, z]`, scalar first, `ij = k` (SPEC §2).
///
/// Used as a passive local→global rotation: `x_G = q ⊗ x_L ⊗ q*`
/// ([`Quat::rotate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Quat(pub [f64; 4]);

impl Default for Quat {
    fn default() -> Self {
        Quat::IDENTITY
    }
}

impl Quat {
    pub const IDENTITY: Quat = Quat([1.0, 0.0, 0.0, 0.0]);

    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quat([w, x, y, z])
    }
    /// The pure quaternion `[0, v]`.
    pub fn pure(v: Vec3) -> Quat {
        Quat([0.0, v.0[0], v.0[1], v.0[2]])
    }
    pub fn w(self) -> f64 {
        self.0[0]
    }
    /// The vector part `[x, y, z]`.
    pub fn vector(self) -> Vec3 {
        Vec3([self.0[1], self.0[2], self.0[3]])
    }
    pub fn conjugate(self) -> Quat {
        Quat([self.0[0], -self.0[1], -self.0[2], -self.0[3]])
    }
    pub fn norm(self) -> f64 {
        let [w, x, y, z] = self.0;
        libm::sqrt(w * w + x * x + y * y + z * z)
    }
    /// `self / ‖self‖`; the identity for a zero or non-finite quaternion.
    pub fn normalized(self) -> Quat {
        let n = self.norm();
        if n > f64::MIN_POSITIVE && n.is_finite() {
            self.scale(1.0 / n)
        } else {
            Quat::IDENTITY
        }
    }
    pub fn scale(self, s: f64) -> Quat {
        let [w, x, y, z] = self.0;
        Quat([w * s, x * s, y * s, z * s])
    }
    #[allow(clippy::should_implement_trait)] // named like the paper's q + q̇Δt
    pub fn add(self, o: Quat) -> Quat {
        Quat([
            self.0[0] + o.0[0],
            self.0[1] + o.0[1],
            self.0[2] + o.0[2],
            self.0[3] + o.0[3],
        ])
    }
    /// Hamilton product `self ⊗ o` (SPEC eq. 5).
    #[allow(clippy::should_implement_trait)] // `⊗` spelt out, not overloaded `*`
    pub fn mul(self, o: Quat) -> Quat {
        let [a1, b1, c1, d1] = self.0;
        let [a2, b2, c2, d2] = o.0;
        Quat([
            a1 * a2 - b1 * b2 - c1 * c2 - d1 * d2,
            a1 * b2 + b1 * a2 + c1 * d2 - d1 * c2,
            a1 * c2 - b1 * d2 + c1 * a2 + d1 * b2,
            a1 * d2 + b1 * c2 - c1 * b2 + d1 * a2,
        ])
    }
    /// `q ⊗ [0, v] ⊗ q*` for a unit quaternion: local → global (SPEC eq. 4, 37).
    pub fn rotate(self, v: Vec3) -> Vec3 {
        // Expanded form of q v q* (two cross products), exact for unit q.
        let u = self.vector();
        let w = self.0[0];
        let t = u.cross(v) * 2.0;
        v + t * w + u.cross(t)
    }
    /// Rotation of `angle_rad` about the unit `axis` (right-hand rule).
    pub fn from_axis_angle(axis: Vec3, angle_rad: f64) -> Quat {
        let (s, c) = libm::sincos(angle_rad * 0.5);
        let a = axis.normalized().unwrap_or(Vec3::Z);
        Quat([c, a.0[0] * s, a.0[1] * s, a.0[2] * s])
    }
    /// Shortest-arc rotation taking direction `from` onto direction `to`:
    /// `normalise([1 + â·b̂, â × b̂])` (SPEC eq. 33 with its erratum; glMatrix
    /// `rotationTo`). Antiparallel inputs rotate by π about an axis
    /// perpendicular to `from`. Zero inputs give the identity.
    pub fn rotation_to(from: Vec3, to: Vec3) -> Quat {
        let (Some(a), Some(b)) = (from.normalized(), to.normalized()) else {
            return Quat::IDENTITY;
        };
        let d = a.dot(b);
        if d < -1.0 + 1e-12 {
            let mut axis = Vec3([1.0, 0.0, 0.0]).cross(a);
            if axis.norm() < 1e-6 {
                axis = Vec3([0.0, 1.0, 0.0]).cross(a);
            }
            return Quat::from_axis_angle(axis, core::f64::consts::PI);
        }
        let c = a.cross(b);
        Quat([1.0 + d, c.0[0], c.0[1], c.0[2]]).normalized()
    }
    /// The rotation matrix R with `R v = q ⊗ v ⊗ q*`.
    pub fn to_matrix(self) -> Mat3 {
        let [w, x, y, z] = self.0;
        Mat3([
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ])
    }
    /// One Euler step of `q̇ = ½ q ⊗ [0, ω]`, normalised (SPEC eq. 16).
    pub fn integrate_euler(self, omega_rad_s: Vec3, dt_s: f64) -> Quat {
        let q_dot = self.mul(Quat::pure(omega_rad_s)).scale(0.5);
        self.add(q_dot.scale(dt_s)).normalized()
    }
    /// Angle of the rotation in radians, in `[0, π]`.
    pub fn angle_rad(self) -> f64 {
        let q = self.normalized();
        2.0 * libm::atan2(q.vector().norm(), libm::fabs(q.0[0]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3, tol: f64) -> bool {
        (a - b).norm() < tol
    }

    #[test]
    fn hamilton_units_multiply_as_ij_equals_k() {
        let i = Quat::new(0.0, 1.0, 0.0, 0.0);
        let j = Quat::new(0.0, 0.0, 1.0, 0.0);
        let k = Quat::new(0.0, 0.0, 0.0, 1.0);
        assert_eq!(i.mul(j), k);
        assert_eq!(j.mul(k), i);
        assert_eq!(k.mul(i), j);
        assert_eq!(i.mul(i), Quat::new(-1.0, 0.0, 0.0, 0.0));
    }

    #[test]
    fn rotation_about_z_by_90_degrees_maps_x_to_y() {
        // Right-handed, counter-clockwise about +Z seen from above.
        let q = Quat::from_axis_angle(Vec3::Z, core::f64::consts::FRAC_PI_2);
        assert!(close(q.rotate(Vec3::new(1.0, 0.0, 0.0)), Vec3::Y, 1e-15));
        // Same as the sandwich product q [0,v] q*.
        let v = Vec3::new(0.3, -1.2, 2.0);
        let sandwich = q.mul(Quat::pure(v)).mul(q.conjugate()).vector();
        assert!(close(q.rotate(v), sandwich, 1e-14));
        assert!(close(q.to_matrix().mul_vec(v), sandwich, 1e-14));
    }

    #[test]
    fn plantar_flexion_is_negative_about_x() {
        // SPEC §2: plantar flexion (toes down) is a rotation in the negative
        // X sense; the forward axis Y then points below the horizon.
        let q = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), -0.3);
        assert!(q.rotate(Vec3::Y).z() < 0.0);
    }

    #[test]
    fn rotation_to_takes_from_onto_to_by_the_shortest_arc() {
        let cases = [
            (Vec3::new(0.1, 0.2, 0.97), Vec3::Z),
            (Vec3::new(1.0, 0.0, 0.0), Vec3::Y),
            (Vec3::new(0.0, 0.0, -1.0), Vec3::Z),
            (Vec3::Z, Vec3::Z),
        ];
        for (a, b) in cases {
            let q = Quat::rotation_to(a, b);
            assert!((q.norm() - 1.0).abs() < 1e-14);
            assert!(close(q.rotate(a.normalized().unwrap()), b, 1e-12));
            // Shortest arc: the rotation angle equals the angle between them.
            let angle = libm::acos(a.normalized().unwrap().dot(b).clamp(-1.0, 1.0));
            assert!((q.angle_rad() - angle).abs() < 1e-7, "{a:?} {b:?}");
        }
    }

    #[test]
    fn euler_integration_of_constant_rate_matches_axis_angle() {
        let omega = Vec3::new(0.0, 0.0, 1.0);
        let mut q = Quat::IDENTITY;
        let dt = 1e-4;
        for _ in 0..10_000 {
            q = q.integrate_euler(omega, dt);
        }
        let expected = Quat::from_axis_angle(Vec3::Z, 1.0);
        assert!((q.angle_rad() - expected.angle_rad()).abs() < 1e-6);
    }

    #[test]
    fn matrix_helpers() {
        let m = Mat3([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]]);
        assert_eq!(m.determinant(), 24.0);
        assert_eq!(m.mul_mat(&Mat3::IDENTITY), m);
        assert_eq!(m.transpose(), m);
        assert_eq!(
            m.mul_vec(Vec3::new(1.0, 1.0, 1.0)),
            Vec3::new(2.0, 3.0, 4.0)
        );
    }
}
