//! The cable and contact constraints of one sub-step: the contact candidates, one solve of
//! the factorized system for the residual and every constraint direction, the pull-only /
//! push-only complementarity problem on the constraints' compliance, and the integration of
//! its result, repeated when a node tunnels beyond the wall.

use super::Work;
use crate::sim::contact::{Candidate, Obstacle, probe};
use crate::sim::lcp::solve_lcp;
use crate::sim::model::RobotModel;
use crate::sim::tendon::solve_cable_lcp;
use crate::util::units::mm_to_m;
use faer::{Mat, MatRef};
use nalgebra::{DMatrix, DVector, Matrix4, Vector3, Vector4};

/// Penetration (m) beyond which a node that was no contact candidate is added and the step's
/// constraints re-solved.
const TUNNEL_SLACK_M: f64 = 1e-5;

/// Constraint re-solves per sub-step after the first.
const MAX_CONTACT_ROUNDS: usize = 3;

/// What the constraint solve found.
#[derive(Debug)]
pub(super) struct Solved {
    /// Cable tensions (N).
    pub(super) tension_n: Vector4<f64>,
    /// Constraint impulses (N·s): the four cables', then one per candidate.
    pub(super) impulses: Vec<f64>,
    /// The contact constraints, in the order of their impulses.
    pub(super) candidates: Vec<Candidate>,
}

/// Contact candidates: surface nodes outside the box whose free-motion prediction
/// x̂ + β v_guess comes within the contact margin of the wall.
pub(super) fn contact_candidates(
    m: &RobotModel,
    w: &mut Work,
    wall: Option<&Obstacle>,
    free: usize,
) -> Vec<Candidate> {
    let mut candidates = Vec::new();
    if let Some(wall) = wall {
        let margin = mm_to_m(m.config.contact.margin_mm);
        for &i in m.free_surface_nodes(free) {
            let p = w.x_hat[i] + w.v_guess[i] * m.beta;
            candidates.extend(probe(wall, &mut w.wall[i], i, p, margin));
        }
    }
    candidates
}

/// Solves the constraints with cable targets `g` and integrates the result into `w.v_new`
/// and `w.x_new`. Repeated, at most `MAX_CONTACT_ROUNDS` more times, while a node ends
/// beyond the wall: it becomes a candidate, or its candidate is re-linearised.
pub(super) fn solve_constraints(
    m: &RobotModel,
    w: &mut Work,
    wall: Option<&Obstacle>,
    free: usize,
    g: Vector4<f64>,
    mut candidates: Vec<Candidate>,
) -> Solved {
    let beta = m.beta;
    let mut round = 0;
    loop {
        let cols = solve_columns(w, free, &candidates);
        let (tension_n, impulses) = if candidates.is_empty() {
            cable_impulses(beta, w, free, cols, g)
        } else {
            coupled_impulses(beta, w, free, cols, g, &candidates)
        };
        integrate(beta, w, free, cols, &impulses);
        let done = match wall {
            None => true,
            Some(_) if round == MAX_CONTACT_ROUNDS => true,
            Some(wall) => !add_tunnelled(wall, w, m.free_surface_nodes(free), &mut candidates),
        };
        if done {
            return Solved {
                tension_n,
                impulses,
                candidates,
            };
        }
        round += 1;
    }
}

/// One solve for the residual (column 0), the four cable directions and one column per
/// contact candidate (constraint b is column b + 1); returns the number of columns.
fn solve_columns(w: &mut Work, free: usize, candidates: &[Candidate]) -> usize {
    let dim = 3 * free;
    let cols = 5 + candidates.len();
    if w.rhs.ncols() < cols {
        w.rhs = Mat::zeros(w.rhs.nrows(), cols);
    }
    let mut rhs = w.rhs.as_mut().subrows_mut(0, dim).subcols_mut(0, cols);
    rhs.fill(0.0);
    for i in 0..free {
        for c in 0..3 {
            rhs[(3 * i + c, 0)] = w.residual[i][c];
        }
    }
    for k in 0..4 {
        for (i, d) in &w.grads[k] {
            if *i < free {
                for c in 0..3 {
                    rhs[(3 * i + c, k + 1)] += d[c];
                }
            }
        }
    }
    for (j, cand) in candidates.iter().enumerate() {
        for c in 0..3 {
            rhs[(3 * cand.node + c, 5 + j)] = -cand.normal[c];
        }
    }
    w.matrix.solve_in_place(rhs.as_mut());
    cols
}

/// The solved columns of the `free` nodes.
fn solved_columns(w: &Work, free: usize, cols: usize) -> MatRef<'_, f64> {
    w.rhs.as_ref().subrows(0, 3 * free).subcols(0, cols)
}

