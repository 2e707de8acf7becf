//! The PPO actor and critic on burn's CPU backend, and the loss pieces that can be checked
//! exactly: the Gaussian log-probability, the clipped surrogate and global gradient-norm
//! clipping (saving and loading: `policy_file`).
//!
//! Actor 128-64 with tanh hidden layers and a tanh on the action mean (the paper's "tanh in
//! the final layer"), Gaussian exploration with a learned, state-independent log-std (the
//! paper's fixed variance is the special case of not training it). Critic 256-256. The
//! first actor layer, the critic's width and the tanh are settings (`PpoConfig`), so that
//! the Pendulum check can use Stable-Baselines3's 64-64 networks with an unbounded mean.
//!
//! With generalized state-dependent exploration (gSDE, Raffin et al. 2022, as
//! Stable-Baselines3 implements it with `full_std` and features not learned) the noise is
//! linear in the actor's last hidden layer h(s): a = μ(s) + h(s)·W with W ~ N(0, σ²) per
//! entry, W held for a few steps. Each component is then Gaussian with variance
//! Σ_j h_j(s)² σ_jk² (+ 10⁻⁶, as SB3), and σ is the learned `[64, act_dim]` matrix, stored
//! flattened in the same `log_std` parameter.

use burn::module::{Module, ModuleVisitor, Param};
use burn::nn::Linear;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::DMatrix;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::ppo_config::PpoConfig;

const SQRT_2: f64 = std::f64::consts::SQRT_2;

/// ln(2π).
const LN_2PI: f32 = 1.837_877_1;

/// Width of the actor's last hidden layer, the features gSDE's noise is linear in.
pub const ACTOR_LATENT: usize = 64;

/// Added to gSDE's variance, as Stable-Baselines3 does, so it never reaches 0.
pub const SDE_EPSILON: f64 = 1e-6;

/// The sizes and form of an actor-critic: what its weights file must match.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelShape {
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// Width of the actor's first hidden layer (the second is `ACTOR_LATENT`).
    pub actor_hidden: usize,
    /// Width of both of the critic's hidden layers.
    pub critic_hidden: usize,
    /// gSDE exploration (a `[ACTOR_LATENT, act_dim]` σ) instead of one σ per component.
    pub use_sde: bool,
    /// A tanh on the action mean (not a weight, but part of what the weights mean).
    pub tanh_mean: bool,
}

impl ModelShape {
    /// The shape the PPO settings `config` give a task of these sizes.
    pub fn new(obs_dim: usize, act_dim: usize, config: &PpoConfig) -> Self {
        Self {
            obs_dim,
            act_dim,
            actor_hidden: config.actor_hidden,
            critic_hidden: config.critic_hidden,
            use_sde: config.use_sde,
            tanh_mean: config.tanh_mean,
        }
    }

    /// Entries of the actor's `log_std`: one per action component, or the
    /// `[ACTOR_LATENT, act_dim]` matrix of σ with gSDE.
    pub fn log_std_len(&self) -> usize {
        if self.use_sde {
            ACTOR_LATENT * self.act_dim
        } else {
            self.act_dim
        }
    }
}

/// The CPU device with autodiff, seeded (burn's flex seed is process-global).
pub fn training_device(seed: u64) -> Device {
    let device = Device::flex().autodiff();
    device.seed(seed);
    device
}

