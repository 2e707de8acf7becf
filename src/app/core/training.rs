//! Training in the app: the trainer's share of each frame (a time budget fitted to the
//! frame rate), starting a run from scratch or from the loaded policy, driving with what
//! it learnt, and run folders: saving one as `endonav train --out` writes it, loading one
//! to resume its training, or loading a policy folder to drive with. A run started while
//! the app records is recorded by its slice schedule (`rl::recording::TrainingRun`).

use super::{AppCore, Clock, Mode, TrainingSession};
use crate::app::error::AppError;
use crate::app::{platform, scenes};
use crate::rl::{Budget, Policy, PpoConfig, Trainer};
use std::path::Path;
use std::time::Duration;

/// Frame rate the automatic training budget aims for.
pub const TARGET_FPS: f64 = 30.0;
/// While a worker thread trains, the window draws at most this often (see
/// [`AppCore::worker_frame_period`]).
pub const WORKER_TRAINING_FPS: f64 = 32.0;
/// ... and with the training environment hidden (more training per frame).
pub const HIDDEN_TARGET_FPS: f64 = 10.0;
/// In the browser, when drawing alone takes more than a 1/[`TARGET_FPS`] frame (a
/// software WebGL, as in headless Chromium), training still gets what keeps the page at
/// this frame rate; otherwise it would get one slice a frame and hardly move.
pub const WEB_SLOW_DRAWING_TRAINING_FPS: f64 = 12.0;
/// With the training environment hidden, training gets at least this share of each frame
/// (s), however long drawing takes: on a software WebGL drawing alone outlasts the hidden
/// frame, and the trainer would get one slice a frame (8 environment steps/s in headless
/// Chromium).
pub const HIDDEN_MIN_TRAIN_S: f64 = 0.05;

impl AppCore {
    /// With the automatic budget on, gives training what the last frame left of a
    /// 1/[`TARGET_FPS`] frame, less one slice (the budget may be overshot by one), at most
    /// 100 ms; at least one slice always runs. `frame_s` was the last frame's length.
    pub fn fit_train_budget(&mut self, frame_s: f64) {
        if !self.train_budget_auto || frame_s <= 0.0 {
            return;
        }
        let slice = self.training.as_ref().map_or(0.0, |t| {
            let p = &t.progress;
            if p.collecting {
                p.env_step_s
            } else {
                p.minibatch_s
            }
        });
        // With the training environment hidden, the user asked for speed: aim lower.
        let hidden = matches!(&self.training, Some(t) if !t.show_env);
        let fps = if hidden {
            HIDDEN_TARGET_FPS
        } else {
            TARGET_FPS
        };
        let other = (frame_s - self.last_frame.train_s).max(0.0);
        let slow_drawing = other + slice >= 1.0 / fps;
        let fps = if platform::IN_BROWSER && slow_drawing {
            WEB_SLOW_DRAWING_TRAINING_FPS.min(fps)
        } else {
            fps
        };
        let floor = if hidden { HIDDEN_MIN_TRAIN_S } else { 0.0 };
        let left = (1.0 / fps - other - slice).max(floor).clamp(0.0, 0.1);
        self.train_budget = Duration::from_secs_f64(left);
    }

    /// While a worker trains, the shortest frame: drawing faster would only take the
    /// trainer's core (a software rasteriser draws on the same cores). `None` otherwise.
    pub fn worker_frame_period(&self) -> Option<Duration> {
        let t = self.training.as_ref()?;
        let trains = self.mode == Mode::Training && t.on_worker() && t.running && !self.paused;
        // With the training environment hidden the user asked for speed: fewer frames.
        let fps = if t.show_env {
            WORKER_TRAINING_FPS
        } else {
            HIDDEN_TARGET_FPS
        };
        trains.then(|| Duration::from_secs_f64(1.0 / fps))
    }

    /// The trainer's share of this frame; returns the seconds it took. On the worker the
    /// frame only reads what it did; in the frame, the frame runs its slices first.
    pub(super) fn train_frame(&mut self, clock: &dyn Clock) -> f64 {
        let Some(t) = &mut self.training else {
            return 0.0;
        };
        let start = clock.now();
        let run = t.running && !self.paused && !t.progress.done;
        let budget = self.train_budget;
        let slices = t.sync(run, |trainer| {
            trainer.run_for_clock(budget, &mut || clock.now() - start)
        });
        // A frame counts for the schedule if the trainer could run in it, or did.
        if let Some(r) = self
            .recorder
            .as_mut()
            .filter(|_| t.recorded && (run || slices > 0))
        {
            r.training_frame(slices as u32, t.view_env.world().tip_mm());
        }
        if t.progress.done && t.running {
            t.running = false;
            self.status = format!("training done: {} steps", t.progress.global_step);
        }
        (clock.now() - start).as_secs_f64()
    }

