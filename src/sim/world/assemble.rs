//! The linearised system of one sub-step.
//!
//! - [`fixed_terms`]: what does not depend on the unknown velocity (into `w.base`):
//!   inertia, Rayleigh mass damping, gravity, the external forces, and the start-of-step
//!   (1 − θ) share of the elastic, damping and cable forces.
//! - [`residual`]: the momentum residual at `w.v_guess`: the fixed terms less the mass term,
//!   the θ share of the elastic and damping forces at x̂ + β v with the rotations
//!   the start's rotations, and the lagged friction.
//! - [`assemble_matrix`]: the system matrix: inertia, the warped material stiffness
//!   R K Rᵀ, the taut cables' geometric stiffness, the friction; with the stress part
//!   implicit also the cells' stress stiffness K_σ, and into the residual the linearised
//!   change of the stress and cable forces over the step that goes with it and with the
//!   cables' geometric stiffness (without that counterpart the cables' term damps and the
//!   cells' term drives: a pulled robot then swings in a limit cycle even at θ = 1).
//! - [`linearise_cables`]: the cables' Jacobians and linearised targets.

use super::{Work, WorldState};
use crate::sim::cell::Cell;
use crate::sim::contact::FrictionDamping;
use crate::sim::model::{CableSegment, RobotModel, StepSize};
use crate::util::units::mm_to_m;
use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector4};

/// How a sub-step's system takes the stress part of the tangent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Stress {
    /// Left out: the rotations are frozen at the linearisation point.
    Explicit,
    /// The exact stress stiffness.
    Exact,
    /// Each point's stress stiffness with its negative part left out (always positive
    /// semidefinite), for a tangent that is indefinite.
    Projected,
}

/// The rotation matrices of the points of the cells touching the first `free` nodes, into
/// `out` (indexed like the world's rotation list): converted once per sub-step, for the
/// fixed terms, the residual and the matrix alike.
pub(super) fn rotation_matrices(
    m: &RobotModel,
    rots: &[UnitQuaternion<f64>],
    free: usize,
    out: &mut Vec<Matrix3<f64>>,
) {
    out.resize(rots.len(), Matrix3::identity());
    for (r, q) in out.iter_mut().zip(&rots[..m.active_points(free)]) {
        *r = q.to_rotation_matrix().into_inner();
    }
}

/// A cell's point rotations from a list made by [`rotation_matrices`].
pub(super) fn cell_rotations<'a>(c: &Cell, rots: &'a [Matrix3<f64>]) -> &'a [Matrix3<f64>] {
    &rots[c.first_point..c.first_point + c.points.len()]
}

/// Adds −Σ_cells K(y, c) over the active cells into `target` (see
/// [`Cell::add_stress_forces`]), for the free nodes.
#[inline(always)]
fn subtract_stress_forces(
    m: &RobotModel,
    rots: &[Matrix3<f64>],
    scratch: &mut Vec<Vector3<f64>>,
    target: &mut [Vector3<f64>],
    free: usize,
    y: impl Fn(usize) -> Vector3<f64>,
    c: f64,
) {
    for cell in &m.cells[..m.active_cells(free)] {
        let r = cell_rotations(cell, rots);
        scratch.clear();
        scratch.resize(cell.nodes.len(), Vector3::zeros());
        cell.add_stress_forces(r, |a| y(cell.nodes[a]), c, m.mu, m.lambda, scratch);
        for (&node, f) in cell.nodes.iter().zip(scratch.iter()) {
            if node < free {
                target[node] -= f;
            }
        }
    }
}

/// The momentum terms that do not change over the Newton iterations, into `w.base`.
#[inline(always)]
pub(super) fn fixed_terms(
    m: &RobotModel,
    dt: StepSize,
    st: &WorldState,
    w: &mut Work,
    external: &[(usize, Vector3<f64>)],
    free: usize,
    explicit: f64,
) {
    let h = dt.h;
    let alpha = m.config.material.rayleigh_mass_per_s;
    for i in 0..free {
        w.base[i] = m.mass[i] * (st.v[i] * (1.0 - explicit * alpha) + h * m.gravity);
    }
    for (i, f) in external {
        if *i < free {
            w.base[*i] += f * h;
        }
    }
    if explicit > 0.0 {
        // The (1 − θ) share at the start: elastic and stiffness damping with the start's
        // rotations, and last step's tensions along the start's cable directions.
        let beta_k = m.config.material.rayleigh_stiffness_s;
        let (x, v) = (&st.x, &st.v);
        subtract_stress_forces(
            m,
            &w.start_rot,
            &mut w.cell_forces,
            &mut w.base,
            free,
            |i| (x[i] + v[i] * beta_k) * explicit,
            explicit,
        );
        for (k, cable) in m.cables.iter().enumerate() {
            cable.length_and_gradient(&st.x, &mut w.grads[k]);
            for (i, d) in &w.grads[k] {
                if *i < free {
                    w.base[*i] -= d * (explicit * st.tension_n[k]);
                }
            }
        }
    }
}

