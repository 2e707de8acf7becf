//! The discrete rod's total potential, assembled: residual (gradient) and tangent stiffness
//! (Hessian, geometric terms included) over the free DOFs, plus the tendon path's length and
//! gradient. Statics and modes both start from here.
//!
//! Unknowns are (x, y, θ) of nodes 1..=N in that order (node 0 is clamped at the origin with
//! θ = 0). The potential is the elastic energy minus the work of gravity, with gravity lumped
//! to the nodes (half of each element's weight to each end, which is also the consistent load
//! of linear elements), plus T ℓ(q) for a taut tendon of tension T (the Lagrangian of the
//! constraint ℓ(q) = ℓ₀ − Δ).

use super::clamped::{ClampedRod, Mesh};
use super::kinematics::{elastic_energy, element_strain, tendon_length};
use nalgebra::{DMatrix, DVector, Matrix6, Vector2, Vector6};

/// A configuration of the rod: node positions and section angles (clamp included), and the
/// tendon's tension.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct State {
    pub x: Vec<Vector2<f64>>,
    pub theta: Vec<f64>,
    pub tension: f64,
}

impl State {
    /// The straight, unloaded rod.
    pub fn straight(mesh: &Mesh) -> Self {
        Self {
            x: mesh
                .arc_length
                .iter()
                .map(|s| Vector2::new(*s, 0.0))
                .collect(),
            theta: vec![0.0; mesh.arc_length.len()],
            tension: 0.0,
        }
    }

    /// Adds the increment `dq` (free DOFs) to the configuration.
    pub fn add(&mut self, dq: &DVector<f64>) {
        for node in 1..self.x.len() {
            let k = 3 * (node - 1);
            self.x[node] += Vector2::new(dq[k], dq[k + 1]);
            self.theta[node] += dq[k + 2];
        }
    }
}

/// Residual, tangent stiffness and tendon terms at one configuration.
pub(super) struct System {
    /// ∂Π/∂q + T ∂ℓ/∂q (N for positions, N m for angles).
    pub residual: DVector<f64>,
    /// Its derivative: ∂²U/∂q² + T ∂²ℓ/∂q².
    pub tangent: DMatrix<f64>,
    /// Tendon path length ℓ (m); 0 without a tendon.
    pub tendon_length: f64,
    /// ∂ℓ/∂q.
    pub tendon_gradient: DVector<f64>,
}

/// Assembles the system at `state`, with gravity scaled by `gravity_scale` (load stepping).
pub(super) fn assemble(rod: &ClampedRod, mesh: &Mesh, state: &State, gravity_scale: f64) -> System {
    let n = mesh.dofs();
    let mut sys = System {
        residual: DVector::zeros(n),
        tangent: DMatrix::zeros(n, n),
        tendon_length: 0.0,
        tendon_gradient: DVector::zeros(n),
    };
    let r = rod.section.tendon_offset_m;
    for e in 0..mesh.elements() {
        let h = mesh.element_length[e];
        let ends = (
            (state.x[e], state.theta[e]),
            (state.x[e + 1], state.theta[e + 1]),
        );
        let es = element_strain(ends.0, ends.1, h);
        let (g, k) = es.pull_back(&elastic_energy(&rod.section, h, &es.strain));
        scatter(mesh, e, &g, &k, 1.0, &mut sys);
        if mesh.tendon_element[e] {
            let path = tendon_length(r, h, &es.strain);
            let (g, k) = es.pull_back(&path);
            sys.tendon_length += path.value;
            for (a, ga) in (0..6).filter_map(|a| mesh.global_dof(e, a).map(|ga| (a, ga))) {
                sys.tendon_gradient[ga] += g[a];
            }
            scatter(mesh, e, &g, &k, state.tension, &mut sys);
        }
    }
    let weight = node_weights(rod, mesh);
    let g = rod.gravity_vector() * gravity_scale;
    for (node, m) in weight.iter().enumerate().skip(1) {
        let k = 3 * (node - 1);
        sys.residual[k] -= m * g.x;
        sys.residual[k + 1] -= m * g.y;
    }
    sys
}

/// Adds `factor` times an element's gradient and Hessian into the system.
fn scatter(
    mesh: &Mesh,
    e: usize,
    g: &Vector6<f64>,
    k: &Matrix6<f64>,
    factor: f64,
    sys: &mut System,
) {
    for a in 0..6 {
        if let Some(ga) = mesh.global_dof(e, a) {
            sys.residual[ga] += factor * g[a];
        }
    }
    scatter_matrix(mesh, e, &(k * factor), &mut sys.tangent);
}

/// Adds an element matrix into a global one.
fn scatter_matrix(mesh: &Mesh, e: usize, k: &Matrix6<f64>, global: &mut DMatrix<f64>) {
    for a in 0..6 {
        let Some(ga) = mesh.global_dof(e, a) else {
            continue;
        };
        for b in 0..6 {
            if let Some(gb) = mesh.global_dof(e, b) {
                global[(ga, gb)] += k[(a, b)];
            }
        }
    }
}

/// The material stiffness at `state`: Σ Jᵀ (h D) J over the elements, the tangent without
/// its geometric terms. It is what a corotational FEM's stiffness-proportional damping
/// multiplies (the element's rest stiffness, rotated).
pub(super) fn material_stiffness(rod: &ClampedRod, mesh: &Mesh, state: &State) -> DMatrix<f64> {
    let n = mesh.dofs();
    let mut k = DMatrix::zeros(n, n);
    for e in 0..mesh.elements() {
        let h = mesh.element_length[e];
        let ends = (
            (state.x[e], state.theta[e]),
            (state.x[e + 1], state.theta[e + 1]),
        );
        let es = element_strain(ends.0, ends.1, h);
        let j = &es.jacobian;
        let energy = elastic_energy(&rod.section, h, &es.strain);
        scatter_matrix(mesh, e, &(j.transpose() * energy.hessian * j), &mut k);
    }
    k
}

/// Lumped node masses (kg): half of each adjacent element's ρ A h.
pub(super) fn node_weights(rod: &ClampedRod, mesh: &Mesh) -> Vec<f64> {
    let rho_a = rod.section.mass_per_length_kg_m();
    let mut m = vec![0.0; mesh.arc_length.len()];
    for (e, h) in mesh.element_length.iter().enumerate() {
        m[e] += 0.5 * rho_a * h;
        m[e + 1] += 0.5 * rho_a * h;
    }
    m
}

/// Half-bandwidth of the tangent stiffness: an element couples two nodes' three DOFs each.
pub(super) const HALF_BANDWIDTH: usize = 5;