/// A linear layer with orthogonal weights of the given gain and zero biases, as CleanRL
/// initialises PPO networks (ppo.md). The weights come from our own seeded generator, not
/// burn's process-wide one, so networks built in parallel (tests, several trainers) are
/// reproducible.
fn orthogonal_linear(
    d_input: usize,
    d_output: usize,
    gain: f64,
    rng: &mut ChaCha8Rng,
    device: &Device,
) -> Linear {
    // PyTorch's orthogonal_: QR of a Gaussian matrix, signs fixed by diag(R).
    let (rows, cols) = (d_output.max(d_input), d_output.min(d_input));
    let g = DMatrix::<f64>::from_fn(rows, cols, |_, _| {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    });
    let qr = g.qr();
    let (mut q, r) = (qr.q(), qr.r());
    for j in 0..cols {
        if r[(j, j)] < 0.0 {
            q.column_mut(j).neg_mut();
        }
    }
    // q is rows × cols with orthonormal columns; burn stores [d_input, d_output].
    let w = if d_input >= d_output {
        q
    } else {
        q.transpose()
    };
    let values: Vec<f32> = (0..d_input)
        .flat_map(|i| (0..d_output).map(move |o| (i, o)))
        .map(|(i, o)| (gain * w[(i, o)]) as f32)
        .collect();
    Linear {
        weight: Param::from_tensor(Tensor::from_data(
            TensorData::new(values, [d_input, d_output]),
            device,
        )),
        bias: Some(Param::from_tensor(Tensor::zeros([d_output], device))),
    }
}

/// Policy network: observation -> mean action in [-1, 1], plus a learned log-std.
#[derive(Module, Debug)]
pub struct Actor {
    l1: Linear,
    l2: Linear,
    mean: Linear,
    /// Log standard deviation: per action component, or with gSDE the `[ACTOR_LATENT,
    /// act_dim]` matrix row by row (see [`ModelShape::log_std_len`]).
    pub log_std: Param<Tensor<1>>,
    /// A tanh on the mean (the paper's); off, the mean is the last layer's output.
    #[module(skip)]
    tanh_mean: bool,
}

impl Actor {
    /// A fresh actor of `shape`, every log-std `log_std0`, weights drawn from `rng`.
    pub fn new(shape: ModelShape, log_std0: f32, rng: &mut ChaCha8Rng, device: &Device) -> Self {
        let hidden = shape.actor_hidden;
        Self {
            l1: orthogonal_linear(shape.obs_dim, hidden, SQRT_2, rng, device),
            l2: orthogonal_linear(hidden, ACTOR_LATENT, SQRT_2, rng, device),
            // A small output gain starts the mean near zero: early actions are exploration.
            mean: orthogonal_linear(ACTOR_LATENT, shape.act_dim, 0.01, rng, device),
            log_std: Param::from_tensor(Tensor::full([shape.log_std_len()], log_std0, device)),
            tanh_mean: shape.tanh_mean,
        }
    }

    /// Sets every log-std to `log_std` (a retrain's narrower exploration).
    pub fn set_log_std(&mut self, log_std: f32) {
        let len = self.log_std.val().dims()[0];
        let device = self.log_std.val().device();
        self.log_std = Param::from_tensor(Tensor::full([len], log_std, &device));
    }

    /// Mean action.
    ///
    /// # Shapes
    /// `obs` [batch, obs_dim] -> [batch, act_dim]
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<2> {
        self.forward_with_latent(obs).0
    }

    /// Mean action and the last hidden layer (gSDE's features).
    ///
    /// # Shapes
    /// `obs` [batch, obs_dim] -> ([batch, act_dim], [batch, ACTOR_LATENT])
    pub fn forward_with_latent(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let x = self.l1.forward(obs).tanh(); // [batch, actor_hidden]
        let latent = self.l2.forward(x).tanh(); // [batch, ACTOR_LATENT]
        let mean = self.mean.forward(latent.clone());
        (if self.tanh_mean { mean.tanh() } else { mean }, latent)
    }
}

/// Value network: observation -> V(s).
#[derive(Module, Debug)]
pub struct Critic {
    l1: Linear,
    l2: Linear,
    out: Linear,
}

impl Critic {
    /// A fresh critic for `obs_dim` inputs with `hidden`-wide layers, weights drawn from
    /// `rng`.
    pub fn new(obs_dim: usize, hidden: usize, rng: &mut ChaCha8Rng, device: &Device) -> Self {
        Self {
            l1: orthogonal_linear(obs_dim, hidden, SQRT_2, rng, device),
            l2: orthogonal_linear(hidden, hidden, SQRT_2, rng, device),
            out: orthogonal_linear(hidden, 1, 1.0, rng, device),
        }
    }