/// Node `i`'s three rows of column `j`.
fn at(rhs: MatRef<'_, f64>, i: usize, j: usize) -> Vector3<f64> {
    Vector3::new(rhs[(3 * i, j)], rhs[(3 * i + 1, j)], rhs[(3 * i + 2, j)])
}

/// Cables only: W = J A⁻¹ Jᵀ and J z, then the pull-only tensions, and the impulses β λ.
/// The general solve (`coupled_impulses`) gives the same tensions up to round-off; this
/// 4×4 path keeps free-space runs bit-identical to the shipped free-space results.
fn cable_impulses(
    beta: f64,
    w: &Work,
    free: usize,
    cols: usize,
    g: Vector4<f64>,
) -> (Vector4<f64>, Vec<f64>) {
    let rhs = solved_columns(w, free, cols);
    let mut wmat = Matrix4::zeros();
    let mut jz = Vector4::zeros();
    for a in 0..4 {
        for (i, d) in &w.grads[a] {
            if *i < free {
                jz[a] += d.dot(&at(rhs, *i, 0));
                for b in 0..4 {
                    wmat[(a, b)] += d.dot(&at(rhs, *i, b + 1));
                }
            }
        }
    }
    let wmat = 0.5 * (wmat + wmat.transpose()) * beta;
    let lambda = solve_cable_lcp(&wmat, &(g - jz), [true; 4]);
    (lambda, lambda.map(|l| beta * l).as_slice().to_vec())
}

/// Cables and contacts in one complementarity problem on the impulses; returns the cable
/// tensions and every impulse.
fn coupled_impulses(
    beta: f64,
    w: &Work,
    free: usize,
    cols: usize,
    g: Vector4<f64>,
    candidates: &[Candidate],
) -> (Vector4<f64>, Vec<f64>) {
    let rhs = solved_columns(w, free, cols);
    // Constraint rows J: the cable length gradients, and -nᵀ at a contact node.
    let row_dot = |a: usize, col: usize| -> f64 {
        if a < 4 {
            w.grads[a]
                .iter()
                .filter(|(i, _)| *i < free)
                .map(|(i, d)| d.dot(&at(rhs, *i, col)))
                .sum()
        } else {
            let c = &candidates[a - 4];
            -c.normal.dot(&at(rhs, c.node, col))
        }
    };
    let size = 4 + candidates.len();
    let wm = DMatrix::from_fn(size, size, |a, b| row_dot(a, b + 1));
    let wm = (&wm + wm.transpose()) * 0.5;
    // Slack rows in velocity units: cable g, contact clearance / β at x̂ + β v.
    let q = DVector::from_fn(size, |a, _| {
        let target = if a < 4 {
            g[a]
        } else {
            let c = &candidates[a - 4];
            let free_motion = w.x_hat[c.node] + w.v_guess[c.node] * beta - c.p_m;
            (c.gap_m + c.normal.dot(&free_motion)) / beta
        };
        target - row_dot(a, 0)
    });
    let impulses = solve_lcp(&wm, &q);
    let lambda = Vector4::from_fn(|k, _| impulses[k] / beta);
    (lambda, impulses.as_slice().to_vec())
}

/// The new velocities and positions of the free nodes: the residual's solution less each
/// constraint's direction times its impulse.
fn integrate(beta: f64, w: &mut Work, free: usize, cols: usize, impulses: &[f64]) {
    let rhs = w.rhs.as_ref().subrows(0, 3 * free).subcols(0, cols);
    for i in 0..free {
        let mut dv = at(rhs, i, 0);
        for (b, &p) in impulses.iter().enumerate() {
            if p != 0.0 {
                dv -= at(rhs, i, b + 1) * p;
            }
        }
        w.v_new[i] = w.v_guess[i] + dv;
        w.x_new[i] = w.x_hat[i] + beta * w.v_new[i];
    }
}

/// Whether a surface node ended beyond the wall: it either met another face (a new
/// candidate) or its face curved away from the linearisation (re-linearised where it ended).
fn add_tunnelled(
    wall: &Obstacle,
    w: &mut Work,
    surface_nodes: &[usize],
    candidates: &mut Vec<Candidate>,
) -> bool {
    let mut changed = false;
    for &i in surface_nodes {
        let Some(hit) = probe(wall, &mut w.wall[i], i, w.x_new[i], -TUNNEL_SLACK_M) else {
            continue;
        };
        match candidates
            .iter_mut()
            .find(|c| c.node == i && c.normal.dot(&hit.normal) > 0.99)
        {
            Some(same_face) => *same_face = hit,
            None => candidates.push(hit),
        }
        changed = true;
    }
    changed
}
