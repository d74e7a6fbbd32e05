//! Just enough signed big-integer arithmetic for exact clipping of arbitrary f32 input.

use std::cmp::Ordering;

/// Sign and little-endian u32 magnitude without leading zero limbs; zero has no limbs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Big {
    neg: bool,
    mag: Vec<u32>,
}

fn trim(mut m: Vec<u32>) -> Vec<u32> {
    while m.last() == Some(&0) {
        m.pop();
    }
    m
}

fn mag_cmp(a: &[u32], b: &[u32]) -> Ordering {
    a.len().cmp(&b.len()).then_with(|| a.iter().rev().cmp(b.iter().rev()))
}

fn mag_add(a: &[u32], b: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(a.len().max(b.len()) + 1);
    let mut carry = 0u64;
    for i in 0..a.len().max(b.len()) {
        let s = *a.get(i).unwrap_or(&0) as u64 + *b.get(i).unwrap_or(&0) as u64 + carry;
        out.push(s as u32);
        carry = s >> 32;
    }
    out.push(carry as u32);
    trim(out)
}

/// `a - b` for `a >= b`.
fn mag_sub(a: &[u32], b: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(a.len());
    let mut borrow = 0i64;
    for (i, &x) in a.iter().enumerate() {
        let mut d = x as i64 - *b.get(i).unwrap_or(&0) as i64 - borrow;
        borrow = (d < 0) as i64;
        d += borrow << 32;
        out.push(d as u32);
    }
    trim(out)
}

fn mag_mul(a: &[u32], b: &[u32]) -> Vec<u32> {
    let mut out = vec![0u32; a.len() + b.len()];
    for (i, &x) in a.iter().enumerate() {
        let mut carry = 0u64;
        for (j, &y) in b.iter().enumerate() {
            let t = out[i + j] as u64 + x as u64 * y as u64 + carry;
            out[i + j] = t as u32;
            carry = t >> 32;
        }
        out[i + b.len()] = carry as u32;
    }
    trim(out)
}

impl Big {
    pub fn zero() -> Big {
        Big { neg: false, mag: vec![] }
    }

    pub fn from_i64(v: i64) -> Big {
        let m = v.unsigned_abs();
        Big { neg: v < 0, mag: trim(vec![m as u32, (m >> 32) as u32]) }
    }

    /// `v * 2^shift`, which must be an integer.
    pub fn from_f32(v: f32, shift: i32) -> Big {
        let (m, e) = decompose(v);
        let k = e + shift;
        assert!(k >= 0, "{v} * 2^{shift} is not an integer");
        let mut mag = vec![0u32; k as usize / 32];
        let wide = m.unsigned_abs() << (k % 32);
        mag.push(wide as u32);
        mag.push((wide >> 32) as u32);
        Big { neg: m < 0, mag: trim(mag) }
    }

    pub fn signum(&self) -> i32 {
        if self.mag.is_empty() {
            0
        } else if self.neg {
            -1
        } else {
            1
        }
    }

    pub fn abs(&self) -> Big {
        Big { neg: false, mag: self.mag.clone() }
    }

    pub fn neg(&self) -> Big {
        Big { neg: !self.neg && !self.mag.is_empty(), mag: self.mag.clone() }
    }

    pub fn mul(&self, o: &Big) -> Big {
        let mag = mag_mul(&self.mag, &o.mag);
        Big { neg: self.neg != o.neg && !mag.is_empty(), mag }
    }

    pub fn add(&self, o: &Big) -> Big {
        if self.neg == o.neg {
            return Big { neg: self.neg, mag: mag_add(&self.mag, &o.mag) };
        }
        match mag_cmp(&self.mag, &o.mag) {
            Ordering::Equal => Big::zero(),
            Ordering::Greater => Big { neg: self.neg, mag: mag_sub(&self.mag, &o.mag) },
            Ordering::Less => Big { neg: o.neg, mag: mag_sub(&o.mag, &self.mag) },
        }
    }

    pub fn sub(&self, o: &Big) -> Big {
        self.add(&o.neg())
    }
}

/// `v = m * 2^e` exactly with `m` odd (or zero, then `e = 0`); `v` finite.
pub fn decompose(v: f32) -> (i64, i32) {
    assert!(v.is_finite());
    let bits = v.to_bits();
    let exp = ((bits >> 23) & 0xff) as i32;
    let frac = (bits & 0x7f_ffff) as i64;
    let (mut m, mut e) = if exp == 0 { (frac, -149) } else { (frac | 1 << 23, exp - 150) };
    if m == 0 {
        return (0, 0);
    }
    let tz = m.trailing_zeros();
    (m, e) = (m >> tz, e + tz as i32);
    (if bits >> 31 == 1 { -m } else { m }, e)
}

#[test]
fn big_arithmetic() {
    let a = Big::from_i64(-123_456_789_012);
    let b = Big::from_i64(987_654_321);
    let c = Big::from_i64(-121_932_631_112_635_269 / 1_000_000); // something unrelated
    assert_eq!(a.mul(&b).add(&c).sub(&c), a.mul(&b));
    assert_eq!(a.add(&a.neg()).signum(), 0);
    assert_eq!(a.mul(&a).signum(), 1);
    assert_eq!(Big::from_f32(-1.5, 1), Big::from_i64(-3));
    assert_eq!(Big::from_f32(3.0, 40).mul(&Big::from_f32(0.25, 2)), Big::from_f32(0.75, 42));
    let big = Big::from_i64(i64::MAX).mul(&Big::from_i64(i64::MAX));
    assert_eq!(big.sub(&big.add(&Big::from_i64(1))), Big::from_i64(-1));
}
