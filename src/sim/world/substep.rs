//! One sub-step of [`World::step`], phase by phase: the prescribed motion of the nodes in
//! the box, the assembly and factorization of the θ-method system, the cables'
//! linearisation, the cable and contact constraint solve with the integration of its
//! result, the checks and element rotations of the new state, and its commit. Nothing is
//! written to the world's state before every check has passed.

use super::assemble::{assemble_system, linearise_cables};
use super::constraints::{Solved, contact_candidates, solve_constraints};
use super::{Work, World, WorldState};
use crate::sim::contact::{Contact, FrictionDamping, Obstacle, clearance_at, mm};
use crate::sim::error::Divergence;
use crate::sim::fem::extract_rotation;
use crate::sim::model::RobotModel;
use crate::util::units::mm_to_m;
use nalgebra::{Vector3, Vector4};

impl World {
    /// One θ-method sub-step (θ = `config.theta`) to tendon values `tendon_mm` and
    /// insertion `insert_mm`. On failure the state is untouched.
    pub(super) fn substep(
        &mut self,
        tendon_mm: [f64; 4],
        insert_mm: f64,
    ) -> Result<(), Divergence> {
        let model = self.model.clone();
        let m = &*model;
        // θ-method: x_{n+1} = x̂ + β v_{n+1} with x̂ = x_n + h(1-θ) v_n, β = θh, and the
        // forces weighted θ at n+1 (linearised, rotations frozen) and 1-θ at n.
        let explicit = m.h * (1.0 - m.config.theta);
        let free = m.free_nodes(insert_mm);
        let wall = self.obstacle.as_deref();
        let (st, w) = (&mut self.state, &mut self.work);

        prescribe_motion(m, st, w, insert_mm, free, explicit);
        let friction = assemble_system(m, st, w, free, explicit);
        w.matrix.factorize(&m.pattern)?;
        let g = linearise_cables(m, st, w, tendon_mm, free, explicit);
        let candidates = contact_candidates(m, w, wall, free);
        let solved = solve_constraints(m, w, wall, free, g, candidates, &st.contacts);

        check_motion(w, free, &solved.impulses)?;
        let updated = update_rotations(m, st, w, free)?;
        st.contacts = wall_contacts(wall, w, &solved, &friction, m.h);
        st.unsure.add(&solved.unsure);
        commit(st, w, updated, solved.tension_n, tendon_mm, insert_mm, m.h);
        Ok(())
    }
}

/// The predicted positions x̂ and the velocity guess: a node outside the box starts from
/// its velocity, a node inside gets its prescribed position and velocity along the axis.
fn prescribe_motion(
    m: &RobotModel,
    st: &WorldState,
    w: &mut Work,
    insert_mm: f64,
    free: usize,
    explicit: f64,
) {
    let n = m.rest.len();
    let box_velocity = m.axis * (mm_to_m(insert_mm - st.insert_mm) / m.h);
    for i in 0..n {
        w.x_hat[i] = st.x[i] + st.v[i] * explicit;
        if i < free {
            w.v_guess[i] = st.v[i];
        } else {
            let prescribed = m.rest[i] + m.axis * mm_to_m(insert_mm);
            w.x_new[i] = prescribed;
            w.v_guess[i] = (prescribed - w.x_hat[i]) / m.beta;
            w.v_new[i] = box_velocity;
        }
    }
}

/// Refuses a new state with a non-finite velocity or impulse, or a node faster than
/// 100 m/s.
fn check_motion(w: &Work, free: usize, impulses: &[f64]) -> Result<(), Divergence> {
    let max_speed = w.v_new[..free].iter().map(|v| v.norm()).fold(0.0, f64::max);
    if !max_speed.is_finite() || !impulses.iter().all(|l| l.is_finite()) {
        return Err(Divergence::NotFinite);
    }
    if max_speed > 100.0 {
        return Err(Divergence::Exploding {
            speed_m_s: max_speed,
        });
    }
    Ok(())
}

/// The new rotations (into `w.rot_new`) of every element that has a node outside the box
/// before or after the sub-step; returns how many elements that is. Refuses an inverted
/// element.
fn update_rotations(
    m: &RobotModel,
    st: &WorldState,
    w: &mut Work,
    free: usize,
) -> Result<usize, Divergence> {
    let active = m.active_elements(free);
    let updated = active.max(m.active_elements(m.free_nodes(st.insert_mm)));
    for (ei, e) in m.elements[..updated].iter().enumerate() {
        let f = e.deformation_gradient(&w.x_new);
        let det = f.determinant();
        if det <= 0.0 {
            return Err(Divergence::Inverted { element: ei, det });
        }
        let mut q = st.element_rot[ei];
        extract_rotation(&f, &mut q, 4);
        w.rot_new[ei] = q;
    }
    Ok(updated)
}

/// The contacts that pushed (positive impulse), at the new positions `w.x_new`. The
/// friction force is the one the implicit system applied: the lagged damping times the
/// solved velocity `w.v_new`.
fn wall_contacts(
    wall: Option<&Obstacle>,
    w: &mut Work,
    solved: &Solved,
    friction: &[FrictionDamping],
    h: f64,
) -> Vec<Contact> {
    let impulses = &solved.impulses;
    solved
        .candidates
        .iter()
        .zip(&impulses[4.min(impulses.len())..])
        .filter(|(_, p)| **p > 0.0)
        .map(|(c, &p)| {
            let x = w.x_new[c.node];
            let v = w.v_new[c.node];
            let friction_force = friction
                .iter()
                .find(|f| f.node == c.node && f.normal.dot(&c.normal) > 0.99)
                .map_or(Vector3::zeros(), |f| -(f.damping * v));
            Contact {
                node: c.node,
                point_mm: mm(&x),
                normal: c.normal.into(),
                normal_force_n: p / h,
                friction_force_n: friction_force.into(),
                gap_mm: wall.map_or(0.0, |wall| clearance_at(wall, &mut w.wall[c.node], x)),
            }
        })
        .collect()
}

/// Moves the new velocities, rotations and positions into the state (the scratch keeps the
/// old buffers), with the tensions, the targets reached and the time.
fn commit(
    st: &mut WorldState,
    w: &mut Work,
    updated: usize,
    tension_n: Vector4<f64>,
    tendon_mm: [f64; 4],
    insert_mm: f64,
    h: f64,
) {
    std::mem::swap(&mut st.v, &mut w.v_new);
    st.element_rot[..updated].copy_from_slice(&w.rot_new[..updated]);
    st.tension_n = tension_n.into();
    std::mem::swap(&mut st.x, &mut w.x_new);
    st.tendon_mm = tendon_mm;
    st.insert_mm = insert_mm;
    st.time_s += h;
}
