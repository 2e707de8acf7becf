//! endonav: a tendon-driven flexible robotic endoscope simulated with real FEM.
//!
//! A simulator of a tendon-driven flexible robotic endoscope, after Ng et al., *Navigation of
//! Tendon-driven Flexible Robotic Endoscope through Deep Reinforcement Learning*. It uses
//! volumetric FEM on tetrahedra, four pull-only tendons, and axial insertion through an
//! actuation box. It is written in Rust, and the whole app also runs in a browser page.
//!
//! What exists: the simulation core, its headless CLI, PPO on burn with the paper's
//! experiments (`train`, `eval` for Fig. 6a/6b and Fig. 7f, `circle` for Fig. 8, `plot`),
//! contact against a stomach wall, the four trained policies π1–π4 in `assets/policies/`,
//! the interactive 3D app (`cargo run --release`) with headless rendering and scripted
//! autotests, and the same app in the browser (see [`app`], "In the browser").
//!
//! # Architecture
//!
//! Layers go one way, each depending only on those before it (`tests/layering.rs` checks
//! the import graph and the external crates of each layer):
//!
//! - [`util`]: atomic file writes, shared summary statistics, millimetre/metre conversion.
//! - [`sim`]: the simulator (FEM, tendons, insertion, contact); no GPU, UI or learning crate.
//! - [`validate`]: independent references the FEM is checked against (a planar geometrically
//!   exact rod with its own solver); it uses `util` and `sim::config` only, and only `cli`
//!   may use it.
//! - [`rl`]: the navigation environments on the simulator, PPO on burn, policy files.
//! - [`render`]: draws plain scene data with wgpu and knows neither `sim` nor `rl`.
//! - [`app`]: glues them into the interactive app (window, headless, autotest, browser).
//! - [`cli`] and `main`: the headless commands and the `endonav` command line.
//! - `pybind` (cargo feature `python`, built by maturin from `pyproject.toml`): the Python
//!   extension `endonav._endonav` under the package in `src/python/endonav` (Gymnasium
//!   environments, a vector environment on Rust threads, Stable-Baselines3 and Ray Tune
//!   sweeps; their docs are the package's docstrings and the README's "Python").
//!
//! Where to read more: world frame, units, the robot, the stomach wall and contact in
//! [`sim`]; the environments, PPO, training, evaluation and the shipped policies in [`rl`];
//! the app, its keys, views, autotests, frame rates and the browser build in [`app`].
//!
//! # Building and testing
//!
//! ```sh
//! cargo run --release          # the main job: opens the app (free-cylinder scene, π1 loaded)
//! cargo test --release         # the tests (what .ci/run runs)
//! ```
//!
//! Rust stable (1.95 or newer) is the only requirement for building. The window needs a
//! display (X11 or Wayland) and a Vulkan, Metal, DX12 or GL driver; the tests render offscreen
//! and need one too: on Debian without a GPU, `apt-get install mesa-vulkan-drivers` gives Mesa's
//! CPU Vulkan driver (lavapipe), which is what the figures here were measured on. It
//! prints a harmless `XDG_RUNTIME_DIR is invalid` line when that variable is unset; pointing
//! it at a private folder (`mkdir -m 0700 /tmp/xdg; export XDG_RUNTIME_DIR=/tmp/xdg`)
//! silences it.
//!
//! `.ci/run` installs the driver, then runs `cargo fmt --check`, `cargo check --target
//! wasm32-unknown-unknown --bin endonav` (exactly what the browser bundle builds; it installs
//! the target with rustup), the tests, the smoke commands of the training and evaluation
//! section of [`rl`], the app's autotest headless, and the browser test `web/test.sh`; it
//! prints the time of each step.
//!
//! # Measured
//!
//! On a 2-core machine, release build. `endonav` is `cargo run --release --` or
//! `target/release/endonav`. Each row gives its commit, or is checked by the test beside it
//! at every commit.
//!
//! | what | figure | how |
//! |---|---|---|
//! | Tendon bending vs the rod reference (`validate::rod`), others released, gravity off | tip angle ratio 0.996, 0.994, 0.992, 0.989, 0.983 at Δ = 0.5, 1.5, 2.5, 4, 7 mm (tendons 0–3) | `cargo test --release --test validation tendon -- --nocapture` |
//! | 87 mm horizontal cantilever vs the rod reference | sag ratio 0.958 (default, 2 or 1 mm layers), 0.964 (3 rings) | `... --test validation cantilever -- --nocapture` |
//! | Hanging bending frequencies vs the rod (linearised eigenproblem) | 120 mm free: 3.847, 21.030 Hz (rod 3.795, 20.712); full insertion, 206 mm free as the mesh clamps it: 1.799, 7.881 Hz (rod 1.788, 7.798) | `... --test validation hanging -- --nocapture` or `endonav validate` |
//! | Swing of the released robot, 206 mm free, tendon 0 at 4 mm let go at once | period 0.5626 s (rod 0.5592 s); amplitude ×0.981 per period against the rod's ×0.904 with the same damping (open: the explicit stress stiffness offsets the damping; commit `ea93cee`) | `endonav validate` (`swing_decay`) |
//! | Undamped energy after that release, E from the hanging pose, 10 s | default θ = 0.65 at 1 MPa: never grows over a period; θ = 0.5 diverges within 0.2–0.77 s at 0.1, 1 and 10 MPa; θ = 0.65 gains up to 2.7 E(0) over a period at 0.1 MPa and 0.85 E(0) at 10 MPa (open; commit `ea93cee`: since the split of `7f9283d` the 0.1 MPa run no longer diverges) | `endonav validate` (`energy_drift`) |
//! | 10 000 random steps, extremes included | no error; kinetic + elastic energy, sampled at every step, at most 0.052 J against the rod's bound of 0.084 J (1.41 J before steps were split where a point turns over 0.2 rad: [`sim::MAX_TURN_RAD`]) | `cargo test --release --test validation random_command -- --nocapture` |
//! | Trainer slices, free-cylinder, 1 thread (commit `a8918f2`, 5 runs) | one environment step 3.87–4.04 ms, one minibatch update of 512 16.2–25.3 ms (medians over one update) | `cargo run --release -- bench --json --trainer` (`assets/measurements/bench.jsonl`) |
//! | Headless training throughput, 2 threads (π1's run at `7f9283d`, wedge element, split steps) | a median of 271 env steps/s per update including updates (127–337), 1 200 128 steps in 1 h 22 min, with tests sharing the cores for its first 37 min; on the tet element a quiet machine gave 527 (`ee758e8`); at `0b3df20` 462 over 32 768 steps against 315 for `e8e3220`'s build run beside it (1 thread: 276 against 187), the metrics the same bit for bit | the README's π1 command; `assets/policies/pi1-free-cylinder/metrics.csv`; the README's training-rate row |
//! | Contact cost: the same random waypoints in free space and in the stomach, interleaved step by step, 1 thread (commit `0b3df20`) | stomach 1.32× the free-space median over 4096 steps (3.74 against 2.84 ms; 5.90 against 4.89 at `6a3c775`); steps with contact 8 %, their median 1.42×; `contacts_median` 0, max 4; no unsure contact solve | `cargo run --release -- bench --scene stomach --steps 4096 --json` (`assets/measurements/bench-stomach.json`) |
//! | Reachable stomach wall (commits `203aec0` and `5db9bb2`, the same triangles) | 15.2 % of the area (5018 of 35 144 triangles; 10.2 % on the tet) from a 100 000-step sweep, 304–329 s on 2 threads | `cargo run --release -- reach` |
//! | App frame rate, 1280×800 window under Xvfb, lavapipe (commit `6a3c775`) | training 31.9–32.2 FPS, teleoperation 29.9–33.7, π1 29.7–36.3, π3 in the stomach 19.5–25.4 (medians of two runs; drawing 21–43 ms of a frame, the step 5.5–7.7 ms) | `xvfb-run -s "-screen 0 1280x800x24" cargo run --release -- --autotest tests/autotest/fps.txt --out fps` |
//! | Browser page, headless Chromium (SwiftShader WebGL2), 1280×800 (commit `e27abd6`) | 119 control steps/s back to back, 29.6 steps/s real time, 9.1 FPS (teleoperation), 10.6 FPS while training; bundle 15.2 MB, 5.2 MB gzipped (the tet element of `ee758e8`: 150–190 steps/s, 13–14 FPS, 12.3 FPS) | `web/test.sh` |
//! | Step time, default robot (1599 nodes, 1464 wedges), random RL-scale commands (commit `0b3df20`, 5 runs) | median 1.83–2.67 ms, p95 2.06–3.05 ms, 374–546 steps/s; phases: assembly 0.81–1.27 ms, factorization 0.53–0.77, constraint solve 0.22–0.33, rotations 0.25–0.34; interleaved with the build of `e8e3220`: 2.81–4.03 ms (the same floats) | `cargo run --release -- bench --json` (`assets/measurements/bench.jsonl`) |
//!
//! More measurements sit with what they measure: contact penetration and friction in
//! [`sim`], the policies' evaluations and the Pendulum check in [`rl`], the app's and the
//! browser's frame rates in [`app`].
//!
//! # Known limits
//!
//! These are the next steps.
//!
//! - **The stress stiffness is explicit.** Rotations are frozen within a sub-step (see
//!   [`sim::World`]), so the released swing decays ×0.981 per period against the rod's
//!   ×0.904, and undamped runs diverge at θ = 0.5 and gain energy at 0.1 / 10 MPa (`endonav
//!   validate`). Tried: BDF2 (diverged); a chord iteration (rotations updated, the same
//!   factorization), which does not contract under a taut tendon: the 0.3 N load is above
//!   the 120 mm cantilever's Euler load (about 0.16 N) and only the follower cable holds
//!   the compressed body, a coupling the frozen-rotation matrix lacks (in the first step of
//!   a 1 mm pull from rest the tension jumps from 1.7 to 30.5 N); full Newton (the iterate's
//!   rotations, stress and follower stiffness, refactorized), quadratic with the cables
//!   slack, but the tendon-compressed tangent is indefinite, random commands switch the
//!   taut set until an element inverts, and θ = 0.65 damps the swing ×0.64 per period.
//!   Landed as the experimental `WorldConfig::implicit_stress` (`validate
//!   --implicit-stress`): one linearisation with the full tangent, projected where it is
//!   indefinite; θ = 0.65 then never gains energy at 0.1–10 MPa and θ = 0.5 no longer
//!   diverges, but drifts by up to 2.8 E(0) and the swing keeps ×0.56 per period (figures
//!   in [`sim::world`]). Next: a globalised Newton (a line search on the step's incremental
//!   potential, the taut set held within a step) and a second-order integrator that damps
//!   the stiff modes, then the policies retrained on it.
//! - **The app on a CPU rasteriser is at the 30 FPS line.** On lavapipe at 1280×800 it holds
//!   30–32 FPS while training and in the stomach, 39–46 FPS otherwise, on a quiet host; a busy
//!   host takes it under 30. A GPU has no such problem.
//! - **In-app training is slower than `train` on a CPU rasteriser.** It runs on a worker
//!   thread that takes only what drawing leaves: in a 1280×800 window on lavapipe (2 cores)
//!   63–83 env steps/s at 31 FPS, against 161–243 for `train` on 1–2 threads (`app` module
//!   docs). Hiding the training environment drops the window to 10 FPS, leaving the rest to
//!   training.
//! - **The shipped policies are built into the binary** (the browser page fetches them
//!   beside its bundle: `rl::shipped`). A folder in `assets/policies/` of the working
//!   directory (or of the build checkout) takes precedence on the desktop, so a retrained
//!   policy saved there is used without a rebuild.
//! - **The browser page on a software WebGL draws 8–14 FPS at 1280×800** (headless
//!   Chromium on SwiftShader), 8–12 FPS while training, and trains slowly there with the
//!   training environment drawn: one environment step a frame, 8–10 steps/s. Hidden, the
//!   environment gets at least 50 ms of every frame: 41.7 steps/s at 7.1 FPS. A GPU browser
//!   is not limited this way. The bundle is 12.6 MB (4.6 MB gzipped) after LTO and wasm-opt,
//!   3.55 MB of it data built in (`web/README.md`). Saving, loading and screenshots in the
//!   page are left to the desktop app.
//! - **The cut view's plane is vertical and faces the camera**; orbit to cut another way.
//!   The strain colour scale follows each frame's maximum.
//! - **The tendons are drawn over everything**, as if the robot were glass, so all four show.
//! - **A user wall in the app** (`--stomach PATH`) computes its reachable wall on first open
//!   if `<mesh>.reach.json` is missing, as `train` does (minutes).
//! - **Contact is node-to-surface.** Robot surface nodes cannot pass the wall, but a sharp
//!   wall ridge can poke between nodes (2 mm apart along the distal sections, 3.1 mm around).
//!   The stomach's folds are smooth at that scale.
//! - **Friction lags one step.** It uses the previous step's normal force and tangent
//!   direction, so while a load grows the friction sits a little under μ F_n, and on the step a
//!   node starts to slip it can exceed it briefly.
//! - **E_s targets are hard at small tolerances.** The reachable wall is where the tip's centre
//!   came within 5 mm of it; no policy gets within 3 mm, and 0.7–26 % within 5 mm. π3 and π4
//!   were trained for 250 k steps each; longer runs and a smaller training tolerance are the
//!   obvious next experiments.
//! - **π1's precision.** It stops as soon as it is inside 3 mm (median final distance
//!   2.6 mm); in episodes that end at 1 mm it gets there in 66.9 % of them at noise 0.
//!   Retrained at 1 mm it reaches 72.3 %, missing mostly the deep targets, and 92.9 % with
//!   its observation statistics frozen and 1.2 M steps (the `rl` docs; not shipped).
//! - **The circle.** On the wedge element a 50 mm horizontal circle fits at no height
//!   (`endonav workspace`: 37.1 mm at z = −150 mm, 42.9 mm at most), so Fig. 8 is traced on
//!   the largest circle with 2 mm to spare, 40 mm at z = −108 mm, by a policy retrained for
//!   it at 2 mm (`fig8-free-circle`: median 1.74 mm, max 1.99 mm). π2, with its 20 mm
//!   tolerance, moves on at about 19 mm from each point of any circle.
//! - **Training time.** π1 took 38 minutes on a quiet 2-core machine on the tet element,
//!   and 1 h 22 min on the wedge element (commit `7f9283d`), with tests beside it for its
//!   first 37 min. The simulator's step is nearly all of it.
//! - **Step time.** On the wedge element it is 1.8–2.7 ms (374–546 steps/s, commit
//!   `0b3df20`; 2.8–4.0 ms before the rotations ran side by side and the sub-step
//!   compiled for AVX2, at the same floats). Far from the 1 ms aim (issue "Speed"): the
//!   factorization and the solves alone take 0.75–1.1 ms.
//!   - `bench` prints the split: assembly 0.8–1.3 ms, factorization 0.5–0.8, constraint
//!     solve 0.2–0.3, rotations 0.25–0.34 (commit `0b3df20`).
//!   - A constant factorization in rotating frames was tried and diverged (see
//!     `src/sim/solver.rs`).
//! - **Loaded meshes are slower.** A Gmsh robot is integrated with quadratic tets, which do
//!   not lock (within 5 % of the rod reference, `endonav validate --mesh`), but carry about
//!   six times the file's nodes: the shipped 1073-node fixture steps at roughly 60 ms,
//!   against 4–5 ms for the generated wedges.
#![warn(missing_docs)]

pub mod app;
pub mod render;
pub mod rl;
pub mod sim;
pub mod util;
pub mod validate;

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;

#[cfg(all(feature = "python", not(target_arch = "wasm32")))]
pub mod pybind;
