//! Numbers the pair kernels are written over: one `f64`, or four at once ([`F64x4`]), so that
//! the contact of four particle pairs is worked out by the same instructions (SIMD across pairs).
//!
//! Every operation of a lane is the IEEE operation a plain `f64` would do (`+ − × ÷ √` are
//! correctly rounded in either form, and nothing is fused), so a kernel run on four lanes gives,
//! lane by lane, bit for bit what it gives on one `f64`. Branches of a kernel become selects
//! ([`Real::select`]): every lane computes both sides and keeps the one its condition picks, so the
//! answer is the one the branch would have given.

use glam::{DQuat, DVec3};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number type the pair kernels run on: `f64`, or several `f64` lanes at once.
pub trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    /// The truth of a comparison, lane by lane.
    type Mask: Copy;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// `self < other`.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other`.
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other`.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self >= other`.
    fn ge(self, other: Self) -> Self::Mask;
    /// `self == other`.
    fn eq(self, other: Self) -> Self::Mask;
    /// Both masks.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Either mask.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// The opposite mask.
    fn not(a: Self::Mask) -> Self::Mask;
    /// `yes` where `mask` holds, else `no`.
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self;
    /// Whether `mask` holds in some lane.
    fn any(mask: Self::Mask) -> bool;
    /// `f` of every lane.
    fn map(self, f: impl Fn(f64) -> f64) -> Self;

    /// `f64::max` for operands that are not NaN.
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Self::select(Self::lt(self, other), other, self)
    }

    /// `f64::min` for operands that are not NaN.
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        Self::select(Self::gt(self, other), other, self)
    }

    /// `f64::clamp`: `lo` below `lo`, `hi` above `hi` (`lo ≤ hi`), NaN stays NaN.
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let x = Self::select(Self::lt(self, lo), lo, self);
        Self::select(Self::gt(x, hi), hi, x)
    }
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn not(a: bool) -> bool {
        !a
    }
    #[inline(always)]
    fn select(mask: bool, yes: Self, no: Self) -> Self {
        // On the bits, so that the compiler selects instead of branching.
        let m = (mask as u64).wrapping_neg();
        f64::from_bits((yes.to_bits() & m) | (no.to_bits() & !m))
    }
    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
}

/// `N` `f64` lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const N: usize>(pub [f64; N]);

/// The block of `N` lane indices from `start` in the list `start..end`: how many are filled, and
/// the indices, a last block with fewer entries repeating its last one in the empty lanes (their
/// results are dropped).
#[inline(always)]
pub fn block<const N: usize>(start: usize, end: usize) -> (usize, [usize; N]) {
    let filled = (end - start).min(N);
    (filled, std::array::from_fn(|l| start + l.min(filled - 1)))
}

/// Four lanes: one AVX register.
pub type F64x4 = Lanes<4>;

/// Two lanes: one SSE2 register.
pub type F64x2 = Lanes<2>;

/// The truth of a comparison of [`Lanes`]: all bits set in a lane where it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneMask<const N: usize>(pub [u64; N]);

impl<const N: usize> LaneMask<N> {
    /// Whether lane `k` holds.
    #[inline(always)]
    pub fn lane(self, k: usize) -> bool {
        self.0[k] != 0
    }
}

impl<const N: usize> Lanes<N> {
    /// Lane `k` is `f(k)`.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self::from_fn(|k| f(self.0[k], o.0[k]))
    }

    #[inline(always)]
    fn compare(self, o: Self, f: impl Fn(f64, f64) -> bool) -> LaneMask<N> {
        LaneMask(std::array::from_fn(|k| (f(self.0[k], o.0[k]) as u64).wrapping_neg()))
    }
}

impl<const N: usize> Add for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
}

impl<const N: usize> Sub for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.zip(o, |a, b| a - b)
    }
}

impl<const N: usize> Mul for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }
}

impl<const N: usize> Div for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
}

