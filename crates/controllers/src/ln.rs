//! The natural logarithm of the barrier B (docs/model.md §4, (4.1)), hsim's own so that the
//! lockstep lanes can take it four at a time in AVX2 registers and round exactly as a scalar run
//! does (the platform's `ln` has no vector form that rounds as it does).
//!
//! The method is fdlibm's `__ieee754_log`, with its error below one unit in the last place:
//! x = 2^k (1 + f) with sqrt(2)/2 <= 1 + f < sqrt(2), s = f / (2 + f), and
//! ln(1 + f) = 2s + s R(s^2) with R a polynomial of degree 7 in s^2, k ln 2 added in two parts.
//! The scalar and the vector form do the same operations in the same order; they differ only in
//! that the vector form computes every branch and keeps the lane's own.

/// ln 2 split so that k ln2_hi is exact for |k| < 2^11.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// The coefficients of R (fdlibm's Lg1 to Lg7).
const LG: [f64; 7] = [
    f64::from_bits(0x3fe5_5555_5555_5593),
    f64::from_bits(0x3fd9_9999_9997_fa04),
    f64::from_bits(0x3fd2_4924_9422_9359),
    f64::from_bits(0x3fcc_71c5_1d8e_78af),
    f64::from_bits(0x3fc7_4664_96cb_03de),
    f64::from_bits(0x3fc3_9a09_d078_c69f),
    f64::from_bits(0x3fc2_f112_df3e_5244),
];
/// 1/3 as fdlibm writes it, for the series near 1.
const THIRD: f64 = f64::from_bits(0x3fd5_5555_5555_5555);

/// Whether `x` is a positive, normal, finite number: the values the method takes; the others
/// (zero, negative, subnormal, infinite, NaN) go to the platform's `ln`.
#[inline(always)]
fn regular(x: f64) -> bool {
    (f64::MIN_POSITIVE..=f64::MAX).contains(&x)
}

/// ln x, to within one unit in the last place.
#[inline]
pub fn ln(x: f64) -> f64 {
    if !regular(x) {
        return x.ln();
    }
    let bits = x.to_bits();
    let hi = (bits >> 32) as i64;
    let hx = hi & 0x000f_ffff;
    // 1 + f below sqrt(2): the exponent's own; above: one more, and 1 + f halved.
    let i = (hx + 0x9_5f64) & 0x10_0000;
    let k = (hi >> 20) - 1023 + (i >> 20);
    let xn = f64::from_bits((((hx | (i ^ 0x3ff0_0000)) as u64) << 32) | (bits & 0xffff_ffff));
    let f = xn - 1.0;
    let dk = k as f64;
    if (0x000f_ffff & (2 + hx)) < 3 {
        // |f| < 2^-20: two terms of the series.
        let r = f * f * (0.5 - THIRD * f);
        return dk * LN2_HI - ((r - dk * LN2_LO) - f);
    }
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG[1] + w * (LG[3] + w * LG[5]));
    let t2 = z * (LG[0] + w * (LG[2] + w * (LG[4] + w * LG[6])));
    let r = t2 + t1;
    if ((hx - 0x6_147a) | (0x6_b851 - hx)) > 0 {
        let hfsq = 0.5 * f * f;
        dk * LN2_HI - ((hfsq - (s * (hfsq + r) + dk * LN2_LO)) - f)
    } else {
        dk * LN2_HI - ((s * (f - r) - dk * LN2_LO) - f)
    }
}

