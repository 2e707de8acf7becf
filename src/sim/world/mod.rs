//! The simulated robot as plain data: [`World::step`] advances one control period.
//!
//! Time integration is the θ-method (default θ = 0.65), linearly implicit like SOFA's Euler
//! solver: forces are weighted θ at the end of the step, linearised once with the element
//! rotations frozen at the start, and 1 - θ at the start. Backward Euler (θ = 1) damps the
//! hanging robot's swing numerically by about half its amplitude per period at 1/30 s.
//! With the rotations frozen, the stress (geometric) part of the stiffness, and with it the
//! coupling of gravity and the tendons' load with rotation, acts explicitly and feeds energy
//! into a swing. Measured by `endonav validate` against the rod reference: the released
//! robot (206 mm free) swings at the rod's period (0.5626 s against 0.5592 s) but keeps
//! ×0.981 of its amplitude per period where the rod with the same damping keeps ×0.904;
//! undamped, θ = 0.5 diverges within a second, and θ = 0.65 gains energy at E = 100 kPa and
//! at 10 MPa (it holds at the default 1 MPa; commit `ea93cee`).
//!
//! `WorldConfig::implicit_stress` (experimental, off) linearises with the full tangent
//! instead: the cells' stress stiffness K_σ (`Cell::add_stress_stiffness_blocks`) joins
//! the matrix and its share of the predicted motion the residual, and so does the taut
//! cables' geometric stiffness, whose residual counterpart the default leaves out (with
//! K_σ implicit and that counterpart missing, a pulled robot swings in a limit cycle even
//! at θ = 1). Where the tangent is indefinite (a body compressed beyond its buckling load
//! with no cable holding it, just after a release), each point's K_σ keeps only its
//! positive part. Statics are unchanged (the same residual at rest). `endonav validate
//! --implicit-stress --json > assets/measurements/validate-implicit-stress.json` measures:
//! θ = 0.65 never gains energy over a period at 0.1, 1 or 10 MPa, and θ = 0.5 no longer
//! diverges but drifts by 0.49, 2.8 and 1.9 E(0); the released swing keeps only ×0.560
//! of its amplitude per period (the rod ×0.904). One linearisation of a large turn pours
//! the swing's energy into stiff modes: undamped, θ = 0.5 takes E from E(0) to 8 E(0) of
//! mostly elastic energy within five steps when only the projected K_σ is used, and θ =
//! 0.65 stops the swing within a period. Newton iterations on the same tangent converge
//! quadratically while no cable is pulled, only linearly (ratio about 0.6) during a pull
//! with stiffness damping (whose rotation derivative the tangent lacks), and without a
//! line search they can invert an element; a second-order integrator with damping of the
//! stiff modes (BDF2 keeps ×0.94 per period of the first mode at 1/30 s, θ = 0.65 ×0.71)
//! is the other half of the fix. The policies are trained without the option. It costs
//! ×1.3 a step: medians 4.72–4.80 ms against 3.62–3.71 ms, p95 8.5–8.8 ms where the
//! projected fallback assembles and factorizes again (two interleaved pairs of `endonav
//! bench --json --steps 1000 [--implicit-stress]`, 2-core VM, commit `707d2a1`, whose
//! stress blocks built in the world frame took it from ×1.4–2.0).
//!
//! Each sub-step assembles the exact warped system (1 + βα) M + (β β_K + β²) R K Rᵀ, β = θh,
//! plus the cables' geometric stiffness, and factorizes it (see `solver`). Forces are the
//! exact corotational forces, so equilibria are exact. Cables enter through their 4×4
//! compliance W = J A⁻¹ Jᵀ and a pull-only complementarity solve, the residual and the
//! four cable directions sharing one five-column solve.
//!
//! Contact with an [`Obstacle`] (the stomach wall) is node-to-surface, SOFA-like: each
//! robot surface node outside the box whose predicted position comes within
//! `contact.margin_mm` of the wall gets a push-only constraint on its linearised clearance,
//! g + nᵀ(x - p) ≥ 0, solved in the same complementarity problem as the cables (one more
//! solve column per candidate, no re-factorization). A node that still ends beyond the wall
//! joins the candidates (or, on the same face, is re-linearised where it ended) and the
//! constraint solve is repeated, at most three times, so fast insertion cannot tunnel.
//! Coulomb friction is implicit and lagged: each node that touched the wall in the last step
//! gets a tangential damping μ F_n / max(|v_t|, v_stick) in the system matrix, which holds it
//! (creeping below `stick_speed_mm_s`) while the load is under μ F_n and lets it slide at the
//! friction bound above. Nodes inside the box never touch: their motion is prescribed.
//!
//! This file holds the world's data and public API; the sub-step is in `substep.rs`, phase by
//! phase, with the system's assembly in `assemble.rs` and the cable and contact constraint
//! solve in `constraints.rs`.

