//! The PPO actor and critic on burn's CPU backend, and the loss pieces that can be checked
//! exactly: the Gaussian log-probability, the clipped surrogate and global gradient-norm
//! clipping (saving and loading: `policy_file`).
//!
//! Actor 128-64 with tanh hidden layers and a tanh on the action mean (the paper's "tanh in
//! the final layer"), Gaussian exploration with a learned, state-independent log-std (the
//! paper's fixed variance is the special case of not training it). Critic 256-256.

use burn::module::{Module, ModuleVisitor, Param};
use burn::nn::Linear;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::DMatrix;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

const SQRT_2: f64 = std::f64::consts::SQRT_2;

/// ln(2π).
const LN_2PI: f32 = 1.837_877_1;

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
    /// Log standard deviation per action component.
    pub log_std: Param<Tensor<1>>,
}

impl Actor {
    /// A fresh actor for `obs_dim` inputs and `act_dim` actions, log-std `log_std0`,
    /// weights drawn from `rng`.
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        log_std0: f32,
        rng: &mut ChaCha8Rng,
        device: &Device,
    ) -> Self {
        Self {
            l1: orthogonal_linear(obs_dim, 128, SQRT_2, rng, device),
            l2: orthogonal_linear(128, 64, SQRT_2, rng, device),
            // A small output gain starts the mean near zero: early actions are exploration.
            mean: orthogonal_linear(64, act_dim, 0.01, rng, device),
            log_std: Param::from_tensor(Tensor::full([act_dim], log_std0, device)),
        }
    }

    /// Mean action.
    ///
    /// # Shapes
    /// `obs` [batch, obs_dim] -> [batch, act_dim]
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<2> {
        let x = self.l1.forward(obs).tanh(); // [batch, 128]
        let x = self.l2.forward(x).tanh(); // [batch, 64]
        self.mean.forward(x).tanh()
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
    /// A fresh critic for `obs_dim` inputs, weights drawn from `rng`.
    pub fn new(obs_dim: usize, rng: &mut ChaCha8Rng, device: &Device) -> Self {
        Self {
            l1: orthogonal_linear(obs_dim, 256, SQRT_2, rng, device),
            l2: orthogonal_linear(256, 256, SQRT_2, rng, device),
            out: orthogonal_linear(256, 1, 1.0, rng, device),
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

/// Log-density of `act` under N(mean, exp(log_std)²), summed over action components.
///
/// # Shapes
/// `mean`, `act`: `[batch, act_dim]`; `log_std`: `[act_dim]` -> `[batch]`
pub fn gaussian_log_prob(mean: Tensor<2>, log_std: Tensor<1>, act: Tensor<2>) -> Tensor<1> {
    let log_std: Tensor<2> = log_std.unsqueeze(); // [1, act_dim], broadcasts over the batch
    let z = (act - mean) / log_std.clone().exp();
    (z.square().mul_scalar(-0.5) - log_std - 0.5 * LN_2PI)
        .sum_dim(1)
        .squeeze_dim::<1>(1)
}

/// Entropy of the Gaussian with per-component `log_std` (a `[1]` tensor).
pub fn gaussian_entropy(log_std: Tensor<1>) -> Tensor<1> {
    (log_std + 0.5 * (1.0 + LN_2PI)).sum()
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
        let model = ActorCritic {
            actor: Actor::new(
                OBSERVATION_DIM,
                ACTION_DIM,
                0.0,
                &mut rand::SeedableRng::seed_from_u64(2),
                &d,
            ),
            critic: Critic::new(
                OBSERVATION_DIM,
                &mut rand::SeedableRng::seed_from_u64(3),
                &d,
            ),
        };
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