impl<const N: usize> Neg for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const N: usize> Real for Lanes<N> {
    type Mask = LaneMask<N>;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; N])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<N> {
        self.compare(o, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<N> {
        self.compare(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask<N> {
        self.compare(o, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> LaneMask<N> {
        self.compare(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn eq(self, o: Self) -> LaneMask<N> {
        self.compare(o, |a, b| a == b)
    }
    #[inline(always)]
    fn and(a: LaneMask<N>, b: LaneMask<N>) -> LaneMask<N> {
        LaneMask(std::array::from_fn(|k| a.0[k] & b.0[k]))
    }
    #[inline(always)]
    fn or(a: LaneMask<N>, b: LaneMask<N>) -> LaneMask<N> {
        LaneMask(std::array::from_fn(|k| a.0[k] | b.0[k]))
    }
    #[inline(always)]
    fn not(a: LaneMask<N>) -> LaneMask<N> {
        LaneMask(std::array::from_fn(|k| !a.0[k]))
    }
    #[inline(always)]
    fn select(mask: LaneMask<N>, yes: Self, no: Self) -> Self {
        Self::from_fn(|k| f64::from_bits((yes.0[k].to_bits() & mask.0[k]) | (no.0[k].to_bits() & !mask.0[k])))
    }
    #[inline(always)]
    fn any(mask: LaneMask<N>) -> bool {
        mask.0.iter().any(|&m| m != 0)
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from_fn(|k| f(self.0[k]))
    }
}

/// A 3-vector of [`Real`]s, with glam's `DVec3` arithmetic written out operation for operation
/// (the same products and sums in the same order), so that `V3<f64>` computes exactly what
/// `DVec3` does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<R> {
    /// x component.
    pub x: R,
    /// y component.
    pub y: R,
    /// z component.
    pub z: R,
}

impl<R: Real> V3<R> {
    /// The vector `(x, y, z)`.
    #[inline(always)]
    pub fn new(x: R, y: R, z: R) -> Self {
        Self { x, y, z }
    }

    /// The zero vector.
    #[inline(always)]
    pub fn zero() -> Self {
        Self::splat(DVec3::ZERO)
    }

    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: DVec3) -> Self {
        Self::new(R::splat(v.x), R::splat(v.y), R::splat(v.z))
    }

    /// `s v`, component by component (`DVec3 * f64`).
    #[inline(always)]
    pub fn scale(self, s: R) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }

    /// `v / s`, component by component.
    #[inline(always)]
    pub fn divided_by(self, s: R) -> Self {
        Self::new(self.x / s, self.y / s, self.z / s)
    }

    /// `(x x') + (y y') + (z z')`, as glam sums it.
    #[inline(always)]
    pub fn dot(self, o: Self) -> R {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }

    /// `|v|²`.
    #[inline(always)]
    pub fn length_squared(self) -> R {
        self.dot(self)
    }

    /// The cross product, as glam writes it.
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.y * o.z - o.y * self.z,
            self.z * o.x - o.z * self.x,
            self.x * o.y - o.x * self.y,
        )
    }

    /// `yes` where `mask` holds, else `no`.
    #[inline(always)]
    pub fn select(mask: R::Mask, yes: Self, no: Self) -> Self {
        Self::new(
            R::select(mask, yes.x, no.x),
            R::select(mask, yes.y, no.y),
            R::select(mask, yes.z, no.z),
        )
    }
}

/// A quaternion `(x, y, z, w)` of [`Real`]s, with glam's `DQuat` product and normalisation
/// written out operation for operation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat<R> {
    /// x component.
    pub x: R,
    /// y component.
    pub y: R,
    /// z component.
    pub z: R,
    /// w (scalar) component.
    pub w: R,
}

impl<R: Real> Quat<R> {
    /// The product `self · rhs`, as glam's `mul_quat` sums it.
    #[inline(always)]
    pub fn times(self, rhs: Self) -> Self {
        let (x0, y0, z0, w0) = (self.x, self.y, self.z, self.w);
        let (x1, y1, z1, w1) = (rhs.x, rhs.y, rhs.z, rhs.w);
        Self {
            x: w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
            y: w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
            z: w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
            w: w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
        }
    }

    /// `self / |self|`, as glam normalises (times the reciprocal length).
    #[inline(always)]
    pub fn normalize(self) -> Self {
        let length = ((self.x * self.x) + (self.y * self.y) + (self.z * self.z) + (self.w * self.w)).sqrt();
        let recip = R::splat(1.0) / length;
        Self {
            x: self.x * recip,
            y: self.y * recip,
            z: self.z * recip,
            w: self.w * recip,
        }
    }

    /// `yes` where `mask` holds, else `no`.
    #[inline(always)]
    pub fn select(mask: R::Mask, yes: Self, no: Self) -> Self {
        Self {
            x: R::select(mask, yes.x, no.x),
            y: R::select(mask, yes.y, no.y),
            z: R::select(mask, yes.z, no.z),
            w: R::select(mask, yes.w, no.w),
        }
    }
}

impl From<DQuat> for Quat<f64> {
    #[inline(always)]
    fn from(q: DQuat) -> Self {
        Self {
            x: q.x,
            y: q.y,
            z: q.z,
            w: q.w,
        }
    }
}

impl From<Quat<f64>> for DQuat {
    #[inline(always)]
    fn from(q: Quat<f64>) -> Self {
        DQuat::from_xyzw(q.x, q.y, q.z, q.w)
    }
}

impl<const N: usize> Quat<Lanes<N>> {
    /// The quaternions `q[0..N]` as lanes.
    #[inline(always)]
    pub fn gather(q: [DQuat; N]) -> Self {
        Self {
            x: Lanes::from_fn(|k| q[k].x),
            y: Lanes::from_fn(|k| q[k].y),
            z: Lanes::from_fn(|k| q[k].z),
            w: Lanes::from_fn(|k| q[k].w),
        }
    }

    /// Lane `k` as a quaternion.
    #[inline(always)]
    pub fn lane(self, k: usize) -> DQuat {
        DQuat::from_xyzw(self.x.0[k], self.y.0[k], self.z.0[k], self.w.0[k])
    }
}

impl<R: Real> Add for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<R: Real> Sub for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<R: Real> Neg for V3<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y, -self.z)
    }
}

