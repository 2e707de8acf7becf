//! The PPO update: each epoch shuffles the rollout (a generator seeded from the run, the
//! update and the epoch), then takes one gradient step per full minibatch on the clipped
//! surrogate, the (optionally clipped) value loss and the entropy bonus. Advantages are
//! normalised per minibatch; a short tail is dropped, as SB3 keeps full batches.

use super::buffers::UpdateState;
use super::random::mix_seed;
use super::tensors::{tensor1, tensor2, to_vec};
use super::{Phase, Trainer};
use crate::rl::environment::Environment;
use crate::rl::metrics::UpdateMetrics;
use crate::rl::policy::{
    ActorCritic, clip_global_grad_norm, clipped_surrogate_loss, gaussian_entropy,
    gaussian_entropy_rows, gaussian_log_prob, gaussian_log_prob_rows, sde_log_std,
};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use web_time::Instant;

/// One minibatch on the training device.
struct Minibatch {
    obs: Tensor<2>,
    act: Tensor<2>,
    old_logp: Tensor<1>,
    old_values: Tensor<1>,
    returns: Tensor<1>,
    adv: Tensor<1>,
}

/// One minibatch's losses (on the graph) and what the diagnostics need.
struct Losses {
    logp: Tensor<1>,
    old_logp: Tensor<1>,
    policy: Tensor<1>,
    value: Tensor<1>,
    entropy: Tensor<1>,
}

impl<E: Environment> Trainer<E> {
    /// GAE over the finished rollout; enters the update phase.
    pub(super) fn start_update(&mut self) {
        let (advantages, returns) = self.advantages_and_returns();
        let lr = self.update_learning_rate();
        let mut state = UpdateState {
            advantages,
            returns,
            order: Vec::new(),
            epoch: 0,
            next: 0,
            lr,
            sums: [0.0; 3],
            count: 0,
            clipfracs: Vec::new(),
            kl: [0.0; 2],
        };
        self.shuffle(&mut state);
        self.phase = Phase::Update(Box::new(state));
    }

    /// The learning rate of the update about to start, annealed linearly over the budget as
    /// it stood when the rollout began (CleanRL's schedule: the first update at the full
    /// rate, none at 0).
    fn update_learning_rate(&self) -> f64 {
        let frac = 1.0 - self.progress_at(self.update_start_step, self.update_start_episodes);
        if self.config.anneal_lr {
            self.config.learning_rate * frac.max(0.0)
        } else {
            self.config.learning_rate
        }
    }

