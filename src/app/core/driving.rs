//! The robot's control steps: how many a frame runs (the elapsed time at the chosen speed,
//! or one while single-stepping), whose action each takes (the keys', or the policy's
//! while it drives toward a target), and the policy's runs themselves: to a clicked or
//! random target, and along a route point after point (the Fig. 8 circle, or waypoints
//! added by Shift+click).

use super::framing::pick;
use super::{AppCore, FrameInput, HeldKeys, Mode, PolicyRun, RouteKind, TRAIL_LEN};
use crate::app::error::AppError;
use crate::rl::StepResult;
use web_time::Instant;

/// Most control steps one frame runs (a slow frame does not snowball).
const MAX_STEPS_PER_FRAME: u32 = 4;
/// The Fig. 8 circle: radius (mm) and number of points.
const CIRCLE_POINTS: usize = 20; // as `endonav circle`

impl AppCore {
    /// The control steps this frame calls for; returns how many ran.
    pub(super) fn sim_frame(&mut self, input: &FrameInput) -> u32 {
        let dt = self.scene.env.world().model().config.control_dt_s;
        let steps = if self.paused {
            self.step_debt = 0.0;
            u32::from(std::mem::take(&mut self.single_step))
        } else {
            self.step_debt += input.dt_s.max(0.0) * self.speed / dt;
            let n = (self.step_debt.floor() as u32).min(MAX_STEPS_PER_FRAME);
            self.step_debt = (self.step_debt - f64::from(n)).min(1.0);
            n
        };
        for _ in 0..steps {
            self.control_step(&input.keys);
        }
        steps
    }

    /// Control steps per second of the scene: `n` steps of a copy of its environment back
    /// to back, with the tendons held still (the app's own robot does not move).
    pub fn bench_steps(&self, n: u32) -> f64 {
        let mut env = self.scene.env.clone();
        let still = HeldKeys::default().action();
        let start = Instant::now();
        for _ in 0..n {
            env.step(&still);
        }
        f64::from(n) / start.elapsed().as_secs_f64().max(1e-9)
    }

    /// One control step of the app's environment: the policy's action while it drives
    /// toward a target, the keys' otherwise.
    fn control_step(&mut self, keys: &HeldKeys) {
        if self.playback.is_some() {
            self.playback_step();
            return;
        }
        let start = Instant::now();
        let action = match self.driver() {
            Some((policy, _)) => {
                let a = policy.act(&self.scene.env.observation());
                [a[0], a[1], a[2], a[3], a[4]]
            }
            None => keys.action(),
        };
        if let Some(g) = &self.grab {
            let forces = g.nodal_forces(self.scene.env.world());
            if let Err(e) = self.scene.env.set_external_forces(&forces) {
                self.status = format!("mouse spring released: {e}");
                self.release_grab();
            }
        }
        let result = self.scene.env.step(&action);
        self.step_time_s = start.elapsed().as_secs_f64();
        if let Some(r) = &mut self.recorder {
            let forces: Vec<(usize, [f64; 3])> = self
                .scene
                .env
                .world()
                .external_forces()
                .iter()
                .map(|(i, f)| (*i, [f.x, f.y, f.z]))
                .collect();
            r.step(&self.scene.env, &action, &forces);
        }
        let tip = self.scene.env.world().tip_mm().map(|v| v as f32);
        self.trail.push_back(tip);
        while self.trail.len() > TRAIL_LEN {
            self.trail.pop_front();
        }
        if let Some(e) = &result.error {
            self.status = format!("simulation error: {e}; the robot was reset");
            self.reset_robot();
            return;
        }
        self.advance_run(&result);
        self.last_step = Some(result);
    }

    /// One control step of the recording being played back; at its end, how the replay
    /// compared with the recording.
    fn playback_step(&mut self) {
        let Some(p) = &mut self.playback else { return };
        match p.step(&mut self.scene.env) {
            Some(Ok(result)) => {
                let (i, n) = p.progress();
                self.status = format!("playing the recording: step {i} of {n}");
                self.trail
                    .push_back(self.scene.env.world().tip_mm().map(|v| v as f32));
                while self.trail.len() > TRAIL_LEN {
                    self.trail.pop_front();
                }
                self.last_step = Some(result);
            }
            Some(Err(e)) => {
                self.status = format!("the recording stopped: {e}");
                self.playback = None;
            }
            None => {
                let r = p.report(&self.scene.env);
                self.status = if r.matches_recording {
                    format!(
                        "recording played: {} steps, the recorded tip path bit for bit",
                        r.steps
                    )
                } else {
                    format!(
                        "recording played: {} steps, largest tip deviation {:.3e} mm",
                        r.steps, r.max_tip_deviation_mm
                    )
                };
                self.playback = None;
            }
        }
    }

    /// The policy driving the running route and the tolerance (mm) at which it moves on:
    /// on the Fig. 8 circle the scene's circle policy where there is one, else the scene's
    /// policy at the scene's tolerance. None while no policy runs.
    fn driver(&self) -> Option<(&crate::rl::Policy, Option<f64>)> {
        let run = self.run.as_ref()?;
        match &self.scene.circle_policy {
            Some(p) if run.kind == RouteKind::Circle => Some((p, p.meta.tolerance_mm)),
            _ => self.scene.policy.as_ref().map(|p| (p, None)),
        }
    }