    /// # Shapes
    /// `obs`: `[batch, obs_dim]` -> `[batch]`
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<1> {
        let x = self.l1.forward(obs).tanh();
        let x = self.l2.forward(x).tanh();
        self.out.forward(x).squeeze_dim::<1>(1)
    }
}

/// Actor and critic in one module, so one backward pass and one optimiser cover both.
#[derive(Module, Debug)]
pub struct ActorCritic {
    /// The policy.
    pub actor: Actor,
    /// The value function.
    pub critic: Critic,
}

impl ActorCritic {
    /// A fresh actor (log-stds `log_std0`) and critic of `shape`, weights drawn from `rng`
    /// in that order.
    pub fn new(shape: ModelShape, log_std0: f32, rng: &mut ChaCha8Rng, device: &Device) -> Self {
        let actor = Actor::new(shape, log_std0, rng, device);
        let critic = Critic::new(shape.obs_dim, shape.critic_hidden, rng, device);
        Self { actor, critic }
    }
}

/// Log-density of `act` under N(mean, exp(log_std)²), summed over action components.
///
/// # Shapes
/// `mean`, `act`: `[batch, act_dim]`; `log_std`: `[act_dim]` -> `[batch]`
pub fn gaussian_log_prob(mean: Tensor<2>, log_std: Tensor<1>, act: Tensor<2>) -> Tensor<1> {
    // [1, act_dim] broadcasts over the batch.
    gaussian_log_prob_rows(mean, log_std.unsqueeze(), act)
}

/// Log-density of `act` under N(mean, exp(log_std)²) with a log-std per row (gSDE), or
/// one row that broadcasts, summed over action components.
///
/// # Shapes
/// `mean`, `act`: `[batch, act_dim]`; `log_std`: `[batch or 1, act_dim]` -> `[batch]`
pub fn gaussian_log_prob_rows(mean: Tensor<2>, log_std: Tensor<2>, act: Tensor<2>) -> Tensor<1> {
    let z = (act - mean) / log_std.clone().exp();
    (z.square().mul_scalar(-0.5) - log_std - 0.5 * LN_2PI)
        .sum_dim(1)
        .squeeze_dim::<1>(1)
}

/// Entropy of the Gaussian with per-component `log_std` (a `[1]` tensor).
pub fn gaussian_entropy(log_std: Tensor<1>) -> Tensor<1> {
    (log_std + 0.5 * (1.0 + LN_2PI)).sum()
}

/// Mean over the batch of the entropies of Gaussians with a log-std per row (a `[1]`
/// tensor).
pub fn gaussian_entropy_rows(log_std: Tensor<2>) -> Tensor<1> {
    (log_std + 0.5 * (1.0 + LN_2PI))
        .sum_dim(1)
        .squeeze_dim::<1>(1)
        .mean()
}

/// gSDE's log standard deviation of each action component for each row of features:
/// ½ ln(Σ_j latent_j² σ_jk² + ε), with σ = exp(`log_std`) as an `[ACTOR_LATENT, act_dim]`
/// matrix. The features should come detached (SB3's `learn_features = False`).
///
/// # Shapes
/// `latent`: `[batch, ACTOR_LATENT]`; `log_std`: `[ACTOR_LATENT * act_dim]` -> `[batch, act_dim]`
pub fn sde_log_std(latent: Tensor<2>, log_std: Tensor<1>, act_dim: usize) -> Tensor<2> {
    let sigma_sq = log_std
        .reshape([ACTOR_LATENT, act_dim])
        .mul_scalar(2.0)
        .exp();
    latent
        .square()
        .matmul(sigma_sq)
        .add_scalar(SDE_EPSILON)
        .log()
        .mul_scalar(0.5)
}

