//! The cable and contact constraints of one sub-step: the contact candidates, one solve of
//! the factorized system for the residual and every constraint direction, the pull-only /
//! push-only complementarity problem on the constraints' compliance, and the integration of
//! its result, repeated when a node tunnels beyond the wall.
//!
//! The solve says when it cannot vouch for its result ([`ContactUnsure`]): when it stops at
//! its round cap (`ContactConfig::max_rounds`) with a node still beyond the wall, when a
//! complementarity solve stops at its pivot cap, or when a node ends deeper beyond the wall
//! than `ContactConfig::penetration_bound_mm`. The end-of-round check probes every free
//! surface node at its new position, so after it no node is deeper than the re-solve
//! threshold (the smaller of `TUNNEL_SLACK_M` and the bound) except the ones it found.

use super::Work;
use crate::sim::contact::{Candidate, Contact, ContactUnsure, Obstacle, probe};
use crate::sim::lcp::{Lcp, solve_lcp};
use crate::sim::model::{RobotModel, StepSize};
use crate::sim::tendon::solve_cable_lcp;
use crate::util::units::{m_to_mm, mm_to_m};
use faer::MatRef;
use nalgebra::{DMatrix, DVector, Matrix4, Vector3, Vector4};

/// Penetration (m) beyond which a node that was no contact candidate is added and the step's
/// constraints re-solved (unless the penetration bound is smaller).
const TUNNEL_SLACK_M: f64 = 1e-5;

/// Linearised clearance (m) below which a waiting contact constraint counts as violated and
/// joins the complementarity problem: far below any physical scale, above round-off.
const VIOLATION_TOL_M: f64 = 1e-10;

/// What the constraint solve found.
#[derive(Debug)]
pub(super) struct Solved {
    /// Cable tensions (N).
    pub(super) tension_n: Vector4<f64>,
    /// Constraint impulses (N·s): the four cables', then one per candidate.
    pub(super) impulses: Vec<f64>,
    /// The contact constraints, in the order of their impulses.
    pub(super) candidates: Vec<Candidate>,
    /// What this sub-step's solve could not vouch for.
    pub(super) unsure: ContactUnsure,
}

/// Contact candidates: surface nodes outside the box whose free-motion prediction
/// x̂ + β v_guess comes within the contact margin of the wall.
fn contact_candidates(
    m: &RobotModel,
    dt: StepSize,
    w: &mut Work,
    wall: Option<&Obstacle>,
    free: usize,
) -> Vec<Candidate> {
    let mut candidates = Vec::new();
    if let Some(wall) = wall {
        let margin = mm_to_m(m.config.contact.margin_mm);
        for &i in m.free_surface_nodes(free) {
            let p = w.x_hat[i] + w.v_guess[i] * dt.beta;
            candidates.extend(probe(wall, &mut w.wall[i], i, p, margin));
        }
    }
    candidates
}

/// The contact constraints of one sub-step's solve: the `active` ones have a solved column
/// (constraint 4 + j is column 5 + j) and enter the complementarity problem; the `waiting`
/// ones have held with zero impulse so far.
struct ConstraintSet {
    active: Vec<Candidate>,
    waiting: Vec<Candidate>,
}

/// Solves the constraints with cable targets `g` and the contact candidates of the free
/// motion, and integrates the result into `w.v_new` and `w.x_new`. Repeated, at most `contact.max_rounds` more times, while a node ends
/// beyond the wall: it becomes a candidate, or its candidate is re-linearised. The
/// candidates of the nodes that pushed in the last sub-step (`last`) start active: they
/// mostly push again, and without them the robot's free fall onto the wall violates every
/// candidate within the margin.
pub(super) fn solve_constraints(
    m: &RobotModel,
    dt: StepSize,
    w: &mut Work,
    wall: Option<&Obstacle>,
    free: usize,
    g: Vector4<f64>,
    last: &[Contact],
) -> Solved {
    let candidates = contact_candidates(m, dt, w, wall, free);
    let contact = &m.config.contact;
    let bound_m = mm_to_m(contact.penetration_bound_mm);
    let threshold = TUNNEL_SLACK_M.min(bound_m);
    let (active, waiting) = candidates
        .into_iter()
        .partition(|c| last.iter().any(|l| l.node == c.node));
    let mut set = ConstraintSet { active, waiting };
    let mut unsure = ContactUnsure::default();
    solve_base_columns(w, free);
    solve_contact_columns(w, free, &set.active, 0..set.active.len());
    let mut round = 0;
    loop {
        let (tension_n, impulses, capped) = solve_active_set(dt.beta, w, free, g, &mut set);
        unsure.lcp_capped += capped;
        let hits = match wall {
            None => Vec::new(),
            Some(wall) => beyond_wall(wall, w, m.free_surface_nodes(free), threshold),
        };
        if hits.is_empty() || round == contact.max_rounds {
            let deepest_m = hits.iter().map(|c| -c.gap_m).fold(0.0, f64::max);
            unsure.capped_rounds = u32::from(!hits.is_empty());
            unsure.over_penetration = u32::from(deepest_m > bound_m);
            unsure.unresolved_mm = m_to_mm(deepest_m);
            unsure.substeps =
                u32::from(unsure.capped_rounds + unsure.lcp_capped + unsure.over_penetration > 0);
            return Solved {
                tension_n,
                impulses,
                candidates: set.active,
                unsure,
            };
        }
        merge_hits(w, free, &mut set, hits);
        round += 1;
    }
}

