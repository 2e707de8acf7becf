//! Gymnasium's Pendulum-v1, ported exactly: the sanity task on which the PPO code must go
//! from random (about -1200) to better than -400 before it is trusted on the robot.
//!
//! θ is measured from upright; the torque u is clipped to ±2; θ̇ is clipped to ±8 rad/s;
//! dt = 0.05 s, g = 10, m = l = 1. Reward -(θ² + 0.1 θ̇² + 0.001 u²) with θ wrapped to
//! [-π, π); observation (cos θ, sin θ, θ̇); episodes are truncated after 200 steps.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Pendulum-v1 state.
#[derive(Clone, Debug)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    steps: u32,
}

/// Length of Pendulum-v1's observation (cos θ, sin θ, θ̇).
pub const PENDULUM_OBSERVATION_DIM: usize = 3;
/// Length of Pendulum-v1's action (the torque).
pub const PENDULUM_ACTION_DIM: usize = 1;

/// The episode length of Pendulum-v1 (a time limit: truncation).
pub const PENDULUM_STEPS: u32 = 200;

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

impl Default for Pendulum {
    fn default() -> Self {
        Self {
            theta: 0.0,
            theta_dot: 0.0,
            steps: 0,
        }
    }
}

impl Pendulum {
    /// θ ~ U[-π, π], θ̇ ~ U[-1, 1].
    pub fn reset(&mut self, seed: u64) -> [f32; PENDULUM_OBSERVATION_DIM] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        self.theta_dot = rng.random_range(-1.0..1.0);
        self.steps = 0;
        self.observation()
    }

    /// (cos θ, sin θ, θ̇).
    pub fn observation(&self) -> [f32; PENDULUM_OBSERVATION_DIM] {
        [
            self.theta.cos() as f32,
            self.theta.sin() as f32,
            self.theta_dot as f32,
        ]
    }

    /// One step with torque `u` (clipped to ±2): (observation, reward, truncated).
    pub fn step(&mut self, u: f64) -> ([f32; PENDULUM_OBSERVATION_DIM], f64, bool) {
        let (g, m, l, dt) = (10.0, 1.0, 1.0, 0.05);
        let u = if u.is_finite() {
            u.clamp(-2.0, 2.0)
        } else {
            0.0
        };
        let th = self.theta;
        let cost = wrap(th).powi(2) + 0.1 * self.theta_dot.powi(2) + 0.001 * u * u;
        let new_theta_dot = (self.theta_dot
            + (3.0 * g / (2.0 * l) * th.sin() + 3.0 / (m * l * l) * u) * dt)
            .clamp(-8.0, 8.0);
        self.theta = th + new_theta_dot * dt;
        self.theta_dot = new_theta_dot;
        self.steps += 1;
        (self.observation(), -cost, self.steps >= PENDULUM_STEPS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_gymnasium() {
        // Gymnasium: θ̇' = θ̇ + (3g/2l sin θ + 3/(ml²) u) dt, θ' = θ + θ̇' dt, reward from the
        // state before the step.
        let mut p = Pendulum {
            theta: 0.5,
            theta_dot: -0.3,
            steps: 0,
        };
        let (obs, reward, truncated) = p.step(1.5);
        let thd = -0.3 + (15.0 * 0.5f64.sin() + 3.0 * 1.5) * 0.05;
        let th = 0.5 + thd * 0.05;
        assert!(
            (f64::from(obs[2]) - thd).abs() < 1e-6 && (f64::from(obs[0]) - th.cos()).abs() < 1e-6
        );
        assert!((reward + (0.25 + 0.1 * 0.09 + 0.001 * 2.25)).abs() < 1e-12);
        assert!(!truncated);
        // Torque clipping, speed clipping, and the 200-step time limit.
        let mut p = Pendulum {
            theta: 3.0,
            theta_dot: 7.9,
            steps: 0,
        };
        let (obs, _, _) = p.step(50.0);
        assert_eq!(obs[2], 8.0);
        let mut last = false;
        for _ in 1..200 {
            last = p.step(0.0).2;
        }
        assert!(last);
        assert!((wrap(3.5) + std::f64::consts::TAU - 3.5).abs() < 1e-12);
    }

    #[test]
    fn random_torques_score_about_minus_1200() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut p = Pendulum::default();
        let mut total = 0.0;
        for episode in 0..100 {
            p.reset(episode);
            loop {
                let (_, r, done) = p.step(rng.random_range(-2.0..2.0));
                total += r;
                if done {
                    break;
                }
            }
        }
        let mean = total / 100.0;
        assert!(
            (-1500.0..-900.0).contains(&mean),
            "random policy return {mean}"
        );
    }
}
