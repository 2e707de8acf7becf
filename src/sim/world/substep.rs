//! One sub-step of [`World::step`], phase by phase: the prescribed motion of the nodes in
//! the box, the fixed terms, residual and factorized matrix of the θ-method, the cables'
//! linearisation, the cable and contact constraint solve with the integration of its
//! result, the checks and the new points' polar rotations, and the commit. Nothing is
//! written to the world's state before every check has passed.
//!
//! The step is linearly implicit, as SOFA's: by default the elastic forces at the end of
//! the step are linearised with the points' rotations frozen at the start, so the stress
//! (geometric) part of the stiffness acts explicitly. With `WorldConfig::implicit_stress`
//! the linearisation takes the full tangent instead (see `world`'s notes on the
//! integrator). A sub-step reports how far its points turned, so that [`World::step`] can
//! take a fast turn in shorter sub-steps.

use super::assemble::{
    Stress, assemble_matrix, fixed_terms, linearise_cables, residual, rotation_matrices,
};
use super::constraints::{Solved, solve_constraints};
use super::{Work, World, WorldState};
use crate::sim::contact::{Contact, FrictionDamping, Obstacle, clearance_at, lagged_friction, mm};
use crate::sim::error::Divergence;
use crate::sim::fem::extract_rotations;
use crate::sim::model::{RobotModel, StepSize};
use crate::util::units::mm_to_m;
use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector4};
use web_time::Instant;

/// Where a step's time goes (ms, summed over its sub-steps): what `bench --json` prints as
/// `assembly_ms`, `factor_ms`, `solve_ms` and `rotations_ms`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct StepPhases {
    /// The fixed terms, the residual, the system matrix and the cables' linearisation.
    pub assembly_ms: f64,
    /// The numeric Cholesky factorization.
    pub factor_ms: f64,
    /// The constraint solve: the multi-column solves, the cable and contact problem and the
    /// integration of its result.
    pub solve_ms: f64,
    /// The new polar rotations of the cells' points, with the inversion check.
    pub rotations_ms: f64,
    /// The sub-steps the step was taken in at last (`config.substeps`, or more where a
    /// point turned too far: see [`World::step`]).
    pub substeps: usize,
}

/// Milliseconds since `since`, restarting the clock.
fn lap(since: &mut Instant) -> f64 {
    let now = Instant::now();
    let ms = (now - *since).as_secs_f64() * 1e3;
    *since = now;
    ms
}

#[cfg(all(test, target_arch = "x86_64"))]
std::thread_local! {
    /// Set by a test to take the portable sub-step on an AVX2 CPU too, so that the two
    /// paths can be compared on one machine.
    pub(super) static FORCE_PORTABLE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether a test asked for the portable sub-step (never outside the unit tests, where the
/// switch does not exist and the step reads no thread-local).
#[cfg(target_arch = "x86_64")]
fn portable_forced() -> bool {
    #[cfg(test)]
    return FORCE_PORTABLE.get();
    #[cfg(not(test))]
    false
}

impl World {
    /// One θ-method sub-step (θ = `config.theta`) of length `dt.h` to tendon values
    /// `tendon_mm` and insertion `insert_mm`; returns the largest turn of a point's rotation
    /// in it (rad). On failure the state is untouched.
    ///
    /// On an x86-64 CPU with AVX2 the sub-step runs compiled for it, its assembly kernels
    /// inlined (the assembly phase 0.89 → 0.83 ms over 6 interleaved `bench` runs). The
    /// results are the same bits on either path: Rust never fuses a multiply and an add
    /// nor reorders a sum, and the math functions are the same calls.
    pub(super) fn substep(
        &mut self,
        dt: StepSize,
        tendon_mm: [f64; 4],
        insert_mm: f64,
    ) -> Result<f64, Divergence> {
        #[cfg(target_arch = "x86_64")]
        if !portable_forced() && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.substep_avx2(dt, tendon_mm, insert_mm) };
        }
        self.substep_portable(dt, tendon_mm, insert_mm)
    }

    /// [`World::substep_portable`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn substep_avx2(
        &mut self,
        dt: StepSize,
        tendon_mm: [f64; 4],
        insert_mm: f64,
    ) -> Result<f64, Divergence> {
        self.substep_portable(dt, tendon_mm, insert_mm)
    }

    /// The sub-step itself, for any CPU the build targets.
    #[inline(always)]
    fn substep_portable(
        &mut self,
        dt: StepSize,
        tendon_mm: [f64; 4],
        insert_mm: f64,
    ) -> Result<f64, Divergence> {
        let model = self.model.clone();
        let m = &*model;
        // θ-method: x_{n+1} = x̂ + β v_{n+1} with x̂ = x_n + h(1-θ) v_n, β = θh, and the
        // forces weighted θ at n+1 (linearised, rotations frozen) and 1-θ at n.
        let explicit = dt.h * (1.0 - m.config.theta);
        let free = m.free_nodes(insert_mm);
        let wall = self.obstacle.as_deref();
        let (st, w) = (&mut self.state, &mut self.work);

        let mut clock = Instant::now();
        prescribe_motion(m, dt, st, w, insert_mm, free, explicit);
        let friction = lagged_friction(&st.contacts, &st.v, free, &m.config.contact);
        rotation_matrices(m, &st.point_rot, free, &mut w.start_rot);
        fixed_terms(m, dt, st, w, &self.external, free, explicit);
        w.rot_new.clone_from(&st.point_rot);
        linearise(
            m,
            dt,
            w,
            &friction,
            free,
            (&st.x, &st.tension_n),
            &mut clock,
        )?;
        let g = linearise_cables(m, dt, &st.x, w, tendon_mm);
        w.phases.assembly_ms += lap(&mut clock);
        let solved = solve_constraints(m, dt, w, wall, free, g, &st.contacts);
        w.phases.solve_ms += lap(&mut clock);

        check_motion(w, free, &solved)?;
        // Cells that entered the box in this sub-step turn back with it too.
        let turn_rad = update_rotations(m, w, &st.point_rot, free.max(m.free_nodes(st.insert_mm)))?;
        w.phases.rotations_ms += lap(&mut clock);
        st.contacts = wall_contacts(wall, w, &solved, &friction, dt.h);
        st.unsure.add(&solved.unsure);
        commit(st, w, solved.tension_n, tendon_mm, insert_mm, dt.h);
        Ok(turn_rad)
    }
}

