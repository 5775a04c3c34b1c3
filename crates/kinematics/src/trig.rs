//! Sines and cosines of all joint values at once.
//!
//! Forward kinematics needs `sin q_i` and `cos q_i` of every revolute joint;
//! a call of the C library's `sincos` per joint brings each its own range
//! reduction and branches, on the sweep's hottest path. Here the joint
//! values go through one branch-free pass in lanes, which the compiler
//! turns into vector instructions: a Cody–Waite reduction by π/2 with a
//! three-part constant (exact for |x| < 2²⁰·π/2), then fdlibm's
//! `__kernel_sin` and `__kernel_cos` polynomials on [−π/4, π/4] and the
//! quadrant's signs. Lanes outside [`REDUCED_RANGE`] or not finite take
//! `f64::sin_cos`. Within the range the results differ from `f64::sin_cos`
//! by at most half an ulp of 1 (1.1e-16) on 200,000 seeded values in
//! [−20, 20], 20,000 spread over ±1e5 and the quadrant boundaries (the test
//! allows 2 ulp). What it saves per forward kinematics call is measured by
//! the kinematics bench (`docs/benchmarks.md`).

/// Largest |x| (rad) reduced in lanes; beyond it (and for non-finite x)
/// `f64::sin_cos` is used.
pub(crate) const REDUCED_RANGE: f64 = 1.0e5;

use crate::model::MAX_DOF;

// The constants are fdlibm's, as bit patterns. π/2 in three parts
// (pio2_1, pio2_2 and pio2_2t), the first two of 33 significant bits, so
// that n · PIO2_1 and n · PIO2_2 are exact for |n| < 2²⁰.
const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
const PIO2_2T: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);

// 1.5 · 2⁵²: adding it rounds a double of magnitude < 2⁵¹ to an integer,
// whose low bits then sit in the low bits of the sum's mantissa.
const ROUND: f64 = 6_755_399_441_055_744.0;

const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);

const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);

/// Lanes computed together; divides [`MAX_DOF`].
const LANES: usize = 4;
const _: () = assert!(MAX_DOF.is_multiple_of(LANES));

/// `(sin x_i, cos x_i)` of every value of `x` (at most [`MAX_DOF`]) into
/// the first `x.len()` entries of `sin` and `cos`; the entries past them up
/// to the next multiple of four get those of 0.
#[inline]
pub(crate) fn sin_cos_all(x: &[f64], sin: &mut [f64; MAX_DOF], cos: &mut [f64; MAX_DOF]) {
    let n = x.len();
    assert!(n <= MAX_DOF, "more than MAX_DOF values");
    for chunk in 0..n.div_ceil(LANES) {
        let at = chunk * LANES;
        // Fixed-size moves only: a copy of a variable length was a call to
        // `memcpy`.
        let mut lane = [0.0; LANES];
        for (k, v) in lane.iter_mut().enumerate() {
            if at + k < n {
                *v = x[at + k];
            }
        }
        let (s, c) = sin_cos_lanes(&lane);
        sin[at..at + LANES].copy_from_slice(&s);
        cos[at..at + LANES].copy_from_slice(&c);
    }
    // Rare: values out of the reduced range are redone one by one.
    for k in 0..n {
        if !x[k].is_finite() || x[k].abs() > REDUCED_RANGE {
            (sin[k], cos[k]) = x[k].sin_cos();
        }
    }
}

/// One pass over a group of lanes; lanes out of [`REDUCED_RANGE`] give
/// meaningless values (the caller redoes them).
#[inline(always)]
fn sin_cos_lanes(x: &[f64; LANES]) -> ([f64; LANES], [f64; LANES]) {
    let mut sin = [0.0; LANES];
    let mut cos = [0.0; LANES];
    for k in 0..LANES {
        let v = x[k];
        // Nearest multiple n of π/2, and the quadrant n mod 4.
        let t = v * std::f64::consts::FRAC_2_PI + ROUND;
        let quadrant = t.to_bits() & 3;
        let n = t - ROUND;
        let r = ((v - n * PIO2_1) - n * PIO2_2) - n * PIO2_2T;
        let z = r * r;
        // fdlibm __kernel_sin (no tail).
        let ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        let s = r + z * r * (S1 + z * ps);
        // fdlibm __kernel_cos (no tail), with its correction for 1 − z/2.
        let pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        let c = w + (((1.0 - w) - hz) + z * pc);
        // Quadrant 1: (c, −s); 2: (−s, −c); 3: (−c, s).
        let swap = quadrant & 1 != 0;
        let (a, b) = if swap { (c, s) } else { (s, c) };
        let neg_sin = quadrant & 2 != 0;
        let neg_cos = (quadrant + 1) & 2 != 0;
        sin[k] = if neg_sin { -a } else { a };
        cos[k] = if neg_cos { -b } else { b };
    }
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulp_of_one_diff(a: f64, b: f64) -> f64 {
        (a - b).abs() / f64::EPSILON
    }

    #[test]
    fn agrees_with_the_library_within_two_ulp_of_one() {
        // A seeded walk over [-20, 20] plus the quadrant boundaries.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut xs: Vec<f64> = (0..200_000)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0
            })
            .collect();
        for k in -16..=16 {
            let b = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([b, b.next_up(), b.next_down(), b + 1e-9, b - 1e-9]);
        }
        xs.extend([0.0, -0.0, 5e-324, 2.0 * std::f64::consts::PI, 9.9e4]);
        // And across the whole reduced range (continuous joints).
        xs.extend((0..20_000).map(|i| (i as f64 - 10_000.0) * 9.999_37 + 0.123));
        let mut worst: f64 = 0.0;
        // Groups of 7 and 12 values: a partial last group of lanes, and all.
        for size in [7, MAX_DOF] {
            for part in xs.chunks(size) {
                let (mut s, mut c) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
                sin_cos_all(part, &mut s, &mut c);
                for (i, &x) in part.iter().enumerate() {
                    let (es, ec) = x.sin_cos();
                    worst = worst
                        .max(ulp_of_one_diff(s[i], es))
                        .max(ulp_of_one_diff(c[i], ec));
                }
            }
        }
        println!("worst difference from f64::sin_cos: {worst} ulp of 1");
        assert!(worst <= 2.0, "worst difference {worst} ulp of 1");
        // Tiny arguments: sin x = x, cos x = 1.
        let (mut s, mut c) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        sin_cos_all(&[1e-300, -3e-200], &mut s, &mut c);
        assert_eq!(s[..2], [1e-300, -3e-200]);
        assert_eq!(c[..2], [1.0, 1.0]);
    }

    #[test]
    fn out_of_range_and_non_finite_values_take_the_library() {
        let xs = [1.0e6, -3.0e9, f64::INFINITY, f64::NAN, -1.0e5 - 1.0];
        let (mut s, mut c) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        sin_cos_all(&xs, &mut s, &mut c);
        for (i, &x) in xs.iter().enumerate() {
            let (es, ec) = x.sin_cos();
            assert!(s[i].to_bits() == es.to_bits() || (s[i].is_nan() && es.is_nan()));
            assert!(c[i].to_bits() == ec.to_bits() || (c[i].is_nan() && ec.is_nan()));
        }
    }
}
