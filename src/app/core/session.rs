//! A training run in the app and where its trainer runs. Natively a worker thread steps
//! the trainer slice by slice while the window draws, so training gets a core of its own
//! instead of what a frame leaves; in the browser (no threads) and where a test checks
//! the frame budget, the frame runs the slices itself within its budget. Either way the
//! trainer goes through the same slices in the same order, so the run is the one `endonav
//! train` makes with the same seed, bit for bit.
//!
//! The frame thread reads the run once a frame ([`TrainingSession::sync`]): the updates
//! completed since, the counters the panels show, and a copy of the first environment for
//! the 3D view. It locks the trainer for that (and for saving or taking the policy), and
//! the worker lets it in between two slices, so a frame waits at most one slice.

use crate::rl::{NavEnv, Trainer, UpdateMetrics};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

/// Training state shown in the app.
pub struct TrainingSession {
    host: TrainerHost,
    /// Not paused.
    pub running: bool,
    /// Every completed update, in order (the plots).
    pub metrics: Vec<UpdateMetrics>,
    /// Draw the first training environment in the 3D view.
    pub show_env: bool,
    /// Seed of the run.
    pub seed: u64,
    /// Initialised from the scene's policy.
    pub from_policy: bool,
    /// Started while a recording ran, which keeps its slice schedule.
    pub recorded: bool,
    /// The trainer's counters as of this frame's [`TrainingSession::sync`].
    pub progress: TrainerProgress,
    /// The first training environment as of this frame's sync: what the view draws.
    pub view_env: NavEnv,
    /// The worker was last told to run.
    worker_runs: bool,
}

/// The counters the panels, the status line and the autotest report show.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrainerProgress {
    /// Environment steps so far.
    pub global_step: u64,
    /// Updates completed.
    pub updates: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Share of the budget done (0 to 1).
    pub progress: f64,
    /// Slices run since the start.
    pub slices: u64,
    /// Mean cost of one environment step (s).
    pub env_step_s: f64,
    /// Mean cost of one minibatch (s).
    pub minibatch_s: f64,
    /// The next slice collects rather than updates.
    pub collecting: bool,
    /// The budget is spent.
    pub done: bool,
}

impl TrainingSession {
    /// A session over `trainer`, on a worker thread when `on_worker` is set; the view
    /// starts as a copy of its first environment.
    pub fn new(trainer: Trainer<NavEnv>, on_worker: bool, running: bool) -> Self {
        let view_env = trainer.envs()[0].clone();
        let progress = progress_of(&trainer);
        Self {
            host: TrainerHost::new(trainer, on_worker),
            running,
            metrics: Vec::new(),
            show_env: true,
            seed: 0,
            from_policy: false,
            recorded: false,
            progress,
            view_env,
            worker_runs: false,
        }
    }

    /// Whether a worker thread steps the trainer.
    pub fn on_worker(&self) -> bool {
        self.host.worker.is_some()
    }

    /// The trainer, locked (the worker pauses between two slices until the guard drops).
    pub fn trainer(&self) -> MutexGuard<'_, Shared> {
        self.host.lock()
    }

    /// Once a frame: tells the worker whether to run (`run`), then reads the updates
    /// completed since the last sync into the plots, the counters and the first
    /// environment. With the trainer in the frame, first runs its slices for
    /// `slices` (given the trainer, returns the updates completed). Returns the slices run
    /// since the last sync.
    pub fn sync(
        &mut self,
        run: bool,
        slices: impl FnOnce(&mut Trainer<NavEnv>) -> Vec<UpdateMetrics>,
    ) -> u64 {
        let on_worker = self.on_worker();
        let mut shared = self.host.lock();
        shared.run = run && on_worker;
        self.worker_runs = shared.run;
        if run && !on_worker {
            let done = slices(&mut shared.trainer);
            shared.finished.extend(done);
        }
        self.metrics.append(&mut shared.finished);
        let before = self.progress.slices;
        self.progress = progress_of(&shared.trainer);
        // Also with the view off: a recording keeps this environment's tip.
        self.view_env.mirror(&shared.trainer.envs()[0]);
        self.progress.slices - before
    }
}

impl TrainingSession {
    /// Stops the worker between two slices (outside training mode), with a last sync.
    pub fn hold(&mut self) {
        if self.worker_runs {
            self.sync(false, |_| Vec::new());
        }
    }
}

fn progress_of(t: &Trainer<NavEnv>) -> TrainerProgress {
    let costs = t.slice_costs();
    TrainerProgress {
        global_step: t.global_step(),
        updates: t.updates(),
        episodes: t.episodes(),
        progress: t.progress(),
        slices: t.slices_run(),
        env_step_s: costs.env_step_s,
        minibatch_s: costs.minibatch_s,
        collecting: t.is_collecting(),
        done: t.is_done(),
    }
}

/// What the frame thread and the worker share, behind one lock.
pub struct Shared {
    /// The trainer.
    pub trainer: Trainer<NavEnv>,
    /// The worker may run slices.
    run: bool,
    /// The worker ends.
    quit: bool,
    /// Updates completed and not yet read by the frame thread.
    finished: Vec<UpdateMetrics>,
}

/// The trainer behind its lock, and the worker thread that steps it if there is one.
struct TrainerHost {
    shared: Arc<(Mutex<Shared>, AtomicBool)>,
    worker: Option<JoinHandle<()>>,
}

impl TrainerHost {
    fn new(trainer: Trainer<NavEnv>, on_worker: bool) -> Self {
        let shared = Shared {
            trainer,
            run: false,
            quit: false,
            finished: Vec::new(),
        };
        let shared = Arc::new((Mutex::new(shared), AtomicBool::new(false)));
        let worker = on_worker.then(|| {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("trainer".into())
                .spawn(move || work(&shared))
                .expect("the trainer's worker thread starts")
        });
        Self { shared, worker }
    }

    /// Locks the shared state for the frame thread: the flag asks the worker to wait.
    fn lock(&self) -> MutexGuard<'_, Shared> {
        let (lock, frame_waiting) = &*self.shared;
        frame_waiting.store(true, Ordering::Release);
        let guard = lock.lock().unwrap_or_else(PoisonError::into_inner);
        frame_waiting.store(false, Ordering::Release);
        guard
    }
}

impl Drop for TrainerHost {
    fn drop(&mut self) {
        self.lock().quit = true;
        if let Some(worker) = self.worker.take() {
            // A worker that panicked has nothing left to hand back.
            let _ = worker.join();
        }
    }
}

/// The worker's loop: one slice at a time while it may run, letting the frame thread in
/// between two.
fn work(shared: &(Mutex<Shared>, AtomicBool)) {
    let (lock, frame_waiting) = shared;
    loop {
        while frame_waiting.load(Ordering::Acquire) {
            std::thread::yield_now();
        }
        let mut s = lock.lock().unwrap_or_else(PoisonError::into_inner);
        if s.quit {
            return;
        }
        if !s.run || s.trainer.is_done() {
            drop(s);
            std::thread::sleep(Duration::from_millis(2));
            continue;
        }
        // One thread steps one environment at a time, so the frame waits at most one
        // step; more step the vector step's environments side by side.
        let done = if s.trainer.threads() > 1 {
            s.trainer.step_vector_slice()
        } else {
            s.trainer.step_slice()
        };
        if let Some(m) = done {
            s.finished.push(m);
        }
    }
}
