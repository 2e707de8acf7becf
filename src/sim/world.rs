//! The simulated robot as plain data: [`World::step`] advances one control period.
//!
//! Time integration is the θ-method (default θ = 0.65), linearly implicit like SOFA's Euler
//! solver: forces are weighted θ at the end of the step, linearised once with the element
//! rotations frozen at the start, and 1 - θ at the start. Backward Euler (θ = 1) damps the
//! hanging robot's swing numerically by about half its amplitude per period at 1/30 s; at
//! θ = 0.65 the decay matches a time-converged reference (see `tests/validation.rs`), so the
//! damping that remains is the material's. BDF2 was tried and diverged: with frozen
//! rotations the stress-dependent stiffness is effectively explicit.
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
//! constraint solve is repeated, at most three times, so fast insertion cannot tunnel. Coulomb friction is implicit and lagged: each node that touched
//! the wall in the last step gets a tangential damping μ F_n / max(|v_t|, v_stick) in the
//! system matrix, which holds it (creeping below `stick_speed_mm_s`) while the load is under
//! μ F_n and lets it slide at the friction bound above. Nodes inside the box never touch:
//! their motion is prescribed.

use super::config::WorldConfig;
use super::contact::{
    Contact, ContactSummary, Obstacle, WallSample, clearance_at, lagged_friction, mm, probe,
};
use super::fem::extract_rotation;
use super::lcp::solve_lcp;
use super::mesh::TetMesh;
use super::model::{RobotModel, SimError};
use super::solver::SystemMatrix;
use super::tendon::{CableGradient, solve_cable_lcp};
use faer::Mat;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, UnitQuaternion, Vector3, Vector4};
use std::sync::Arc;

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
    element_rot: Vec<UnitQuaternion<f64>>,
    tendon_mm: [f64; 4],
    tension_n: [f64; 4],
    insert_mm: f64,
    insert_step_mm: f64,
    time_s: f64,
    steps: u64,
    contacts: Vec<Contact>,
}

/// Scratch buffers reused every step.
#[derive(Debug)]
struct Work {
    x_hat: Vec<Vector3<f64>>,
    v_guess: Vec<Vector3<f64>>,
    residual: Vec<Vector3<f64>>,
    matrix: SystemMatrix,
    patch_u: Vec<[Vector3<f64>; 4]>,
    patch_r: Vec<Matrix3<f64>>,
    patch_c: Vec<Vector3<f64>>,
    patch_blocks: Vec<Matrix3<f64>>,
    rhs: Mat<f64>,
    grads: [CableGradient; 4],
    x_new: Vec<Vector3<f64>>,
    v_new: Vec<Vector3<f64>>,
    rot_new: Vec<UnitQuaternion<f64>>,
    wall: Vec<WallSample>,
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
}

