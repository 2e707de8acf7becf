//! A training run in the app and where its trainer runs. Natively a worker thread steps
//! the trainer slice by slice while the window draws, so training runs beside drawing
//! instead of in a share of each frame; in the browser (no threads) and where a test
//! checks the frame budget, the frame runs the slices itself within its budget. Either way
//! the environments are independent and the updates come in the same order, so the run is
//! the one `endonav train` makes with the same seed, bit for bit.
//!
//! After every slice the trainer publishes the updates it completed, the counters the
//! panels show and a copy of its first environment; the frame thread reads that once a
//! frame ([`TrainingSession::sync`]) without waiting for the slice in flight. It locks the
//! trainer itself only to save the run or take its policy, and the worker lets it in
//! between two slices. The worker runs at a lower priority than the window, which draws
//! on the same cores with a software rasteriser: drawing comes first, training takes the
//! rest.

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
        let host = TrainerHost::new(trainer, on_worker);
        let (progress, view_env) = {
            let published = lock(&host.shared.published);
            (published.progress, published.env.clone())
        };
        Self {
            host,
            running,
            metrics: Vec::new(),
            show_env: true,
            seed: 0,
            from_policy: false,
            recorded: false,
            progress,
            view_env,
        }
    }

    /// Whether a worker thread steps the trainer.
    pub fn on_worker(&self) -> bool {
        self.host.worker.is_some()
    }

    /// The trainer, locked (the worker pauses between two slices until the guard drops).
    pub fn trainer(&self) -> MutexGuard<'_, Trainer<NavEnv>> {
        self.host.lock_trainer()
    }

    /// Once a frame: tells the worker whether to run (`run`), then reads what the trainer
    /// published since the last sync: the updates completed (into the plots), the
    /// counters and the first environment. With the trainer in the frame, first runs its
    /// slices for `slices` (given the trainer, returns the updates completed). Returns the
    /// slices run since the last sync.
    pub fn sync(
        &mut self,
        run: bool,
        slices: impl FnOnce(&mut Trainer<NavEnv>) -> Vec<UpdateMetrics>,
    ) -> u64 {
        let shared = &*self.host.shared;
        if self.host.worker.is_some() {
            shared.run.store(run, Ordering::Release);
        } else if run {
            let mut trainer = self.host.lock_trainer();
            let done = slices(&mut trainer);
            shared.publish(&trainer, done);
        }
        let mut published = lock(&shared.published);
        self.metrics.append(&mut published.finished);
        let before = self.progress.slices;
        self.progress = published.progress;
        self.view_env.mirror(&published.env);
        self.progress.slices - before
    }

    /// Stops the worker between two slices (outside training mode).
    pub fn hold(&mut self) {
        self.host.shared.run.store(false, Ordering::Release);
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

/// What the trainer last published for the frame thread.
struct Published {
    /// Updates completed and not yet read.
    finished: Vec<UpdateMetrics>,
    progress: TrainerProgress,
    /// A copy of the first environment.
    env: NavEnv,
}

/// What the frame thread and the worker share.
struct Shared {
    trainer: Mutex<Trainer<NavEnv>>,
    published: Mutex<Published>,
    /// The worker may run slices.
    run: AtomicBool,
    /// The worker ends.
    quit: AtomicBool,
    /// The frame thread waits for the trainer's lock: the worker lets it in.
    frame_waiting: AtomicBool,
}

impl Shared {
    /// Publishes the trainer's state after a slice, with the updates it completed.
    fn publish(&self, trainer: &Trainer<NavEnv>, done: impl IntoIterator<Item = UpdateMetrics>) {
        let mut p = lock(&self.published);
        p.finished.extend(done);
        p.progress = progress_of(trainer);
        p.env.mirror(&trainer.envs()[0]);
    }
}

/// A lock, whether or not a panic poisoned it (the state is plain data either way).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The trainer behind its lock, and the worker thread that steps it if there is one.
struct TrainerHost {
    shared: Arc<Shared>,
    worker: Option<JoinHandle<()>>,
}

impl TrainerHost {
    fn new(trainer: Trainer<NavEnv>, on_worker: bool) -> Self {
        let published = Published {
            finished: Vec::new(),
            progress: progress_of(&trainer),
            env: trainer.envs()[0].clone(),
        };
        let shared = Arc::new(Shared {
            trainer: Mutex::new(trainer),
            published: Mutex::new(published),
            run: AtomicBool::new(false),
            quit: AtomicBool::new(false),
            frame_waiting: AtomicBool::new(false),
        });
        let worker = on_worker.then(|| {
            let shared = shared.clone();
            std::thread::Builder::new()
                .name("trainer".into())
                .spawn(move || work(&shared))
                .expect("the trainer's worker thread starts")
        });
        Self { shared, worker }
    }

    /// Locks the trainer for the frame thread: the flag asks the worker to wait.
    fn lock_trainer(&self) -> MutexGuard<'_, Trainer<NavEnv>> {
        self.shared.frame_waiting.store(true, Ordering::Release);
        let guard = lock(&self.shared.trainer);
        self.shared.frame_waiting.store(false, Ordering::Release);
        guard
    }
}

impl Drop for TrainerHost {
    fn drop(&mut self) {
        self.shared.quit.store(true, Ordering::Release);
        if let Some(worker) = self.worker.take() {
            // A worker that panicked has nothing left to hand back.
            let _ = worker.join();
        }
    }
}

/// The worker's loop: one slice at a time while it may run, publishing after each and
/// letting the frame thread in between two.
fn work(shared: &Shared) {
    lower_priority();
    while !shared.quit.load(Ordering::Acquire) {
        while shared.frame_waiting.load(Ordering::Acquire) {
            std::thread::yield_now();
        }
        let mut trainer = lock(&shared.trainer);
        if !shared.run.load(Ordering::Acquire) || trainer.is_done() {
            drop(trainer);
            std::thread::sleep(Duration::from_millis(2));
            continue;
        }
        // One thread steps one environment at a time; more step the vector step's
        // environments side by side.
        let done = if trainer.threads() > 1 {
            trainer.step_vector_slice()
        } else {
            trainer.step_slice()
        };
        shared.publish(&trainer, done);
    }
}

/// Makes the calling thread run only where the window's threads leave a core idle
/// (`SCHED_IDLE` on Linux, inherited by the threads it starts; elsewhere as is). Measured in
/// the window on lavapipe (2 cores, `app` module docs): at nice 10 the window fell to 26 FPS,
/// with `SCHED_IDLE` it holds 31 FPS.
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: sched_setscheduler only reads its arguments; id 0 is the calling thread.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
    }
}
