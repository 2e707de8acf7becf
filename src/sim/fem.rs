//! Linear tetrahedra and the rotation of a deformation gradient.
//!
//! [`Element`] is a mesh tet's rest data (corner nodes, shape-function gradients
//! g_i = ∇N_i from the inverse of [X_1 - X_0, X_2 - X_0, X_3 - X_0], volume), used for
//! display and strain views; the integrator's elements are in `cell`. [`extract_rotation`]
//! is the polar rotation every corotational point uses ([`extract_rotations`] runs it on
//! the step's points four side by side, with the same bits), and [`lame`] the Lamé
//! parameters.
#![allow(non_snake_case)] // F, R, Dm_inv: the notation of the derivation

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Lamé parameters from Young's modulus and Poisson ratio.
pub fn lame(young_modulus_pa: f64, poisson_ratio: f64) -> (f64, f64) {
    let mu = young_modulus_pa / (2.0 * (1.0 + poisson_ratio));
    let lambda =
        young_modulus_pa * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio));
    (mu, lambda)
}

/// Rest data of one tet.
#[derive(Clone, Debug)]
pub struct Element {
    /// Corner node indices.
    pub nodes: [usize; 4],
    /// Shape-function gradients g_0..g_3 (1/m).
    pub grads: [Vector3<f64>; 4],
    /// Rest volume (m³).
    pub volume: f64,
    /// Rest corner positions (m).
    pub rest: [Vector3<f64>; 4],
}

impl Element {
    /// Precomputes the rest data of a positively oriented tet.
    pub fn new(nodes: [usize; 4], positions: &[Vector3<f64>]) -> Self {
        let rest = nodes.map(|i| positions[i]);
        let Dm = Matrix3::from_columns(&[rest[1] - rest[0], rest[2] - rest[0], rest[3] - rest[0]]);
        let volume = Dm.determinant() / 6.0;
        let Dm_inv = Dm.try_inverse().unwrap_or_else(Matrix3::zeros);
        let g1 = Dm_inv.row(0).transpose();
        let g2 = Dm_inv.row(1).transpose();
        let g3 = Dm_inv.row(2).transpose();
        let grads = [-(g1 + g2 + g3), g1, g2, g3];
        Self {
            nodes,
            grads,
            volume,
            rest,
        }
    }

    /// Deformation gradient F = Σ x_i ⊗ g_i at the given positions.
    pub fn deformation_gradient(&self, x: &[Vector3<f64>]) -> Matrix3<f64> {
        let mut F = Matrix3::zeros();
        for k in 0..4 {
            F += x[self.nodes[k]] * self.grads[k].transpose();
        }
        F
    }
}

/// Rotation of the polar decomposition of `F`, by the iteration of Müller et al. (2016),
/// "A Robust Method to Extract the Rotational Part of Deformations", warm-started from `q`.
/// It returns a proper rotation even for inverted or degenerate `F`.
pub fn extract_rotation(F: &Matrix3<f64>, q: &mut UnitQuaternion<f64>, max_iter: usize) {
    for _ in 0..max_iter {
        let R = q.to_rotation_matrix();
        let R = R.matrix();
        let mut num = Vector3::zeros();
        let mut den = 0.0;
        for c in 0..3 {
            num += R.column(c).cross(&F.column(c));
            den += R.column(c).dot(&F.column(c));
        }
        let omega = num / (den.abs() + 1e-9 * F.norm() + 1e-300);
        let w = omega.norm();
        if w < 1e-9 {
            break; // 1e-9 rad: far below anything the solver resolves
        }
        if w < 0.1 {
            // exp(ω/2) to first order: no trigonometry on the common, warm-started path.
            let dq = nalgebra::Quaternion::new(0.0, 0.5 * omega.x, 0.5 * omega.y, 0.5 * omega.z)
                * q.into_inner();
            *q = UnitQuaternion::from_quaternion(q.into_inner() + dq);
        } else {
            *q = UnitQuaternion::from_scaled_axis(omega) * *q;
            q.renormalize_fast();
        }
    }
}

/// How many polar rotations [`extract_rotations`] iterates side by side.
const LANES: usize = 4;

/// [`extract_rotation`] of each `fs[p]`, warm-started from and written to `qs[p]`, with the
/// same floating-point results, bit for bit: the common path runs four points side by
/// side (independent chains the CPU overlaps and the compiler vectorises), each lane doing
/// nalgebra's operations in nalgebra's order; a lane that needs the large-turn update takes
/// it through nalgebra itself. On an x86-64 CPU with AVX2 the same code runs compiled for
/// it (four f64 lanes instead of two); Rust never fuses a multiply and an add, so the
/// results are the same on either path.
pub fn extract_rotations(fs: &[Matrix3<f64>], qs: &mut [UnitQuaternion<f64>], max_iter: usize) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { extract_rotations_avx2(fs, qs, max_iter) };
        return;
    }
    extract_rotations_portable(fs, qs, max_iter);
}

