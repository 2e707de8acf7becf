//! The simulator: volumetric FEM of the tendon-driven endoscope, with no GPU, UI or learning
//! dependency, so it builds for wasm32 and tests fast.
//!
//! # World frame and units
//!
//! Units are SI inside (metres, kilograms, seconds); every interface (CLI, JSON, controls,
//! reports) uses millimetres, as the paper does.
//!
//! - The origin is the centre of the actuation box's exit face, z points up, and gravity acts
//!   along −z.
//! - By default the robot hangs down out of the box, so the insertion axis is −z.
//! - Tendon k sits at k·90° around the axis. Tendon 0 points along +x and tendon 1 along −y.
//!   `sim --json` reports these directions as `tendon_dirs`.
//!
//! # The robot
//!
//! The default robot is generated (`src/sim/generate.rs`). It has the paper's geometry: a
//! 1000 mm back end, a 68 mm tendon section and a 19 mm front end, all Ø11.8 mm and solid,
//! with no lumen.
//!
//! - **Mesh.** The body is made of layers, each a centre node plus a ring of 12 nodes. Layers
//!   are 2 mm apart in the tendon and front sections, and the spacing grows by ×1.04 per layer
//!   along the back end. That gives 1599 nodes and 4392 tets (the paper: 1920 and 4728).
//! - **Element.** The prisms between layers are 6-node corotational wedges (`cell`): linear
//!   on the cross-section's triangle times linear along the axis, integrated at three points
//!   on their axial mid-plane, with one mean dilatation per wedge for the λ energy. Their
//!   shape functions hold the bending field u_z ∝ x·z that one ring of linear tets cannot,
//!   and the mid-plane points remove the parasitic shear of pure bending; the tests check
//!   that only the six rigid modes are free. Against the rod reference (`validate::rod`, an
//!   independent planar geometrically exact rod with the meshed 12-gon's A and I), measured
//!   with `cargo test --release --test validation -- --nocapture`:
//!   - one tendon pulled by Δ = 0.5–7 mm (others released, gravity off), tip angle within
//!     2 % (the linear tets it replaces were 7–9 % short);
//!   - the 87 mm horizontal cantilever under gravity sags 0.958 of the rod (4.2 % stiff; the
//!     rest is the in-plane Poisson contraction that linear triangles cannot follow, and it
//!     shrinks as rings are added), where the linear tets reached 0.70.
//!
//!   Loaded Gmsh tets have no prisms: each gets a node at the middle of each edge and is
//!   integrated as a 10-node quadratic tet with one mean dilatation (`cell`). On the two
//!   shipped Gmsh fixtures (`endonav validate --mesh`) the cantilever, the tendon angles and
//!   the hanging frequencies are then within 5 % of the rod, where their linear tets, even
//!   grouped three by three under one dilatation, were 29 % stiff and 8–9.5 % short. A
//!   loaded mesh's cable points are coupled to a slab one element thick (it has no node
//!   layers); see `model`.
//! - **Material.** E = 1 MPa: the paper's "1000" in SOFA's mm/kg/s units, a soft silicone.
//!   ν = 0.45, density 1100 kg/m³. Rayleigh damping is α = 0.1 /s and β_K = 0.005 s.
//! - **Tendons.** The four tendons are at r = 4.5 mm. Each cable's points are coupled to whole
//!   cross-sections (like RBE3, or the robot's spacer disks), from the tendon section's
//!   proximal end to its distal anchor.
//!   - A tendon's value is its displacement (rest length minus current length), clamped to
//!     [−7, 7] mm.
//!   - A cable only pulls. A cable at value 0 holds its length: a released tendon is a
//!     negative value.
//!   - A tendon's value changes by at most 1 mm per step.
//! - **Box.** At insertion 0, 120 mm of the robot is outside the box. The insertion range is
//!   [0, 80] mm, so the free length is 120–200 mm. Insertion changes by at most 5 mm per step.
//!   - Nodes inside the box only slide along its axis.
//!   - Nodes are numbered along the axis, so the free nodes always form a prefix of the system.
//! - **Time step.** Each control step is 1/30 s, integrated with a linearly implicit θ-method
//!   (θ = 0.65; θ = 1 is backward Euler). Every step assembles the warped stiffness R K Rᵀ
//!   exactly, adds the taut cables' geometric stiffness, and factorizes with faer's sparse
//!   Cholesky. The rotations are frozen over the step, so the stress (geometric) part of the
//!   stiffness acts explicitly; making it implicit (Newton iterations with the corotational
//!   stress stiffness) is open work.
//!   - A fast turn is split. Frozen rotations take a turn φ within a sub-step along its
//!     tangent, which stretches the fibres across it by about φ²/2. Where a point turns by
//!     more than [`MAX_TURN_RAD`] (0.2 rad, 2 %), the step is taken again in twice as many
//!     sub-steps, up to [`MAX_SPLIT`] times. Under random RL-scale commands 0.3 % of steps
//!     split (`endonav bench` prints the share). Unsplit, 10 000 random and extreme commands
//!     peaked at 1.41 J, where the rod of the same section bounds the motion at 0.084 J;
//!     split, they peak at 0.052 J.
//!   - The factorization costs about 1.0 ms (`bench` at `a8918f2`), not the 7–11 ms of a
//!     general 5760-unknown system: only nodes outside the box enter it, numbering them
//!     along the axis keeps the factor banded, and the lower triangle is stored as the
//!     supernodal factorization reads it (see `solver`).
//!   - Backward Euler at 1/30 s damps the swing numerically by about half per period.
//!   - At θ = 0.65 the decay matches a time-converged reference (8 sub-steps, θ = 0.55), so
//!     what remains is the material's damping.
//! - **Divergence.** A NaN anywhere in the new state (every component of every free node's
//!   position and velocity, every impulse and tension is checked; a maximum would skip a
//!   NaN), an inverted quadrature point (or a NaN determinant) or a node faster than
//!   100 m/s makes the step return an error that names the reason. The world keeps its last
//!   good state.
//! - **External forces.** `World::set_external_forces` applies constant nodal forces (N) in
//!   every following step; `World::energy` counts their potential −Σ f·x with the kinetic,
//!   elastic and gravitational energy.
//!
//! Gmsh MSH 4.1 ASCII files load with `--mesh` (`src/sim/gmsh.rs` documents how the axis and
//! sections are found, and how unused nodes, negatively oriented tets and slivers are
//! handled). The Gmsh fixtures in `tests/fixtures/` were written by Gmsh 4.15 with
//! `make_gmsh_fixtures.py`; `make_robustness_fixtures.py` derives flawed copies from them.
//!
//! # The stomach wall
//!
//! `src/sim/stomach.rs` generates a simplified rigid stomach at adult scale: the esophagus, a
//! tube of radius 11 mm on the insertion axis from z = +40 mm (inside the actuation box, where
//! the robot's motion is prescribed and nothing touches) down to the cardia at about
//! z = −90 mm, smoothly joined to a J-shaped bag (fundus, body of radius 45 mm, antrum, and a
//! closed pyloric canal of radius 10 mm at (85, 0, −190) mm). Overall 160 × 90 × 294 mm (the
//! bag alone is 195 mm tall) and 0.97 L. The surface is extracted by marching tetrahedra on a
//! 4 mm grid, so it is **closed** by construction, with normals pointing out of the cavity:
//! 17 574 vertices, 35 144 triangles. The stomach scene keeps the free-space box pose,
//! gravity and world frame, so a free-space policy means the same thing in it.
//!
//! ```sh
//! cargo run --release -- stomach-mesh --out assets/stomach/stomach.obj   # regenerate the shipped OBJ
//! ```
//!
//! Your own wall: `--stomach PATH` on `train`, `eval` and `reach` takes an OBJ (polygons,
//! `v/vt/vn`, negative indices, as Blender writes it) or STL (ASCII or binary), in mm and the
//! world frame, closed or open at its entries, with normals out of the cavity. Unusable files
//! are refused with exit code 2 and a message naming the problem: a parse error with its line,
//! bad indices, zero-area triangles, non-manifold edges, inconsistent orientation, inward
//! normals, or a cavity the robot cannot enter (a surface point of the straight robot at
//! insertion 0 beyond the wall). A wall open at its entry works too: the shipped stomach with
//! its esophageal cap removed loads and sweeps.
//!
//! # Contact
//!
//! Implemented in `World::step` (`src/sim/world/`), SOFA-like:
//!
//! - **Normal.** Each robot surface node outside the box whose predicted position comes within
//!   1 mm of the wall (parry3d point projection on the oriented mesh) gets a push-only
//!   constraint on its linearised clearance. The constraints are solved together with the
//!   four cables in one complementarity problem (`src/sim/lcp.rs`, an exact active-set
//!   method), with one extra solve column per candidate and no re-factorisation. A node that
//!   still ends a step beyond the wall (it met another face, or the face curved away) is added
//!   or re-linearised and the constraints re-solved, up to three times, so fast insertion does
//!   not tunnel (`contact.max_rounds`). Only the candidates that the solution violates
//!   enter the complementarity problem (those of the last step's contacts start in it): a
//!   robot lying along a wall has two or three candidates within the margin per pushing
//!   node, and each costs a solve column. Measured: pressing the robot into a floor at the
//!   fastest insertion (5 mm per step) leaves 0.004 mm of penetration; the 300-target
//!   evaluations in the stomach (600 episodes per policy) stay within 0.021 mm. The bound the
//!   solver vouches for, and the tests hold, is `contact.penetration_bound_mm` (0.05 mm).
//! - **Unsure solves.** A sub-step whose re-solves stop at the round cap with a node still
//!   beyond the wall, whose complementarity solve stops at its pivot cap (`src/sim/lcp.rs`),
//!   or that ends with a penetration above the bound is still taken, but counted in the
//!   step's report (`StepReport.contact.unsure`, a `ContactUnsure`: sub-steps, capped rounds,
//!   capped LCP solves, over-penetrations, deepest unresolved penetration). `eval` sums them
//!   over its episodes (`wall_load.unsure_steps`, `wall_load.unsure`), the contact benches
//!   and `bench --soak N` report them.
//! - **Friction.** Coulomb, μ = 0.1 (the authors' SOFA scene), implicit and lagged by one
//!   step: a node that touched the wall gets a tangential damping `μ F_n / max(|v_t|, 0.05 mm/s)`
//!   in the system matrix. Inside the friction cone it holds (a tip pushed at 3° from the
//!   normal slides 0.016 mm, against 5 mm without friction); outside it slides with friction at
//!   with friction about its bound or above it (at 15°: 0.93 mm). The reported friction is
//!   the one the system applied, the lagged damping times the solved velocity: while a slide
//!   speeds up it exceeds μ F_n by about the speed ratio (median friction/normal 0.19 at 15°),
//!   a limit of friction lagged outside the complementarity solve. Clearances are cached per node
//!   with the 1-Lipschitz bound, so most nodes skip the query.
//! - **Reports.** `World::contacts()` gives every contact's node, point, normal, normal force
//!   and friction force; `StepReport.contact` sums them (count, total, max, deepest
//!   penetration); `eval` writes the wall load of the stomach episodes (`wall_load` in
//!   `eval.json`); `app::scene_of` hands the contacts with their forces to the renderer's plain
//!   scene data (`src/render/scene.rs`), for the app to draw the wall load.
//! - **Cost.** `endonav bench --scene stomach` drives the same random waypoints in free space
//!   and in the stomach (the figures are in the crate docs' "Measured" table).
//!
//! Settings are in `WorldConfig::contact` (`friction`, `margin_mm`, `stick_speed_mm_s`,
//! `max_rounds`, `penetration_bound_mm`). `endonav bench --scene floor` times the robot
//! lying along a floor (about 30 contacts) against free space.
//!
//! # Modules
//!
//! - [`mesh`]: validated tet meshes in the robot's material frame, with surface extraction.
//! - [`generate`]: the paper's robot as a graded layered tet mesh.
//! - [`gmsh`]: loader for Gmsh MSH 4.1 ASCII files.
//! - [`cell`]: the integrator's elements: corotational wedges and quadratic tets.
//! - [`fem`]: mesh tets' rest data and the polar rotation.
//! - [`tendon`]: cables through the mesh and their pull-only complementarity solve.
//! - [`lcp`]: the complementarity solve of cables and contacts together.
//! - [`solver`]: the per-step sparse factorization and its prefix solves.
//! - [`surface`]: triangle surfaces of rigid scenery (OBJ, STL) and their checks.
//! - [`stomach`]: the generated simplified stomach.
//! - [`contact`]: wall clearance and ray picking against rigid scenery (parry3d).
//! - [`config`], [`model`], [`world`]: settings, shared robot data, and the stepping world.

pub mod cell;
pub mod config;
pub mod contact;
pub mod error;
pub mod fem;
pub mod generate;
pub mod gmsh;
pub mod lcp;
pub mod mesh;
pub mod model;
pub mod solver;
pub mod stomach;
pub mod surface;
pub mod tendon;
pub mod world;

pub use config::{BoxPose, ContactConfig, Material, SOFTEST_YOUNG_MODULUS_PA, WorldConfig};
pub use error::{Divergence, SimError};
pub use generate::RobotGeometry;
pub use mesh::{MeshError, Section, TetMesh};
pub use model::RobotModel;
pub use world::{
    Controls, Energy, MAX_SPLIT, MAX_TURN_RAD, StepPhases, StepReport, World, WorldState,
};