/// The residual at `w.v_guess` with the start's rotations `w.start_rot`, into `w.residual`.
#[inline(always)]
pub(super) fn residual(
    m: &RobotModel,
    dt: StepSize,
    w: &mut Work,
    friction: &[FrictionDamping],
    free: usize,
) {
    for i in 0..free {
        w.residual[i] = w.base[i] - m.mass[i] * dt.mass_coef * w.v_guess[i];
    }
    // θ share at the end: −β f(x̂ + β v) − β β_K K v, as one generalised displacement
    // y = β x̂ + (β² + β β_K) v with rest coefficient β.
    let (x_hat, v, beta, s) = (&w.x_hat, &w.v_guess, dt.beta, dt.stiff_coef);
    subtract_stress_forces(
        m,
        &w.start_rot,
        &mut w.cell_forces,
        &mut w.residual,
        free,
        |i| x_hat[i] * beta + v[i] * s,
        beta,
    );
    for f in friction {
        if f.node < free {
            w.residual[f.node] -= f.damping * w.v_guess[f.node] * dt.h;
        }
    }
}

/// The system matrix of the `free` nodes with the start's rotations `w.start_rot`, and the
/// cables' geometric stiffness at positions `x` with tensions `tension_n` (the
/// linearisation point); factorized by the caller. With `stress` it adds the full
/// tangent's stress part, and its counterpart to the residual (so [`residual`] must have
/// run first).
#[inline(always)]
pub(super) fn assemble_matrix(
    m: &RobotModel,
    dt: StepSize,
    (x, tension_n): (&[Vector3<f64>], &[f64; 4]),
    w: &mut Work,
    friction: &[FrictionDamping],
    free: usize,
    stress: Stress,
) {
    w.matrix.begin(&m.pattern, 3 * free, &m.mass, dt.mass_coef);
    for (k, cell) in m.cells[..m.active_cells(free)].iter().enumerate() {
        let r = cell_rotations(cell, &w.start_rot);
        cell_blocks(
            m,
            (&mut w.cell_blocks, &mut w.cell_c),
            cell,
            r,
            dt.stiff_coef,
        );
        if stress != Stress::Explicit {
            add_stress_stiffness(m, dt, x, w, cell, free, stress == Stress::Projected);
        }
        scatter_cell(m, w, k, cell, dt.stiff_coef * m.lambda);
    }
    assemble_cable_stiffness(m, x, tension_n, dt.beta * dt.beta, w);
    if stress != Stress::Explicit {
        cable_turn_residual(m, dt, x, tension_n, w, free);
    }
    for f in friction {
        w.matrix
            .add_node_block(&m.pattern, f.node, &(f.damping * dt.h));
    }
}

/// The cell's stress stiffness K_σ at the start `x` (rotations polar there), made
/// implicit: β² K_σ joins the cell's blocks and −β K_σ (x̂ + β v_guess − x) the residual,
/// so the end-of-step elastic force is linearised with the full tangent.
fn add_stress_stiffness(
    m: &RobotModel,
    dt: StepSize,
    x: &[Vector3<f64>],
    w: &mut Work,
    cell: &Cell,
    free: usize,
    positive_only: bool,
) {
    let n = cell.nodes.len();
    let r = cell_rotations(cell, &w.start_rot);
    w.stress_blocks.clear();
    w.stress_blocks.resize(n * n, Matrix3::zeros());
    cell.add_stress_stiffness_blocks(
        r,
        x,
        m.mu,
        m.lambda,
        1.0,
        positive_only,
        &mut w.stress_blocks,
    );
    let d: [Vector3<f64>; crate::sim::cell::MAX_NODES] = std::array::from_fn(|a| {
        cell.nodes.get(a).map_or(Vector3::zeros(), |&i| {
            w.x_hat[i] + w.v_guess[i] * dt.beta - x[i]
        })
    });
    let beta2 = dt.beta * dt.beta;
    for a in 0..n {
        for b in a..n {
            let block = w.stress_blocks[a * n + b];
            w.cell_blocks[a * n + b] += block * beta2;
            if cell.nodes[a] < free {
                w.residual[cell.nodes[a]] -= block * d[b] * dt.beta;
            }
            if b != a && cell.nodes[b] < free {
                w.residual[cell.nodes[b]] -= block.transpose() * d[a] * dt.beta;
            }
        }
    }
}

/// A cell's warped material stiffness blocks (into `blocks`, cleared first) and
/// volumetric coupling (into `c`), scaled by `coef` (β² + β β_K in a sub-step:
/// elasticity and stiffness damping).
#[inline(always)]
pub(super) fn cell_blocks(
    m: &RobotModel,
    (blocks, c): (&mut Vec<Matrix3<f64>>, &mut Vec<Vector3<f64>>),
    cell: &Cell,
    r: &[Matrix3<f64>],
    coef: f64,
) {
    let n = cell.nodes.len();
    c.clear();
    c.resize(n, Vector3::zeros());
    blocks.clear();
    blocks.resize(n * n, Matrix3::zeros());
    cell.add_stiffness_blocks(r, m.mu, coef, blocks, c);
}