    /// Ends a policy run on success or at the episode's step limit, or moves the route on.
    fn advance_run(&mut self, result: &StepResult) {
        let reached = match self.driver() {
            Some((_, Some(tolerance_mm))) => result.distance_mm <= tolerance_mm,
            _ => result.success,
        };
        let Some(run) = &mut self.run else { return };
        run.steps += 1;
        let done = reached || run.steps >= self.scene.env.config().max_steps;
        if !done {
            return;
        }
        if run.kind == RouteKind::Target {
            self.status = format!(
                "{} in {} steps, {:.1} mm from the target",
                if reached { "reached" } else { "not reached" },
                run.steps,
                result.distance_mm
            );
            self.run = None;
            return;
        }
        run.errors.push(result.distance_mm);
        if run.next_point < run.route.len() {
            let p = run.route[run.next_point];
            run.next_point += 1;
            run.steps = 0;
            self.scene.env.retarget(p);
            self.status = format!(
                "{}: point {} of {}",
                run.kind.name(),
                run.next_point,
                run.route.len()
            );
        } else {
            let errors = &run.errors;
            self.status = format!(
                "{}: {} points, median error {:.1} mm, max {:.1} mm",
                run.kind.name(),
                errors.len(),
                crate::util::median(errors),
                errors.iter().copied().fold(0.0, f64::max)
            );
            self.run = None;
        }
    }

    /// Puts the robot back at rest, keeping the target (the run toward it ends).
    pub(super) fn reset_robot(&mut self) {
        self.playback = None;
        let target = self.scene.env.target_mm();
        self.scene.env.reset(0);
        self.scene.env.set_target(target);
        if let Some(r) = &mut self.recorder {
            r.reset(0);
        }
        self.trail.clear();
        self.run = None;
        self.last_step = None;
        self.grab = None;
    }

    /// Sets the target and, in policy mode, lets the policy drive to it.
    pub(super) fn drive_to(&mut self, target: [f64; 3]) {
        self.scene.env.retarget(target);
        self.run = None;
        if self.mode == Mode::Training {
            return;
        }
        if self.mode == Mode::Policy {
            if self.scene.policy.is_some() {
                self.run = Some(PolicyRun {
                    steps: 0,
                    kind: RouteKind::Target,
                    route: Vec::new(),
                    next_point: 0,
                    errors: Vec::new(),
                });
            } else {
                self.status = "no policy loaded: drive with the keys".into();
            }
        }
    }

    /// The next of a fixed sequence of random targets from the scene's region.
    pub(super) fn random_target(&mut self) -> [f64; 3] {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(self.next_random_target);
        self.next_random_target += 1;
        self.scene.env.region().sample(&mut rng)
    }

    /// Starts the Fig. 8 circle: the policy drives to each of its points in turn.
    pub(super) fn circle(&mut self) -> Result<(), AppError> {
        if self.scene.kind.is_stomach() {
            return Err(AppError::Refused(
                "the Fig. 8 circle is a free-space task: open free-cylinder or free-sphere".into(),
            ));
        }
        if self.scene.policy.is_none() && self.scene.circle_policy.is_none() {
            return Err(AppError::Refused("the circle needs a policy".into()));
        }
        let points = crate::rl::env::circle_points(crate::rl::env::FIG8_CIRCLE, CIRCLE_POINTS);
        self.mode = Mode::Policy;
        self.drive_to(points[0]);
        if let Some(run) = &mut self.run {
            run.kind = RouteKind::Circle;
            run.route = points;
            run.next_point = 1;
        }
        Ok(())
    }

    /// Adds the point under pixel `(x, y)` (picked as a click is) to the policy's route of
    /// waypoints: a route under way grows, a run to one target becomes a route that goes on
    /// from it, and otherwise the policy sets off for this first point.
    pub(super) fn add_waypoint(
        &mut self,
        x: f32,
        y: f32,
        viewport: [f32; 2],
    ) -> Result<(), AppError> {
        if self.scene.policy.is_none() {
            return Err(AppError::Refused("waypoints need a policy".into()));
        }
        let Some(point) = self.pick_at(x, y, viewport)? else {
            return Ok(());
        };
        self.mode = Mode::Policy;
        let target = self.scene.env.target_mm();
        match &mut self.run {
            Some(run) if run.kind == RouteKind::Circle => {
                return Err(AppError::Refused(
                    "the Fig. 8 circle is running: waypoints wait until it ends".into(),
                ));
            }
            Some(run) if run.kind == RouteKind::Target => {
                run.route = vec![target, point];
                run.next_point = 1;
            }
            Some(run) => run.route.push(point),
            None => {
                self.drive_to(point);
                if let Some(run) = &mut self.run {
                    run.route = vec![point];
                    run.next_point = 1;
                }
            }
        }
        if let Some(run) = &mut self.run {
            run.kind = RouteKind::Waypoints;
            self.status = format!("waypoints: {} in the route", run.route.len());
        }
        Ok(())
    }

    /// Picks the target under pixel `(x, y)`: the first wall seen from inside, snapped to
    /// the reachable wall, in the stomach; the region's surface (cylinder side) or the
    /// depth of its centre (ball) in free space.
    pub(super) fn click(&mut self, x: f32, y: f32, viewport: [f32; 2]) -> Result<(), AppError> {
        if let Some(target) = self.pick_at(x, y, viewport)? {
            self.drive_to(target);
        }
        Ok(())
    }

    /// The target under pixel `(x, y)` as a click picks it (none in an empty viewport).
    fn pick_at(
        &mut self,
        x: f32,
        y: f32,
        viewport: [f32; 2],
    ) -> Result<Option<[f64; 3]>, AppError> {
        let [w, h] = viewport;
        if w < 1.0 || h < 1.0 {
            return Ok(None);
        }
        let ray = self.camera.ray(x, y, w, h);
        let target = pick(&self.scene.env, ray.origin, ray.dir)
            .ok_or_else(|| AppError::Refused("the click missed the target region".into()))?;
        self.last_pick_snap_mm = Some(target.1);
        Ok(Some(target.0))
    }
}
