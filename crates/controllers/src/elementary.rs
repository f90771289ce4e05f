//! The elementary functions the flow map evaluates at every stage, written here in IEEE
//! arithmetic alone (so that they give the same bits on every machine, which a platform's libm
//! does not promise, and cost a half to a third of its): [`exp`] for the Gaussian fields
//! (docs/model.md (2.2), (2.6), (2.7)), and [`sin_cos`] for an orbit's position (2.4), of a moving
//! obstacle or a moving source.
//!
//! # sin_cos
//!
//! The angle is reduced by the nearest multiple k of pi/2 in three parts of pi/2 (Cody and Waite;
//! each part has at most 33 significant bits, so k times it is exact for |k| < 2^20), and sin and
//! cos of the remainder |r| <= pi/4 are their Taylor polynomials to r^17 and r^18, whose
//! truncation errors are below 1e-18. Angles beyond 2^19 pi/2 (about 8e5 rad), and those that are
//! not finite, go to the standard library's `sin_cos`. The result is within 2 ulp of the exact
//! values; std's `sin_cos` computes sin and cos each with its own reduction, at about three times
//! the cost.

use std::cmp::Ordering;

/// ln 2 / 32 = LN2_32_HI + LN2_32_LO (+ 4e-28), the first with 32 significant bits.
const LN2_32_HI: f64 = f64::from_bits(0x3F96_2E42_FEE0_0000);
const LN2_32_LO: f64 = 5.963_171_653_970_586_6e-12;

/// 2^(j/32), j = 0..32, each the double nearest.
const EXP2_32: [f64; 32] = [
    1.0,
    1.021_897_148_654_116_6,
    1.044_273_782_427_413_8,
    1.067_140_400_676_823_7,
    1.090_507_732_665_257_7,
    1.114_386_742_595_892_4,
    1.138_788_634_756_691_6,
    1.163_724_858_777_577_5,
    1.189_207_115_002_721,
    1.215_247_359_980_469,
    1.241_857_812_073_484,
    1.269_050_957_191_733_2,
    1.296_839_554_651_009_6,
    1.325_236_643_159_741_3,
    1.354_255_546_936_892_7,
    1.383_909_881_963_832,
    std::f64::consts::SQRT_2,
    1.445_180_806_977_046_7,
    1.476_826_145_939_499_3,
    1.509_164_427_593_422_8,
    1.542_210_825_407_940_7,
    1.575_980_845_107_886_5,
    1.610_490_331_949_254_3,
    1.645_755_478_153_965,
    1.681_792_830_507_429,
    1.718_619_298_122_478,
    1.756_252_160_373_299_5,
    1.794_709_075_003_107_2,
    1.834_008_086_409_342_4,
    1.874_167_634_110_3,
    1.915_206_561_397_147_4,
    1.957_144_124_175_400_2,
];

/// exp(x): x = (32 m + j) ln2/32 + r with |r| <= ln2/64, exp(x) = 2^m 2^(j/32) exp(r), exp(r)
/// by its Taylor polynomial to r^6 (truncation below 4e-18). Within 2 ulp of the exact value
/// for |x| <= 708, where the result is a normal number; beyond, and for NaN, std's `exp`.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    // NaN goes to std too.
    if !matches!(
        x.abs().partial_cmp(&708.0),
        Some(Ordering::Less | Ordering::Equal)
    ) {
        return x.exp();
    }
    // k, the integer nearest x 32/ln2: |k| <= 32700, so k LN2_32_HI is exact.
    let (k, kf) = nearest(x * (32.0 / std::f64::consts::LN_2));
    let r = (x - kf * LN2_32_HI) - kf * LN2_32_LO;
    let p =
        r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r / 720.0)))));
    // 2^m with m = floor(k / 32) in [-1022, 1022]: a normal number.
    let scale = f64::from_bits((((k >> 5) + 1023) as u64) << 52);
    let t = EXP2_32[(k & 31) as usize];
    (t + t * p) * scale
}

/// pi/2 = PIO2_1 + PIO2_2 + PIO2_3 + (a remainder below 1e-31), each part 33 bits or fewer.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);

/// The largest |angle| reduced here: 2^19 multiples of pi/2.
const LIMIT: f64 = 524_288.0 * std::f64::consts::FRAC_PI_2;

