//! Finishing an update: the weights the next rollout acts with, and the update's
//! [`UpdateMetrics`] record (losses and KL averaged over its minibatches, the episodes that
//! ended during its rollout, explained variance and throughput).

use super::buffers::{Rollout, UpdateState};
use super::{EpisodeRecord, Phase, Trainer};
use crate::rl::environment::Environment;
use crate::rl::metrics::UpdateMetrics;
use burn::module::Module;

/// Means over the episodes that ended during one rollout (NaN when none did).
struct EpisodeMeans {
    episodic_return: f64,
    episodic_length: f64,
    success_rate: f64,
    final_distance_mm: f64,
    sim_errors: u64,
}

impl<E: Environment> Trainer<E> {
    /// Counts the update, refreshes the inference copy of the model, and returns the
    /// update's metrics; the next slice starts a fresh rollout.
    pub(super) fn finish_update(&mut self, state: &UpdateState) -> UpdateMetrics {
        self.updates += 1;
        self.inference = self.model().valid();
        let explained_variance = explained_variance(&state.returns, &self.rollout.values);
        let episodes = episode_means(&std::mem::take(&mut self.finished));
        let count = state.count.max(1) as f64;
        let steps = self.global_step - self.update_start_step;
        let metrics = UpdateMetrics {
            update: self.updates,
            global_step: self.global_step,
            episodes: self.episodes,
            wall_s: self.wall_s(),
            episodic_return: episodes.episodic_return,
            episodic_length: episodes.episodic_length,
            success_rate: episodes.success_rate,
            final_distance_mm: episodes.final_distance_mm,
            learning_rate: state.lr,
            policy_loss: state.sums[0] / count,
            value_loss: state.sums[1] / count,
            entropy: state.sums[2] / count,
            old_approx_kl: state.kl[0],
            approx_kl: state.kl[1],
            clipfrac: state.clipfracs.iter().sum::<f64>() / state.clipfracs.len().max(1) as f64,
            explained_variance,
            sps: steps as f64 / self.update_started.elapsed().as_secs_f64().max(1e-9),
            sim_errors: episodes.sim_errors,
        };
        self.rollout = Rollout::default();
        self.phase = Phase::Collect(None);
        metrics
    }
}

/// 1 - Var(returns - values) / Var(returns) (NaN when the returns do not vary).
fn explained_variance(returns: &[f32], values: &[f32]) -> f64 {
    let ret: Vec<f64> = returns.iter().map(|v| f64::from(*v)).collect();
    let val: Vec<f64> = values.iter().map(|v| f64::from(*v)).collect();
    let var = |x: &[f64]| {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len() as f64
    };
    let resid: Vec<f64> = ret.iter().zip(&val).map(|(a, b)| a - b).collect();
    let var_ret = var(&ret);
    if var_ret == 0.0 {
        f64::NAN
    } else {
        1.0 - var(&resid) / var_ret
    }
}

/// Means over `episodes`; tasks without targets (Pendulum) have no success or distance to
/// report.
fn episode_means(episodes: &[EpisodeRecord]) -> EpisodeMeans {
    let k = episodes.len() as f64;
    let mean_of = |f: &dyn Fn(&EpisodeRecord) -> f64| {
        if episodes.is_empty() {
            f64::NAN
        } else {
            episodes.iter().map(f).sum::<f64>() / k
        }
    };
    let distances: Vec<f64> = episodes
        .iter()
        .filter_map(|e| e.final_distance_mm)
        .collect();
    EpisodeMeans {
        episodic_return: mean_of(&|e| e.episodic_return),
        episodic_length: mean_of(&|e| f64::from(e.length)),
        success_rate: if distances.is_empty() {
            f64::NAN
        } else {
            mean_of(&|e| f64::from(u8::from(e.success)))
        },
        final_distance_mm: if distances.is_empty() {
            f64::NAN
        } else {
            distances.iter().sum::<f64>() / distances.len() as f64
        },
        sim_errors: episodes.iter().filter(|e| e.error).count() as u64,
    }
}
