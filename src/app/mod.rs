//! The glue between the simulator, the learning code and the renderer, and the interactive
//! app built from them. [`scene`] turns a world into the renderer's plain data; [`core`]
//! is the frame loop's state and step (no window, GPU or egui); [`ui`] is the egui frame
//! around it; [`window`] runs it in a window (eframe), [`headless`] offscreen, and
//! [`autotest`] drives either through a script; `run` (desktop) starts the window or a
//! script, and in the browser `web` (wasm32 only) starts the same window code on the page's
//! canvas. What differs between the two (files, screenshots, the report, logging) sits
//! behind one seam, [`platform`]; [`error`] is the layer's error type.
//!
//! # The app
//!
//! `cargo run --release` opens one window; `--scene free-sphere`, `--scene stomach` or
//! `--scene stomach-deep` (the winnable stomach task of [`crate::rl::stomach_deep`], its π3
//! built in; `--stomach PATH` for your own wall) open another scene first. One frame loop
//! (`src/app/core/`, `AppCore::frame`) owns everything: each frame it applies the keys and
//! clicks, advances the simulation by the control steps the elapsed time calls for (1/30 s
//! each, times the speed), advances the PPO trainer within a per-frame time budget, and draws.
//! It drives the same `NavEnv` and the same `Trainer` state machine as `train` and `eval`; the
//! window (eframe), the headless runner and the tests all call that one function.
//!
//! Screenshots, in `assets/screenshots/` (made by `tests/autotest/tour.txt`):
//!
//! | file | shows |
//! |---|---|
//! | `01-free-cylinder.png` | free-cylinder at start: π1 loaded, the target region (cylinder side), the box |
//! | `02-teleop.png` | teleoperation: tendons 0 and 1 pulled, inserted, with the tip trail |
//! | `03-tets.png` | `V`: every tet edge of the deforming mesh |
//! | `04-cut.png` | `V` again: the tets behind a plane through the centreline, coloured by von Mises strain |
//! | `05-policy-clicked-target.png` | a click on the cylinder; π1 reaches it in 21 steps (3.0 mm) |
//! | `06-circle.png` | `C`: the Fig. 8 circle traced by its policy, the planned points and the trail |
//! | `07-stomach-clicked-target.png` | the E_s stomach: π3 drives the tip toward a clicked point on the inner wall (7.7 mm off after 128 steps) |
//! | `08-help.png` | `F1`: the keys |
//! | `09-training.png` | PPO training from scratch, live, with its plots |
//! | `10-browser.png` | endonav in headless Chromium: π3 at a clicked stomach wall point |
//! | `11-tip-camera.png` | `I`: the tip camera's picture of the stomach wall, lit by its lamp (made by `tests/autotest/views.txt`) |
//! | `12-mouse-spring.png` | Ctrl+drag: the mouse spring pulls the robot, its force in newtons (`tests/autotest/views.txt`) |
//! | `13-stomach-deep-clicked-target.png` | `stomach-deep`: a click at the bottom of the stomach; the 1.5 M π3 inserts 136 mm and reaches the point 6.9 mm inside the wall in 69 steps (4.7 mm), one node on the wall (0.011 N) |
//!
//! ## What is drawn
//!
//! The robot surface from the FEM mesh, smooth-shaded with normals recomputed every frame,
//! its back, tendon-driven and front sections in grey, orange and teal; the four tendons as
//! coloured lines through the robot (red 0 at +x, green 1 at −y, blue 2 at −x, yellow 3 at
//! +y); the actuation box; the stomach, translucent (its inner far side stronger than the near
//! side, so the robot shows through); contact forces as orange arrows; the target and its
//! tolerance sphere (yellow, green when reached); the tip trail; the free-space target region.
//!
//! The view modes (`V`, the panel, `render --view`) are `surface`, `tets` (every tet edge) and
//! `cut`: the tets on the far side of a vertical plane that faces the camera and follows the
//! robot's centreline, each coloured by the von Mises equivalent of its Green–Lagrange strain,
//! with a colour bar (0 to the frame's maximum rounded up to 1, 2 or 5 × 10ⁿ). The default
//! camera frames the distal sections and the target region; `B` frames the whole robot
//! outside the box, `Home` resets.
//!
//! ## Panels
//!
//! Scene, mode (teleoperation, policy, training), view; tendon values and tensions,
//! insertion, tip, target, distance and success within the tolerance, the pick's snap
//! distance, contacts and wall load in the stomach; step time, frame rate, speed, 3D
//! resolution; the policy; training controls and six live plots (episodic return, success
//! rate, episode length, value and policy losses, entropy, approximate KL).
//!
//! ## Keys
//!
//! F1 or H shows them in the app (in the browser H only, since browsers keep F1):
//!
//! | key | does |
//! |---|---|
//! | Q / A, W / S, E / D, R / F | pull / release tendon 0 (+x), 1 (−y), 2 (−x), 3 (+y): 0.5 mm per control step, the MDP's increment |
//! | Up / Down | insert / retract, 2 mm per step |
//! | Backspace | reset the robot to rest |
//! | Space, Right | pause / resume, single step |
//! | = / − | simulation speed ×2 / ×½ (×1/16 to ×4: four control steps a frame at most) |
//! | 1 / 2 / 3 | mode: teleoperation / policy / training |
//! | click, drag, right-drag, wheel | set the target, orbit, pan, zoom |
//! | Shift+click | add a waypoint: the policy follows the waypoints in order |
//! | Ctrl+drag | pull the robot with the mouse spring (force shown in N) |
//! | Home (or 0), B | reset the camera, frame the whole robot |
//! | V | view: surface / tets / cut |
//! | I | the tip camera's picture-in-picture |
//! | N, C | a random target driven by the policy, the Fig. 8 circle |
//! | T, Y | train starting from the loaded policy, pause / resume training |
//! | P or F12 | screenshot to `screenshots/` |
//!
//! ## The tip camera
//!
//! What a camera in the distal face sees (the paper reserves the front end for one): `I`
//! or the panel's switch shows it as a square picture-in-picture in the view's
//! bottom-left corner, with a field-of-view slider (horizontal, default 120°, a common
//! endoscope's); `endonav render --camera tip [--fov-deg F]` makes it the whole picture.
//! It sits 0.6 mm ahead of the face's centre looking along the front end, with world +x
//! (made square to the axis; where tendon 0 pulls, as the robot does not twist) up, so
//! the picture turns with the tip as a real endoscope's does. The only light is a lamp at
//! the camera whose light falls to half at 60 mm (`render::gpu::LAMP_HALF_MM`); the wall
//! is opaque, so in the stomach it shows the wall from inside, as an endoscopist sees it.
//! The target point shows, its tolerance sphere does not (from inside it would tint
//! everything), nor do the target region, the tip trail, the force arrows, the mouse
//! spring and the tendons.
//! `tests/tip_camera.rs` checks, through the frame loop and the pixels, that a target 30
//! mm along the tip's axis is at the picture's centre and one 30° off it where 120°
//! puts it.
//!
//! ## Pulling the robot
//!
//! Ctrl+drag grabs the robot's surface point under the cursor, as MuJoCo's viewer does, and
//! pulls it with a spring toward the mouse's point on the plane through it that faces the
//! camera: 0.0015 N/mm (about the free robot's own tip stiffness, so the tip goes about half
//! way; a stiffer spring, held over each 1/30 s step, makes the robot swing ever wider),
//! at most 0.2 N. The force is shared by the nodes of the 8 mm slice of robot around the
//! point (on one triangle's three nodes it would crush that element), drawn as a white
//! line with its size in newtons beside the mouse and in the robot panel, and reaches the
//! simulator through `World::set_external_forces` before every control step; a running
//! policy keeps driving against it. Releasing the mouse ends it. Autotest scripts do the
//! same with `grab-point`, `drag-point` and `release`.
//!
//! ## Recording and playing back
//!
//! The timing panel's "record" button records the control steps from rest (the robot is
//! reset when it starts) until "stop recording", which saves `recordings/SCENE-SECONDS.json`
//! (see `rl::recording`; the browser page keeps it in memory, having no files). Every
//! autotest session is recorded into `OUT/recording-K.json`, one per scene it visits, and
//! listed under `recordings` in `autotest.json`. "open recording" (the training panel's
//! last row; `open-recording FILE` in a script), or dropping a recording's file on the
//! window or the browser page, loads the recording's scene and plays it back
//! in the view, one recorded step per control step in place of the keys and the policy,
//! and says at its end whether the tip followed the recorded path bit for bit. The page
//! also plays the recording its URL names: `index.html?recording=FILE` (a path relative to
//! the page, or any URL the browser may fetch; the bundle carries
//! `example-recording.json`, one episode of π1: 21 steps to its target). A recording made natively replays in the
//! browser to within rounding, not bit for bit: the page's status says by how much. A
//! training run started while the app records is recorded too, by its seed, settings, the
//! policy it started from and its slice schedule (the trainer's slices in each frame);
//! `endonav replay` re-runs it and checks the first training environment's tip after every
//! frame bit for bit (the app's own playback shows the recorded control steps only). A run
//! resumed from a run folder, or one already going when the recording starts, is not
//! recorded.
//!
//! ## Click to set a target
//!
//! A click (a drag orbits) casts the pick ray through the pixel. In the stomach it takes the
//! first wall point seen from inside (parry's ray cast with front faces culled: walls the ray
//! enters through are passed) and snaps it to the nearest point of the reachable wall; in free
//! space it takes the cylinder side, or the point of the ray nearest the ball's centre. In
//! policy mode the loaded policy then drives the tip there closed loop until it is within the
//! tolerance or 128 steps pass. Shift+click picks a point the same way and adds it to a
//! route of waypoints, which the policy follows in order as `endonav path` does (moving on
//! at its tolerance or after 128 steps); a route can grow while it runs, and a running
//! single target becomes its first point. The view draws a running route (waypoints or
//! the Fig. 8 circle) as a line through its points, each a small ball, those left behind
//! dimmer. The status line reports the route's median and
//! largest error when it ends. On start free-cylinder loads π1, free-sphere π2 and the
//! stomach π3, from `assets/policies/`. The circle button runs Fig. 8 the way `endonav circle`
//! does (20 points, r = 40 mm at z = −108 mm; free-space scenes only), driven by the shipped
//! circle policy `fig8-free-circle` (built in), which moves on at 2 mm, whatever the scene's
//! own policy.
//!
//! ## Training live
//!
//! Train from scratch or from the loaded policy (the retrain strategy), pause and resume, show
//! or hide the training environment, save the policy (a policy folder with `metrics.csv`,
//! usable by `eval` and `--init-from`), load one, and switch to policy mode with what was
//! trained. The trainer runs in slices (one environment step or one minibatch) within a
//! per-frame budget; "auto" gives it what is left of a 1/30 s frame after drawing, less one
//! slice (1/10 s with the environment hidden, and then at least 50 ms however long drawing
//! takes). With the same seed and step count it gives the
//! same metrics as `endonav train`, bit for bit (a test checks it).
//!
//! ## Headless rendering and autotests
//!
//! ```text
//! endonav render --scene S [--cables C1,C2,C3,C4 --insert X --steps N
//!     --gravity G --mesh M.msh --stomach W.obj] [--target X,Y,Z [--policy P]] [--view V] [--ui]
//!     [--width W --height H] --out FILE.png
//! ```
//!
//! ramps the world as `sim` does (or drives the policy from rest to the target through the
//! app's frame loop), then draws it offscreen through the app's own window code: the 3D view
//! alone (with the strain colour bar in the cut view), or with the panels under `--ui`
//! (640×400 at least).
//!
//! `endonav --autotest SCRIPT --out DIR [--headless]` drives the real app (windowed or not)
//! through a script of key presses, clicks, training frames and screenshots, and writes
//! `DIR/autotest.json`: the state after every instruction (tip, target, distance, tendons,
//! trainer steps), per-instruction frame times, and the frame-time median and p95. Every frame
//! of a script is 1/30 s of simulated time, so a script gives the same run in the window and
//! headless, step for step (training frames excepted: the trainer's share of a frame is wall
//! time). The instructions are listed in `src/app/autotest.rs`; `tests/autotest/smoke.txt`
//! and `tests/autotest/tour.txt` (which made the screenshots) are examples.
//!
//! ```sh
//! cargo run --release -- render --scene free-sphere --cables 6,0,-2,3 --insert 40 --view cut --out cut.png
//! cargo run --release -- --autotest tests/autotest/tour.txt --out tour --headless
//! xvfb-run -s "-screen 0 1280x800x24" cargo run --release -- --autotest tests/autotest/tour.txt --out tour
//! ```
//!
//! ## Frame rates
//!
//! 1280×800 window, lavapipe on a 2-core VM, the real window under Xvfb; `frame_time` of each
//! instruction in `autotest.json`, medians, from
//! `xvfb-run -s "-screen 0 1280x800x24" cargo run --release -- --autotest tests/autotest/fps.txt --out fps`:
//!
//! | what (tests/autotest/fps.txt) | run 1 | run 2 |
//! |---|---|---|
//! | teleoperation, free-cylinder (tendons and insertion held) | 40 FPS (24.8 ms) | 46 FPS (21.6 ms) |
//! | π1 driving to a clicked target | 39 FPS (25.8 ms) | 43 FPS (23.0 ms) |
//! | π3 in the stomach (35 144 wall triangles, drawn indexed, both sides) | 31.5 FPS (31.7 ms) | 30 FPS (33.5 ms) |
//! | PPO training from π1, training environment shown | 31 FPS (31.9 ms) | 32 FPS (31.3 ms) |
//!
//! Two runs on a quiet host; p95s are 29–41 ms (a frame that runs a minibatch update, 15 ms,
//! is among them). With another job on the host, an earlier run (before the indexed wall) gave
//! 23–29.5 FPS. The training row is the in-frame trainer's, before the worker thread below.
//!
//! **Training in the window** runs on a worker thread (natively; the browser keeps the
//! in-frame slices). The worker is `SCHED_IDLE`, so drawing on lavapipe, which runs on the
//! same two cores, comes first, and the window draws at most 32 FPS while it trains (10
//! with the training environment hidden). `xvfb-run -s "-screen 0 1280x800x24" endonav
//! --autotest tests/autotest/train-fps.txt --out DIR` at commit `2103f78`, one run each
//! (environment steps over the instruction's wall time, training from scratch, the
//! environment shown):
//!
//! | trainer | frame rate (median) | env steps/s | against headless `train --threads N` in the same session |
//! |---|---|---|---|
//! | worker, 1 thread | 31.2 FPS | 63 | 161 steps/s: 0.39 |
//! | worker, 2 threads (the default) | 31.3 FPS | 83 | 243 steps/s: 0.34 |
//! | worker at nice 10 instead, 1 thread | 25.8 FPS | 101 | 0.63 |
//! | worker, 1 thread, `LP_NUM_THREADS=1` | 26.3 FPS | 151 | 0.94 |
//! | the in-frame trainer it replaced (`7d163f0`) | 27.8 FPS | 27 | 0.17 |
//!
//! Drawing the training view (the 3D view, six plots and the panels at 1280×800) costs
//! lavapipe most of both cores at 31 FPS, and the 3D resolution hardly changes that (0.4
//! instead of 0.6: the same rates), so on this machine the window's 30 FPS and the issue's
//! 0.8 of the headless rate do not fit together; the worker takes what drawing leaves. On
//! a GPU, drawing leaves the trainer its cores. The run is the one `endonav train` makes
//! with the same seed, bit for bit, on one thread or two (`tests/app.rs`).
//!
//! Where a frame goes: each instruction's `frame_parts_ms` in `autotest.json` gives the
//! median and mean of simulation (control steps), trainer, UI (panels' layout and the
//! view's scene data) and drawing (the rest of the frame's interval: egui's tessellation,
//! wgpu's rendering and presenting). Teleoperation at 1280×800,
//! `tests/autotest/frame-parts.txt` at commit `84f8bb3`, medians:
//!
//! | | window under Xvfb | headless (`--headless`) |
//! |---|---|---|
//! | tip camera off, 3D resolution 0.6 | 38.4 FPS: simulation 5.2, UI 0.4, drawing 20.5 ms | 58.4 FPS: drawing 12.8 ms |
//! | tip camera's picture-in-picture on | 36.3 FPS: drawing 21.6 ms | 57.7 FPS: drawing 14.3 ms |
//! | 3D resolution 0.4 | 40.2 FPS: drawing 19.4 ms | 69.9 FPS |
//! | 3D resolution 0.25 | 44.3 FPS: drawing 17.1 ms | 76.5 FPS |
//!
//! The picture-in-picture costs about 1 ms. In the window most of the frame is the
//! window's own cost on lavapipe (egui's 1280×800 pass and presenting it), which the 3D
//! resolution hardly changes, so the issue's 60 FPS in the window is not reached.
//!
//! On a CPU rasteriser the 3D view draws at 0.6 of the window's resolution each way and is
//! copied up without filtering (the "3D resolution" slider; 1 on a GPU). Four choices keep
//! llvmpipe fast, each measured: the view draws offscreen with its own depth buffer and is
//! copied texel for texel into egui's pass (a filtered egui image cost 20 ms a frame, a depth
//! buffer on egui's pass 20 ms too); the panels are see-through over a window cleared to
//! their colour (filling them cost 12 ms); the wall is drawn indexed, each of its 17 k
//! vertices shaded once per pass instead of 105 k corners (the stomach frame went from 35 to
//! 24 ms headless).
//!
//! # In the browser
//!
//! The same app runs in a browser page: the same `AppCore` frame loop, `World`, trainer,
//! renderer and panels, compiled to wasm32 by [trunk](https://trunkrs.dev) from `web/`
//! (`web/index.html`, `web/Trunk.toml`). wgpu draws with WebGPU where the browser has it and
//! WebGL2 otherwise; burn trains on its CPU backend. Only the edges differ, each behind
//! `src/app/platform/` (`native.rs`, `web.rs`): start-up (`src/app/web.rs`), the clock
//! (`web-time`), no files (saving and loading run folders and the screenshot key are the desktop app's), and
//! on a software WebGL the trainer's share of a frame (below).
//!
//! ```sh
//! web/serve.sh     # installs trunk, wasm-bindgen-cli, wasm-opt if missing, builds, serves http://127.0.0.1:8080
//! web/test.sh      # builds the release bundle and tests it in headless Chromium (installs chromium)
//! ```
//!
//! The first `web/serve.sh` on a fresh machine installs trunk 0.21.14 (about 6.5 min), the
//! wasm-bindgen-cli that matches `Cargo.lock` (about 2.5 min) and binaryen's wasm-opt from npm
//! (seconds) into `/var/cache/endonav-tools` (or `~/.cache/endonav-tools`), then builds: about
//! 8 min from clean on 2 cores with the `web` profile's LTO, and wasm-opt (binaryen.js) a few
//! minutes more (`web/README.md` has the bundle's make-up). The shipped
//! policies and the stomach's wall are not built into the bundle: the page fetches them
//! from the `assets/` folder beside it (`rl::shipped`) when a scene first needs them, π1 and
//! the circle policy before it starts, the stomach's π3 and wall when that scene is opened
//! (commands wait for them meanwhile, and the status line says so).
//! Everything runs on the page's main thread (the web has no threads): the simulator's
//! control steps and the trainer's slices fit into each frame as on the desktop. Keys are the
//! desktop's; help is on `H` (browsers keep F1). The page shows the download's progress,
//! states the mesh it runs (the desktop's: 1599 nodes, 4392 tetrahedra), and a browser with
//! neither WebGPU nor WebGL2 gets a sentence saying so and what to do, not a blank page.
//! Screenshot: `assets/screenshots/10-browser.png` (π3 at a clicked stomach wall point, in
//! headless Chromium).
//!
//! ## The browser test
//!
//! `web/test.sh` (run by `.ci/run`) builds the bundle, serves it on 127.0.0.1 and loads
//! `index.html?autotest=1` in Debian's headless Chromium, driving it over the DevTools
//! protocol (`web/browser.py`, standard library only). The app runs `web/autotest.txt`
//! itself: it holds the tendon key W, switches the three view modes, times the simulator,
//! clicks a stomach wall point, lets π3 drive to it, and trains for 200 frames; it writes its
//! log to the page's `#autotest` element, and asks the test for a screenshot at each
//! `screenshot` line (holding still until it is taken). The script checks every effect, that
//! each screenshot is not blank, then loads the page over a connection throttled to 2 MB/s
//! (the download's progress must show) and with WebGL and WebGPU turned off (the page must
//! say so). The same script runs natively in `cargo test` (`tests/render.rs`), so a change
//! that breaks it fails without a browser too.
//!
//! Its output on a 2-core VM for the code of commit `745fcd6` (with the `web/test.sh` of
//! the commit after it, which times the native app before and after the page; headless Chromium 156, WebGL2 on
//! SwiftShader: no GPU, no WebGPU adapter; the build phase relinked endonav with LTO and ran
//! wasm-opt; from clean, `.ci/run` took 35 min in all before LTO, of which the tools 10 min
//! and the wasm build 7 min):
//!
//! ```text
//! == web: tools
//! trunk 0.21.14, wasm-bindgen 0.2.130, Chromium 156.0.8078.159 built on Debian GNU/Linux 12 (bookworm)
//! -- phase 'tools': 1 s
//! == web: trunk build --release
//! -- phase 'build': 263 s
//! == web: bundle
//! bundle (wasm + js): 10.22 MB raw, 3.25 MB gzipped
//!   wasm 10.06 MB raw, 3.23 MB gzipped; js 0.16 MB raw, 0.02 MB gzipped
//! fetched before the page starts (π1 and the circle policy): 0.64 MB raw, 0.59 MB gzipped
//! fetched when the stomach scene opens (π3, the wall and its reachable set): 1.48 MB raw, 0.60 MB gzipped
//! -- phase 'bundle': 3 s
//! == web: the page's timed steps in the native app, before the page
//! -- phase 'native-before': 61 s
//! == web: the autotest in headless Chromium
//! page: FEM mesh: 1599 nodes, 1464 elements (4392 tetrahedra drawn), the desktop app's (the paper's: 1920 nodes, 4728 tetrahedra)
//! autotest in the browser: 54 s, 8 console lines
//!   tendon key W: tip y change (mm): -32.5
//!   control steps per second (300 back to back, free scene): 233.3
//!   control steps per second in the real-time loop: 29.9
//!   frame rate, real-time teleoperation (FPS): 11.2
//!   clicked wall point to target (mm): 0.01
//!   policy: final distance to the clicked target (mm): 4.9317
//!   policy: control steps: 14
//!   training: environment steps in 200 frames: 200
//!   training: environment steps per second: 10.6
//!   frame rate while training (FPS): 10.7
//!   training, environment hidden: environment steps per second: 52.2
//!   frame rate, training environment hidden (FPS): 7.4
//!   screenshot web/test-out/teleop.png: 1324 colours, the commonest covers 64 %
//!   screenshot web/test-out/tets.png: 952 colours, the commonest covers 63 %
//!   screenshot web/test-out/cut.png: 1082 colours, the commonest covers 63 %
//!   screenshot web/test-out/stomach-policy.png: 2319 colours, the commonest covers 55 %
//!   screenshot web/test-out/stomach-tip-camera.png: 3170 colours, the commonest covers 49 %
//!   screenshot web/test-out/training.png: 1239 colours, the commonest covers 51 %
//! -- phase 'autotest': 54 s
//! == web: the page's timed steps in the native app, after the page
//! control steps per second, 300 back to back: page 233.3, native 415.0 before and 436.5 after, page / native 0.55 (0.56 to before, 0.53 to after)
//! -- phase 'native': 2 s
//! == web: loading progress over a throttled connection
//! while loading at 2 MB/s the page says: downloading endonav: 0.6 of 11.4 MB | downloading endonav: 1.5 of 11.4 MB | downloading endonav: 2.4 of 11.4 MB
//! -- phase 'loading': 3 s
//! == web: a recording given in the page's URL
//! the page, given a recording in its URL, says: recording played: 21 steps, largest tip deviation 1.599e-11 mm
//! -- phase 'recording': 4 s
//! == web: the page without WebGL and WebGPU
//! without WebGL and WebGPU the page says: This browser cannot draw endonav's 3D view: neither WebGPU nor WebGL2 could start. Turn on hardware acceleration or WebGL in the browser's settings, or run the desktop app (cargo run --release).
//! -- phase 'no-webgl': 2 s
//! web test passed; report, console and screenshots in web/test-out
//! ```
//!
//! On that machine the page is limited by drawing, not simulation. Headless Chromium's
//! software WebGL costs about 55 ms per million canvas pixels a frame: at 1280×800 the page
//! drew 13–14 FPS on the tet element (about 10 with π3 in the stomach, whose wall fills the
//! view), at 640×400 32 FPS; on the wedges 8–11. The simulator itself does 86–136 control
//! steps/s in the page over 60 steps (0.6–1.0 of the native app's in the same session; such
//! short samples are noisy on this VM), 133.9 over 300 steps against the native 173.2
//! (0.77, at `a847634`), so the default free scene runs in real time (30 steps/s) with room
//! to spare.
//! When drawing alone takes more than a 1/30 s frame in the browser, training takes the frame
//! down to 12 FPS instead of getting one slice a frame (8–10 environment steps/s); hiding the
//! training environment gives it at least 50 ms of every frame (41.7 steps/s at 7.1 FPS in
//! the run above). On a GPU browser the desktop's rule (whatever a 30 FPS frame leaves)
//! applies.

pub mod autotest;
pub mod core;
pub mod error;
#[cfg(not(target_arch = "wasm32"))]
pub mod frames;
pub mod keys;
pub mod platform;
pub mod scene;
pub mod scenes;
pub mod ui;
pub mod viewport;
pub mod window;

#[cfg(not(target_arch = "wasm32"))]
pub mod headless;
#[cfg(not(target_arch = "wasm32"))]
pub mod run;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use error::AppError;
#[cfg(not(target_arch = "wasm32"))]
pub use platform::save_png;
#[cfg(not(target_arch = "wasm32"))]
pub use run::{run_autotest, run_window};
