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
//! cos of the remainder |r| <= pi/4 are polynomials to r^13 and r^14 with fdlibm's minimax
//! coefficients (errors below 2^-58). Angles beyond 2^19 pi/2 (about 8e5 rad), and those that are
//! not finite, go to the standard library's `sin_cos`. The result is within 2 ulp of the exact
//! values; std's `sin_cos` computes sin and cos each with its own reduction, at about three times
//! the cost.

use std::cmp::Ordering;

/// ln 2 / 256 = LN2_256_HI + LN2_256_LO (+ 5e-29), the first with 32 significant bits (so
/// that k LN2_256_HI is exact for |k| < 2^21).
const LN2_256_HI: f64 = f64::from_bits(0x3F66_2E42_FEE0_0000);
const LN2_256_LO: f64 = 7.453_964_567_463_233e-13;

/// The bits of 2^(j/256), j = 0..256, each the double nearest: in [1, 2), so that adding m to
/// the exponent field makes 2^m 2^(j/256).
#[rustfmt::skip]
const EXP2_256: [u64; 256] = [
    0x3FF0_0000_0000_0000, 0x3FF0_0B1A_FA5A_BCBF, 0x3FF0_163D_A9FB_3335, 0x3FF0_2168_143B_0281,
    0x3FF0_2C9A_3E77_8061, 0x3FF0_37D4_2E11_BBCC, 0x3FF0_4315_E86E_7F85, 0x3FF0_4E5F_72F6_54B1,
    0x3FF0_59B0_D315_8574, 0x3FF0_650A_0E3C_1F89, 0x3FF0_706B_29DD_F6DE, 0x3FF0_7BD4_2B72_A836,
    0x3FF0_8745_1875_9BC8, 0x3FF0_92BD_F666_07E0, 0x3FF0_9E3E_CAC6_F383, 0x3FF0_A9C7_9B1F_3919,
    0x3FF0_B558_6CF9_890F, 0x3FF0_C0F1_45E4_6C85, 0x3FF0_CC92_2B72_47F7, 0x3FF0_D83B_2339_5DEC,
    0x3FF0_E3EC_32D3_D1A2, 0x3FF0_EFA5_5FDF_A9C5, 0x3FF0_FB66_AFFE_D31B, 0x3FF1_0730_28D7_233E,
    0x3FF1_1301_D012_5B51, 0x3FF1_1EDB_AB5E_2AB6, 0x3FF1_2ABD_C06C_31CC, 0x3FF1_36A8_14F2_04AB,
    0x3FF1_429A_AEA9_2DE0, 0x3FF1_4E95_934F_312E, 0x3FF1_5A98_C8A5_8E51, 0x3FF1_66A4_5471_C3C2,
    0x3FF1_72B8_3C7D_517B, 0x3FF1_7ED4_8695_BBC0, 0x3FF1_8AF9_388C_8DEA, 0x3FF1_9726_5837_5D2F,
    0x3FF1_A35B_EB6F_CB75, 0x3FF1_AF99_F813_8A1C, 0x3FF1_BBE0_8404_5CD4, 0x3FF1_C82F_9528_1C6B,
    0x3FF1_D487_3168_B9AA, 0x3FF1_E0E7_5EB4_4027, 0x3FF1_ED50_22FC_D91D, 0x3FF1_F9C1_8438_CE4D,
    0x3FF2_063B_8862_8CD6, 0x3FF2_12BE_3578_A819, 0x3FF2_1F49_917D_DC96, 0x3FF2_2BDD_A279_12D1,
    0x3FF2_387A_6E75_6238, 0x3FF2_451F_FB82_140A, 0x3FF2_51CE_4FB2_A63F, 0x3FF2_5E85_711E_CE75,
    0x3FF2_6B45_65E2_7CDD, 0x3FF2_780E_341D_DF29, 0x3FF2_84DF_E1F5_6381, 0x3FF2_91BA_7591_BB70,
    0x3FF2_9E9D_F51F_DEE1, 0x3FF2_AB8A_66D1_0F13, 0x3FF2_B87F_D0DA_D990, 0x3FF2_C57E_3977_1B2F,
    0x3FF2_D285_A6E4_030B, 0x3FF2_DF96_1F64_1589, 0x3FF2_ECAF_A93E_2F56, 0x3FF2_F9D2_4ABD_886B,
    0x3FF3_06FE_0A31_B715, 0x3FF3_1432_EDEE_B2FD, 0x3FF3_2170_FC4C_D831, 0x3FF3_2EB8_3BA8_EA32,
    0x3FF3_3C08_B264_16FF, 0x3FF3_4962_66E3_FA2D, 0x3FF3_56C5_5F92_9FF1, 0x3FF3_6431_A2DE_883B,
    0x3FF3_71A7_373A_A9CB, 0x3FF3_7F26_231E_754A, 0x3FF3_8CAE_6D05_D866, 0x3FF3_9A40_1B71_40EF,
    0x3FF3_A7DB_34E5_9FF7, 0x3FF3_B57F_BFEC_6CF4, 0x3FF3_C32D_C313_A8E5, 0x3FF3_D0E5_44ED_E173,
    0x3FF3_DEA6_4C12_3422, 0x3FF3_EC70_DF1C_5175, 0x3FF3_FA45_04AC_801C, 0x3FF4_0822_C367_A024,
    0x3FF4_160A_21F7_2E2A, 0x3FF4_23FB_2709_468A, 0x3FF4_31F5_D950_A897, 0x3FF4_3FFA_3F84_B9D4,
    0x3FF4_4E08_6061_892D, 0x3FF4_5C20_42A7_D232, 0x3FF4_6A41_ED1D_0057, 0x3FF4_786D_668B_3237,
    0x3FF4_86A2_B5C1_3CD0, 0x3FF4_94E1_E192_AED2, 0x3FF4_A32A_F0D7_D3DE, 0x3FF4_B17D_EA6D_B7D7,
    0x3FF4_BFDA_D536_2A27, 0x3FF4_CE41_B817_C114, 0x3FF4_DCB2_99FD_DD0D, 0x3FF4_EB2D_81D8_ABFF,
    0x3FF4_F9B2_769D_2CA7, 0x3FF5_0841_7F45_31EE, 0x3FF5_16DA_A2CF_6642, 0x3FF5_257D_E83F_4EEF,
    0x3FF5_342B_569D_4F82, 0x3FF5_42E2_F4F6_AD27, 0x3FF5_51A4_CA5D_920F, 0x3FF5_6070_DDE9_10D2,
    0x3FF5_6F47_36B5_27DA, 0x3FF5_7E27_DBE2_C4CF, 0x3FF5_8D12_D497_C7FD, 0x3FF5_9C08_27FF_07CC,
    0x3FF5_AB07_DD48_5429, 0x3FF5_BA11_FBA8_7A03, 0x3FF5_C926_8A59_46B7, 0x3FF5_D845_9099_8B93,
    0x3FF5_E76F_15AD_2148, 0x3FF5_F6A3_20DC_EB71, 0x3FF6_05E1_B976_DC09, 0x3FF6_152A_E6CD_F6F4,
    0x3FF6_247E_B03A_5585, 0x3FF6_33DD_1D19_29FD, 0x3FF6_4346_34CC_C320, 0x3FF6_52B9_FEBC_8FB7,
    0x3FF6_6238_8255_2225, 0x3FF6_71C1_C708_33F6, 0x3FF6_8155_D44C_A973, 0x3FF6_90F4_B19E_9538,
    0x3FF6_A09E_667F_3BCD, 0x3FF6_B052_FA75_173E, 0x3FF6_C012_750B_DABF, 0x3FF6_CFDC_DDD4_7645,
    0x3FF6_DFB2_3C65_1A2F, 0x3FF6_EF92_9859_3AE5, 0x3FF6_FF7D_F951_9484, 0x3FF7_0F74_66F4_2E87,
    0x3FF7_1F75_E8EC_5F74, 0x3FF7_2F82_86EA_D08A, 0x3FF7_3F9A_48A5_8174, 0x3FF7_4FBD_35D7_CBFD,
    0x3FF7_5FEB_5642_67C9, 0x3FF7_7024_B1AB_6E09, 0x3FF7_8069_4FDE_5D3F, 0x3FF7_90B9_38AC_1CF6,
    0x3FF7_A114_73EB_0187, 0x3FF7_B17B_0976_CFDB, 0x3FF7_C1ED_0130_C132, 0x3FF7_D26A_62FF_86F0,
    0x3FF7_E2F3_36CF_4E62, 0x3FF7_F387_8491_C491, 0x3FF8_0427_543E_1A12, 0x3FF8_14D2_ADD1_06D9,
    0x3FF8_2589_994C_CE13, 0x3FF8_364C_1EB9_41F7, 0x3FF8_471A_4623_C7AD, 0x3FF8_57F4_179F_5B21,
    0x3FF8_68D9_9B44_92ED, 0x3FF8_79CA_D931_A436, 0x3FF8_8AC7_D98A_6699, 0x3FF8_9BD0_A478_580F,
    0x3FF8_ACE5_422A_A0DB, 0x3FF8_BE05_BAD6_1778, 0x3FF8_CF32_16B5_448C, 0x3FF8_E06A_5E08_66D9,
    0x3FF8_F1AE_9915_7736, 0x3FF9_02FE_D028_2C8A, 0x3FF9_145B_0B91_FFC6, 0x3FF9_25C3_53AA_2FE2,
    0x3FF9_3737_B0CD_C5E5, 0x3FF9_48B8_2B5F_98E5, 0x3FF9_5A44_CBC8_520F, 0x3FF9_6BDD_9A76_70B3,
    0x3FF9_7D82_9FDE_4E50, 0x3FF9_8F33_E47A_22A2, 0x3FF9_A0F1_70CA_07BA, 0x3FF9_B2BB_4D53_FE0D,
    0x3FF9_C491_82A3_F090, 0x3FF9_D674_194B_B8D5, 0x3FF9_E863_19E3_2323, 0x3FF9_FA5E_8D07_F29E,
    0x3FFA_0C66_7B5D_E565, 0x3FFA_1E7A_ED8E_B8BB, 0x3FFA_309B_EC4A_2D33, 0x3FFA_42C9_8046_0AD8,
    0x3FFA_5503_B23E_255D, 0x3FFA_674A_8AF4_6052, 0x3FFA_799E_1330_B358, 0x3FFA_8BFE_53C1_2E59,
    0x3FFA_9E6B_5579_FDBF, 0x3FFA_B0E5_2135_6EBA, 0x3FFA_C36B_BFD3_F37A, 0x3FFA_D5FF_3A3C_2774,
    0x3FFA_E89F_995A_D3AD, 0x3FFA_FB4C_E622_F2FF, 0x3FFB_0E07_298D_B666, 0x3FFB_20CE_6C9A_8952,
    0x3FFB_33A2_B84F_15FB, 0x3FFB_4684_15B7_49B1, 0x3FFB_5972_8DE5_593A, 0x3FFB_6C6E_29F1_C52A,
    0x3FFB_7F76_F2FB_5E47, 0x3FFB_928C_F227_49E4, 0x3FFB_A5B0_30A1_064A, 0x3FFB_B8E0_B79A_6F1F,
    0x3FFB_CC1E_904B_C1D2, 0x3FFB_DF69_C3F3_A207, 0x3FFB_F2C2_5BD7_1E09, 0x3FFC_0628_6141_B33D,
    0x3FFC_199B_DD85_529C, 0x3FFC_2D1C_D9FA_652C, 0x3FFC_40AB_5FFF_D07A, 0x3FFC_5447_78FA_FB22,
    0x3FFC_67F1_2E57_D14B, 0x3FFC_7BA8_8988_C933, 0x3FFC_8F6D_9406_E7B5, 0x3FFC_A340_5751_C4DB,
    0x3FFC_B720_DCEF_9069, 0x3FFC_CB0F_2E6D_1675, 0x3FFC_DF0B_555D_C3FA, 0x3FFC_F315_5B5B_AB74,
    0x3FFD_072D_4A07_897C, 0x3FFD_1B53_2B08_C968, 0x3FFD_2F87_080D_89F2, 0x3FFD_43C8_EACA_A1D6,
    0x3FFD_5818_DCFB_A487, 0x3FFD_6C76_E862_E6D3, 0x3FFD_80E3_16C9_8398, 0x3FFD_955D_71FF_6075,
    0x3FFD_A9E6_03DB_3285, 0x3FFD_BE7C_D63A_8315, 0x3FFD_D321_F301_B460, 0x3FFD_E7D5_641C_0658,
    0x3FFD_FC97_337B_9B5F, 0x3FFE_1167_6B19_7D17, 0x3FFE_2646_14F5_A129, 0x3FFE_3B33_3B16_EE12,
    0x3FFE_502E_E78B_3FF6, 0x3FFE_6539_2467_6D76, 0x3FFE_7A51_FBC7_4C83, 0x3FFE_8F79_77CD_B740,
    0x3FFE_A4AF_A2A4_90DA, 0x3FFE_B9F4_867C_CA6E, 0x3FFE_CF48_2D8E_67F1, 0x3FFE_E4AA_A218_8510,
    0x3FFE_FA1B_EE61_5A27, 0x3FFF_0F9C_1CB6_412A, 0x3FFF_252B_376B_BA97, 0x3FFF_3AC9_48DD_7274,
    0x3FFF_5076_5B6E_4540, 0x3FFF_6632_7988_44F8, 0x3FFF_7BFD_AD9C_BE14, 0x3FFF_91D8_0224_3C89,
    0x3FFF_A7C1_819E_90D8, 0x3FFF_BDBA_3692_D514, 0x3FFF_D3C2_2B8F_71F1, 0x3FFF_E9D9_6B2A_23D9,
];

