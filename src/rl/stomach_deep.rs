//! The stomach task that can be won, `--env stomach-deep` (issue "Policies retrained",
//! point 4): what it changes from E_s, its reachable wall, and the policies trained on it,
//! each with the command that made it and the figures it gave.
//!
//! # Why E_s could not be won at small tolerances
//!
//! E_s (`--env stomach`, [`crate::rl`]) measures the distance from the centre of the distal
//! face to a point on the wall. The body is Ø11.8 mm, so with the robot beside the wall the
//! centre stays at least 5.9 mm from it, and only a head-on touch gets within 3 mm: no
//! policy ever did (0 % within 3 mm, π3 25.7 % within 5 mm). With insertion held to 80 mm
//! the robot stays in the upper stomach, and its back end never meets the wall. And its
//! reachable set, every triangle any sweep episode came within 5 mm of, kept growing with
//! the sweep (about 3 points of the wall per doubling at 100 k steps).
//!
//! # The task
//!
//! [`StomachTask::Deep`](crate::rl::stomach_scene::StomachTask::Deep) changes three things
//! and keeps the rest of E_s (observation, action, reward, 128 steps, 5 mm training
//! tolerance, the wall, contact and friction):
//!
//! - **Success** is the distal face's centre within the tolerance of the wall target moved
//!   R + 1 mm = 6.9 mm inward along the wall's normal (R the body's radius): where the face's
//!   centre is when the body lies 1 mm from the wall at that point. A triangle whose moved
//!   centre comes within R of the wall elsewhere (a fold) is dropped; of 1000 drawn targets
//!   (`tests/stomach_deep.rs`) every one is more than R − 1 mm from the wall, and at least
//!   90 % sit 6.9 mm from it.
//! - **Reach**: insertion 0–200 mm. Pushed straight in, the tip meets the stomach's floor
//!   at about 110 mm and slides along the greater curvature toward the antrum; at 200 mm
//!   the robot is held at 7 nodes spread over 208 mm of its length (1.09 N in all), with no
//!   unsure contact solve and penetration under the 0.05 mm bound.
//! - **The reachable set** is the triangles whose moved point comes within 5 mm of the tip
//!   in at least 1 % of the sweep's episodes (the sweep of [`crate::rl::reach`]: random
//!   waypoints at the MDP's action scale, episodes of 128 steps from the initial pose). That
//!   estimates where a random episode gets with that probability, which settles as the
//!   sweep grows; the union of every visit does not (E_s's: 8.6, 11.9, 15.3 and 18.3 % of
//!   the wall at 25 k, 50 k, 100 k and 200 k steps, [`crate::rl`]).
//!
//! # The reachable wall
//!
//! ```sh
//! endonav reach --env stomach-deep --stomach assets/stomach/stomach.obj --plot assets/figures/stomach-deep-coverage.png
//! ```
//!
//! From the clean tree of commit `f10da6d`, 400 000 steps, 19 min 18 s on 2 threads (swept
//! again by the build of `23fec04`, 26 min beside other work: the same triangles):
//! **12 128 of 35 144 triangles, 34.4 % of the wall's area** (E_s: 15.2 %). The share from
//! the sweep's first 50 k, 100 k, 200 k and 400 k steps is 34.91, 34.11, 34.77 and
//! 34.39 %: the last doubling changes the area by −1.07 % (it does not grow; the changes
//! are sampling noise at the 1 % threshold). The union of every visit, by contrast, covers
//! 48.8, 52.9, 57.6 and 60.4 % and still grows (+4.9 % of its area on the last doubling).
//! Figure, both curves: `assets/figures/stomach-deep-coverage.png`. The cache ships as
//! `assets/stomach/stomach.obj.reach-deep.json`.
//!
//! # π3 and π4 on `stomach-deep`
//!
//! From the clean tree of commit `d5e17f8`, both for 500 000 steps (501 760, 245 updates),
//! on 2 threads, one after the other:
//!
//! ```sh
//! endonav train --env stomach-deep --init-from assets/policies/pi2-free-sphere --config assets/configs/navigation.toml --steps 500000 --seed 5 --out runs/pi3-deep
//! endonav train --env stomach-deep --config assets/configs/navigation.toml --steps 500000 --seed 6 --out runs/pi4-deep
//! ```
//!
//! They ship as `assets/policies/pi3-stomach-deep` and `assets/policies/pi4-stomach-deep`
//! (`tests/reproduce.rs` reruns their first 2 updates), and each was trained on from there
//! (the next section). Training success at 5 mm (stochastic, by episodes) over the tenth of
//! the updates before the last and over the last, as `endonav plot --metrics` prints it:
//!
//! - **π3** (π2 retrained, seed 5): 24 min 39 s. 63.2 % over the first 10 updates, since
//!   π2 already reaches most targets off the wall; then 94.4 % and 96.0 % (+1.7 ± 0.9
//!   points), under the 2 points the issue takes as converged.
//! - **π4** (from scratch, seed 6): 27 min 16 s. 1.9 % over the first 10 updates; then
//!   72.1 % and 76.8 % (+4.7 ± 2.3 points): **not converged** at 500 k steps.
//!
//! No simulation error in either. Curves: each folder's `training.png`.
//!
//! **On 300 fresh targets** of the deep task (seed 2026, noise 0, the build of `d5e17f8`;
//! each tolerance its own episodes, so "within T" is the episode ending at T), with one
//! standard error, √(p(1 − p)/300), beside each rate (the shipped pair trained on, below):
//!
//! ```sh
//! endonav eval --policy assets/policies/pi3-stomach-deep --env stomach-deep --targets 300 --seed 2026 --noise 0 --tolerances 3,5,10,15,20 --tolerance-mm 3 --out assets/policies/pi3-stomach-deep/eval-stomach-deep
//! ```
//!
//! (likewise π2, π4 and E_s's π3, each `--out` its folder's `eval-stomach-deep`)
//!
//! | success within | 3 mm | 5 mm | 10 mm | 15 mm | 20 mm | median final (3 mm episodes) |
//! |---|---|---|---|---|---|---|
//! | π2 (free space) | 15.3 ± 2.1 % | 43.3 ± 2.9 % | 89.3 ± 1.8 % | 96.7 ± 1.0 % | 98.3 ± 0.7 % | 17.0 mm |
//! | **π3 (retrained on `stomach-deep`)** | **89.3 ± 1.8 %** | **95.3 ± 1.2 %** | **97.3 ± 0.9 %** | 98.3 ± 0.7 % | 99.0 ± 0.6 % | 2.69 mm |
//! | π4 (direct on `stomach-deep`) | 34.3 ± 2.7 % | 68.3 ± 2.7 % | 94.7 ± 1.3 % | 100.0 % | 100.0 % | 14.8 mm |
//! | E_s's shipped π3 | 50.7 ± 2.9 % | 76.0 ± 2.5 % | 94.3 ± 1.3 % | 96.7 ± 1.0 % | 97.7 ± 0.9 % | 3.00 mm |
//!
//! The issue's pass (π3 ≥ 60 % within 5 mm and ≥ 95 % within 10 mm) holds: 95.3 and
//! 97.3 %. The paper's ordering π3 > π4 holds at 3, 5 and 10 mm (seeds 5 and 6, the only
//! ones run), π4 ahead at 15 and 20 mm; but π4 had not converged (above), so both were
//! trained on (the next section). No simulation
//! error. π2 and π3 keep off the wall on the way (a median 0 % of their steps touch it):
//! with the targets off the wall there is no need to press on it; the contact solve stopped
//! at its round cap in 3 of π3's 17 141 steps and 4 of π2's 35 143, at most 0.021 mm beyond
//! the wall. π4 leans on it (a median 44 % of its steps in contact, peak node force up to
//! 0.83 N), and there the solver is less sure: 311 of its 29 926 steps stopped at the round
//! cap, 53 of them with a node more than the 0.05 mm bound beyond the wall (0.118 mm at
//! most). `endonav bench --scene stomach-deep --steps 4096 --json >
//! assets/measurements/bench-stomach-deep.json` (random waypoints pressing the robot on the
//! wall, 17.6 % of the steps in contact, up to 12 nodes): median 4.27 ms against 3.04 in free
//! space with the same 200 mm range (1.40×), p99 8.43 against 5.61 ms (1.50×), within the
//! cost bounds of "The simulator, faithful" (2× and 5×); 14 of 4096 steps unsure, 3 over the
//! penetration bound (0.073 mm at most).
//!
//! # Trained on to 1 M steps
//!
//! From the clean tree of commit `ca2b173`, each policy above trained on for another
//! 500 000 steps, on 2 threads, one after the other (π4 35 min 21 s, π3 53 min 1 s, both
//! slowed by builds beside them):
//!
//! ```sh
//! endonav train --env stomach-deep --init-from assets/policies/pi4-stomach-deep --config assets/configs/navigation.toml --steps 500000 --seed 8 --out runs/pi4-deep-1m
//! endonav train --env stomach-deep --init-from assets/policies/pi3-stomach-deep --config assets/configs/navigation.toml --steps 500000 --seed 7 --out runs/pi3-deep-1m
//! ```
//!
//! `--init-from` carries the weights and the observation and reward statistics; the
//! optimiser starts afresh and the learning rate anneals again from 3·10⁻⁴ (the checkpoints
//! `--resume` would have continued stayed in the first runs' folders, which did not ship).
//! So each policy had 1 003 520 steps (490 updates) in all, π3 after π2, π4 from scratch:
//! the issue's "same number of steps". They ship as `assets/policies/pi3-stomach-deep-1m`
//! and `assets/policies/pi4-stomach-deep-1m` (`tests/reproduce.rs` reruns their first 2
//! updates from the committed first-run policies); the 1.5 M pair below supersedes them as
//! the shipped pair.
//!
//! The two chains drawn as one curve each, with the convergence figures printed (the
//! figure is now drawn with the 1.5 M runs below added):
//!
//! ```sh
//! endonav plot --metrics "pi3 retrained from pi2=assets/policies/pi3-stomach-deep/metrics.csv+assets/policies/pi3-stomach-deep-1m/metrics.csv,pi4 trained directly=assets/policies/pi4-stomach-deep/metrics.csv+assets/policies/pi4-stomach-deep-1m/metrics.csv" --out assets/figures/stomach-deep-training.png
//! ```
//!
//! - **π3**: 94.7 % over the tenth of the updates before the last, 95.1 % over the last
//!   (+0.3 ± 0.7 points): **converged**.
//! - **π4**: 91.6 % and 93.8 % (+2.2 ± 0.9 points): 0.2 points above the issue's 2, well
//!   within the windows' sampling error (each about 800 episodes), but not under it; its
//!   curve (`assets/figures/stomach-deep-training.png`) is still creeping up, toward π3's
//!   level, by about 2 points per 100 k steps.
//!
//! No simulation error in either. On the same 300 targets as above (seed 2026, noise 0,
//! the build of `ca2b173`; `--out` each folder's `eval-stomach-deep`):
//!
//! ```sh
//! endonav eval --policy assets/policies/pi3-stomach-deep-1m --env stomach-deep --targets 300 --seed 2026 --noise 0 --tolerances 3,5,10,15,20 --tolerance-mm 3 --out assets/policies/pi3-stomach-deep-1m/eval-stomach-deep
//! endonav eval --policy assets/policies/pi4-stomach-deep-1m --env stomach-deep --targets 300 --seed 2026 --noise 0 --tolerances 3,5,10,15,20 --tolerance-mm 3 --out assets/policies/pi4-stomach-deep-1m/eval-stomach-deep
//! ```
//!
//! | success within | 3 mm | 5 mm | 10 mm | 15 mm | 20 mm | median final (3 mm episodes) |
//! |---|---|---|---|---|---|---|
//! | π2 (free space, above) | 15.3 ± 2.1 % | 43.3 ± 2.9 % | 89.3 ± 1.8 % | 96.7 ± 1.0 % | 98.3 ± 0.7 % | 17.0 mm |
//! | **π3, 1 M steps** | **88.3 ± 1.9 %** | **96.3 ± 1.1 %** | **99.7 ± 0.3 %** | 99.7 ± 0.3 % | 100.0 % | 2.68 mm |
//! | π4, 1 M steps | 77.0 ± 2.4 % | 96.7 ± 1.0 % | 100.0 % | 100.0 % | 100.0 % | 2.84 mm |
//!
//! The issue's pass holds for π3 (96.3 % within 5 mm, 99.7 % within 10 mm; the 500 k π3
//! had 95.3 and 97.3 %), and π4 passes it too. The paper's ordering π3 > π4 holds at 3 mm
//! (88.3 against 77.0 %, seeds 5 then 7 and 6 then 8, the only ones run); at 5 mm and above
//! the two are level within a standard error. π3 keeps off the wall (a median 0 % of its
//! steps touching, 10 of 16 585 steps at the contact solve's round cap, at most 0.039 mm
//! beyond the wall). π4 has learnt to lean on it less (a median 5.5 % of its steps in
//! contact, from 44 %), but where it presses the solver is still less sure: 42 of its 19 618
//! steps at the round cap, 8 of them with a node more than the 0.05 mm bound beyond the wall
//! (0.125 mm at most).
//!
//! # Trained on to 1.5 M steps: converged, the shipped pair
//!
//! From the clean tree of commit `14808f5`, each 1 M policy trained on for another
//! 500 000 steps, on 2 threads, one after the other (π4 28 min 1 s, π3 27 min 58 s; a
//! 300-target evaluation of π4 ran beside π3 for 87 s):
//!
//! ```sh
//! endonav train --env stomach-deep --init-from assets/policies/pi4-stomach-deep-1m --config assets/configs/navigation.toml --steps 500000 --seed 10 --out runs/pi4-deep-1.5m
//! endonav train --env stomach-deep --init-from assets/policies/pi3-stomach-deep-1m --config assets/configs/navigation.toml --steps 500000 --seed 9 --out runs/pi3-deep-1.5m
//! ```
//!
//! Each has 1 505 280 steps (735 updates) in all, π3 after π2. They ship as
//! `assets/policies/pi3-stomach-deep-1.5m` and `assets/policies/pi4-stomach-deep-1.5m`
//! (`tests/reproduce.rs` reruns their first 2 updates from the committed 1 M policies), and
//! the 1.5 M π3 is now the app's `stomach-deep` scene policy, built in and fetched by the
//! page. The three runs of each chain drawn as one curve, with the convergence figures
//! printed (`assets/figures/stomach-deep-training.png`):
//!
//! ```sh
//! endonav plot --metrics "pi3 retrained from pi2=assets/policies/pi3-stomach-deep/metrics.csv+assets/policies/pi3-stomach-deep-1m/metrics.csv+assets/policies/pi3-stomach-deep-1.5m/metrics.csv,pi4 trained directly=assets/policies/pi4-stomach-deep/metrics.csv+assets/policies/pi4-stomach-deep-1m/metrics.csv+assets/policies/pi4-stomach-deep-1.5m/metrics.csv" --out assets/figures/stomach-deep-training.png
//! ```
//!
//! - **π3**: 97.0 % over the tenth of the updates before the last, 97.0 % over the last
//!   (+0.0 ± 0.4 points): **converged** (+0.3 ± 0.7 at 1 M).
//! - **π4**: 94.6 % over the tenth of the updates before the last, 94.9 % over the last
//!   (+0.2 ± 0.6 points): **converged** (+2.2 ± 0.9 at 1 M); its curve is flat from
//!   about 1 M steps on, a few points under π3's.
//!
//! Both rise by less than the issue's 2 points over the last tenth of their steps. No
//! simulation error in either. On the same 300 targets (seed 2026, noise 0, the build of
//! `14808f5`):
//!
//! ```sh
//! endonav eval --policy assets/policies/pi3-stomach-deep-1.5m --env stomach-deep --targets 300 --seed 2026 --noise 0 --tolerances 3,5,10,15,20 --tolerance-mm 3 --out assets/policies/pi3-stomach-deep-1.5m/eval-stomach-deep
//! endonav eval --policy assets/policies/pi4-stomach-deep-1.5m --env stomach-deep --targets 300 --seed 2026 --noise 0 --tolerances 3,5,10,15,20 --tolerance-mm 3 --out assets/policies/pi4-stomach-deep-1.5m/eval-stomach-deep
//! ```
//!
//! | success within | 3 mm | 5 mm | 10 mm | 15 mm | 20 mm | median final (3 mm episodes) |
//! |---|---|---|---|---|---|---|
//! | π2 (free space, above) | 15.3 ± 2.1 % | 43.3 ± 2.9 % | 89.3 ± 1.8 % | 96.7 ± 1.0 % | 98.3 ± 0.7 % | 17.0 mm |
//! | **π3, 1.5 M steps** | **89.0 ± 1.8 %** | **97.7 ± 0.9 %** | **100.0 %** | 100.0 % | 100.0 % | 2.69 mm |
//! | π4, 1.5 M steps | 84.3 ± 2.1 % | 95.0 ± 1.3 % | 99.7 ± 0.3 % | 100.0 % | 100.0 % | 2.75 mm |
//!
//! The issue's pass holds for both (π3 97.7 % within 5 mm and 100 % within 10 mm, π4 95.0
//! and 99.7 %). The paper's ordering π3 > π4 holds at 3 and 5 mm (89.0 against 84.3 %, 97.7
//! against 95.0 %, each gap under two combined standard errors; seeds 5, 7, 9 for π3 and 6,
//! 8, 10 for π4, the only ones run), and both are level from 10 mm on. From 1 M steps π4
//! gained 7.3 points at 3 mm, π3 0.7. π4 now leans on the wall little (a median 2.3 % of its
//! steps in contact, 7 of 17 037 steps at the contact solve's round cap, none over the
//! 0.05 mm penetration bound, 0.049 mm at most). π3 touches in a median 0 % of its steps,
//! but where it does it presses harder than at 1 M (0.49 N at one node at most): 55 of its
//! 16 029 steps at the round cap, 18 of them over the bound (0.167 mm at most, from 0.039 mm
//! at 1 M). That is the contact solve's accuracy under load, the open point of "The
//! simulator, faithful", not a figure of the policy's.
//!
//! Success against tolerance of π2 and the 1.5 M π3 and π4, `assets/figures/fig7f-stomach-deep.png`:
//!
//! ```sh
//! endonav plot --compare "pi2 free space=assets/policies/pi2-free-sphere/eval-stomach-deep,pi3 retrained=assets/policies/pi3-stomach-deep-1.5m/eval-stomach-deep,pi4 direct=assets/policies/pi4-stomach-deep-1.5m/eval-stomach-deep" --out assets/figures/fig7f-stomach-deep.png
//! ```