/// The complementarity solve of the cables and the active contacts, activating every
/// waiting contact its result violates and solving again until none is: that is the
/// solution of the problem with every candidate, but a wall touched along its length has
/// several candidates per pushing node (a ring's neighbours lie within the margin), and
/// each active one costs a solve column. Returns the tensions, the impulses (cables, then
/// the active contacts) and how many complementarity solves stopped at their cap.
fn solve_active_set(
    beta: f64,
    w: &mut Work,
    free: usize,
    g: Vector4<f64>,
    set: &mut ConstraintSet,
) -> (Vector4<f64>, Vec<f64>, u32) {
    let mut capped = 0;
    loop {
        let cols = 5 + set.active.len();
        let (tension_n, impulses) = if set.active.is_empty() {
            cable_impulses(beta, w, free, cols, g)
        } else {
            let (tension_n, impulses, lcp_capped) =
                coupled_impulses(beta, w, free, cols, g, &set.active);
            capped += u32::from(lcp_capped);
            (tension_n, impulses)
        };
        integrate(beta, w, free, cols, &impulses);
        let first_new = set.active.len();
        let (violated, holding): (Vec<_>, Vec<_>) = set
            .waiting
            .iter()
            .partition(|c| c.gap_m + c.normal.dot(&(w.x_new[c.node] - c.p_m)) < -VIOLATION_TOL_M);
        if violated.is_empty() {
            return (tension_n, impulses, capped);
        }
        set.active.extend(violated);
        set.waiting = holding;
        solve_contact_columns(w, free, &set.active, first_new..set.active.len());
    }
}

/// Solves the residual (column 0) and the four cable directions (columns 1 to 4).
fn solve_base_columns(w: &mut Work, free: usize) {
    let dim = 3 * free;
    let mut rhs = w.rhs.as_mut().subrows_mut(0, dim).subcols_mut(0, 5);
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
    w.matrix.solve_in_place(rhs.as_mut());
}

/// Solves the columns of the active contacts `range` (contact j is column 5 + j), growing
/// the buffer as needed and keeping the columns already solved.
fn solve_contact_columns(
    w: &mut Work,
    free: usize,
    active: &[Candidate],
    range: std::ops::Range<usize>,
) {
    let cols = 5 + range.end;
    if w.rhs.ncols() < cols {
        let rows = w.rhs.nrows();
        w.rhs
            .resize_with(rows, cols.next_power_of_two(), |_, _| 0.0);
    }
    let dim = 3 * free;
    let first = 5 + range.start;
    let mut rhs = w
        .rhs
        .as_mut()
        .subrows_mut(0, dim)
        .subcols_mut(first, range.len());
    rhs.fill(0.0);
    for (j, cand) in active[range].iter().enumerate() {
        for c in 0..3 {
            rhs[(3 * cand.node + c, j)] = -cand.normal[c];
        }
    }
    w.matrix.solve_in_place(rhs.as_mut());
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
/// tensions, every impulse, and whether the complementarity solve stopped at its cap.
fn coupled_impulses(
    beta: f64,
    w: &Work,
    free: usize,
    cols: usize,
    g: Vector4<f64>,
    candidates: &[Candidate],
) -> (Vector4<f64>, Vec<f64>, bool) {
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
    // W is symmetric: a cable row against a contact column is taken as the contact row
    // against the cable column, three products instead of a sum over the cable's nodes.
    let wm = DMatrix::from_fn(size, size, |a, b| {
        if a < 4 && b >= 4 {
            row_dot(b, a + 1)
        } else {
            row_dot(a, b + 1)
        }
    });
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
    let Lcp {
        lambda: impulses,
        capped,
    } = solve_lcp(&wm, &q);
    let lambda = Vector4::from_fn(|k, _| impulses[k] / beta);
    (lambda, impulses.as_slice().to_vec(), capped)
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

/// The surface nodes that ended deeper beyond the wall than `threshold` (m), each as a
/// constraint linearised where it ended.
fn beyond_wall(
    wall: &Obstacle,
    w: &mut Work,
    surface_nodes: &[usize],
    threshold: f64,
) -> Vec<Candidate> {
    surface_nodes
        .iter()
        .filter_map(|&i| probe(wall, &mut w.wall[i], i, w.x_new[i], -threshold))
        .collect()
}

/// Adds the nodes that ended beyond the wall to the constraints: a node that met another
/// face becomes a new (waiting) candidate, one whose face curved away from its
/// linearisation is re-linearised where it ended (an active one re-solves its column).
fn merge_hits(w: &mut Work, free: usize, set: &mut ConstraintSet, hits: Vec<Candidate>) {
    let same_face =
        |c: &Candidate, hit: &Candidate| c.node == hit.node && c.normal.dot(&hit.normal) > 0.99;
    for hit in hits {
        if let Some(j) = set.active.iter().position(|c| same_face(c, &hit)) {
            set.active[j] = hit;
            solve_contact_columns(w, free, &set.active, j..j + 1);
        } else if let Some(c) = set.waiting.iter_mut().find(|c| same_face(c, &hit)) {
            *c = hit;
        } else {
            set.waiting.push(hit);
        }
    }
}