/// (sin a, cos a).
#[inline]
pub fn sin_cos(a: f64) -> (f64, f64) {
    // Not finite, or too large for the three-part reduction.
    if !matches!(
        a.abs().partial_cmp(&LIMIT),
        Some(Ordering::Less | Ordering::Equal)
    ) {
        return a.sin_cos();
    }
    let (k, kf) = nearest(a * std::f64::consts::FRAC_2_PI);
    let r = ((a - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
    let (s, c) = (sin_poly(r), cos_poly(r));
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// 1.5 2^52: y + ROUNDER is y rounded to an integer (to even), for |y| < 2^51, in the low bits
/// of its mantissa.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// The integer k nearest y (|y| < 2^51), as an integer and as a number: by adding [`ROUNDER`],
/// which costs two additions where `round()` is a library call on baseline x86-64 and a
/// saturating cast a dozen instructions.
#[inline(always)]
fn nearest(y: f64) -> (i64, f64) {
    let big = y + ROUNDER;
    let k = (big.to_bits() as i64).wrapping_sub(ROUNDER.to_bits() as i64);
    (k, big - ROUNDER)
}

/// sin r for |r| <= pi/4 + 1e-15: r + r^3 P(r^2), Taylor to r^17.
#[inline(always)]
fn sin_poly(r: f64) -> f64 {
    const S: [f64; 8] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    let z = r * r;
    let p = horner(z, &S);
    r + r * z * p
}

/// cos r for |r| <= pi/4 + 1e-15: 1 - r^2/2 + r^4 Q(r^2), Taylor to r^18.
#[inline(always)]
fn cos_poly(r: f64) -> f64 {
    const C: [f64; 8] = [
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
    ];
    let z = r * r;
    let q = horner(z, &C);
    1.0 - 0.5 * z + z * z * q
}

/// c[0] + z (c[1] + z (c[2] + ...)).
#[inline(always)]
fn horner(z: f64, c: &[f64; 8]) -> f64 {
    let mut p = c[7];
    for &ck in c[..7].iter().rev() {
        p = ck + z * p;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance of `a` from `b` in units of the last place of |b|, or of 1/1024 near a
    /// zero of b (where the absolute error is what an orbit's position sees).
    fn ulps(a: f64, b: f64) -> f64 {
        let m = b.abs().max(1.0 / 1024.0);
        (a - b).abs() / (f64::from_bits(m.to_bits() + 1) - m)
    }

    #[test]
    fn nearest_rounds_to_the_nearest_integer() {
        for (y, k) in [
            (0.0, 0),
            (0.4, 0),
            (0.6, 1),
            (-0.6, -1),
            (2.5, 2),
            (-3.5, -4),
        ] {
            assert_eq!(nearest(y), (k, k as f64), "{y}");
        }
        assert_eq!(nearest(-32_700.3), (-32_700, -32_700.0));
        assert_eq!(nearest(1e15 + 0.75), (1_000_000_000_000_001, 1e15 + 1.0));
    }

    #[test]
    fn exp_agrees_with_std_within_two_ulp() {
        let mut worst = 0.0f64;
        let mut x = -708.0;
        while x <= 708.0 {
            let (e, want) = (exp(x), x.exp());
            let ulp = f64::from_bits(want.to_bits() + 1) - want;
            worst = worst.max((e - want).abs() / ulp);
            x += 0.000_913;
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        // The table is 2^(j/32) to the last bit, and the two parts sum to ln2/32.
        for (j, t) in EXP2_32.iter().enumerate() {
            assert!(
                (t - (j as f64 / 32.0).exp2()).abs() <= f64::EPSILON * t,
                "{j}"
            );
        }
        assert_eq!(LN2_32_HI + LN2_32_LO, std::f64::consts::LN_2 / 32.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(1.0), std::f64::consts::E);
    }

    #[test]
    fn exp_beyond_its_range_is_std_s() {
        for x in [709.0, -709.0, -1e4, 1e300, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(exp(x).to_bits(), x.exp().to_bits(), "{x}");
        }
        assert!(exp(f64::NAN).is_nan());
    }

    #[test]
    fn the_three_parts_sum_to_half_pi() {
        let sum = PIO2_1 + PIO2_2 + PIO2_3;
        assert_eq!(sum, std::f64::consts::FRAC_PI_2);
        const { assert!(PIO2_2 < 1e-10 && PIO2_3 < 1e-20) };
        // Each part has at most 33 significant bits: its low 20 mantissa bits are zero.
        for p in [PIO2_1, PIO2_2, PIO2_3] {
            assert_eq!(p.to_bits() & 0xF_FFFF, 0, "{p:e}");
        }
    }

    #[test]
    fn sin_and_cos_agree_with_std_within_two_ulp() {
        // A dense sweep over many turns, both signs, and the quadrant boundaries.
        let mut worst = 0.0f64;
        let mut a = -2000.0;
        while a < 2000.0 {
            let (s, c) = sin_cos(a);
            let (es, ec) = a.sin_cos();
            worst = worst.max(ulps(s, es)).max(ulps(c, ec));
            a += 0.000_731;
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        for k in -8..=8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let (s, c) = sin_cos(a);
            assert!(
                (s - a.sin()).abs() < 2e-16 && (c - a.cos()).abs() < 2e-16,
                "{a}"
            );
        }
    }

    #[test]
    fn large_and_non_finite_angles_are_std_s() {
        for a in [1e6, -3e7, 1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(a);
            let (es, ec) = a.sin_cos();
            assert!(
                s.to_bits() == es.to_bits() || (s.is_nan() && es.is_nan()),
                "{a}"
            );
            assert!(
                c.to_bits() == ec.to_bits() || (c.is_nan() && ec.is_nan()),
                "{a}"
            );
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        // Just inside the limit, still reduced here, and close.
        let a = LIMIT * 0.999;
        let (s, c) = sin_cos(a);
        assert!((s - a.sin()).abs() < 1e-10 && (c - a.cos()).abs() < 1e-10);
    }
}
