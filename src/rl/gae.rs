//! Generalised advantage estimation (Schulman et al. 2016) over one environment's rollout.
//!
//! Episode ends are of two kinds (ppo.md, checklist items 1–2): a *terminated* step (target
//! reached, or a simulation error, whose broken state must not be bootstrapped from) has no
//! future value; a *truncated* step (the 128-step limit) does, and is bootstrapped with the
//! value of the real final observation, not of the next episode's first one. In both cases
//! the advantage does not flow across the boundary.

/// One rollout step as GAE needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Reward of the step.
    pub reward: f64,
    /// V(s_t).
    pub value: f64,
    /// V(s_{t+1}) of the state the step reached (the final observation at an episode end).
    pub next_value: f64,
    /// Whether `next_value` counts (false when the episode terminated or the sim failed).
    pub bootstrap: bool,
    /// Whether the episode ended at this step (terminated or truncated).
    pub episode_end: bool,
}

/// Advantages and returns (advantage + value) of a rollout, in step order.
pub fn gae(steps: &[Transition], gamma: f64, lambda: f64) -> (Vec<f64>, Vec<f64>) {
    let mut advantages = vec![0.0; steps.len()];
    let mut next_advantage = 0.0;
    for (t, s) in steps.iter().enumerate().rev() {
        let future = if s.bootstrap {
            gamma * s.next_value
        } else {
            0.0
        };
        let delta = s.reward + future - s.value;
        let carry = if s.episode_end {
            0.0
        } else {
            gamma * lambda * next_advantage
        };
        advantages[t] = delta + carry;
        next_advantage = advantages[t];
    }
    let returns = advantages
        .iter()
        .zip(steps)
        .map(|(a, s)| a + s.value)
        .collect();
    (advantages, returns)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(
        reward: f64,
        value: f64,
        next_value: f64,
        bootstrap: bool,
        episode_end: bool,
    ) -> Transition {
        Transition {
            reward,
            value,
            next_value,
            bootstrap,
            episode_end,
        }
    }

    #[test]
    fn matches_a_hand_computed_rollout_with_a_truncation_and_a_termination() {
        let (g, l) = (0.9, 0.8);
        // Episode A: two steps, truncated at the second (bootstrapped with V = 4).
        // Episode B: two steps, terminated at the second. The rollout then ends mid-episode C.
        let steps = [
            step(1.0, 2.0, 3.0, true, false),
            step(0.5, 3.0, 4.0, true, true),
            step(2.0, 1.0, 1.5, true, false),
            step(10.0, 1.5, 99.0, false, true),
            step(-1.0, 0.5, 0.7, true, false),
        ];
        let (adv, ret) = gae(&steps, g, l);
        // By hand, backwards:
        let d4 = -1.0 + g * 0.7 - 0.5; // last step: bootstraps, nothing after it
        let a4 = d4;
        let d3 = 10.0 - 1.5; // terminated: no future value
        let a3 = d3; // boundary: nothing flows from step 4
        let d2 = 2.0 + g * 1.5 - 1.0;
        let a2 = d2 + g * l * a3;
        let d1 = 0.5 + g * 4.0 - 3.0; // truncated: bootstraps with the final observation
        let a1 = d1;
        let d0 = 1.0 + g * 3.0 - 2.0;
        let a0 = d0 + g * l * a1;
        let expected = [a0, a1, a2, a3, a4];
        for k in 0..5 {
            assert!(
                (adv[k] - expected[k]).abs() < 1e-12,
                "step {k}: {} vs {}",
                adv[k],
                expected[k]
            );
            assert!((ret[k] - (expected[k] + steps[k].value)).abs() < 1e-12);
        }
    }
}