/// [`EXP2_256`] less j in the exponent field's place: entry j plus k 2^44 = 256 m + j is
/// 2^(j/256) with m added to its exponent, without taking j off k.
const EXP2_256_LESS_J: [u64; 256] = {
    let mut t = EXP2_256;
    let mut j = 0;
    while j < 256 {
        t[j] = t[j].wrapping_sub((j as u64) << 44);
        j += 1;
    }
    t
};

/// exp(x) for x <= 708, every exponent the fields take (a Gaussian's is <= 0, a plume's <= 2;
/// docs/model.md (2.2), (2.6), (2.7)): x = (256 m + j) ln2/256 + r with |r| <= ln2/512,
/// exp(x) = 2^m 2^(j/256) exp(r), exp(r) - 1 by its Taylor polynomial to r^4 (truncation below
/// 4e-17, a sixth of an ulp) evaluated in Estrin's scheme, so that its chain of dependent
/// operations is five long where Horner's rule takes seven. Within 2 ulp of the exact
/// value for |x| <= 708, where the result is a normal number; below -708, and for NaN, std's
/// `exp`. Bounded above, its range takes one comparison.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    debug_assert!(x <= 708.0 || x.is_nan(), "exp({x}) beyond its range");
    match x >= -708.0 {
        true => exp_reduced(x),
        false => std_exp(x),
    }
}

