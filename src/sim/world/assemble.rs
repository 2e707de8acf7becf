//! The linearised system of one sub-step: the residual of the momentum balance at the
//! velocity guess and the system matrix (inertia, the elastic patches, the taut cables'
//! geometric stiffness and the lagged friction), and the cables' linearisation.

use super::{Work, WorldState};
use crate::sim::contact::{FrictionDamping, lagged_friction};
use crate::sim::model::{Patch, RobotModel};
use crate::util::units::mm_to_m;
use nalgebra::{Matrix3, Vector3, Vector4};

/// Assembles the residual at `w.v_guess` and the system matrix of the `free` nodes, and
/// returns the lagged friction dampings it added (the contact reports use them).
pub(super) fn assemble_system(
    m: &RobotModel,
    st: &WorldState,
    w: &mut Work,
    free: usize,
    explicit: f64,
) -> Vec<FrictionDamping> {
    assemble_inertia(m, st, w, free, explicit);
    assemble_elastic(m, st, w, free, explicit);
    assemble_cable_stiffness(m, st, w);
    add_lagged_friction(m, st, w, free)
}

/// Starts the matrix with its mass part and the residual with inertia, Rayleigh mass
/// damping and gravity.
fn assemble_inertia(m: &RobotModel, st: &WorldState, w: &mut Work, free: usize, explicit: f64) {
    let h = m.h;
    w.matrix.begin(&m.pattern, 3 * free, &m.mass, m.mass_coef);
    for i in 0..free {
        w.residual[i] = m.mass[i]
            * (st.v[i] * (1.0 - explicit * m.config.material.rayleigh_mass_per_s)
                - m.mass_coef * w.v_guess[i]
                + h * m.gravity);
    }
}

/// Adds the elastic terms of the active patches to the residual and the system matrix: per
/// element the deviatoric-and-shear part, per patch the volumetric part of its mean
/// dilatation, with the rotations frozen at the start of the step.
fn assemble_elastic(m: &RobotModel, st: &WorldState, w: &mut Work, free: usize, explicit: f64) {
    let n_elements = m.elements.len();
    for (pi, p) in m.patches[..m.active_patches(free)].iter().enumerate() {
        let theta = patch_displacements(m, st, w, p, explicit);
        add_patch_elements(m, w, p, free, theta);
        scatter_patch(m, w, n_elements + pi, p);
    }
}

/// The local displacements and frozen rotations of a patch's elements (into `w.patch_u`
/// and `w.patch_r`), and the patch's mean dilatation.
fn patch_displacements(
    m: &RobotModel,
    st: &WorldState,
    w: &mut Work,
    p: &Patch,
    explicit: f64,
) -> f64 {
    let beta = m.beta;
    let beta_k = m.config.material.rayleigh_stiffness_s;
    let mut theta = 0.0;
    w.patch_u.clear();
    w.patch_r.clear();
    for &ei in &p.elements {
        let e = &m.elements[ei];
        let r = st.element_rot[ei].to_rotation_matrix().into_inner();
        let rt = r.transpose();
        let u = [0, 1, 2, 3].map(|k| {
            let i = e.nodes[k];
            let now = if explicit > 0.0 {
                (rt * st.x[i] - e.rest[k]) + rt * st.v[i] * beta_k
            } else {
                Vector3::zeros()
            };
            beta * (rt * w.x_hat[i] - e.rest[k])
                + m.stiff_coef * (rt * w.v_guess[i])
                + now * explicit
        });
        theta += e.volume * e.dilatation(&u);
        w.patch_u.push(u);
        w.patch_r.push(r);
    }
    theta / p.volume
}

/// Each element's forces into the residual (deviatoric-and-shear part per element,
/// volumetric part from the patch's mean dilatation `theta`), and its stiffness blocks and
/// volumetric coupling vectors into the patch's scratch (`w.patch_blocks`, `w.patch_c`).
fn add_patch_elements(m: &RobotModel, w: &mut Work, p: &Patch, free: usize, theta: f64) {
    let n_patch = p.nodes.len();
    w.patch_c.clear();
    w.patch_c.resize(n_patch, Vector3::zeros());
    w.patch_blocks.clear();
    w.patch_blocks.resize(n_patch * n_patch, Matrix3::zeros());
    for (k, &ei) in p.elements.iter().enumerate() {
        let e = &m.elements[ei];
        let r = w.patch_r[k];
        let ku = e.apply_rest_stiffness(&w.patch_u[k], m.mu, 0.0);
        for ((&node, kuc), g) in e.nodes.iter().zip(ku).zip(&e.grads) {
            if node < free {
                w.residual[node] -= r * (kuc + g * (m.lambda * e.volume * theta));
            }
        }
        let g_hat = e.grads.map(|g| r * g);
        let coef = m.stiff_coef * m.mu * e.volume;
        let slots = p.corner_slots[k];
        for a in 0..4 {
            for b in a..4 {
                let block = (Matrix3::identity() * e.grads[a].dot(&e.grads[b])
                    + g_hat[b] * g_hat[a].transpose())
                    * coef;
                // Accumulate in the patch's upper block triangle (transposed when the
                // corners' patch order is reversed), scattered once per patch below.
                let (ia, ib) = (slots[a], slots[b]);
                if ia <= ib {
                    w.patch_blocks[ia * n_patch + ib] += block;
                } else {
                    w.patch_blocks[ib * n_patch + ia] += block.transpose();
                }
            }
            w.patch_c[slots[a]] += g_hat[a] * e.volume;
        }
    }
}

