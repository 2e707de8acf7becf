//! Reinforcement learning on the simulator: the paper's navigation environments, a
//! Gymnasium-shaped environment interface, and PPO on burn (networks, losses, the
//! resumable trainer, policy files). This layer uses `sim` only; it knows nothing of
//! rendering or the UI.
//!
//! In the commands below, `endonav` is `cargo run --release --` or `target/release/endonav`.
//!
//! # Navigation environments
//!
//! `src/rl/env.rs` implements the paper's MDP behind a Gymnasium-shaped trait
//! (`src/rl/environment.rs`: `reset(seed)`, `step(action) -> observation, reward, terminated,
//! truncated, info`, with the tip-target distance in mm, success and any simulation error in
//! `info`).
//!
//! - **Observation (Eq. 5).** Tip position (mm), the four tendon values (mm), the last axial
//!   motion (mm), the target (mm), and the step count.
//! - **Action (Eq. 6).** Five values in [−1, 1]: 0.5 mm of tendon and 2 mm of insertion per
//!   step at ±1. Tendon values are clamped to [−7, 7] mm, insertion to [0, 80] mm.
//! - **Reward (Eq. 7).** `R = 1000·[reached] − 8·distance_mm − 1·step`. The step count Re is 1
//!   at the first step.
//! - **Episode ends.** Reaching the tolerance terminates the episode. Step 128 truncates it
//!   (and is bootstrapped). A simulation error truncates it too: it counts as a failure,
//!   carries its reason, is not bootstrapped from the broken state, and training goes on.
//! - **Parallel stepping.** `step_parallel` steps many environments on all cores, with
//!   results independent of the thread count.
//!
//! The target regions (world frame, mm) come from the measured workspace. At full pull the
//! static lateral reach is 42 mm at insertion 0 and 35.5 mm at 80.
//!
//! - **`free-cylinder` (E_f1).** The side of the cylinder of radius 25 mm about the z axis,
//!   for z in [−190, −115]: reachable by bending alone over the whole insertion range. The
//!   radius is below the smallest static reach and above half the largest; a 25 mm bend puts
//!   the tip at z = −113 mm at insertion 0 and −192 mm at 80, so the height is that span less
//!   2 mm at each end.
//! - **`free-sphere` (E_f2).** The ball of radius 55 mm centred at (0, 0, −150). It contains
//!   the paper's Fig. 8 circle (radius 50 mm, horizontal, at z = −150), which lies outside
//!   this model's workspace (see "Where a circle fits").
//! - **`free-circle` (ours).** The side of the cylinder of the circle we trace
//!   ([`env::FIG8_CIRCLE`]: radius 40 mm), for z within 4 mm of its plane (−108 mm),
//!   at a 2 mm tolerance; the trainer chains episodes ([`EnvConfig::chain_episodes`], 8
//!   here): one that reaches its target hands its robot, bent as it ended, to the next, as
//!   the circle goes from point to point. Evaluations start every episode at rest.
//! - **`stomach` (E_s).** Targets on the reachable stomach wall; see "The stomach
//!   environment E_s" below.
//!
//! # PPO
//!
//! PPO-Clip on burn's CPU backend (`src/rl/trainer/`), checked against the list in
//! `ppo.md`: GAE(λ) that bootstraps time-limit truncations with the value of the real final
//! observation and never a terminated or failed step; the raw sampled action and its
//! log-probability are stored and only the environment clips; advantages are normalised per
//! minibatch; entropy bonus, clipped value loss, global gradient-norm clipping; running
//! observation normalisation whose statistics are saved with the policy; reward scaling by the
//! running spread of the discounted return (as CleanRL). Actor 128-64 (tanh) with a tanh on
//! the mean and a learned state-independent log-std; critic 256-256; orthogonal initialisation
//! from our own seeded generator.
//!
//! - **Settings.** All in `PpoConfig` (`src/rl/ppo_config.rs`), overridable by
//!   `--config FILE.toml` (any subset; unknown names are errors). Learning rate 3e-4 (linearly
//!   annealed as CleanRL does: set before each rollout from the budget spent, so the first
//!   update runs at the full rate and none at 0), 8 environments × 256 steps per rollout, 10
//!   epochs, γ 0.99, λ 0.95, clip 0.2, grad-norm 0.5, entropy 0.
//! - **Entropy 0 departs from the paper,** whose loss has an entropy term without a stated
//!   coefficient. 0 is the default of Stable-Baselines3 (the authors' stack) and of CleanRL's
//!   continuous PPO: exploration comes from the learned log-std, and a bonus on it only
//!   widens the Gaussian. `ent_coef` sets one.
//! - **"Batch 512"** is read as the minibatch size, as Stable-Baselines3 (the authors' stack)
//!   names it: each 2048-step rollout is split into 4 minibatches of 512.
//! - **Exploration.** A learned log-std. The navigation policies start it at −0.5
//!   (`assets/configs/navigation.toml`): at CleanRL's std 1 most sampled actions saturate.
//! - **A state machine.** The trainer collects, then updates minibatch by minibatch, and can
//!   be advanced in slices: `step_slice` runs one environment step or one minibatch, `run_for`
//!   runs slices for a time budget (the app calls it each frame), `run_update` runs a whole
//!   update flat out. Slicing and thread count do not change a run (tested bit for bit).
//! - **Determinism.** Every random draw (initial weights, action noise, minibatch order,
//!   episode seeds) comes from ChaCha8 streams derived from (seed, update, environment).
//!
//! Sanity check on Pendulum-v1 (`src/rl/pendulum.rs`, Gymnasium's dynamics), with RL-Zoo's
//! tuned Stable-Baselines3 settings in `assets/configs/pendulum.toml`: gSDE exploration
//! (noise linear in the actor's last hidden layer, redrawn every 4 steps; `rl::policy`),
//! SB3's 64-64 networks with an unbounded mean, no normalisation, a constant learning rate.
//! The file says which two values translate SB3's conventions rather than copy them.
//!
//! ```sh
//! for s in 0 1 2 3 4; do
//!   cargo run --release -- train --env pendulum --config assets/configs/pendulum.toml --out runs/pendulum-$s --steps 100000 --seed $s
//! done
//! ```
//!
//! Two values are retuned from RL-Zoo's: rollouts of 4 × 512 steps instead of 4 × 1024 (twice
//! the updates per sample) and lr 7e-4 instead of 1e-3 (at 512 steps and 1e-3 the median
//! was 33 k, but one seed needed 53 k and the later updates slid back to −350).
//!
//! Steps until an update's episodes first average −400 and −200 (commit `6a96ff9`, 2048
//! steps per update, about 28 s a run on this 2-core VM):
//!
//! | seed | to −400 | to −200 | mean of the last 4 updates |
//! |---|---|---|---|
//! | 0 | 30 720 | 38 912 | −173 |
//! | 1 | 32 768 | 45 056 | −188 |
//! | 2 | 32 768 | 43 008 | −224 |
//! | 3 | 32 768 | 38 912 | −206 |
//! | 4 | 30 720 | 36 864 | −256 |
//! | median | 32 768 | 38 912 | |
//!
//! The reference, Stable-Baselines3 2.9.2 PPO (torch 2.16, CPU), counted the same way, one
//! thread a run, about 80 s a run. With RL-Zoo's settings
//! (`python -m endonav.examples.sb3_pendulum --seeds 0,1,2,3,4`, at commit `0535441`):
//!
//! | seed | to −400 | to −200 | last rollout's mean |
//! |---|---|---|---|
//! | 0 | 40 960 | 73 728 | −140 |
//! | 1 | 36 864 | 53 248 | −193 |
//! | 2 | 40 960 | 53 248 | −176 |
//! | 3 | 40 960 | 61 440 | −186 |
//! | 4 | 45 056 | 61 440 | −228 |
//! | median | 40 960 | 61 440 | |
//!
//! and with the two values endonav retunes (`… --n-steps 512 --learning-rate 7e-4`, at
//! commit `6a96ff9`):
//!
//! | seed | to −400 | to −200 | last rollout's mean |
//! |---|---|---|---|
//! | 0 | 30 720 | 47 104 | −172 |
//! | 1 | 32 768 | 51 200 | −201 |
//! | 2 | 32 768 | 51 200 | −248 |
//! | 3 | 32 768 | 51 200 | −205 |
//! | 4 | 30 720 | 45 056 | −256 |
//! | median | 32 768 | 51 200 | |
//!
//! So the trainer reaches −200 at a median of 39 k steps, all five seeds within 50 k, and
//! SB3 with the same settings at 51 k (61 k with RL-Zoo's); to −400 both take 33 k. With
//! RL-Zoo's own values the trainer needed 61 k, as SB3 (commit `dc7b09f`: 45–66 k), and
//! without gSDE and SB3's networks about 200 k. `cargo test --release --test ppo` pins
//! seed 0: past −200 within 49 152 steps (24 updates), and its deterministic policy better
//! than −200 on 20 fresh episodes (−151). The shipped curve, metrics and `run.json` in
//! `assets/pendulum/` are seed 0's run above.
//!
//! # Training and evaluation
//!
//! A run folder holds `run.json`, `metrics.csv` (one row per update: CleanRL's names
//! `episodic_return`, `episodic_length`, `value_loss`, `policy_loss`, `entropy`,
//! `old_approx_kl`, `approx_kl`, `clipfrac`, `explained_variance`, `SPS`, `learning_rate`, plus
//! `success_rate`, `final_distance_mm`, `sim_errors`), `checkpoint/` (written atomically every
//! 10 updates and on Ctrl+C), `policy/` and `training.png`. `--resume DIR` continues a run
//! (episodes in flight restart, so it is not bit-identical to an uninterrupted run);
//! `--init-from POLICY` starts from a trained policy (the paper's retrain strategy) with its
//! observation and reward-scaling statistics and a fresh optimiser (`--reset-reward-scale`
//! scales rewards afresh; policies saved before the reward statistics were kept start
//! afresh anyway); `--checkpoint-every N` sets the checkpoint interval. A policy is a
//! folder: `model.bpk` (burn's record of actor and critic) and `policy.json` (task,
//! observation layout, normalisation and reward-scaling statistics, tolerance, MDP and
//! region, PPO settings).
//!
//! ```text
//! endonav train --env free-cylinder|free-sphere --out DIR [--seed S] [--steps N | --episodes N]
//!               [--tolerance-mm T] [--init-from POLICY [--reset-reward-scale]] [--resume DIR]
//!               [--config FILE.toml] [--checkpoint-every N] [--stop-after-updates N]
//! endonav eval --policy P [--env E] [--targets N] [--seed S] [--noise 0,15,30,45,60]
//!              [--tolerances 1,2,3,5,10,20] [--out DIR] [--json] [--threads N]
//! endonav circle --policy P [--radius-mm 50] [--points 20] [--out DIR] [--json]
//! endonav path --points FILE.csv [--policy P] [--out DIR] [--json]
//! endonav plot --metrics DIR/metrics.csv --out FILE.png
//! ```
//!
//! - **eval.** The deterministic policy (mean action) on N fresh targets, the same targets at
//!   every noise level. Noise x is the paper's maximum disturbance: a uniform sample in
//!   [−x/100, x/100] added to each action component, then clipped to [−1, 1]. Success at
//!   tolerance T is the paper's: each tolerance is its own set of episodes, which end when
//!   the tip comes within T or after 128 steps, on the same targets and noise draws (one run
//!   to the smallest tolerance gives them all, see [`evaluate`]; `eval.json` says
//!   `"episodes_end_at": "each tolerance"`). The final distance (Fig. 6b), the steps and the
//!   wall loads are those of the episodes ending at the training tolerance (`--tolerance-mm`).
//!   Simulation errors count as failures. `--out` writes `eval.json`,
//!   `success_vs_tolerance.{csv,png}` (Fig. 6a) and `final_distance.csv` with
//!   `final_distance_density.png` (Fig. 6b).
//! - **circle.** Fig. 8: 20 points on a horizontal circle centred on the axis (by default
//!   40 mm at z = −108 mm, `--radius-mm` and `--z-mm` set another), followed closed loop
//!   without reset; the policy moves to the next point on
//!   success (its training tolerance) or after 128 steps. The error of a point is the distance
//!   when it moves on. `--json` gives `radius_mm`, `z_mm`, `median_error_mm`,
//!   `max_error_mm` and every point; `--out` writes `circle.{json,csv,png}`.
//! - **path.** Any path, followed as the circle is: the points of a CSV file (x,y,z in mm,
//!   world frame, separated by commas, semicolons or spaces; a header line and `#` comments
//!   are skipped), in order, by the shipped π1 (3 mm) unless `--policy` names another
//!   (`cli::path` says why not π2, whose 20 mm tolerance leaves each point up to 20 mm
//!   off). The same report and files (`path.{json,csv,png}`, the PNG a top view).
//! - **Recordings and replay** ([`recording`]). `eval --record DIR` writes every episode as
//!   `noise-N-target-I.json`; the app's record button writes `recordings/SCENE-SECONDS.json`
//!   (from rest: the robot is reset when it starts); every autotest writes
//!   `OUT/recording-K.json`, one per scene it visits. A recording holds the task and its
//!   settings, the policy's name, the machine's commit, platform and CPU features, and each
//!   control step's action, target and external forces (the mouse spring), with the tip
//!   after it. `endonav replay FILE [--out DIR [--gif] [--every N]] [--json]` replays it
//!   headless and reports `steps`, `final_tip_mm`, `matches_recording` (every tip position
//!   equal to the bit) and `max_tip_deviation_mm`, and names what differs from the
//!   recording's machine (bit for bit holds on the same commit, platform and CPU
//!   features). Another format or version, a damaged or edited file (an FNV-1a checksum),
//!   is refused with exit code 2. Not recorded: live training in the app (its trainer's
//!   slices follow wall time; the policy it produces can be saved and evaluated instead).
//! - **--stop-after-updates N** stops a run after N updates with a checkpoint and leaves the
//!   budget, and so the learning-rate schedule, as it is: the first N rows of `metrics.csv`
//!   are those of the whole run (`tests/reproduce.rs` checks π1's first 2 this way).
//!
//! Smoke versions, as `.ci/run` runs them:
//!
//! ```sh
//! endonav train --env free-cylinder --out /tmp/smoke --steps 4096      # two updates
//! endonav eval --policy assets/policies/pi1-free-cylinder --targets 20 --json
//! endonav circle --policy assets/policies/pi2-free-sphere --json
//! endonav bench --steps 50 --trainer                                   # also times the trainer's slices
//! ```
//!
//! # The shipped policies
//!
//! Each policy folder in `assets/policies/` holds its `metrics.csv`, `training.png`, and
//! `eval/` (π2 also `circle/`; π2, π3 and π4 `eval-stomach/`) as the commands below wrote
//! them; the figures here are read from those files. The policy and model files of the
//! app's four (π1, π2, π3 and the Fig. 8 circle policy) are built into the binary, or
//! fetched by the browser page ([`shipped`]).
//!
//! ## π1: free-cylinder
//!
//! `assets/policies/pi1-free-cylinder`, trained on `free-cylinder` with a 3 mm tolerance, on
//! the wedge element with steps split at fast turns, from the clean tree of commit `7f9283d`
//! in one uninterrupted run:
//!
//! ```sh
//! endonav train --env free-cylinder --config assets/configs/navigation.toml --out runs/pi1 --steps 1200000 --seed 1
//! ```
//!
//! Its `run.json` records that command, the commit and the CPU features. `cargo test
//! --release --test reproduce` runs the recorded command for 2 updates
//! (`--stop-after-updates 2`) and checks that they give the first 2 rows of the shipped
//! `metrics.csv` bit for bit, timing columns aside. On a machine whose platform or CPU
//! features differ from the recorded ones, it prints the differences instead of failing.
//!
//! An earlier seed on the tet element (`ee758e8`), run on a quiet machine, gave these
//! figures. `endonav train --env free-cylinder --config assets/configs/navigation.toml --out
//! runs/seed7 --steps 1200000 --seed 7` took **38 min 17 s** (median 527 steps/s, 27 234
//! episodes; training success passed 90 % at 391 k steps, 12 min). Then `endonav eval
//! --policy runs/seed7/policy --targets 1000 --seed 99 --noise 0,15,30` gave 100.0 %,
//! 100.0 % and 99.9 % within 3 mm.
//!
//! A quarter of an hour on the wedge element (issue "Speed", point 4: π1 from scratch in
//! ≤ 15 min to ≥ 90 % within 3 mm): the same command with `--steps 307200 --seed 31 --out
//! runs/pi1-15min` took 15 min 24 s at commit `42fc339` (a median 2.62 ms a step, 19.9 ms
//! a minibatch), training success ending at 72–83 %, and `endonav eval --policy
//! runs/pi1-15min/policy --targets 1000 --seed 99 --noise 0,15,30 --tolerances 3
//! --tolerance-mm 3` gave 78.0, 82.9 and 87.8 % within 3 mm. A larger learning rate with
//! shorter rollouts did worse (20–41 % after 300 k steps, commit `d006734`'s configs, since
//! removed). At commit `0b3df20` (the same floats on a step about 1.4× faster) the same
//! command with `--steps 393216 --seed 31 --out runs/pi1-15min-c` took 16 min 30 s (397
//! steps/s, the host slow for part of it), training success ending at 82–83 %, and
//! `endonav eval --policy runs/pi1-15min-c/policy --targets 5000 --seed 99 --noise 0,15,30
//! --tolerances 3 --tolerance-mm 3` gave 75.2, 79.9 and 85.1 % within 3 mm (18 min 17 s):
//! the extra steps a faster step buys do not reach 90 % on this schedule either; the shipped
//! π1's run passed 90 % training success only near 460 k steps.
//!
//! Evaluation on 1000 fresh targets (`assets/policies/pi1-free-cylinder/eval/eval.json`),
//! Fig. 6a and 6b, each tolerance its own episodes, measured at commit `14b68cf` on the
//! wedge element:
//!
//! ```sh
//! endonav eval --policy assets/policies/pi1-free-cylinder --targets 1000 --seed 2024 --out assets/policies/pi1-free-cylinder/eval
//! ```
//!
//! | noise | ≤ 1 mm | ≤ 2 mm | ≤ 3 mm | ≤ 5 mm | ≤ 10 mm | ≤ 20 mm | median final distance | mean steps |
//! |---|---|---|---|---|---|---|---|---|
//! | 0 % | 66.9 % | 89.1 % | 96.0 % | 100.0 % | 100.0 % | 100.0 % | 2.64 mm | 30.2 |
//! | 15 % | 68.9 % | 93.6 % | 98.0 % | 100.0 % | 100.0 % | 100.0 % | 2.64 mm | 28.8 |
//! | 30 % | 68.6 % | 95.1 % | 99.7 % | 100.0 % | 100.0 % | 100.0 % | 2.57 mm | 28.0 |
//! | 45 % | 59.0 % | 96.5 % | 99.6 % | 100.0 % | 100.0 % | 100.0 % | 2.53 mm | 29.6 |
//! | 60 % | 48.4 % | 93.5 % | 99.4 % | 100.0 % | 100.0 % | 100.0 % | 2.52 mm | 32.5 |
//!
//! 1000 targets, seed 2024, final distances and steps at 3.0 mm; 386 050 steps in 1124 s
//! (343 steps/s).
//!
//! The pass mark (≥ 90 % within 3 mm at noise 0, 15 and 30 %) holds. The π1 this run
//! replaced (trained at `3a3eb8e`, without the split steps) had 92.3 / 94.3 / 95.9 % within
//! 3 mm and 40.1 % within 1 mm at noise 0; the tet-trained one before it 100.0 % and 68.3 %.
//! Near misses go on towards the target, and noise helps them get in (96.0 % at noise 0,
//! 99.7 % at 30 %). Figures: `assets/policies/pi1-free-cylinder/eval/success_vs_tolerance.png`
//! (success versus tolerance) and
//! `assets/policies/pi1-free-cylinder/eval/final_distance_density.png` (final distance
//! densities).
//!
//! Training (`assets/policies/pi1-free-cylinder/metrics.csv`): 1 200 128 environment steps,
//! 26 707 episodes (the paper: 52 634) and 586 updates. It took 1 h 22 min of wall time on
//! this 2-core machine, with the test suite beside it for its first 37 min: a median of
//! 271 env steps/s including the updates. The training success rate (stochastic policy,
//! mean of 10 updates) passed 90 % after 360 k steps (29 min) and 95 % after 512 k steps
//! (42 min), and ended at 99.3 %. Curve:
//! `assets/policies/pi1-free-cylinder/training.png`.
//!
//! **π1 retrained at 1 mm**: experiments toward sub-millimetre navigation, in
//! [`precise`]. The best ships as `assets/policies/pi1-precise` (not built into the app): on
//! 5000 fresh targets 99.56 % within 1 mm at noise 0 and 96.52 % at 30 %, median final
//! distance 0.78 mm.
//!
//! ## π2: free-sphere, and the Fig. 8 circle
//!
//! `assets/policies/pi2-free-sphere`: the shipped π1 retrained on `free-sphere` with the
//! paper's 20 mm tolerance (the retrain strategy; the paper does not say how π2 started),
//! from the clean tree of commit `7d163f0` on the wedge element, in one uninterrupted run.
//! π2, π3 and π4 each ship a `run.json` with their command, commit and CPU features, and
//! `tests/reproduce.rs` reruns the first 2 updates of each, as it does π1's.
//!
//! ```sh
//! endonav train --env free-sphere --init-from assets/policies/pi1-free-cylinder --config assets/configs/navigation.toml --out runs/pi2 --steps 200000 --seed 2
//! endonav eval --policy runs/pi2/policy --targets 1000 --seed 2024 --out runs/pi2-eval
//! endonav circle --policy runs/pi2/policy --out runs/pi2-circle
//! ```
//!
//! Evaluation on 1000 fresh targets in the ball (`assets/policies/pi2-free-sphere/eval/eval.json`),
//! each tolerance its own episodes, measured with the build of commit `7d163f0`, which
//! trained it:
//!
//! ```sh
//! endonav eval --policy assets/policies/pi2-free-sphere --targets 1000 --seed 2024 --out assets/policies/pi2-free-sphere/eval
//! ```
//!
//! | noise | ≤ 1 mm | ≤ 2 mm | ≤ 3 mm | ≤ 5 mm | ≤ 10 mm | ≤ 20 mm | median final distance | mean steps |
//! |---|---|---|---|---|---|---|---|---|
//! | 0 % | 3.9 % | 11.6 % | 22.7 % | 42.4 % | 76.6 % | 99.9 % | 19.06 mm | 13.8 |
//! | 15 % | 3.5 % | 12.7 % | 22.7 % | 43.1 % | 77.9 % | 99.9 % | 19.04 mm | 14.3 |
//! | 30 % | 3.4 % | 15.1 % | 25.4 % | 46.4 % | 79.9 % | 99.9 % | 19.04 mm | 15.0 |
//! | 45 % | 4.4 % | 16.1 % | 28.4 % | 49.2 % | 82.9 % | 100.0 % | 19.08 mm | 15.6 |
//! | 60 % | 3.6 % | 18.0 % | 32.2 % | 52.6 % | 83.9 % | 100.0 % | 19.13 mm | 16.4 |
//!
//! 1000 targets, seed 2024, final distances and steps at 20.0 mm; 624 909 steps in 2923 s
//! (beside the stomach evaluations for part of it).
//!
//! π2 reaches all but one of the 1000 targets within its 20 mm tolerance (all at noise 45 %
//! and 60 %) in about 14 steps. Episodes that go on get within 10 mm of 77–84 % of the
//! targets and within 3 mm of 23–32 %, though it was never rewarded for going closer. The π2
//! shipped before it (retrained on the tet element from an older π1, evaluated on the
//! wedges at `b0f7af3`) read 100.0 %, 87–91 % and 39–44 %. The paper's Fig. 8 circle, 50 mm
//! at z = −150 mm (`assets/policies/pi2-free-sphere/circle/circle.json`; 18.6 mm at the build
//! of commit `7d163f0`, the same to the last digit again at `f9ebdb7`): median error
//! 18.6 mm, max 20.0 mm, 20 of 20 points reached within 20 mm; the reached points lie inside
//! the 50 mm circle, at about 35 mm from the axis, since the policy moves on as soon as it is
//! within 20 mm. On the circle we trace (40 mm at −108 mm) it gives 18.2 / 19.9 mm:
//!
//! ```sh
//! endonav circle --policy assets/policies/pi2-free-sphere --radius-mm 50 --z-mm -150 \
//!     --workspace assets/workspace/workspace.json --out assets/policies/pi2-free-sphere/circle
//! ```
//! Retraining took 200 704 steps, 13 126 episodes and 23 min 9 s (beside π4's training).
//! Figure: `assets/policies/pi2-free-sphere/circle/circle.png` (π2 on the Fig. 8 circle).
//!
//! **Where a circle fits.** `endonav workspace` maps the radii the tip can hold at each
//! height (`rl::workspace`: a quasi-static sweep over insertion, pull and two bending
//! directions; at commit `32b3dd1`, 1230 held poses, 59 s on 2 threads beside a soak):
//!
//! ```sh
//! endonav workspace --radius-mm 50 --out assets/workspace
//! ```
//!
//! | z (mm) | −180 | −160 | −150 | −140 | −120 | −100 |
//! |---|---|---|---|---|---|---|
//! | largest circle radius (mm) | 35.3 | 36.4 | 37.1 | 37.8 | 39.5 | 42.9 |
//!
//! A 50 mm circle fits at no height on the wedge element: the tip reaches at most 43.8 mm
//! from the axis toward a tendon (45.7 mm between two) with both at their 7 mm limit at
//! insertion 0, and the section's outer radius shrinks as the robot is inserted. The
//! largest horizontal circle is 42.9 mm at z = −100 mm, at the pull limit; at the circle's
//! height of −150 mm it is 37.1 mm. The paper's 50 mm is therefore outside this model's
//! reach (figure: `assets/workspace/workspace.png`).
//!
//! ## The Fig. 8 circle policy
//!
//! A 20 mm policy cannot trace a circle to 2 mm, and π1 (3 mm, trained on the whole
//! cylinder) misses the circle's band by more than that. `fig8-free-circle` is π1 retrained
//! on `free-circle` (targets on a band about the largest circle the map holds with 2 mm to
//! spare, 40 mm at z = −108 mm; tolerance 2 mm; up to 8 episodes chained, each starting where
//! the last reached its target, as the circle goes from point to point). Its settings are
//! `assets/configs/fig8.toml`: π1's exploration narrowed to std e^−2 of the action range
//! (π1's own moves the tip by more than 2 mm a step) and π1's observation statistics frozen.
//! Left to update, the running statistics moved the band's normalised target height by about
//! 0.2 σ (4 mm) within 60 k steps, and success at 2 mm fell from 61 to 0 % at every learning
//! rate tried (3e-4, 1e-4, 5e-5). Trained from the clean tree of commit `b969ee6`:
//!
//! ```sh
//! endonav train --env free-circle --init-from assets/policies/pi1-free-cylinder --config assets/configs/fig8.toml --out runs/fig8 --steps 800000 --seed 8
//! ```
//!
//! 800 768 steps, 24 611 episodes, 35 min 40 s on 2 threads; training success at 2 mm went
//! from 61 % to 99–100 % by update 200 of 391 (`training.png`). With the build of commit
//! `f9ebdb7`:
//!
//! ```sh
//! endonav circle --policy assets/policies/fig8-free-circle --workspace assets/workspace/workspace.json \
//!     --out assets/policies/fig8-free-circle/circle
//! endonav circle --policy assets/policies/fig8-free-circle --radius-mm 50 --workspace assets/workspace/workspace.json \
//!     --out assets/policies/fig8-free-circle/circle-50
//! endonav eval --policy assets/policies/fig8-free-circle --env free-circle --targets 1000 --seed 2024 \
//!     --noise 0,30 --tolerances 1,2,3,5,10 --tolerance-mm 2 --out assets/policies/fig8-free-circle/eval
//! ```
//!
//! - **The circle, 40 mm at z = −108 mm:** median error 1.74 mm, max 1.99 mm, 20 of 20 points
//!   within 2 mm (`circle/circle.png` draws the section's outer and inner edges with the
//!   planned and reached points; the robot moves on at 2 mm, in about 15 steps a point).
//! - **The paper's 50 mm** (at the same height, `circle-50`): median 9.7 mm, max 13.5 mm,
//!   none within 2 mm; the section's outer edge lies at 42.0–42.7 mm there, so the policy
//!   stops at the edge it can hold.
//! - **1000 fresh band targets** (`eval/eval.json`, each tolerance its own episodes): within
//!   2 mm 97.8 % at noise 0 and 99.3 % at 30 %, within 3 mm 100 %, within 1 mm 59.8 % and
//!   88.5 % (it was never rewarded for going closer than 2 mm; noise lifts success, as it
//!   does for π1 at 3 mm); median final distance 1.83 and 1.71 mm.
//!
//! The app's circle button uses this policy in the free scenes (it is built in, so the page
//! has it too). It is not π2: π2 stays the paper's 20 mm policy that π3 starts from.
//!
//! # The stomach environment E_s
//!
//! `--env stomach`: the robot starts as in free space, straight at insertion 0, which puts it
//! down the esophagus with the tip just past the cardia (our reading of Fig. 7d's initial
//! posture). Observation, action and reward are the free-space ones. Targets are drawn,
//! area-weighted, on the reachable part of the wall (the wall itself and contact are in the
//! `sim` module's docs): the triangles within 5 mm of a tip position visited by a seeded
//! sweep of 100 000 steps. The sweep chains random waypoints (every tendon value and the
//! insertion uniform in their ranges, a new waypoint every 8–32 steps) approached at the
//! MDP's action scale in episodes of 128 steps from the initial pose; random waypoints reach
//! the workspace's edges, which independent random actions average away. **Reachable: 5018 of
//! 35 144 triangles, 15.2 % of the wall's area**, from 100 096 tip positions (304 s on 2
//! threads, commit `203aec0`, wedge element; the stiffer tet element reached 10.2 %; the
//! same triangles again at `5db9bb2`, whose fingerprint covers the robot's elements). The
//! result is cached as `<mesh>.reach.json` beside the mesh (the shipped one ships with it:
//! [`shipped`]) and recomputed when the wall, the robot's model (nodes, elements) or its
//! configuration changes:
//!
//! ```sh
//! cargo run --release -- reach --stomach assets/stomach/stomach.obj   # recompute the shipped cache
//! ```
//!
//! **The set has not converged.** The same sweep at other lengths (seed 1, each on a copy of
//! the shipped wall so its cache stays, build of commit `f9ebdb7`): 8.6 % of the wall at
//! 25 k steps, 11.9 % at 50 k, 15.3 % at 100 k (5035 triangles: 17 more than the shipped
//! cache, whose sweep ran on older code), 18.3 % at 200 k (303 s). Each doubling adds about
//! 3 points, 20 % of the set at the last; the robot, held to 80 mm of insertion, keeps
//! finding new wall at the edge of its reach (issue "Policies retrained", point 4).
//!
//! ```sh
//! cp assets/stomach/stomach.obj /tmp/s/ && endonav reach --stomach /tmp/s/stomach.obj --steps 200000
//! ```
//!
//! The training tolerance of E_s is 5 mm (the paper does not give it; at 10 mm π2 already
//! succeeds on 91 % of the training targets, which would leave nothing for contact to teach).
//!
//! ## π3, π4 and Fig. 7f
//!
//! ```sh
//! endonav train --env stomach --init-from assets/policies/pi2-free-sphere --config assets/configs/navigation.toml --steps 250000 --seed 3 --out runs/pi3
//! endonav train --env stomach --config assets/configs/navigation.toml --steps 250000 --seed 4 --out runs/pi4
//! cargo run --release -- eval --policy assets/policies/pi3-stomach-retrained --env stomach \
//!     --targets 300 --seed 2026 --noise 0,30 --tolerances 3,5,10,15,20 --tolerance-mm 3 \
//!     --out assets/policies/pi3-stomach-retrained/eval-stomach    # likewise for π2 and π4
//! cargo run --release -- plot --compare "pi2 free space=assets/policies/pi2-free-sphere/eval-stomach,pi3 retrained=assets/policies/pi3-stomach-retrained/eval-stomach,pi4 direct=assets/policies/pi4-stomach-direct/eval-stomach" \
//!     --out assets/figures/fig7f-stomach.png
//! ```
//!
//! π3 (`assets/policies/pi3-stomach-retrained`) is π2 retrained in the stomach
//! (`--init-from`), π4 (`assets/policies/pi4-stomach-direct`) is trained from scratch there,
//! both for 251 904 steps (33.5 and 31.4 min, run side by side on the 2 cores with other
//! jobs), from the clean tree of commit `7d163f0` on the wedge element and its reachable
//! wall; π3 started from the π2 committed at `2b587f2`. All three are evaluated on the same
//! fresh wall targets with the same episode end (3 mm, so every episode runs its 128 steps
//! and "within T" is first passage within T, which is the episode ending at T), noise 0,
//! with the build of commit `7d163f0`:
//!
//! | success within | 3 mm | 5 mm | 10 mm | 15 mm | 20 mm |
//! |---|---|---|---|---|---|
//! | π2 (free space), 300 targets | 0 % | 0.7 % | 64.7 % | 91.0 % | 98.7 % |
//! | **π3 (retrained)**, 300 targets | 0 % | **25.7 %** | **78.7 %** | 89.7 % | 97.7 % |
//! | π4 (direct), 300 targets | 0 % | 18.7 % | 66.3 % | 83.0 % | 95.7 % |
//! | π2, 50 targets (the paper's count) | 0 % | 2 % | 62 % | 92 % | 98 % |
//! | π3, 50 targets | 0 % | 32 % | 80 % | 88 % | 98 % |
//! | π4, 50 targets | 0 % | 24 % | 62 % | 82 % | 96 % |
//!
//! Figure: `assets/figures/fig7f-stomach.png` (Fig. 7f: success versus tolerance in the
//! stomach; `fig7f-stomach-50.png` for the 50 targets, drawn likewise from `eval-stomach-50`,
//! `--targets 50 --seed 50`).
//!
//! **π3 leads where contact matters, but the paper's π2 > π4 does not hold.** On 300 targets
//! one standard error of an unpaired difference is about 3.5 points at 10 mm. π3 leads π4 by
//! 12 points at 10 mm and 7 at 5 mm, which is clear; π2 and π4 tie at 10 mm (64.7 against
//! 66.3 %), π2 and π3 tie at 15 and 20 mm, and π4 trails both there. The free-space π2
//! almost never gets within 5 mm (0.7 %): it never touches the wall (a median 0 % of its
//! steps), so it stops short of targets on it. No policy gets within 3 mm: the tip's centre
//! only comes that close to the wall head-on. With 30 % action noise the table barely moves
//! (`eval-stomach/eval.json`). The wall load differs in kind: π4 learned to lean on the wall
//! (it touches it in a median 61 % of its steps, against 6.6 % for π3), at a median peak
//! contact force of 0.017 N against 0.009 N for π3. The policies shipped before, trained on
//! the tet element and evaluated on the wedges (commit `14596b3`), read 82.3 / 85.3 / 61.3 %
//! in the 10 mm column: that π2 came from an older π1 and touched the wall in 12.5 % of its
//! steps.
//!
//! The training curves share one plot:
//!
//! ```sh
//! endonav plot --metrics "pi3 retrained from pi2=assets/policies/pi3-stomach-retrained/metrics.csv,pi4 trained directly=assets/policies/pi4-stomach-direct/metrics.csv" --out assets/figures/stomach-training.png
//! ```
//!
//! π3 starts where π2 left off (0 % stochastic training success at 5 mm over its first 10
//! updates, a first explained variance of 0.40 with π2's reward scaling carried over) and
//! ends at 31 % (mean of its last 10 updates); π4 starts at 0 % and ends at 23 %, with a
//! return that never catches up (−25 700 against −18 100 over the last 10 updates; figure:
//! `assets/figures/stomach-training.png`, π3 and π4 training in the stomach).
//!
//! ## The stomach task that can be won
//!
//! `--env stomach-deep` lets the robot 200 mm in, into the body of the stomach, where its
//! back end lies along the wall, measures success against the wall target moved the body's
//! radius plus 1 mm inward, and draws targets from a reachable set that has settled (34.4 %
//! of the wall). Its definition, its reachable wall and the policies trained on it are in
//! [`stomach_deep`]. The shipped π3 and π4 stay E_s's until they are retrained there.

pub mod env;
pub mod environment;
pub mod error;
pub mod evaluate;
pub mod gae;
pub mod metrics;
pub mod normalize;
pub mod pendulum;
pub mod policy;
pub mod policy_file;
pub mod ppo_config;
pub mod precise;
pub mod reach;
pub mod recording;
pub mod run_folder;
pub mod shipped;
pub mod stomach_deep;
pub mod stomach_scene;
pub mod tasks;
pub mod trainer;
pub mod workspace;

pub use env::{Action, EnvConfig, NavEnv, Observation, StepResult, TargetRegion};
pub use environment::{Environment, PendulumEnv, Step, StepInfo, step_parallel};
pub use error::RlError;
pub use metrics::UpdateMetrics;
pub use policy_file::{Policy, PolicyMeta};
pub use ppo_config::PpoConfig;
pub use tasks::Task;
pub use trainer::{Budget, EpisodeRecord, Trainer, TrainerState};