/// [`extract_rotations_portable`] compiled for AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn extract_rotations_avx2(
    fs: &[Matrix3<f64>],
    qs: &mut [UnitQuaternion<f64>],
    max_iter: usize,
) {
    extract_rotations_portable(fs, qs, max_iter);
}

/// [`extract_rotations`] for any CPU the build targets.
#[inline(always)]
fn extract_rotations_portable(
    fs: &[Matrix3<f64>],
    qs: &mut [UnitQuaternion<f64>],
    max_iter: usize,
) {
    let mut f_chunks = fs.chunks_exact(LANES);
    let mut q_chunks = qs.chunks_exact_mut(LANES);
    for (f, q) in (&mut f_chunks).zip(&mut q_chunks) {
        let f: &[Matrix3<f64>; LANES] = f.try_into().expect("a chunk of LANES");
        let q: &mut [UnitQuaternion<f64>; LANES] = q.try_into().expect("a chunk of LANES");
        extract_lanes(f, q, max_iter);
    }
    for (f, q) in f_chunks.remainder().iter().zip(q_chunks.into_remainder()) {
        extract_rotation(f, q, max_iter);
    }
}

/// [`extract_rotation`] on [`LANES`] points at once (see [`extract_rotations`]). The
/// comments name the nalgebra call each expression reproduces.
#[inline(always)]
fn extract_lanes(
    fs: &[Matrix3<f64>; LANES],
    qs: &mut [UnitQuaternion<f64>; LANES],
    max_iter: usize,
) {
    // Quaternion coordinates (i, j, k, w) by lane, and F column-major by lane.
    let mut q: [[f64; LANES]; 4] =
        std::array::from_fn(|c| std::array::from_fn(|l| qs[l].coords[c]));
    let f: [[f64; LANES]; 9] =
        std::array::from_fn(|e| std::array::from_fn(|l| fs[l].as_slice()[e]));
    // F.norm(): Σ over columns of the column's 3-term dot product, from zero.
    let f_norm: [f64; LANES] = std::array::from_fn(|l| {
        let mut sq = 0.0;
        for c in 0..3 {
            let (a, b, d) = (f[3 * c][l], f[3 * c + 1][l], f[3 * c + 2][l]);
            sq += a * a + b * b + d * d;
        }
        f64::sqrt(sq)
    });
    let mut active = [true; LANES];
    for _ in 0..max_iter {
        let (omega, w) = lanes_step(&q, &f, &f_norm);
        let small = lanes_small_update(&q, &omega);
        for l in 0..LANES {
            if !active[l] {
                continue;
            }
            if w[l] < 1e-9 {
                active[l] = false;
            } else if w[l] < 0.1 {
                for (qc, sc) in q.iter_mut().zip(&small) {
                    qc[l] = sc[l];
                }
            } else {
                let mut ql = lane_quaternion(&q, l);
                ql = UnitQuaternion::from_scaled_axis(Vector3::new(
                    omega[0][l],
                    omega[1][l],
                    omega[2][l],
                )) * ql;
                ql.renormalize_fast();
                for (qc, v) in q.iter_mut().zip(ql.coords.iter()) {
                    qc[l] = *v;
                }
            }
        }
        if !active.contains(&true) {
            break;
        }
    }
    for (l, out) in qs.iter_mut().enumerate() {
        *out = lane_quaternion(&q, l);
    }
}

/// Lane `l`'s quaternion, taken as the unit quaternion it is (no renormalisation).
fn lane_quaternion(q: &[[f64; LANES]; 4], l: usize) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
        q[3][l], q[0][l], q[1][l], q[2][l],
    ))
}

/// One iteration's correction ω = Σ_c R_c × F_c / (|Σ_c R_c · F_c| + 1e-9 ‖F‖ + 1e-300)
/// and its norm, per lane.
#[inline(always)]
fn lanes_step(
    q: &[[f64; LANES]; 4],
    f: &[[f64; LANES]; 9],
    f_norm: &[f64; LANES],
) -> ([[f64; LANES]; 3], [f64; LANES]) {
    let mut omega = [[0.0; LANES]; 3];
    let mut norm = [0.0; LANES];
    for l in 0..LANES {
        let (i, j, k, w) = (q[0][l], q[1][l], q[2][l], q[3][l]);
        // UnitQuaternion::to_rotation_matrix.
        let (ww, ii, jj, kk) = (w * w, i * i, j * j, k * k);
        let ij = i * j * 2.0;
        let wk = w * k * 2.0;
        let wj = w * j * 2.0;
        let ik = i * k * 2.0;
        let jk = j * k * 2.0;
        let wi = w * i * 2.0;
        // Column-major, as R.column(c) reads it.
        let r = [
            ww + ii - jj - kk,
            wk + ij,
            ik - wj,
            ij - wk,
            ww - ii + jj - kk,
            wi + jk,
            wj + ik,
            jk - wi,
            ww - ii - jj + kk,
        ];
        let mut num = [0.0; 3];
        let mut den = 0.0;
        for c in 0..3 {
            let (ax, ay, az) = (r[3 * c], r[3 * c + 1], r[3 * c + 2]);
            let (bx, by, bz) = (f[3 * c][l], f[3 * c + 1][l], f[3 * c + 2][l]);
            // Vector3::cross and Vector3::dot.
            num[0] += ay * bz - az * by;
            num[1] += az * bx - ax * bz;
            num[2] += ax * by - ay * bx;
            den += ax * bx + ay * by + az * bz;
        }
        let scale = den.abs() + 1e-9 * f_norm[l] + 1e-300;
        let o = [num[0] / scale, num[1] / scale, num[2] / scale];
        // Vector3::norm: the dot product added to zero.
        let mut sq = 0.0;
        sq += o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
        norm[l] = f64::sqrt(sq);
        for c in 0..3 {
            omega[c][l] = o[c];
        }
    }
    (omega, norm)
}