impl From<DVec3> for V3<f64> {
    #[inline(always)]
    fn from(v: DVec3) -> Self {
        Self::new(v.x, v.y, v.z)
    }
}

impl From<V3<f64>> for DVec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Self {
        DVec3::new(v.x, v.y, v.z)
    }
}

impl<const N: usize> V3<Lanes<N>> {
    /// The vectors `v[0..N]` as lanes.
    #[inline(always)]
    pub fn gather(v: [DVec3; N]) -> Self {
        Self::new(Lanes::from_fn(|k| v[k].x), Lanes::from_fn(|k| v[k].y), Lanes::from_fn(|k| v[k].z))
    }

    /// Lane `k` as a vector.
    #[inline(always)]
    pub fn lane(self, k: usize) -> DVec3 {
        DVec3::new(self.x.0[k], self.y.0[k], self.z.0[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `V3<f64>` computes what glam's `DVec3` does, bit for bit, and four lanes what four single
    /// numbers do, on awkward values (signed zeros, tiny and huge magnitudes).
    #[test]
    fn lanes_match_glam_and_each_other() {
        let values = [0.0, -0.0, 1.0, -2.5, 1e-300, 3.7e250, 0.1, -7.3e-5, 12345.678];
        let v = |k: usize| DVec3::new(values[k % 9], values[(k * 7 + 3) % 9], values[(k * 5 + 1) % 9]);
        for k in 0..40 {
            let (a, b) = (v(k), v(k + 11));
            let (va, vb) = (V3::<f64>::from(a), V3::<f64>::from(b));
            assert_eq!(va.dot(vb).to_bits(), a.dot(b).to_bits());
            assert_eq!(DVec3::from(va.cross(vb)), a.cross(b));
            assert_eq!(DVec3::from(va - vb.scale(b.y)), a - b.y * b);
            let lanes = V3::<F64x4>::gather([a, b, v(k + 2), v(k + 5)]);
            let other = V3::<F64x4>::gather([b, a, v(k + 3), v(k + 1)]);
            let crossed = lanes.cross(other);
            let dotted = lanes.dot(other);
            for (lane, (x, y)) in [(a, b), (b, a), (v(k + 2), v(k + 3)), (v(k + 5), v(k + 1))].into_iter().enumerate() {
                assert_eq!(crossed.lane(lane), x.cross(y));
                assert_eq!(dotted.0[lane].to_bits(), x.dot(y).to_bits());
            }
        }
        let x = Lanes([1.0, -3.0, 0.5, f64::NAN]);
        let clamped = x.clamp(F64x4::splat(-1.0), F64x4::splat(1.0));
        for lane in 0..4 {
            let expected = x.0[lane].clamp(-1.0, 1.0);
            assert!(clamped.0[lane] == expected || (expected.is_nan() && clamped.0[lane].is_nan()));
        }
    }
}