/// The residual and the factorized matrix at positions and tensions `at`, timed into the
/// phases: with `WorldConfig::implicit_stress` the exact tangent, or where that is
/// indefinite (a body compressed beyond its buckling load with no cable holding it, as
/// just after a release) the projected one.
#[inline(always)]
fn linearise(
    m: &RobotModel,
    dt: StepSize,
    w: &mut Work,
    friction: &[FrictionDamping],
    free: usize,
    at: (&[Vector3<f64>], &[f64; 4]),
    clock: &mut Instant,
) -> Result<(), Divergence> {
    let tries: &[Stress] = if m.config.implicit_stress {
        &[Stress::Exact, Stress::Projected]
    } else {
        &[Stress::Explicit]
    };
    let mut last = Ok(());
    for &stress in tries {
        residual(m, dt, w, friction, free);
        assemble_matrix(m, dt, at, w, friction, free, stress);
        w.phases.assembly_ms += lap(clock);
        last = w.matrix.factorize(&m.pattern);
        w.phases.factor_ms += lap(clock);
        if last.is_ok() {
            break;
        }
    }
    last
}

/// The predicted positions x̂ and the velocity guess: a node outside the box starts from
/// its velocity, a node inside gets its prescribed position and velocity along the axis.
fn prescribe_motion(
    m: &RobotModel,
    dt: StepSize,
    st: &WorldState,
    w: &mut Work,
    insert_mm: f64,
    free: usize,
    explicit: f64,
) {
    let n = m.rest.len();
    let box_velocity = m.axis * (mm_to_m(insert_mm - st.insert_mm) / dt.h);
    for i in 0..n {
        w.x_hat[i] = st.x[i] + st.v[i] * explicit;
        if i < free {
            w.v_guess[i] = st.v[i];
        } else {
            let prescribed = m.rest[i] + m.axis * mm_to_m(insert_mm);
            w.x_new[i] = prescribed;
            w.v_guess[i] = (prescribed - w.x_hat[i]) / dt.beta;
            w.v_new[i] = box_velocity;
        }
    }
}

/// Refuses a new state with a non-finite position, velocity, impulse or cable tension, or
/// a node faster than 100 m/s.
fn check_motion(w: &Work, free: usize, solved: &Solved) -> Result<(), Divergence> {
    // Every component is checked itself: `f64::max` and comparisons ignore a NaN, so a
    // maximum or a threshold alone would let one through.
    let finite = |v: &Vector3<f64>| v.iter().all(|c| c.is_finite());
    if !w.v_new[..free].iter().all(finite)
        || !w.x_new[..free].iter().all(finite)
        || !solved.impulses.iter().all(|l| l.is_finite())
        || !solved.tension_n.iter().all(|t| t.is_finite())
    {
        return Err(Divergence::NotFinite);
    }
    let max_speed = w.v_new[..free].iter().map(|v| v.norm()).fold(0.0, f64::max);
    if max_speed > 100.0 {
        return Err(Divergence::Exploding {
            speed_m_s: max_speed,
        });
    }
    Ok(())
}

/// The polar rotations (into `w.rot_new`, warm-started from the start's, `old`) of every
/// point of the cells that touch a free node, at the new positions `w.x_new`. Cells wholly
/// in the box move rigidly along its axis and keep their rotations. Refuses an inverted
/// point. Returns the largest angle (rad) between a point's old and new rotation.
#[inline(always)]
fn update_rotations(
    m: &RobotModel,
    w: &mut Work,
    old: &[UnitQuaternion<f64>],
    free: usize,
) -> Result<f64, Divergence> {
    let cells = &m.cells[..m.active_cells(free)];
    let points = m.active_points(free);
    w.point_f.resize(points, Matrix3::zeros());
    for (ci, c) in cells.iter().enumerate() {
        for (k, p) in c.points.iter().enumerate() {
            let f = c.deformation_gradient(p, &w.x_new);
            let det = f.determinant();
            // Written so that a NaN determinant (a NaN position) is refused too.
            if det.is_nan() || det <= 0.0 {
                return Err(Divergence::Inverted { element: ci, det });
            }
            w.point_f[c.first_point + k] = f;
        }
    }
    extract_rotations(&w.point_f[..points], &mut w.rot_new[..points], 8);
    // cos(φ/2) = |q_old · q_new|: the smallest dot product is the largest turn.
    let least_dot = old[..points]
        .iter()
        .zip(&w.rot_new[..points])
        .map(|(a, b)| a.coords.dot(&b.coords).abs())
        .fold(1.0, f64::min);
    Ok(2.0 * least_dot.min(1.0).acos())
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
    tension_n: Vector4<f64>,
    tendon_mm: [f64; 4],
    insert_mm: f64,
    h: f64,
) {
    std::mem::swap(&mut st.v, &mut w.v_new);
    std::mem::swap(&mut st.point_rot, &mut w.rot_new);
    st.tension_n = tension_n.into();
    std::mem::swap(&mut st.x, &mut w.x_new);
    st.tendon_mm = tendon_mm;
    st.insert_mm = insert_mm;
    st.time_s += h;
}