/// Scatters a cell's blocks, with its volumetric coupling scaled by `lambda_coef` (λ times
/// the system's stiffness coefficient), into the system matrix at stencil `stencil` (the
/// cell's index).
#[inline(always)]
pub(super) fn scatter_cell(
    m: &RobotModel,
    w: &mut Work,
    stencil: usize,
    cell: &Cell,
    lambda_coef: f64,
) {
    let n = cell.nodes.len();
    let coef = lambda_coef / cell.volume_m3;
    for a in 0..n {
        for b in a..n {
            let block = w.cell_blocks[a * n + b] + w.cell_c[a] * w.cell_c[b].transpose() * coef;
            w.matrix.add_block(&m.pattern, stencil, a, b, &block);
        }
    }
}

/// Adds the geometric stiffness of the taut cables, scaled by `coef` (β² in a sub-step),
/// with the given tensions: each segment pulls its ends together along its current
/// direction, so a lateral motion of the cable rotates that force (λ/ℓ (I - u uᵀ)). Without
/// it in the implicit matrix, a hard-pulled tendon section flip-flops from step to step.
#[inline(always)]
pub(super) fn assemble_cable_stiffness(
    m: &RobotModel,
    x: &[Vector3<f64>],
    tension_n: &[f64; 4],
    coef: f64,
    w: &mut Work,
) {
    for (seg, u, tension, length) in taut_segments(m, x, tension_n) {
        let h_seg = (Matrix3::identity() - u * u.transpose()) * (coef * tension / length);
        for a in 0..seg.nodes.len() {
            for b in a..seg.nodes.len() {
                let block = h_seg * (seg.weights[a] * seg.weights[b]);
                w.matrix.add_block(&m.pattern, seg.stencil, a, b, &block);
            }
        }
    }
}

/// The turn of the taut cables' forces over the step, with the start's tensions:
/// −β T ∇²L (x̂ + β v_guess − x) into the residual, the counterpart of their geometric
/// stiffness in the matrix.
fn cable_turn_residual(
    m: &RobotModel,
    dt: StepSize,
    x: &[Vector3<f64>],
    tension_n: &[f64; 4],
    w: &mut Work,
    free: usize,
) {
    for (seg, u, tension, length) in taut_segments(m, x, tension_n) {
        let motion: Vector3<f64> = seg
            .nodes
            .iter()
            .zip(&seg.weights)
            .map(|(&n, &c)| (w.x_hat[n] + w.v_guess[n] * dt.beta - x[n]) * c)
            .sum();
        let pull = (motion - u * u.dot(&motion)) * (dt.beta * tension / length);
        for (&n, &c) in seg.nodes.iter().zip(&seg.weights) {
            if n < free {
                w.residual[n] -= pull * c;
            }
        }
    }
}

/// The segments of the taut cables at positions `x` with tensions `tension_n`, each with
/// its unit direction, its cable's tension (N) and its length (m); collapsed segments,
/// which have no direction, are left out.
fn taut_segments<'a>(
    m: &'a RobotModel,
    x: &'a [Vector3<f64>],
    tension_n: &'a [f64; 4],
) -> impl Iterator<Item = (&'a CableSegment, Vector3<f64>, f64, f64)> + 'a {
    m.cable_segments
        .iter()
        .zip(tension_n)
        .filter(|(_, t)| **t > 0.0)
        .flat_map(move |(segments, &tension)| {
            segments.iter().filter_map(move |seg| {
                segment_direction(seg, x).map(|(u, length)| (seg, u, tension, length))
            })
        })
}

/// A cable segment's unit direction and length (m) at positions `x`; `None` for a
/// collapsed segment, which has no direction.
fn segment_direction(seg: &CableSegment, x: &[Vector3<f64>]) -> Option<(Vector3<f64>, f64)> {
    let d: Vector3<f64> = seg
        .nodes
        .iter()
        .zip(&seg.weights)
        .map(|(&n, &c)| x[n] * c)
        .sum();
    let length = d.norm();
    (length >= 1e-9).then(|| (d / length, length))
}

/// Cable lengths and Jacobians at positions `at` (the start, into `w.grads`), and each
/// cable's linearised target g = (L_target − L(at) − J (x̂ + β v_guess − at)) / β.
#[inline(always)]
pub(super) fn linearise_cables(
    m: &RobotModel,
    dt: StepSize,
    at: &[Vector3<f64>],
    w: &mut Work,
    tendon_mm: [f64; 4],
) -> Vector4<f64> {
    let beta = dt.beta;
    let mut g = Vector4::zeros();
    for (k, cable) in m.cables.iter().enumerate() {
        let length = cable.length_and_gradient(at, &mut w.grads[k]);
        let target = cable.rest_length_m - mm_to_m(tendon_mm[k]);
        let predicted: f64 = w.grads[k]
            .iter()
            .map(|(i, d)| d.dot(&(w.x_hat[*i] + beta * w.v_guess[*i] - at[*i])))
            .sum();
        g[k] = (target - length - predicted) / beta;
    }
    g
}