mod assemble;
mod constraints;
mod modes;
mod substep;

pub use substep::StepPhases;

use crate::sim::cell::MAX_POINTS;
use crate::sim::config::WorldConfig;
use crate::sim::contact::{Contact, ContactSummary, ContactUnsure, Obstacle, WallSample, mm};
use crate::sim::error::{Divergence, SimError};
use crate::sim::mesh::TetMesh;
use crate::sim::model::{RobotModel, StepSize};
use crate::sim::solver::SystemMatrix;
use crate::sim::tendon::CableGradient;
use crate::util::units::{m_to_mm, m3_to_mm, mm_to_m};
use faer::Mat;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// The largest turn of a point's rotation over one sub-step (rad) that the step accepts.
/// The system is linearised with the rotations frozen at the sub-step's start, so a turn
/// φ within it is taken along its tangent: fibres across the turn stretch by √(1 + φ²) − 1
/// ≈ φ²/2 (2 % at 0.2 rad) and the element stores that as elastic energy. With three
/// cables taut, points near the tendons' anchor turned 0.53 rad in one step and left
/// 1.41 J in the free part, seventeen times the rod's bound for the whole motion
/// (`tests/validation.rs`).
pub const MAX_TURN_RAD: f64 = 0.2;

/// The most sub-steps a step is split into, as a multiple of `config.substeps`.
pub const MAX_SPLIT: usize = 16;

/// Commanded absolute actuator values for one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Controls {
    /// Accumulated tendon displacement per tendon (mm), clamped to the tendon limit.
    pub tendon_mm: [f64; 4],
    /// Insertion (mm), clamped to the insertion range.
    pub insert_mm: f64,
}

/// What one control step produced.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepReport {
    /// Tip position (mm).
    pub tip_mm: [f64; 3],
    /// Unit direction of the front end.
    pub tip_dir: [f64; 3],
    /// Accumulated tendon values reached (mm).
    pub tendon_values_mm: [f64; 4],
    /// Tendon tensions (N), never negative.
    pub tendon_tension_n: [f64; 4],
    /// Insertion reached (mm).
    pub insert_mm: f64,
    /// Insertion change in this step (mm): the paper's "last axial motion".
    pub insert_step_mm: f64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall load of the step (all zero without an obstacle).
    pub contact: ContactSummary,
}

/// The complete mutable state: cloning it is a snapshot.
#[derive(Clone, Debug)]
pub struct WorldState {
    x: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    /// Rotation of each cell quadrature point (polar at `x`).
    point_rot: Vec<UnitQuaternion<f64>>,
    tendon_mm: [f64; 4],
    tension_n: [f64; 4],
    insert_mm: f64,
    insert_step_mm: f64,
    time_s: f64,
    steps: u64,
    contacts: Vec<Contact>,
    /// What the last step's contact solves could not vouch for, over its sub-steps.
    unsure: ContactUnsure,
}