    /// A new run on copies of the scene's environment, from scratch or from its policy.
    pub(super) fn start_training(&mut self, from_policy: bool) -> Result<(), AppError> {
        let config = PpoConfig {
            threads: self.train_threads,
            ..PpoConfig::default()
        };
        let envs = vec![self.template.clone(); config.num_envs];
        let budget = Budget {
            steps: Some(self.train_steps),
            episodes: None,
        };
        let mut trainer = Trainer::new(envs, config.clone(), self.train_seed, budget)?;
        if from_policy {
            let policy = self
                .scene
                .policy
                .as_ref()
                .ok_or_else(|| AppError::Refused("no policy loaded to retrain from".into()))?;
            trainer.init_from(policy)?;
        }
        let init_policy = from_policy.then(|| self.scene.policy_source.clone());
        if let Some(r) = &mut self.recorder {
            r.start_training(self.train_seed, self.train_steps, &config, init_policy);
        }
        let mut session = TrainingSession::new(trainer, self.train_on_worker, true);
        session.seed = self.train_seed;
        session.from_policy = from_policy;
        session.recorded = self.recorder.is_some();
        self.training = Some(session);
        self.run = None;
        self.mode = Mode::Training;
        self.status = format!(
            "training {} from {}",
            self.scene.kind.name(),
            if from_policy {
                "the loaded policy"
            } else {
                "scratch"
            }
        );
        Ok(())
    }

    /// The trained policy with its metadata (as `endonav train` writes it).
    pub fn trained_policy(&self) -> Option<Policy> {
        let t = self.training.as_ref()?;
        let trainer = t.trainer();
        let task = self.scene.kind;
        let meta = crate::rl::run_folder::policy_meta(
            task,
            Some(self.scene.env.config().tolerance_mm),
            t.seed,
            trainer.describe_env(),
        );
        Some(trainer.policy(meta))
    }

    /// Pauses training and drives with what it learnt.
    pub(super) fn use_trained_policy(&mut self) -> Result<(), AppError> {
        let policy = self.trained_policy().ok_or_else(nothing_trained)?;
        if let Some(t) = &mut self.training {
            t.running = false;
        }
        self.scene.policy = Some(policy);
        self.scene.policy_source = "trained in the app".into();
        self.mode = Mode::Policy;
        self.status = "driving with the trained policy".into();
        Ok(())
    }

    /// Saves the run as a run folder (checkpoint, policy, metrics).
    pub(super) fn save_run(&mut self, dir: &Path) -> Result<(), AppError> {
        let t = self.training.as_ref().ok_or_else(nothing_trained)?;
        crate::rl::run_folder::save_run(
            &t.trainer(),
            dir,
            self.scene.kind,
            Some(self.scene.env.config().tolerance_mm),
            t.seed,
            &t.metrics,
        )?;
        self.status = format!(
            "saved the run to {} (endonav train --resume continues it)",
            dir.display()
        );
        Ok(())
    }

    /// A run folder resumes its training (paused); a policy folder becomes the policy.
    pub(super) fn load(&mut self, dir: &Path) -> Result<(), AppError> {
        if dir.join("run.json").is_file() {
            self.resume_run(dir)
        } else {
            self.load_policy_folder(dir)
        }
    }

    /// Resumes a run folder of this scene, paused, with its metrics for the plots.
    fn resume_run(&mut self, dir: &Path) -> Result<(), AppError> {
        let budget = Budget::default();
        let mut c = crate::rl::run_folder::load_checkpoint(dir, budget)?;
        c.state.config.threads = self.train_threads; // no effect on the results
        if c.task != self.scene.kind {
            return Err(AppError::Refused(format!(
                "{} is a {} run, not {}",
                dir.display(),
                c.task.name(),
                self.scene.kind.name()
            )));
        }
        let seed = c.state.seed;
        let n = c.state.config.num_envs;
        let trainer = Trainer::resume(vec![self.template.clone(); n], c.state, c.model, c.optim)?;
        let metrics = crate::rl::metrics::read_csv(&dir.join("metrics.csv"))?;
        let mut session = TrainingSession::new(trainer, self.train_on_worker, false);
        session.metrics = metrics;
        session.seed = seed;
        self.training = Some(session);
        self.mode = Mode::Training;
        self.status = format!(
            "resumed {} (paused: Y or the panel continues)",
            dir.display()
        );
        Ok(())
    }

    /// Drives with the policy of a policy folder, or of a run folder's `policy/`.
    fn load_policy_folder(&mut self, dir: &Path) -> Result<(), AppError> {
        let policy_dir = if dir.join("policy").join("policy.json").is_file() {
            dir.join("policy")
        } else {
            dir.to_path_buf()
        };
        let p = scenes::load_policy(&policy_dir, self.scene.kind)?;
        self.scene.policy = Some(p);
        self.scene.policy_source = policy_dir.display().to_string();
        self.status = format!("loaded policy {}", policy_dir.display());
        Ok(())
    }
}

fn nothing_trained() -> AppError {
    AppError::Refused("nothing trained yet".into())
}