/// The small-turn update q ← normalize(q + (0, ω/2) q) of every lane.
#[inline(always)]
fn lanes_small_update(q: &[[f64; LANES]; 4], omega: &[[f64; LANES]; 3]) -> [[f64; LANES]; 4] {
    let mut out = [[0.0; LANES]; 4];
    for l in 0..LANES {
        let (qi, qj, qk, qw) = (q[0][l], q[1][l], q[2][l], q[3][l]);
        let (si, sj, sk, sw) = (0.5 * omega[0][l], 0.5 * omega[1][l], 0.5 * omega[2][l], 0.0);
        // Quaternion * Quaternion, with s the left factor.
        let dw = sw * qw - si * qi - sj * qj - sk * qk;
        let di = sw * qi + si * qw + sj * qk - sk * qj;
        let dj = sw * qj - si * qk + sj * qw + sk * qi;
        let dk = sw * qk + si * qj - sj * qi + sk * qw;
        let (ni, nj, nk, nw) = (qi + di, qj + dj, qk + dk, qw + dw);
        // Unit::new_normalize: the 4-term dot product as nalgebra pairs it, added to zero.
        let mut a = ni * ni;
        let mut b = nj * nj;
        a += nk * nk;
        b += nw * nw;
        let mut sq = 0.0;
        sq += a + b;
        let n = f64::sqrt(sq);
        out[0][l] = ni / n;
        out[1][l] = nj / n;
        out[2][l] = nk / n;
        out[3][l] = nw / n;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn rotation_of(F: &Matrix3<f64>) -> Matrix3<f64> {
        let mut q = UnitQuaternion::identity();
        extract_rotation(F, &mut q, 100);
        *q.to_rotation_matrix().matrix()
    }

    /// The side-by-side extraction gives nalgebra's results bit for bit: warm starts near
    /// and far from the answer (the large-turn path), stops before the cap, a degenerate F,
    /// and a remainder that is not a whole chunk.
    #[test]
    fn side_by_side_rotations_are_bit_identical() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for &(spread, turn) in &[(0.02, 0.01), (0.3, 0.05), (0.5, 2.0), (0.0, 0.0)] {
            let n = 103;
            let fs: Vec<Matrix3<f64>> = (0..n)
                .map(|k| {
                    let r = UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| {
                        rng.random_range(-1.5..1.5)
                    }));
                    let s = Matrix3::identity()
                        + Matrix3::from_fn(|_, _| rng.random_range(-spread..=spread));
                    if k == 50 {
                        Matrix3::zeros()
                    } else {
                        r.to_rotation_matrix().matrix() * s
                    }
                })
                .collect();
            let start: Vec<UnitQuaternion<f64>> = fs
                .iter()
                .map(|f| {
                    let mut q = UnitQuaternion::identity();
                    extract_rotation(f, &mut q, 100);
                    UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| {
                        rng.random_range(-turn..=turn)
                    })) * q
                })
                .collect();
            for iters in [1, 8, 100] {
                let mut scalar = start.clone();
                for (f, q) in fs.iter().zip(&mut scalar) {
                    extract_rotation(f, q, iters);
                }
                let mut lanes = start.clone();
                extract_rotations(&fs, &mut lanes, iters);
                let mut portable = start.clone();
                extract_rotations_portable(&fs, &mut portable, iters);
                let bits = |q: &UnitQuaternion<f64>| q.coords.map(f64::to_bits);
                for ((a, b), c) in scalar.iter().zip(&lanes).zip(&portable) {
                    assert_eq!(
                        bits(b),
                        bits(c),
                        "the CPU's own path and the portable one differ"
                    );
                    let same = a
                        .coords
                        .iter()
                        .zip(b.coords.iter())
                        .all(|(x, y)| x.to_bits() == y.to_bits());
                    assert!(
                        same,
                        "spread {spread}, turn {turn}, {iters} iterations: {a:?} against {b:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn polar_rotation_matches_svd() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..50 {
            let F =
                Matrix3::from_fn(|_, _| rng.random_range(-1.0..1.0)) + Matrix3::identity() * 1.5;
            if F.determinant() <= 0.1 {
                continue;
            }
            let svd = F.svd(true, true);
            let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
            let expected = u * vt;
            assert!((rotation_of(&F) - expected).norm() < 1e-8);
        }
    }
}