/// Scratch buffers reused every step.
#[derive(Debug)]
struct Work {
    x_hat: Vec<Vector3<f64>>,
    /// The velocity the system is linearised at (the free nodes' start velocity;
    /// prescribed in the box).
    v_guess: Vec<Vector3<f64>>,
    /// The momentum terms that do not depend on the unknown velocity.
    base: Vec<Vector3<f64>>,
    residual: Vec<Vector3<f64>>,
    matrix: SystemMatrix,
    cell_forces: Vec<Vector3<f64>>,
    cell_c: Vec<Vector3<f64>>,
    cell_blocks: Vec<Matrix3<f64>>,
    stress_blocks: Vec<Matrix3<f64>>,
    /// The start's point rotations as matrices, for the sub-step's linearisation.
    start_rot: Vec<Matrix3<f64>>,
    /// The new polar rotations, warm-started from the start's.
    rot_new: Vec<UnitQuaternion<f64>>,
    /// The new deformation gradients of those points, for the rotations' extraction.
    point_f: Vec<Matrix3<f64>>,
    rhs: Mat<f64>,
    grads: [CableGradient; 4],
    x_new: Vec<Vector3<f64>>,
    v_new: Vec<Vector3<f64>>,
    wall: Vec<WallSample>,
    /// Where the current step's time goes.
    phases: StepPhases,
}

/// A simulated robot (see the module docs). `Send`: many worlds run in one process, sharing
/// one [`RobotModel`].
#[derive(Debug)]
pub struct World {
    model: Arc<RobotModel>,
    state: WorldState,
    initial: WorldState,
    work: Work,
    obstacle: Option<Arc<Obstacle>>,
    /// Constant nodal forces (N) applied in every step (see [`World::set_external_forces`]).
    external: Vec<(usize, Vector3<f64>)>,
}

/// The parts of the mechanical energy (J). Gravity's zero is at the world origin, so only
/// differences mean something.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Energy {
    /// ½ Σ m v².
    pub kinetic_j: f64,
    /// The cells' elastic energy.
    pub elastic_j: f64,
    /// −Σ m g·x.
    pub gravity_j: f64,
    /// −Σ f·x of the external forces in effect.
    pub external_j: f64,
}

impl Energy {
    /// Kinetic + elastic + gravitational + external potential.
    pub fn total_j(&self) -> f64 {
        self.kinetic_j + self.elastic_j + self.gravity_j + self.external_j
    }
}

impl Clone for World {
    fn clone(&self) -> Self {
        let mut world = Self::from_model(self.model.clone()).with_state(self.state.clone());
        world.obstacle = self.obstacle.clone();
        world.external = self.external.clone();
        world
    }
}

impl World {
    /// Builds a world from a configuration and a mesh (see [`RobotModel::new`]).
    pub fn new(config: WorldConfig, mesh: &TetMesh) -> Result<Self, SimError> {
        Ok(Self::from_model(Arc::new(RobotModel::new(config, mesh)?)))
    }

    /// A world at rest from a shared model.
    pub fn from_model(model: Arc<RobotModel>) -> Self {
        let n = model.rest.len();
        let insert_mm = model.config.box_pose.insert_range_mm[0]
            .max(0.0)
            .min(model.config.box_pose.insert_range_mm[1]);
        let x: Vec<_> = model
            .rest
            .iter()
            .map(|p| p + model.axis * mm_to_m(insert_mm))
            .collect();
        let state = WorldState {
            x,
            v: vec![Vector3::zeros(); n],
            point_rot: vec![UnitQuaternion::identity(); model.point_count],
            tendon_mm: [0.0; 4],
            tension_n: [0.0; 4],
            insert_mm,
            insert_step_mm: 0.0,
            time_s: 0.0,
            steps: 0,
            contacts: Vec::new(),
            unsure: ContactUnsure::default(),
        };
        let m = model.pattern.max_dim();
        let work = Work {
            x_hat: vec![Vector3::zeros(); n],
            v_guess: vec![Vector3::zeros(); n],
            base: vec![Vector3::zeros(); n],
            residual: vec![Vector3::zeros(); n],
            matrix: SystemMatrix::default(),
            cell_forces: Vec::new(),
            cell_c: Vec::new(),
            cell_blocks: Vec::new(),
            stress_blocks: Vec::new(),
            start_rot: vec![Matrix3::identity(); model.point_count],
            rot_new: vec![UnitQuaternion::identity(); model.point_count],
            point_f: Vec::with_capacity(model.point_count),
            rhs: Mat::zeros(m, 5),
            grads: Default::default(),
            x_new: vec![Vector3::zeros(); n],
            v_new: vec![Vector3::zeros(); n],
            wall: vec![WallSample::UNKNOWN; n],
            phases: StepPhases::default(),
        };
        Self {
            model,
            initial: state.clone(),
            state,
            work,
            obstacle: None,
            external: Vec::new(),
        }
    }