    /// A fresh order of the rollout's transitions for the epoch `state` is in.
    fn shuffle(&self, state: &mut UpdateState) {
        let batch = self.rollout.values.len();
        let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(
            self.seed ^ 0x5EED,
            self.updates,
            state.epoch as u64,
        ));
        let mut order: Vec<usize> = (0..batch).collect();
        for i in (1..batch).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        state.order = order;
        state.next = 0;
    }

    /// One minibatch gradient step; returns the metrics after the last one of the update.
    pub(super) fn minibatch(&mut self) -> Option<UpdateMetrics> {
        let start = Instant::now();
        let Phase::Update(mut state) = std::mem::replace(&mut self.phase, Phase::Collect(None))
        else {
            return None;
        };
        let batch = state.order.len();
        let mb = self.config.minibatch_size;
        let idx: Vec<usize> = state.order[state.next..(state.next + mb).min(batch)].to_vec();
        state.next += idx.len();
        self.gradient_step(&idx, &mut state);
        let epoch_done = state.next + mb > batch; // a short tail is dropped, as SB3 keeps full batches
        let result = if epoch_done {
            self.end_epoch(&mut state)
        } else {
            None
        };
        if result.is_none() {
            self.phase = Phase::Update(state);
        }
        self.costs.add_minibatch(start.elapsed().as_secs_f64());
        result
    }

    /// After an epoch: the update's metrics when it was the last (or the KL passed its
    /// target), else a fresh shuffle for the next.
    fn end_epoch(&mut self, state: &mut UpdateState) -> Option<UpdateMetrics> {
        let kl_stop = self
            .config
            .target_kl
            .is_some_and(|target| state.kl[1] > target);
        state.epoch += 1;
        if state.epoch >= self.config.update_epochs || kl_stop {
            Some(self.finish_update(state))
        } else {
            self.shuffle(state);
            None
        }
    }

    /// One optimiser step on the transitions `idx`.
    fn gradient_step(&mut self, idx: &[usize], state: &mut UpdateState) {
        let batch = self.minibatch_tensors(idx, state);
        let model = self.model.take().expect("model present");
        let losses = self.losses(&model, batch);
        let loss = losses.policy.clone()
            - losses
                .entropy
                .clone()
                .mul_scalar(self.config.ent_coef as f32)
            + losses.value.clone().mul_scalar(self.config.vf_coef as f32);
        self.record_diagnostics(losses, idx.len(), state);
        let mut grads = GradientsParams::from_grads(loss.backward(), &model);
        clip_global_grad_norm(&model, &mut grads, self.config.max_grad_norm as f32);
        self.model = Some(self.optim.step(state.lr, model, grads));
    }

    /// The transitions `idx` of the rollout as tensors, advantages normalised.
    fn minibatch_tensors(&self, idx: &[usize], state: &UpdateState) -> Minibatch {
        let (d, a, m) = (self.obs_dim, self.act_dim, idx.len());
        let r = &self.rollout;
        let gather = |src: &[f32], width: usize| -> Vec<f32> {
            idx.iter()
                .flat_map(|&i| src[i * width..(i + 1) * width].iter().copied())
                .collect()
        };
        let mut adv = gather(&state.advantages, 1);
        if self.config.norm_adv && m > 1 {
            normalize_advantages(&mut adv);
        }
        let dev = &self.device;
        Minibatch {
            obs: tensor2(gather(&r.obs, d), m, d, dev),
            act: tensor2(gather(&r.actions, a), m, a, dev),
            old_logp: tensor1(gather(&r.logp, 1), dev),
            old_values: tensor1(gather(&r.values, 1), dev),
            returns: tensor1(gather(&state.returns, 1), dev),
            adv: tensor1(adv, dev),
        }
    }

    /// The clipped surrogate, the value loss and the entropy of `model` on `batch`.
    fn losses(&self, model: &ActorCritic, batch: Minibatch) -> Losses {
        let (mean, latent) = model.actor.forward_with_latent(batch.obs.clone());
        let log_std = if self.config.learn_log_std {
            model.actor.log_std.val()
        } else {
            model.actor.log_std.val().detach()
        };
        let (logp, entropy) = if self.config.use_sde {
            // SB3 keeps the features out of the exploration's gradient.
            let rows = sde_log_std(latent.detach(), log_std, self.act_dim);
            (
                gaussian_log_prob_rows(mean, rows.clone(), batch.act),
                gaussian_entropy_rows(rows),
            )
        } else {
            (
                gaussian_log_prob(mean, log_std.clone(), batch.act),
                gaussian_entropy(log_std),
            )
        };
        let clip = self.config.clip_coef as f32;
        let policy = clipped_surrogate_loss(logp.clone(), batch.old_logp.clone(), batch.adv, clip);
        let values = model.critic.forward(batch.obs);
        let value = value_loss(
            values,
            batch.old_values,
            batch.returns,
            self.config.clip_vloss.then_some(clip),
        );
        Losses {
            logp,
            old_logp: batch.old_logp,
            policy,
            value,
            entropy,
        }
    }

    /// Adds the minibatch's losses, KL estimates and clip fraction to the update's.
    fn record_diagnostics(&self, losses: Losses, m: usize, state: &mut UpdateState) {
        // CleanRL's estimators, off the graph.
        let logratio = to_vec(losses.logp.detach() - losses.old_logp);
        let (mut kl_old, mut kl, mut clipped_n) = (0.0, 0.0, 0usize);
        for lr in &logratio {
            let lr = f64::from(*lr);
            kl_old += -lr;
            kl += lr.exp() - 1.0 - lr;
            if (lr.exp() - 1.0).abs() > self.config.clip_coef {
                clipped_n += 1;
            }
        }
        state.kl = [kl_old / m as f64, kl / m as f64];
        state.clipfracs.push(clipped_n as f64 / m as f64);
        state.sums[0] += f64::from(losses.policy.into_scalar::<f32>());
        state.sums[1] += f64::from(losses.value.into_scalar::<f32>());
        state.sums[2] += f64::from(losses.entropy.into_scalar::<f32>());
        state.count += 1;
    }
}

/// Advantages to zero mean and unit (sample) standard deviation.
fn normalize_advantages(adv: &mut [f32]) {
    let m = adv.len();
    let mean = adv.iter().map(|v| f64::from(*v)).sum::<f64>() / m as f64;
    let var = adv
        .iter()
        .map(|v| (f64::from(*v) - mean).powi(2))
        .sum::<f64>()
        / (m - 1) as f64;
    let std = var.sqrt() + 1e-8;
    for v in adv {
        *v = ((f64::from(*v) - mean) / std) as f32;
    }
}

/// Half the mean squared error of the values; with `clip`, the larger of it and the error
/// of the value moved at most `clip` from the old one.
fn value_loss(
    values: Tensor<1>,
    old_values: Tensor<1>,
    returns: Tensor<1>,
    clip: Option<f32>,
) -> Tensor<1> {
    let Some(clip) = clip else {
        return (values - returns).square().mean().mul_scalar(0.5);
    };
    let unclipped = (values.clone() - returns.clone()).square();
    let clipped_v = old_values.clone() + (values - old_values).clamp(-clip, clip);
    let clipped = (clipped_v - returns).square();
    unclipped.max_pair(clipped).mean().mul_scalar(0.5)
}