impl Clone for World {
    fn clone(&self) -> Self {
        let mut world = Self::from_model(self.model.clone()).with_state(self.state.clone());
        world.obstacle = self.obstacle.clone();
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
            .map(|p| p + model.axis * (insert_mm * 1e-3))
            .collect();
        let state = WorldState {
            x,
            v: vec![Vector3::zeros(); n],
            element_rot: vec![UnitQuaternion::identity(); model.elements.len()],
            tendon_mm: [0.0; 4],
            tension_n: [0.0; 4],
            insert_mm,
            insert_step_mm: 0.0,
            time_s: 0.0,
            steps: 0,
            contacts: Vec::new(),
        };
        let m = model.pattern.max_dim();
        let work = Work {
            x_hat: vec![Vector3::zeros(); n],
            v_guess: vec![Vector3::zeros(); n],
            residual: vec![Vector3::zeros(); n],
            matrix: SystemMatrix::default(),
            patch_u: Vec::new(),
            patch_r: Vec::new(),
            patch_c: Vec::new(),
            patch_blocks: Vec::new(),
            rhs: Mat::zeros(m, 5),
            grads: Default::default(),
            x_new: vec![Vector3::zeros(); n],
            v_new: vec![Vector3::zeros(); n],
            rot_new: vec![UnitQuaternion::identity(); model.elements.len()],
            wall: vec![WallSample::UNKNOWN; n],
        };
        Self {
            model,
            initial: state.clone(),
            state,
            work,
            obstacle: None,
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
                    2e3 * self.model.radius_m
                )));
            }
        }
        self.obstacle = obstacle;
        self.work.wall.fill(WallSample::UNKNOWN);
        self.state.contacts.clear();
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

    /// The shared immutable model.
    pub fn model(&self) -> &Arc<RobotModel> {
        &self.model
    }

    /// Back to the initial rest state (no rebuild).
    pub fn reset(&mut self) {
        self.state.clone_from(&self.initial);
    }

    /// A copy of the full state.
    pub fn snapshot(&self) -> WorldState {
        self.state.clone()
    }

    /// Restores a snapshot taken from a world of the same model.
    pub fn restore(&mut self, state: &WorldState) {
        self.state.clone_from(state);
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
        (self.model.tip.position(&self.state.x) * 1e3).into()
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
        [0, 1, 2, 3].map(|k| (c[k].rest_length_m - c[k].length(&self.state.x)) * 1e3)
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
            .map(|p| [(p.x * 1e3) as f32, (p.y * 1e3) as f32, (p.z * 1e3) as f32])
            .collect()
    }

    /// Kinetic and elastic energy (J) of the current state.
    pub fn energies_j(&self) -> (f64, f64) {
        let m = &self.model;
        let kinetic = m
            .mass
            .iter()
            .zip(&self.state.v)
            .map(|(mi, v)| 0.5 * mi * v.norm_squared())
            .sum();
        let mut elastic = 0.0;
        for p in &m.patches {
            let mut theta = 0.0;
            for &ei in &p.elements {
                let e = &m.elements[ei];
                let r = self.state.element_rot[ei].to_rotation_matrix().into_inner();
                let u = e.local_displacement(&self.state.x, &r);
                elastic += e.energy(&self.state.x, &r, m.mu, 0.0);
                theta += e.volume * e.dilatation(&u);
            }
            elastic += 0.5 * m.lambda * theta * theta / p.volume;
        }
        (kinetic, elastic)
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
            contact: ContactSummary::of(&self.state.contacts),
        }
    }

    /// Advances one control period toward the commanded values. On divergence the world
    /// keeps the state it had before the step and returns the reason.
    pub fn step(&mut self, controls: &Controls) -> Result<StepReport, SimError> {
        let cfg = &self.model.config;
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
        let substeps = cfg.substeps;
        for j in 1..=substeps {
            let t = j as f64 / substeps as f64;
            let tendon =
                [0, 1, 2, 3].map(|k| start_tendon[k] + (target_tendon[k] - start_tendon[k]) * t);
            let insert = start_insert + (target_insert - start_insert) * t;
            if let Err(reason) = self.substep(tendon, insert) {
                self.state = before;
                return Err(SimError::Diverged {
                    step: self.state.steps,
                    reason,
                });
            }
        }
        self.state.insert_step_mm = target_insert - start_insert;
        self.state.steps += 1;
        Ok(self.report())
    }

    /// One backward-Euler sub-step to tendon values `tendon_mm` and insertion `insert_mm`.
    fn substep(&mut self, tendon_mm: [f64; 4], insert_mm: f64) -> Result<(), String> {
        let model = self.model.clone();
        let m = &*model;
        let n = m.rest.len();
        let (beta, h) = (m.beta, m.h);
        // θ-method: x_{n+1} = x̂ + β v_{n+1} with x̂ = x_n + h(1-θ) v_n, β = θh, and the
        // forces weighted θ at n+1 (linearised, rotations frozen) and 1-θ at n.
        let explicit = h * (1.0 - m.config.theta);
        let free = m.free_nodes(insert_mm);
        let active = m.active_elements(free);
        let box_velocity = m.axis * ((insert_mm - self.state.insert_mm) * 1e-3 / h);
        let st = &self.state;
        let w = &mut self.work;

        // Velocity guess, and the prescribed motion of the nodes inside the box.
        for i in 0..n {
            w.x_hat[i] = st.x[i] + st.v[i] * explicit;
            if i < free {
                w.v_guess[i] = st.v[i];
            } else {
                let prescribed = m.rest[i] + m.axis * (insert_mm * 1e-3);
                w.x_new[i] = prescribed;
                w.v_guess[i] = (prescribed - w.x_hat[i]) / beta;
                w.v_new[i] = box_velocity;
            }
        }

        // Residual of the linearised momentum balance at v_guess, and the system matrix.
        let dim = 3 * free;
        w.matrix.begin(&m.pattern, dim, &m.mass, m.mass_coef);
        for i in 0..free {
            w.residual[i] = m.mass[i]
                * (st.v[i] * (1.0 - explicit * m.config.material.rayleigh_mass_per_s)
                    - m.mass_coef * w.v_guess[i]
                    + h * m.gravity);
        }
        assemble_elastic(m, st, w, free, explicit);
        assemble_cable_stiffness(m, st, w);

        // Lagged implicit Coulomb friction at last step's contacts (see the module docs):
        // a tangential damping C, fully implicit (weight h), so it never adds energy.
        let contact_cfg = &m.config.contact;
        let friction = lagged_friction(&st.contacts, &st.v, free, contact_cfg);
        for f in &friction {
            w.matrix
                .add_node_block(&m.pattern, f.node, &(f.damping * h));
            w.residual[f.node] -= f.damping * w.v_guess[f.node] * h;
        }
        w.matrix.factorize(&m.pattern)?;

        let g = linearise_cables(m, st, w, tendon_mm, free, explicit);

        // Contact candidates: surface nodes whose free-motion prediction nears the wall.
        let wall = self.obstacle.as_deref();
        let surface_nodes = m.free_surface_nodes(free);
        let mut candidates = Vec::new();
        if let Some(wall) = wall {
            let margin = contact_cfg.margin_mm * 1e-3;
            for &i in surface_nodes {
                let p = w.x_hat[i] + w.v_guess[i] * beta;
                candidates.extend(probe(wall, &mut w.wall[i], i, p, margin));
            }
        }

        // One solve for the residual (column 0), the four cable directions and one column
        // per contact; constraint b is column b + 1. Repeated when a node that was no
        // candidate ends beyond the wall.
        let mut round = 0;
        let (lambda, impulses) = loop {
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
            let rhs = rhs.as_ref();
            let at = |i: usize, j: usize| {
                Vector3::new(rhs[(3 * i, j)], rhs[(3 * i + 1, j)], rhs[(3 * i + 2, j)])
            };
            let (lambda, impulses) = if candidates.is_empty() {
                // W = J A⁻¹ Jᵀ and J z, then the pull-only tensions. The general solve below
                // gives the same tensions up to round-off; this 4×4 path keeps free-space
                // runs bit-identical to the shipped free-space results.
                let mut wmat = Matrix4::zeros();
                let mut jz = Vector4::zeros();
                for a in 0..4 {
                    for (i, d) in &w.grads[a] {
                        if *i < free {
                            jz[a] += d.dot(&at(*i, 0));
                            for b in 0..4 {
                                wmat[(a, b)] += d.dot(&at(*i, b + 1));
                            }
                        }
                    }
                }
                let wmat = 0.5 * (wmat + wmat.transpose()) * beta;
                let lambda = solve_cable_lcp(&wmat, &(g - jz), [true; 4]);
                (lambda, lambda.map(|l| beta * l).as_slice().to_vec())
            } else {
                // Constraint rows J: the cable length gradients, and -nᵀ at a contact node.
                let row_dot = |a: usize, col: usize| -> f64 {
                    if a < 4 {
                        w.grads[a]
                            .iter()
                            .filter(|(i, _)| *i < free)
                            .map(|(i, d)| d.dot(&at(*i, col)))
                            .sum()
                    } else {
                        let c = &candidates[a - 4];
                        -c.normal.dot(&at(c.node, col))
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
            };
            for i in 0..free {
                let mut dv = at(i, 0);
                for (b, &p) in impulses.iter().enumerate() {
                    if p != 0.0 {
                        dv -= at(i, b + 1) * p;
                    }
                }
                w.v_new[i] = w.v_guess[i] + dv;
                w.x_new[i] = w.x_hat[i] + beta * w.v_new[i];
            }
            let Some(wall) = wall else {
                break (lambda, impulses);
            };
            if round == MAX_CONTACT_ROUNDS {
                break (lambda, impulses);
            }
            // A node beyond the wall either met another face (a new constraint) or its
            // face curved away from the linearisation (re-linearised where it ended).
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
            if !changed {
                break (lambda, impulses);
            }
            round += 1;
        };

        // New state, checked before it is committed.
        let max_speed = w.v_new[..free].iter().map(|v| v.norm()).fold(0.0, f64::max);
        if !max_speed.is_finite() || !impulses.iter().all(|l| l.is_finite()) {
            return Err("a position, velocity or tension became NaN".into());
        }
        if max_speed > 100.0 {
            return Err(format!(
                "exploding energy: a node moves at {max_speed:.0} m/s"
            ));
        }
        let updated = active.max(m.active_elements(m.free_nodes(st.insert_mm)));
        for (ei, e) in m.elements[..updated].iter().enumerate() {
            let f = e.deformation_gradient(&w.x_new);
            let det = f.determinant();
            if det <= 0.0 {
                return Err(format!("element {ei} inverted (det F = {det:.3})"));
            }
            let mut q = st.element_rot[ei];
            extract_rotation(&f, &mut q, 4);
            w.rot_new[ei] = q;
        }

        let st = &mut self.state;
        std::mem::swap(&mut st.v, &mut w.v_new);
        st.element_rot[..updated].copy_from_slice(&w.rot_new[..updated]);
        st.tension_n = lambda.into();
        st.contacts = candidates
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
            .collect();
        std::mem::swap(&mut st.x, &mut w.x_new);
        st.tendon_mm = tendon_mm;
        st.insert_mm = insert_mm;
        st.time_s += h;
        Ok(())
    }
}

/// Adds the elastic terms of the active patches to the residual and the system matrix: per
/// element the deviatoric-and-shear part, per patch the volumetric part of its mean
/// dilatation, with the rotations frozen at the start of the step.
fn assemble_elastic(m: &RobotModel, st: &WorldState, w: &mut Work, free: usize, explicit: f64) {
    let beta = m.beta;
    let beta_k = m.config.material.rayleigh_stiffness_s;
    let n_elements = m.elements.len();
    for (pi, p) in m.patches[..m.active_patches(free)].iter().enumerate() {
        // Local displacements, rotations and the patch's mean dilatation.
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
        theta /= p.volume;
        let n_patch = p.nodes.len();
        w.patch_c.clear();
        w.patch_c.resize(n_patch, Vector3::zeros());
        w.patch_blocks.clear();
        w.patch_blocks.resize(n_patch * n_patch, Matrix3::zeros());
        for (k, &ei) in p.elements.iter().enumerate() {
            let e = &m.elements[ei];
            let r = w.patch_r[k];
            // Deviatoric-and-shear part per element, volumetric part from the patch.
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
        let coef = m.stiff_coef * m.lambda / p.volume;
        for a in 0..n_patch {
            for b in a..n_patch {
                let block = w.patch_blocks[a * n_patch + b]
                    + w.patch_c[a] * w.patch_c[b].transpose() * coef;
                w.matrix
                    .add_block(&m.pattern, n_elements + pi, a, b, &block);
            }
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

/// Cable lengths and Jacobians at the start of the step (into `w.grads`), the explicit part
/// of last step's tensions (into the residual), and each cable's linearised target
/// g = (L_target - L - J (x̂ - x + β v_guess)) / β.
fn linearise_cables(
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
        let target = cable.rest_length_m - tendon_mm[k] * 1e-3;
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

/// Penetration (m) beyond which a node that was no contact candidate is added and the step's
/// constraints re-solved.
const TUNNEL_SLACK_M: f64 = 1e-5;

/// Constraint re-solves per sub-step after the first.
const MAX_CONTACT_ROUNDS: usize = 3;