    fn with_state(mut self, state: WorldState) -> Self {
        self.state = state;
        self
    }

    /// Puts rigid scenery around the robot (or removes it with `None`). Fails, leaving the
    /// world unchanged, when the robot's initial pose does not fit inside the cavity: a
    /// surface node outside the box lies beyond the wall.
    pub fn set_obstacle(&mut self, obstacle: Option<Arc<Obstacle>>) -> Result<(), SimError> {
        if let Some(wall) = &obstacle {
            let free = self.model.free_nodes(self.initial.insert_mm);
            let worst = self
                .model
                .free_surface_nodes(free)
                .iter()
                .map(|&i| (i, wall.clearance(mm(&self.initial.x[i]))))
                .min_by(|a, b| a.1.gap_mm.total_cmp(&b.1.gap_mm));
            if let Some((i, c)) = worst
                && c.gap_mm < 0.0
            {
                let p = mm(&self.initial.x[i]);
                return Err(SimError::Scene(format!(
                    "the robot cannot enter the cavity: at its initial pose the surface point ({:.1}, {:.1}, {:.1}) mm is {:.1} mm beyond the wall (the entry must hold a {:.1} mm robot on the insertion axis, and the wall's normals must face out of the cavity)",
                    p[0],
                    p[1],
                    p[2],
                    -c.gap_mm,
                    m_to_mm(2.0 * self.model.radius_m)
                )));
            }
        }
        self.obstacle = obstacle;
        self.work.wall.fill(WallSample::UNKNOWN);
        self.state.contacts.clear();
        self.state.unsure = ContactUnsure::default();
        Ok(())
    }

    /// The scenery, if any.
    pub fn obstacle(&self) -> Option<&Arc<Obstacle>> {
        self.obstacle.as_ref()
    }

    /// Contacts of the last step: node, point, normal and forces.
    pub fn contacts(&self) -> &[Contact] {
        &self.state.contacts
    }

    /// Where the last step's time went, summed over its sub-steps (`bench` reports it).
    pub fn last_step_phases(&self) -> StepPhases {
        self.work.phases
    }

    /// The shared immutable model.
    pub fn model(&self) -> &Arc<RobotModel> {
        &self.model
    }

    /// Back to the initial rest state (no rebuild), without external forces.
    pub fn reset(&mut self) {
        self.state.clone_from(&self.initial);
        self.external.clear();
    }

    /// A copy of the full state.
    pub fn snapshot(&self) -> WorldState {
        self.state.clone()
    }

    /// Restores a snapshot taken from a world of the same model.
    pub fn restore(&mut self, state: &WorldState) {
        self.state.clone_from(state);
    }

    /// Takes on the state of `other`, a world of the same model, reusing this one's
    /// buffers: a view of a world stepped elsewhere (the app draws a training environment
    /// this way while a worker thread steps it).
    pub fn mirror(&mut self, other: &World) {
        self.restore(&other.state);
    }