/// Scatters a patch's blocks, with its volumetric coupling, into the system matrix at
/// stencil `stencil`.
fn scatter_patch(m: &RobotModel, w: &mut Work, stencil: usize, p: &Patch) {
    let n_patch = p.nodes.len();
    let coef = m.stiff_coef * m.lambda / p.volume;
    for a in 0..n_patch {
        for b in a..n_patch {
            let block =
                w.patch_blocks[a * n_patch + b] + w.patch_c[a] * w.patch_c[b].transpose() * coef;
            w.matrix.add_block(&m.pattern, stencil, a, b, &block);
        }
    }
}

/// Adds the geometric stiffness of the taut cables, with last step's tensions: each segment
/// pulls its ends together along its current direction, so a lateral motion of the cable
/// rotates that force (λ/ℓ (I - u uᵀ)). Without it in the implicit matrix, a hard-pulled
/// tendon section flip-flops from step to step.
fn assemble_cable_stiffness(m: &RobotModel, st: &WorldState, w: &mut Work) {
    let beta = m.beta;
    for (k, segments) in m.cable_segments.iter().enumerate() {
        let tension = st.tension_n[k];
        if tension <= 0.0 {
            continue;
        }
        for seg in segments {
            let d: Vector3<f64> = seg
                .nodes
                .iter()
                .zip(&seg.weights)
                .map(|(&n, &c)| st.x[n] * c)
                .sum();
            let length = d.norm();
            if length < 1e-9 {
                continue;
            }
            let u = d / length;
            let h_seg =
                (Matrix3::identity() - u * u.transpose()) * (beta * beta * tension / length);
            for a in 0..seg.nodes.len() {
                for b in a..seg.nodes.len() {
                    let block = h_seg * (seg.weights[a] * seg.weights[b]);
                    w.matrix.add_block(&m.pattern, seg.stencil, a, b, &block);
                }
            }
        }
    }
}

/// Lagged implicit Coulomb friction at last step's contacts (see the module docs of
/// `world`): a tangential damping C, fully implicit (weight h), so it never adds energy.
fn add_lagged_friction(
    m: &RobotModel,
    st: &WorldState,
    w: &mut Work,
    free: usize,
) -> Vec<FrictionDamping> {
    let h = m.h;
    let friction = lagged_friction(&st.contacts, &st.v, free, &m.config.contact);
    for f in &friction {
        w.matrix
            .add_node_block(&m.pattern, f.node, &(f.damping * h));
        w.residual[f.node] -= f.damping * w.v_guess[f.node] * h;
    }
    friction
}

/// Cable lengths and Jacobians at the start of the step (into `w.grads`), the explicit part
/// of last step's tensions (into the residual), and each cable's linearised target
/// g = (L_target - L - J (x̂ - x + β v_guess)) / β.
pub(super) fn linearise_cables(
    m: &RobotModel,
    st: &WorldState,
    w: &mut Work,
    tendon_mm: [f64; 4],
    free: usize,
    explicit: f64,
) -> Vector4<f64> {
    let beta = m.beta;
    let mut g = Vector4::zeros();
    for (k, cable) in m.cables.iter().enumerate() {
        let length = cable.length_and_gradient(&st.x, &mut w.grads[k]);
        let target = cable.rest_length_m - mm_to_m(tendon_mm[k]);
        let predicted: f64 = w.grads[k]
            .iter()
            .map(|(i, d)| d.dot(&(w.x_hat[*i] - st.x[*i] + beta * w.v_guess[*i])))
            .sum();
        g[k] = (target - length - predicted) / beta;
    }
    if explicit > 0.0 {
        for k in 0..4 {
            for (i, d) in &w.grads[k] {
                if *i < free {
                    w.residual[*i] -= d * (explicit * st.tension_n[k]);
                }
            }
        }
    }
    g
}