/// PPO-Clip policy loss: -mean(min(r A, clip(r, 1-ε, 1+ε) A)) with r = exp(logp - logp_old).
///
/// # Shapes
/// all inputs `[batch]` -> `[1]`
pub fn clipped_surrogate_loss(
    logp: Tensor<1>,
    logp_old: Tensor<1>,
    advantages: Tensor<1>,
    clip: f32,
) -> Tensor<1> {
    let ratio = (logp - logp_old).exp();
    let unclipped = ratio.clone() * advantages.clone();
    let clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages;
    unclipped.min_pair(clipped).mean().neg()
}

struct GradSquares<'a> {
    grads: &'a GradientsParams,
    total: Option<Tensor<1>>,
}

impl ModuleVisitor for GradSquares<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            let s = g.square().sum();
            self.total = Some(match self.total.take() {
                Some(t) => t + s,
                None => s,
            });
        }
    }
}

struct GradScale<'a> {
    grads: &'a mut GradientsParams,
    scale: f32,
}

impl ModuleVisitor for GradScale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(param.id) {
            self.grads.register::<D>(param.id, g.mul_scalar(self.scale));
        }
    }
}

/// Scales all gradients of `module` so their global L2 norm is at most `max_norm` (burn's
/// own clipping works tensor by tensor). Returns the norm before clipping.
pub fn clip_global_grad_norm<M: Module>(
    module: &M,
    grads: &mut GradientsParams,
    max_norm: f32,
) -> f32 {
    let mut squares = GradSquares { grads, total: None };
    module.visit(&mut squares);
    let norm = squares
        .total
        .map(|t| t.into_scalar::<f32>())
        .unwrap_or(0.0)
        .sqrt();
    if norm > max_norm {
        module.visit(&mut GradScale {
            grads,
            scale: max_norm / (norm + 1e-6),
        });
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rl::env::{ACTION_DIM, OBSERVATION_DIM};
    use burn::tensor::TensorData;

    fn t2(v: Vec<f32>, rows: usize, cols: usize, d: &Device) -> Tensor<2> {
        Tensor::from_data(TensorData::new(v, [rows, cols]), d)
    }
    fn t1(v: Vec<f32>, d: &Device) -> Tensor<1> {
        let n = v.len();
        Tensor::from_data(TensorData::new(v, [n]), d)
    }
    fn vec1(t: Tensor<1>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    #[test]
    fn gaussian_log_prob_and_entropy_match_the_closed_form() {
        let d = Device::flex();
        let (mean, act, log_std) = (
            vec![0.1, -0.4, 0.9, 0.0],
            vec![0.3, -1.0, 0.2, 0.5],
            vec![-0.5, 0.3],
        );
        let lp = vec1(gaussian_log_prob(
            t2(mean.clone(), 2, 2, &d),
            t1(log_std.clone(), &d),
            t2(act.clone(), 2, 2, &d),
        ));
        for b in 0..2 {
            let mut expected = 0.0f64;
            for k in 0..2 {
                let s = f64::from(log_std[k]).exp();
                let z = (f64::from(act[2 * b + k]) - f64::from(mean[2 * b + k])) / s;
                expected += -0.5 * z * z - s.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
            }
            assert!(
                (f64::from(lp[b]) - expected).abs() < 1e-5,
                "row {b}: {} vs {expected}",
                lp[b]
            );
        }
        let h = vec1(gaussian_entropy(t1(log_std.clone(), &d)))[0];
        let expected: f64 = log_std
            .iter()
            .map(|&l| f64::from(l) + 0.5 * (1.0 + (2.0 * std::f64::consts::PI).ln()))
            .sum();
        assert!((f64::from(h) - expected).abs() < 1e-5);
    }

    #[test]
    fn sde_variance_is_the_features_squared_times_sigma_squared() {
        let d = Device::flex();
        let act = 2;
        let latent: Vec<f32> = (0..2 * ACTOR_LATENT)
            .map(|i| ((i as f32) * 0.37).sin())
            .collect();
        let log_std: Vec<f32> = (0..ACTOR_LATENT * act)
            .map(|i| -1.0 + 0.01 * i as f32)
            .collect();
        let rows = sde_log_std(
            t2(latent.clone(), 2, ACTOR_LATENT, &d),
            t1(log_std.clone(), &d),
            act,
        );
        let got = rows.into_data().try_into_vec::<f32>().unwrap();
        for b in 0..2 {
            for k in 0..act {
                // The variance of Σ_j h_j W_jk with independent W_jk ~ N(0, σ_jk²).
                let var: f64 = (0..ACTOR_LATENT)
                    .map(|j| {
                        let h = f64::from(latent[b * ACTOR_LATENT + j]);
                        let s = f64::from(log_std[j * act + k]).exp();
                        h * h * s * s
                    })
                    .sum::<f64>()
                    + SDE_EPSILON;
                let expected = 0.5 * var.ln();
                assert!(
                    (f64::from(got[b * act + k]) - expected).abs() < 1e-5,
                    "row {b} component {k}: {} vs {expected}",
                    got[b * act + k]
                );
            }
        }
    }

    #[test]
    fn clipped_surrogate_matches_the_hand_formula() {
        let d = Device::flex();
        let logp = vec![0.0f32, 0.5, -0.5, 0.1];
        let old = vec![0.0f32, 0.0, 0.0, 0.0];
        let adv = vec![1.0f32, 2.0, -1.0, -3.0];
        let loss = vec1(clipped_surrogate_loss(
            t1(logp.clone(), &d),
            t1(old, &d),
            t1(adv.clone(), &d),
            0.2,
        ))[0];
        let expected: f64 = -(0..4)
            .map(|i| {
                let r = f64::from(logp[i]).exp();
                let a = f64::from(adv[i]);
                (r * a).min(r.clamp(0.8, 1.2) * a)
            })
            .sum::<f64>()
            / 4.0;
        assert!(
            (f64::from(loss) - expected).abs() < 1e-5,
            "{loss} vs {expected}"
        );
    }

    #[test]
    fn layers_start_orthogonal_with_their_gain() {
        let d = Device::flex();
        let mut rng = rand::SeedableRng::seed_from_u64(4);
        for (i, o) in [(OBSERVATION_DIM, 128), (64, ACTION_DIM)] {
            let l = orthogonal_linear(i, o, 2.0, &mut rng, &d);
            let w = l.weight.val().into_data().try_into_vec::<f32>().unwrap();
            let m = DMatrix::<f64>::from_fn(i, o, |r, c| f64::from(w[r * o + c]));
            // The short side is orthonormal (times the gain squared).
            let gram = if i <= o {
                &m * m.transpose()
            } else {
                m.transpose() * &m
            };
            let k = i.min(o);
            let err = (gram - DMatrix::<f64>::identity(k, k) * 4.0).abs().max();
            assert!(err < 1e-5, "{i}x{o}: {err}");
        }
    }

    #[test]
    fn global_gradient_norm_is_clipped() {
        use burn::tensor::Distribution;
        let d = training_device(3);
        let shape = ModelShape::new(OBSERVATION_DIM, ACTION_DIM, &PpoConfig::default());
        let model = ActorCritic::new(shape, 0.0, &mut rand::SeedableRng::seed_from_u64(2), &d);
        let obs: Tensor<2> =
            Tensor::random([16, OBSERVATION_DIM], Distribution::Normal(0.0, 1.0), &d);
        let loss = model.critic.forward(obs).mul_scalar(100.0).square().mean();
        let mut grads = GradientsParams::from_grads(loss.backward(), &model);
        let before = clip_global_grad_norm(&model, &mut grads, 0.5);
        let after = clip_global_grad_norm(&model, &mut grads, 0.5);
        assert!(
            before > 0.5 && (after - 0.5).abs() < 1e-3,
            "norm {before} -> {after}"
        );
    }
}
