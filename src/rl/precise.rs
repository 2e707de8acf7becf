//! π1 at a 1 mm tolerance (issue "Policies retrained", point 1): the experiments, each with
//! the command that ran it and the figures it gave. The paper's 3 mm π1 stays the default
//! ([`crate::rl`], "The shipped policies"); the best 1 mm policy ships beside it as
//! `assets/policies/pi1-precise` (the last section): on 5000 fresh targets 99.56 % within
//! 1 mm at noise 0 and 96.52 % at 30 %, 100 % within 3 mm at both, median final distance
//! 0.78 mm, which misses the aim of ≤ 0.7 mm. The last sections measure why: the tip is
//! still moving when it enters the ball, the 12-d observation has no velocity, and the
//! policy's step lands a median 0.72 mm from the target where the best single action would
//! land 0.30 mm from it; neither a settle under the disturbance nor a stronger approach
//! term changed that.
//!
//! The aim: ≥ 95 % within 1 mm and ≥ 99.8 % within 3 mm at noise 0 and 30 % on fresh
//! targets, median final distance ≤ 0.7 mm at noise 0. Every evaluation below is
//! `endonav eval --policy runs/X/policy --targets 1000 --seed 77 --noise 0,30 --tolerances
//! 1,3 --tolerance-mm 1` unless it says otherwise.
//!
//! **Narrowed exploration.** From the clean tree of commit
//! `af083e7`, with π1's exploration narrowed (`assets/configs/precise.toml`):
//!
//! ```sh
//! endonav train --env free-cylinder --init-from assets/policies/pi1-free-cylinder --config assets/configs/precise.toml --tolerance-mm 1 --steps 600000 --seed 11 --out runs/pi1-1mm
//! endonav eval --policy runs/pi1-1mm/policy --targets 1000 --seed 77 --noise 0,30 --tolerances 1,3 --tolerance-mm 1
//! ```
//!
//! 600 064 steps, 24 min 43 s. Training success at 1 mm (stochastic) rose from 70 to 84 %
//! by 270 k steps and fell back to 72–76 %. On 1000 fresh targets the policy gets within
//! 1 mm of 72.3 % (noise 0) and 68.1 % (30 %), within 3 mm of 98.1 and 99.6 %, median final
//! distance 0.90 mm: above the shipped π1's 66.9 %, far below the 95 % aimed at. The misses
//! are the deep targets: of 200 (seed 77, recorded with `--record`), 73 % of those below
//! z = −175 mm are missed and none above −130 mm. They need the most insertion, so the
//! longest, softest free length, where a unit of action moves the tip most; a missed
//! episode comes within 1.0–3.6 mm (median 1.28) and then drifts 3–20 mm away by step 128.
//! The 12-d observation has no tip velocity.
//!
//! With π1's observation statistics frozen as well, and then for twice the steps:
//!
//! ```sh
//! endonav train --env free-cylinder --init-from assets/policies/pi1-free-cylinder --config assets/configs/precise-frozen.toml --tolerance-mm 1 --steps 600000 --seed 11 --out runs/pi1-1mm-frozen
//! endonav train --env free-cylinder --init-from assets/policies/pi1-free-cylinder --config assets/configs/precise-frozen.toml --tolerance-mm 1 --steps 1200000 --seed 12 --out runs/pi1-1mm-frozen-long
//! ```
//!
//! (the clean tree of commits `90bea50` and `8f7379b`, 14 min 38 s and 30 min 25 s on 2
//! threads), evaluated as above:
//!
//! | run | ≤ 1 mm, noise 0 | ≤ 1 mm, 30 % | ≤ 3 mm, noise 0 | ≤ 3 mm, 30 % | median final |
//! |---|---|---|---|---|---|
//! | `precise.toml`, 600 k steps | 72.3 % | 68.1 % | 98.1 % | 99.6 % | 0.90 mm |
//! | `precise-frozen.toml`, 600 k | 81.6 % | 73.8 % | 99.0 % | 99.3 % | 0.87 mm |
//! | `precise-frozen.toml`, 1.2 M | 92.9 % | 81.7 % | 99.6 % | 99.9 % | 0.80 mm |
//!
//! The long run's training success (stochastic) rose from 71 to 89–93 % and was still rising
//! slowly at the end. Close to the aim (≥ 95 % within 1 mm and ≥ 99.8 % within 3 mm at noise
//! 0 and 30 %, median ≤ 0.7 mm) and not there; noise costs 11 points at 1 mm. Not shipped: a
//! new π1 would also change what π2, π3, π4 and the circle policy were retrained from.
//!
//! **Training under the disturbance** (`disturbance_percent` in [`PpoConfig`](crate::rl::PpoConfig): the paper's
//! noise added to the actions the environments are given, the stored action and its
//! log-probability the policy's own). The long run retrained on with 30 % of it
//! (`assets/configs/precise-disturbed.toml`, commit `86da52a`, seed 13) was stopped after
//! 420 k steps: on the same 300 targets (seed 77) it had fallen from 92.0 / 86.0 % within
//! 1 mm (noise 0 / 30 %) to 85.0 / 84.7 %, training success flat at 78–80 %:
//!
//! ```sh
//! endonav train --env free-cylinder --init-from runs/pi1-1mm-frozen-long/policy --config assets/configs/precise-disturbed.toml --tolerance-mm 1 --steps 1200000 --seed 13 --out runs/pi1-1mm-disturbed
//! endonav eval --policy runs/pi1-1mm-disturbed/policy --targets 300 --seed 77 --noise 0,30 --tolerances 1,3 --tolerance-mm 1
//! ```
//!
//! **The shaped approach term** ([`EnvConfig::depth_reward_per_mm`](crate::rl::EnvConfig::depth_reward_per_mm): a reaching step also
//! earns w·(T − d)), retrained on from the long run, 600 k steps each (commits `d514679` and
//! `008c2cb`, 29 min 30 s and 21 min 19 s on 2 threads), evaluated on the 1000 targets above:
//!
//! ```sh
//! endonav train --env free-cylinder --init-from runs/pi1-1mm-frozen-long/policy --config assets/configs/precise-depth.toml --tolerance-mm 1 --steps 600000 --seed 14 --out runs/pi1-1mm-depth-chained
//! endonav train --env free-cylinder --init-from runs/pi1-1mm-depth-chained/policy --config assets/configs/precise-depth-strong.toml --tolerance-mm 1 --steps 600000 --seed 15 --out runs/pi1-1mm-depth-strong
//! ```
//!
//! | run | ≤ 1 mm, noise 0 | ≤ 1 mm, 30 % | ≤ 3 mm, noise 0 | ≤ 3 mm, 30 % | median final |
//! |---|---|---|---|---|---|
//! | then `precise-depth.toml` (w = 500 per mm), 600 k | 95.8 % | 87.5 % | 100.0 % | 99.9 % | 0.80 mm |
//! | then `precise-depth-strong.toml` (w = 3000), 600 k | 98.1 % | 87.5 % | 100.0 % | 99.8 % | 0.77 mm |
//! | then `precise-depth-disturbed.toml` (w = 3000, 15 % disturbance), 400 k | 96.3 % | 89.1 % | 100.0 % | 99.9 % | 0.81 mm |
//!
//! (the last: commit `c12d83d`, seed 16, 24 min 21 s, `--init-from
//! runs/pi1-1mm-depth-strong/policy`). Noise 0 passes the aim (≥ 95 % within 1 mm, ≥ 99.8 %
//! within 3 mm); the 30 % noise (at most 89.1 %) and the median (at best 0.77 mm against
//! ≤ 0.7) do not. Training under the disturbance trades noise-0 success for noise-30 success
//! instead of raising both, and the term moves the median
//! little: the first step inside the ball is what ends the episode, and near the deep
//! targets a step moves the tip by about as much as the ball's radius. A chain of runs
//! from `runs/`, so not shippable as it stands: a shipped policy reproduces from a
//! committed one (`tests/reproduce.rs`).
//!
//! **Why noise costs at 1 mm.** Of 200 targets (seed 77) at 30 % noise the strong-term
//! policy missed 23 (`eval … --noise 30 --record DIR`, read back from the recordings): in
//! each, the tip came within 1.0–2.1 mm (median 1.15) and then swung 2–18 mm about the
//! target for the rest of the 128 steps, shallow targets (z = −117 mm) as well as deep ones.
//! The disturbance sets off the hanging robot's swing, which this model damps little
//! (×0.981 of the amplitude per period, `sim::world`), and the 12-d observation has no
//! velocity to damp it with; an episode that ends at the first step inside the ball never
//! asks the policy to stop there.
//!
//! **Episodes that go on inside the tolerance** ([`EnvConfig::settle_steps`](crate::rl::EnvConfig::settle_steps)):
//! with 2, an episode succeeds once the tip has stayed inside 1 mm for 2 more steps (3 in a
//! row), Rf paid then, the approach term on each step inside. Retrained on from the strong
//! term's policy with `assets/configs/precise-settle.toml` (commit `7700ddc`, clean tree),
//! then once more from that:
//!
//! ```sh
//! endonav train --env free-cylinder --init-from runs/pi1-1mm-depth-strong/policy --config assets/configs/precise-settle.toml --tolerance-mm 1 --steps 400000 --seed 17 --threads 1 --out runs/pi1-1mm-settle
//! endonav train --env free-cylinder --init-from runs/pi1-1mm-settle/policy --config assets/configs/precise-settle.toml --tolerance-mm 1 --steps 800000 --seed 19 --out runs/pi1-1mm-settle-long
//! endonav eval --policy runs/pi1-1mm-settle-long/policy --targets 1000 --seed 77 --noise 0,30 --tolerances 1,3 --tolerance-mm 1 --settle-steps 0
//! ```
//!
//! (27 min 0 s on one thread beside the run below, and 39 min 53 s on 2 threads). Training
//! success (stochastic, settled) went from 35 to 65 % and from 54 to 80–86 %. Evaluated three
//! ways: `--settle-steps 0` (the paper's success, the first step inside ends the episode)
//! and `--settle-steps 2` (the training's episode; final distances after settling), and 1:
//!
//! | run | episodes | ≤ 1 mm, noise 0 | ≤ 1 mm, 30 % | ≤ 3 mm, noise 0 | ≤ 3 mm, 30 % | median final, noise 0 / 30 % |
//! |---|---|---|---|---|---|---|
//! | `precise-settle.toml`, 400 k | paper's | 95.7 % | 90.0 % | 100.0 % | 100.0 % | 0.79 / 0.83 mm |
//! | | settle 2 | 81.4 % | 28.0 % | 100.0 % | 99.2 % | 0.75 / 2.93 mm |
//! | then 800 k more | paper's | **98.5 %** | **96.0 %** | 100.0 % | 100.0 % | 0.80 / 0.81 mm |
//! | | settle 2 | 93.0 % | 50.8 % | 100.0 % | 99.9 % | **0.68** / 0.97 mm |
//! | | settle 1 | 97.8 % | 79.0 % | 100.0 % | 100.0 % | **0.62** / 0.81 mm |
//!
//! On 5000 fresh targets (a seed not used before, `--targets 5000 --seed 5000
//! --settle-steps 0 --json`, 13 min 41 s on 2 threads, commit `f9fd812`) the longer run
//! gets within 1 mm of **98.68 %** at noise 0 and **96.64 %** at 30 %, within 3 mm of
//! 100.0 % at both, median final distance 0.80 and 0.79 mm, no simulation error.
//!
//! (The strong term's policy itself, on 200 of these targets: 96.5 / 85.0 % the paper's
//! way, 74.0 / 21.0 % settled.) The paper's success now passes the aim at both noise levels
//! (≥ 95 % within 1 mm, ≥ 99.8 % within 3 mm), and the settled episode's median passes
//! ≤ 0.7 mm; the median of the paper's episode (0.80 mm) does not, nor does the settled
//! success at 30 % noise (one step of settling, measured at commit `841b690`, passes both
//! at noise 0: 97.8 % and 0.62 mm). The same retraining with 15 % training disturbance on top
//! (`assets/configs/precise-settle-disturbed.toml`, seed 18, one thread) kept its training
//! success flat at 31–36 % over 400 k steps, and was left there.
//!
//! **A 0.6 mm curriculum step** (`assets/configs/precise-fine.toml`: the paper's episode,
//! trained at 0.6 mm, the strong approach term, exploration narrowed to std e^-3.5),
//! retrained on from the longer settle run (commit `cbcf9ee`, clean tree, 19 min 26 s on 2
//! threads, 401 408 steps):
//!
//! ```sh
//! endonav train --env free-cylinder --init-from runs/pi1-1mm-settle-long/policy --config assets/configs/precise-fine.toml --tolerance-mm 0.6 --steps 400000 --seed 21 --out runs/pi1-fine
//! ```
//!
//! Training success at 0.6 mm started at 92 % and stayed at 87–98 % per update: the
//! settled policy already gets within 0.6 mm when the episode lets it. On the 1000
//! development targets it gets within 1 mm of 99.6 % (noise 0) and 96.1 % (30 %), within
//! 3 mm of 100.0 % at both, median final distance 0.78 mm at both.
//!
//! **Why the median stays near 0.8 mm.** The paper's episode ends at the first step inside
//! the ball, and that step is short and not aimed at the centre precisely. On 100 targets
//! (seed 4242, noise 0, `--record`, read back from the recordings) the tip was a median
//! 1.32 mm from the target before that step (quartiles 1.18–1.60), the step moved it
//! 0.84 mm (0.59–1.18) and it landed at 0.79 mm: aimed at the centre it would have landed
//! at about 0.48 mm. The landing's own error, about 0.6 mm, is the policy's precision per
//! step; a uniform landing in the 1 mm ball would give a median of 0.79 mm. Training at a
//! smaller tolerance improved success (98.7 → 99.6 % at noise 0 on 5000 targets) but not
//! the median of the step that first crosses 1 mm.
//!
//! **What ships**: `assets/policies/pi1-precise` is `runs/pi1-fine`, the sixth run of a
//! chain from the shipped π1 (frozen-long → depth-chained → depth-strong → settle →
//! settle-long → fine, 4.0 M steps in all); the five runs before it ship under its
//! `links/`, each with its `run.json` and `metrics.csv`. `cargo test --release --test
//! reproduce` reruns every link's and the last run's first 2 updates, each from the
//! committed copy of the link before it (a recorded `--init-from runs/NAME/policy` is read
//! as `links/NAME`). It is not built into the app; use it with `--policy
//! assets/policies/pi1-precise`. Evaluated on 5000 fresh targets (commit `cbcf9ee`,
//! 12 min 57 s on 2 threads):
//!
//! ```sh
//! endonav eval --policy assets/policies/pi1-precise --targets 5000 --seed 5000 --noise 0,30 --tolerances 1,3 --tolerance-mm 1 --settle-steps 0 --out assets/policies/pi1-precise/eval --json
//! ```
//!
//! | noise | ≤ 1 mm | ≤ 3 mm | median final distance | mean steps |
//! |---|---|---|---|---|
//! | 0 % | 99.56 % | 100.0 % | 0.78 mm | 32.1 |
//! | 30 % | 96.52 % | 100.0 % | 0.79 mm | 47.1 |
//!
//! No simulation error. The success aims hold (≥ 95 % within 1 mm, ≥ 99.8 % within
//! 3 mm, at noise 0 and 30 %); the median (≤ 0.7 mm) does not. With episodes that go on
//! inside the ball (the 1000 development targets, commit `cbcf9ee`), the median passes and
//! the 30 % success does not: `--settle-steps 1` gives 99.1 % within 1 mm and a median of
//! 0.61 mm at noise 0, 76.6 % at 30 %; `--settle-steps 2` 94.4 % and 0.66 mm, 47.0 %.
//! The disturbance's tendon and insertion increments stay until the policy takes them
//! back, so each step under it starts the tip swinging anew.
//!
//! **What holds the settle back under noise** (`tests/examples/noise_kick.rs`, first run as
//! `examples/noise_kick.rs` at commit `9ad0220`, the same figures since, on the shipped
//! policy):
//!
//! ```sh
//! cargo run --release --example noise_kick -- assets/policies/pi1-precise 200 64 30
//! ```
//!
//! From the first step inside 1 mm without noise (199 of 200 fresh targets), one more
//! step, 64 disturbance draws each: the 30 % disturbance moves the tip a median 0.33 mm
//! from where the undisturbed step leaves it (quartiles 0.20–0.48, 95th percentile
//! 0.70 mm), and every draw lies within 1 mm of its target's mean, so the kick alone would
//! let a well-aimed policy stay in the ball. The policy's own undisturbed step lands a
//! median 0.72 mm from the target, where the best single action (Gauss–Newton on the step,
//! from the true state) lands 0.30 mm from it; with the controls held the tip moves on by
//! a median 0.74 mm in that step, and the more it moves on its own, the more the policy's
//! step misses (correlation 0.66 over the targets). The tip is still swinging when it
//! enters the ball, and the 12-d observation (Eq. 5) holds its position but not its
//! velocity, so the policy cannot tell where the swing will carry it; of the disturbed
//! steps, 64.0 % end inside 1 mm. The gap between 0.72 and 0.30 mm is what an observation with the tip's velocity
//! (or its previous position) could close: a departure from the paper's state, not tried.
//!
//! **Retrained on that settle under the disturbance** (`assets/configs/precise-settle1-disturbed.toml`:
//! one settle step, the paper's 30 % disturbance on the training environments, std
//! e^-3.5; commit `fa3c718`, clean tree, 18 min 33 s on 2 threads, 401 408 steps):
//!
//! ```sh
//! endonav train --env free-cylinder --init-from assets/policies/pi1-precise --config assets/configs/precise-settle1-disturbed.toml --tolerance-mm 1 --steps 400000 --seed 23 --out runs/pi1-settle1-disturbed
//! endonav eval --policy runs/pi1-settle1-disturbed/policy --targets 1000 --seed 77 --noise 0,30 --tolerances 1,3 --tolerance-mm 1 --settle-steps 1
//! ```
//!
//! Training success (stochastic, settled, disturbed) was 78 % over the first tenth of the
//! updates and 76 % over the last (52–94 % per update). On the 1000 development targets, settled one step: 92.5 % within
//! 1 mm at noise 0 and 76.7 % at 30 %, 100 % within 3 mm at both, median final distance
//! 0.64 / 0.81 mm; the shipped policy the same way: 99.1 / 76.6 %, 0.61 mm at noise 0.
//! Nothing gained at 30 %, 6.6 points lost at 0: not shipped.
//!
//! **A smaller stopping tolerance** (the shipped policy, episodes that end at 0.6 mm, its
//! training tolerance; commit `0b39d95`):
//!
//! ```sh
//! endonav eval --policy assets/policies/pi1-precise --targets 1000 --seed 77 --noise 0,30 --tolerances 0.6,1,3 --tolerance-mm 0.6 --settle-steps 0 --out DIR
//! ```
//!
//! Median final distance 0.48 mm at noise 0 and 0.53 mm at 30 %, but the episode ends
//! within 1 mm of the target (the share of `final_distance_mm` ≤ 1 in
//! `DIR/final_distance.csv`) in only 95.8 % and 71.6 % of the targets: those that do not
//! reach 0.6 mm in 128 steps swing away from it. The paper's success at 1 mm is that of
//! the 1 mm episode (99.6 / 96.1 %, the same trajectories up to 1 mm); quoting it beside
//! the 0.6 mm episode's median would pass the aim on paper only, so neither this nor the
//! settle is counted as meeting it.
//!
//! **A stronger approach term on the paper's episode** (`assets/configs/precise-landing.toml`:
//! 10 000 per mm instead of 3000, std e^-3.5; commit `6e8c641`, clean tree, 16 min 17 s on
//! 2 threads, 401 408 steps):
//!
//! ```sh
//! endonav train --env free-cylinder --init-from assets/policies/pi1-precise --config assets/configs/precise-landing.toml --tolerance-mm 1 --steps 400000 --seed 24 --out runs/pi1-landing
//! endonav eval --policy runs/pi1-landing/policy --targets 1000 --seed 77 --noise 0,30 --tolerances 1,3 --tolerance-mm 1 --settle-steps 0
//! ```
//!
//! Training success at 1 mm 98–100 % per update throughout, its mean final distance
//! 0.76 mm over the first tenth of the updates and 0.77 mm over the last. On the 1000
//! development targets: within 1 mm 99.6 % at noise 0 and 93.7 % at 30 %, within 3 mm
//! 100 % at both, median final distance 0.755 mm at noise 0 (0.81 at 30 %); the shipped
//! policy: 99.6 / 96.1 %, 0.78 mm. The landing moved by 0.02 mm and the 30 % success fell
//! under the aim: the step that enters the ball is as precise as the policy's step is
//! (above), whatever it is paid. Not shipped.