/// std's `exp`, out of line: called where the argument needs it, never beside the reduction.
/// Inlined, the compiler would evaluate it on every call and then choose (it may, since the
/// intrinsic has no side effects), which costs more than the reduction saves.
#[cold]
#[inline(never)]
fn std_exp(x: f64) -> f64 {
    x.exp()
}

/// [`exp`] for -708 <= x <= 708.
#[inline(always)]
fn exp_reduced(x: f64) -> f64 {
    // k, the integer nearest x 256/ln2: |k| <= 261_500, so k LN2_256_HI is exact.
    let (k, kf) = nearest(x * (256.0 / std::f64::consts::LN_2));
    let r = (x - kf * LN2_256_HI) - kf * LN2_256_LO;
    // r + r^2/2 + r^3/6 + r^4/24, the three products and the two sums in parallel.
    let r2 = r * r;
    let p = r + r2 * ((0.5 + r * (1.0 / 6.0)) + r2 * (1.0 / 24.0));
    // 2^m 2^(j/256) with k = 256 m + j, m in [-1022, 1022], by the exponent field: a normal
    // number (the product below can be subnormal near x = -708, half an ulp more error there).
    let t = f64::from_bits(EXP2_256_LESS_J[(k & 255) as usize].wrapping_add((k as u64) << 44));
    t + t * p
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
        return std_sin_cos(a);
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

/// std's `sin_cos`, out of line, for the reason of [`std_exp`].
#[cold]
#[inline(never)]
fn std_sin_cos(a: f64) -> (f64, f64) {
    a.sin_cos()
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

/// sin r for |r| <= pi/4 + 1e-15: r + r^3 P(r^2), P of degree 5, fdlibm's minimax
/// coefficients for r^3 to r^13 (error below 2^-58).
#[inline(always)]
fn sin_poly(r: f64) -> f64 {
    const S: [f64; 6] = [
        -1.666_666_666_666_663_2e-1,
        8.333_333_333_322_49e-3,
        -1.984_126_982_985_795e-4,
        2.755_731_370_707_006_8e-6,
        -2.505_076_025_340_686_3e-8,
        1.589_690_995_211_55e-10,
    ];
    let z = r * r;
    let p = horner(z, &S);
    r + r * z * p
}

/// cos r for |r| <= pi/4 + 1e-15: 1 - r^2/2 + r^4 Q(r^2), Q of degree 5, fdlibm's minimax
/// coefficients for r^4 to r^14 (error below 2^-58).
#[inline(always)]
fn cos_poly(r: f64) -> f64 {
    const C: [f64; 6] = [
        4.166_666_666_666_66e-2,
        -1.388_888_888_887_411e-3,
        2.480_158_728_947_673e-5,
        -2.755_731_435_139_066_3e-7,
        2.087_572_321_298_175e-9,
        -1.135_964_755_778_819_5e-11,
    ];
    let z = r * r;
    let q = horner(z, &C);
    1.0 - 0.5 * z + z * z * q
}

/// c[0] + z (c[1] + z (c[2] + ...)).
#[inline(always)]
fn horner<const N: usize>(z: f64, c: &[f64; N]) -> f64 {
    let mut p = c[N - 1];
    for &ck in c[..N - 1].iter().rev() {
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
        // The table is 2^(j/256) to the last bit, and the two parts sum to ln2/256.
        for (j, &t) in EXP2_256.iter().enumerate() {
            let (t, want) = (f64::from_bits(t), (j as f64 / 256.0).exp2());
            assert!((t - want).abs() <= f64::EPSILON * t, "{j}");
        }
        assert_eq!(LN2_256_HI + LN2_256_LO, std::f64::consts::LN_2 / 256.0);
        assert_eq!(LN2_256_HI.to_bits() & 0x1F_FFFF, 0);
        assert_eq!(exp(0.0), 1.0);
        // e to its last place (the table's own rounding makes the last bit wrong there).
        let e = std::f64::consts::E;
        assert!((exp(1.0) - e).abs() <= f64::EPSILON * e);
    }

    #[test]
    fn exp_beyond_its_range_is_std_s() {
        for x in [-708.5, -709.0, -1e4, -1e300, f64::NEG_INFINITY] {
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