/// [`ln`] of four lanes in AVX2 registers, lane for lane the scalar value to the last bit.
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn ln4(x: std::arch::x86_64::__m256d) -> std::arch::x86_64::__m256d {
    use std::arch::x86_64::*;
    let c = _mm256_set1_epi64x;
    let bits = _mm256_castpd_si256(x);
    let hi = _mm256_srli_epi64::<32>(bits);
    let hx = _mm256_and_si256(hi, c(0x000f_ffff));
    let i = _mm256_and_si256(_mm256_add_epi64(hx, c(0x9_5f64)), c(0x10_0000));
    let k = _mm256_add_epi64(
        _mm256_sub_epi64(_mm256_srli_epi64::<20>(hi), c(1023)),
        _mm256_srli_epi64::<20>(i),
    );
    let high = _mm256_or_si256(hx, _mm256_xor_si256(i, c(0x3ff0_0000)));
    let xn = _mm256_or_si256(
        _mm256_slli_epi64::<32>(high),
        _mm256_and_si256(bits, c(0xffff_ffff)),
    );
    let v = |a: f64| _mm256_set1_pd(a);
    let f = _mm256_sub_pd(_mm256_castsi256_pd(xn), v(1.0));
    // k as f64, exactly: k added to the bits of 1.5 2^52, which is then taken away.
    let magic = v(6_755_399_441_055_744.0);
    let dk = _mm256_sub_pd(
        _mm256_castsi256_pd(_mm256_add_epi64(k, _mm256_castpd_si256(magic))),
        magic,
    );
    let (add, sub, mul) = (_mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd);
    let hi_part = mul(dk, v(LN2_HI));
    let lo_part = mul(dk, v(LN2_LO));
    let near_one = mul(mul(f, f), sub(v(0.5), mul(v(THIRD), f)));
    let near_one = sub(hi_part, sub(sub(near_one, lo_part), f));
    let s = _mm256_div_pd(f, add(v(2.0), f));
    let z = mul(s, s);
    let w = mul(z, z);
    let t1 = mul(w, add(v(LG[1]), mul(w, add(v(LG[3]), mul(w, v(LG[5]))))));
    let t2 = mul(
        z,
        add(
            v(LG[0]),
            mul(w, add(v(LG[2]), mul(w, add(v(LG[4]), mul(w, v(LG[6])))))),
        ),
    );
    let r = add(t2, t1);
    let hfsq = mul(mul(v(0.5), f), f);
    let wide = sub(
        hi_part,
        sub(sub(hfsq, add(mul(s, add(hfsq, r)), lo_part)), f),
    );
    let narrow = sub(hi_part, sub(sub(mul(s, sub(f, r)), lo_part), f));
    let ij = _mm256_or_si256(
        _mm256_sub_epi64(hx, c(0x6_147a)),
        _mm256_sub_epi64(c(0x6_b851), hx),
    );
    let is_wide = _mm256_castsi256_pd(_mm256_cmpgt_epi64(ij, c(0)));
    let small = _mm256_cmpgt_epi64(
        c(3),
        _mm256_and_si256(_mm256_add_epi64(hx, c(2)), c(0x000f_ffff)),
    );
    let out = _mm256_blendv_pd(narrow, wide, is_wide);
    let out = _mm256_blendv_pd(out, near_one, _mm256_castsi256_pd(small));
    let ok = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_GE_OQ>(x, v(f64::MIN_POSITIVE)),
        _mm256_cmp_pd::<_CMP_LE_OQ>(x, v(f64::MAX)),
    );
    if _mm256_movemask_pd(ok) == 0b1111 {
        return out;
    }
    // A lane outside the method's values: the scalar function's answer for it.
    let (mut xs, mut os) = ([0.0; 4], [0.0; 4]);
    // SAFETY: four f64s each, unaligned loads and stores.
    unsafe {
        _mm256_storeu_pd(xs.as_mut_ptr(), x);
        _mm256_storeu_pd(os.as_mut_ptr(), out);
    }
    for (o, &xi) in os.iter_mut().zip(&xs) {
        if !regular(xi) {
            *o = xi.ln();
        }
    }
    // SAFETY: as above.
    unsafe { _mm256_loadu_pd(os.as_ptr()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance in units in the last place between two positive finite numbers.
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    /// Values over the barrier's range rho / d in [1, 1e12], near 1 on both sides, and across
    /// the exponent range, from a fixed generator.
    fn samples() -> Vec<f64> {
        let mut rng = hybrid_core::SplitMix64::new(7);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut v: Vec<f64> = (0..200_000).map(|_| 10f64.powf(12.0 * unit())).collect();
        v.extend((0..50_000).map(|i| 1.0 + (i as f64 - 25_000.0) * 1e-9));
        let mut rng = hybrid_core::SplitMix64::new(8);
        v.extend((0..50_000).map(|_| f64::from_bits(rng.next_u64() >> 2 | 0x0010_0000_0000_0000)));
        v.extend([
            1.0,
            2.0,
            0.5,
            std::f64::consts::E,
            std::f64::consts::SQRT_2,
            1e300,
        ]);
        v
    }

    #[test]
    fn ln_is_within_one_ulp_of_the_platform_ln() {
        let mut worst = 0;
        for x in samples() {
            let (a, b) = (ln(x), x.ln());
            if a == b {
                continue;
            }
            assert!(a.signum() == b.signum(), "ln({x:e}) = {a:e}, want {b:e}");
            worst = worst.max(ulps(a.abs(), b.abs()));
        }
        assert!(worst <= 1, "worst {worst} ulps");
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(f64::INFINITY), f64::INFINITY);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan() && ln(f64::NAN).is_nan());
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_lanes_are_the_scalar_ln_to_the_bit() {
        use std::arch::x86_64::*;
        if !std::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut v = vec![
            0.0,
            -1.0,
            f64::INFINITY,
            f64::NAN,
            1e-310,
            f64::MIN_POSITIVE,
            f64::MAX,
        ];
        v.extend(samples());
        for chunk in v.chunks_exact(4) {
            let mut out = [0.0; 4];
            // SAFETY: AVX2 is present; four f64s each.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), ln4(_mm256_loadu_pd(chunk.as_ptr()))) };
            for (o, &x) in out.iter().zip(chunk) {
                assert_eq!(o.to_bits(), ln(x).to_bits(), "ln({x:e})");
            }
        }
    }
}