    /// Current node positions (m), world node order.
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.state.x
    }

    /// Current node velocities (m/s).
    pub fn velocities(&self) -> &[Vector3<f64>] {
        &self.state.v
    }

    /// Tip position (mm).
    pub fn tip_mm(&self) -> [f64; 3] {
        m3_to_mm(self.model.tip.position(&self.state.x).into())
    }

    /// Unit direction of the front end: from the centre of its base to the tip.
    pub fn tip_dir(&self) -> [f64; 3] {
        let d =
            self.model.tip.position(&self.state.x) - self.model.front_base.position(&self.state.x);
        d.try_normalize(1e-12).unwrap_or(self.model.axis).into()
    }

    /// Accumulated tendon values (mm).
    pub fn tendon_values_mm(&self) -> [f64; 4] {
        self.state.tendon_mm
    }

    /// Tendon tensions of the last step (N).
    pub fn tendon_tensions_n(&self) -> [f64; 4] {
        self.state.tension_n
    }

    /// Measured cable displacements L_rest - L (mm).
    pub fn cable_displacements_mm(&self) -> [f64; 4] {
        let c = &self.model.cables;
        [0, 1, 2, 3].map(|k| m_to_mm(c[k].rest_length_m - c[k].length(&self.state.x)))
    }

    /// Current insertion (mm).
    pub fn insert_mm(&self) -> f64 {
        self.state.insert_mm
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.state.time_s
    }

    /// Control steps taken since the last reset.
    pub fn steps(&self) -> u64 {
        self.state.steps
    }

    /// Boundary triangles indexing [`World::positions`].
    pub fn surface_triangles(&self) -> &[[usize; 3]] {
        &self.model.surface
    }

    /// Surface vertex positions for rendering (mm, f32), indexed like the triangles.
    pub fn positions_mm_f32(&self) -> Vec<[f32; 3]> {
        self.state
            .x
            .iter()
            .map(|p| m3_to_mm((*p).into()).map(|c| c as f32))
            .collect()
    }

    /// Kinetic and elastic energy (J) of the current state.
    pub fn energies_j(&self) -> (f64, f64) {
        let e = self.energy();
        (e.kinetic_j, e.elastic_j)
    }

    /// The mechanical energy of the current state, each part (J). Elastic energy uses the
    /// points' rotations, which are polar at the current positions after every step.
    pub fn energy(&self) -> Energy {
        let m = &self.model;
        let x = &self.state.x;
        let kinetic_j = m
            .mass
            .iter()
            .zip(&self.state.v)
            .map(|(mi, v)| 0.5 * mi * v.norm_squared())
            .sum();
        let elastic_j = m
            .cells
            .iter()
            .map(|c| {
                let mut rots = [Matrix3::identity(); MAX_POINTS];
                for (r, q) in rots.iter_mut().zip(&self.state.point_rot[c.first_point..]) {
                    *r = q.to_rotation_matrix().into_inner();
                }
                c.energy(x, &rots[..c.points.len()], m.mu, m.lambda)
            })
            .sum();
        let gravity_j = -m
            .mass
            .iter()
            .zip(x)
            .map(|(mi, p)| mi * m.gravity.dot(p))
            .sum::<f64>();
        let external_j = -self
            .external
            .iter()
            .map(|(i, f)| f.dot(&x[*i]))
            .sum::<f64>();
        Energy {
            kinetic_j,
            elastic_j,
            gravity_j,
            external_j,
        }
    }

    /// Applies constant forces (N, world frame) to nodes in every following step, until
    /// replaced or cleared (an empty list): a push on the robot, as the app's perturbation
    /// does. They act on nodes outside the box (a node inside follows the box). Their
    /// potential −Σ f·x is counted in [`World::energy`].
    pub fn set_external_forces(&mut self, forces: &[(usize, [f64; 3])]) -> Result<(), SimError> {
        let n = self.model.rest.len();
        if let Some((i, f)) = forces
            .iter()
            .find(|(i, f)| *i >= n || !f.iter().all(|c| c.is_finite()))
        {
            return Err(SimError::Config(format!(
                "external force on node {i} ({f:?} N): the node must exist (the robot has {n}) and the force be finite"
            )));
        }
        self.external = forces
            .iter()
            .map(|(i, f)| (*i, Vector3::from(*f)))
            .collect();
        Ok(())
    }

    /// The external forces in effect (node, N).
    pub fn external_forces(&self) -> &[(usize, Vector3<f64>)] {
        &self.external
    }

    /// The report of the current state.
    pub fn report(&self) -> StepReport {
        StepReport {
            tip_mm: self.tip_mm(),
            tip_dir: self.tip_dir(),
            tendon_values_mm: self.state.tendon_mm,
            tendon_tension_n: self.state.tension_n,
            insert_mm: self.state.insert_mm,
            insert_step_mm: self.state.insert_step_mm,
            sim_time_s: self.state.time_s,
            contact: ContactSummary::of(&self.state.contacts, self.state.unsure),
        }
    }

    /// The control period in `pieces` sub-steps from the tendon values and insertion `start`
    /// to `target`, interpolated linearly. Returns false, without the remaining sub-steps,
    /// where a point turned by more than [`MAX_TURN_RAD`] in one and `may_split`; the
    /// caller restores the state then, and on a divergence.
    fn attempt(
        &mut self,
        pieces: usize,
        may_split: bool,
        (start_tendon, start_insert): ([f64; 4], f64),
        (target_tendon, target_insert): ([f64; 4], f64),
    ) -> Result<bool, Divergence> {
        self.state.unsure = ContactUnsure::default();
        let dt = StepSize::new(&self.model.config, pieces);
        self.work.phases.substeps = pieces;
        for j in 1..=pieces {
            let t = j as f64 / pieces as f64;
            let tendon =
                [0, 1, 2, 3].map(|k| start_tendon[k] + (target_tendon[k] - start_tendon[k]) * t);
            let insert = start_insert + (target_insert - start_insert) * t;
            let turn_rad = self.substep(dt, tendon, insert)?;
            if turn_rad > MAX_TURN_RAD && may_split {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Advances one control period toward the commanded values, in `config.substeps`
    /// sub-steps; where a point's rotation turns by more than [`MAX_TURN_RAD`] in one, the
    /// period is taken again in twice as many (up to [`MAX_SPLIT`] times as many). On
    /// divergence the world keeps the state it had before the step and returns the reason.
    pub fn step(&mut self, controls: &Controls) -> Result<StepReport, SimError> {
        let model = self.model.clone();
        let cfg = &model.config;
        if !controls.tendon_mm.iter().all(|v| v.is_finite()) || !controls.insert_mm.is_finite() {
            return Err(SimError::Config("controls must be finite numbers".into()));
        }
        let limit = cfg.tendon_limit_mm;
        let rate = cfg.tendon_rate_mm_per_step;
        let [lo, hi] = cfg.box_pose.insert_range_mm;
        let start_tendon = self.state.tendon_mm;
        let start_insert = self.state.insert_mm;
        let target_tendon = [0, 1, 2, 3].map(|k| {
            start_tendon[k]
                + (controls.tendon_mm[k].clamp(-limit, limit) - start_tendon[k]).clamp(-rate, rate)
        });
        let ins_rate = cfg.insert_rate_mm_per_step;
        let target_insert = start_insert
            + (controls.insert_mm.clamp(lo, hi) - start_insert).clamp(-ins_rate, ins_rate);
        let before = self.state.clone();
        self.work.phases = StepPhases::default();
        let start = (start_tendon, start_insert);
        let target = (target_tendon, target_insert);
        let mut pieces = cfg.substeps;
        loop {
            let may_split = pieces < cfg.substeps * MAX_SPLIT;
            match self.attempt(pieces, may_split, start, target) {
                Ok(true) => break,
                // Too far for rotations frozen over a sub-step: the step again in twice as many.
                Ok(false) => {
                    self.state.clone_from(&before);
                    pieces *= 2;
                }
                Err(reason) => {
                    self.state = before;
                    return Err(SimError::Diverged {
                        step: self.state.steps,
                        reason: reason.to_string(),
                    });
                }
            }
        }
        self.state.insert_step_mm = target_insert - start_insert;
        self.state.steps += 1;
        Ok(self.report())
    }
}

#[cfg(test)]
mod tests;
