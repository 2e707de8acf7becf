//! The PPO trainer as the app and the CLI rely on it: slicing does not change a run, the
//! same seed gives the same run on any thread count, a saved policy acts exactly as the
//! trained one, and the trainer learns Pendulum-v1 (random about -1200) past -200 within 50 k
//! steps, as tuned Stable-Baselines3 PPO does.

use endonav::rl::normalize::ObsNormalizer;
use endonav::rl::policy_file::POLICY_FORMAT;
use endonav::rl::{Budget, Environment, PendulumEnv, Policy, PolicyMeta, PpoConfig, Trainer};

fn tiny_config(threads: usize) -> PpoConfig {
    PpoConfig {
        num_envs: 3,
        num_steps: 80,
        minibatch_size: 30,
        // Pendulum episodes are 200 steps: two updates see some end.
        update_epochs: 2,
        threads,
        ..PpoConfig::default()
    }
}

fn pendulum_trainer(config: PpoConfig, seed: u64) -> Trainer<PendulumEnv> {
    let envs = vec![PendulumEnv::default(); config.num_envs];
    Trainer::new(
        envs,
        config,
        seed,
        Budget {
            steps: Some(10_000),
            episodes: None,
        },
    )
    .unwrap()
}

fn meta() -> PolicyMeta {
    PolicyMeta {
        format: POLICY_FORMAT.into(),
        version: 1,
        task: "pendulum".into(),
        observation_layout: "pendulum-v1: cos, sin, theta_dot".into(),
        observation_dim: 0,
        action_dim: 0,
        tolerance_mm: None,
        env: serde_json::Value::Null,
        ppo: PpoConfig::default(),
        obs_norm: ObsNormalizer::new(0),
        reward_stats: None,
        trained_steps: 0,
        trained_episodes: 0,
        seed: 0,
    }
}

fn probe_actions(policy: &Policy) -> Vec<u32> {
    let probes: Vec<Vec<f32>> = (0..7)
        .map(|i| {
            vec![
                (i as f32 * 0.7).cos(),
                (i as f32 * 0.7).sin(),
                i as f32 - 3.0,
            ]
        })
        .collect();
    policy
        .act_batch(&probes)
        .into_iter()
        .flatten()
        .map(f32::to_bits)
        .collect()
}

/// The metrics row without its timings (NaN fields compare equal as empty CSV fields).
fn strip_timing(mut m: endonav::rl::UpdateMetrics) -> String {
    m.sps = 0.0;
    m.wall_s = 0.0;
    m.csv_row()
}

#[test]
fn sliced_and_flat_training_give_the_same_run_on_any_thread_count() {
    let flat = |threads| {
        let mut t = pendulum_trainer(tiny_config(threads), 5);
        let metrics: Vec<_> = (0..2)
            .map(|_| strip_timing(t.run_update(&|| false).unwrap()))
            .collect();
        (metrics, probe_actions(&t.policy(meta())))
    };
    let mut sliced = pendulum_trainer(tiny_config(1), 5);
    let mut sliced_metrics = Vec::new();
    let mut slices = 0;
    while sliced_metrics.len() < 2 {
        if let Some(m) = sliced.step_slice() {
            sliced_metrics.push(strip_timing(m));
        }
        slices += 1;
    }
    // 80 vector steps of 3 environments, then 2 epochs of 8 minibatches, per update.
    assert_eq!(slices, 2 * (80 * 3 + 2 * 8));
    let (one, actions_one) = flat(1);
    let (two, actions_two) = flat(2);
    assert_eq!(one, two);
    assert_eq!(actions_one, actions_two);
    assert_eq!(one, sliced_metrics);
    assert_eq!(actions_one, probe_actions(&sliced.policy(meta())));
    // A different seed is a different run.
    let mut other = pendulum_trainer(tiny_config(1), 6);
    other.run_update(&|| false);
    assert_ne!(actions_one, probe_actions(&other.policy(meta())));
    let costs = sliced.slice_costs();
    assert!(costs.env_step_s > 0.0 && costs.minibatch_s > 0.0);
}

#[test]
fn a_saved_policy_acts_exactly_as_the_trained_one() {
    let mut t = pendulum_trainer(tiny_config(1), 9);
    t.run_update(&|| false).unwrap();
    let policy = t.policy(meta());
    assert!(
        policy.meta.obs_norm.count > 100.0,
        "statistics travel with the policy"
    );
    let dir = std::env::temp_dir().join(format!("endonav-policy-{}", std::process::id()));
    policy.save(&dir).unwrap();
    let loaded = Policy::load(&dir).unwrap();
    assert_eq!(loaded.meta, policy.meta);
    assert_eq!(probe_actions(&loaded), probe_actions(&policy));
    // Saving again replaces the folder atomically and leaves no partial copy behind.
    policy.save(&dir).unwrap();
    let siblings: Vec<_> = std::fs::read_dir(dir.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with(dir.file_name().unwrap().to_str().unwrap())
                && name != dir.file_name().unwrap().to_str().unwrap()
        })
        .collect();
    assert!(siblings.is_empty(), "left behind: {siblings:?}");
    std::fs::write(dir.join("model.bpk"), b"not a burnpack").unwrap();
    let err = Policy::load(&dir).unwrap_err();
    assert!(
        err.is_bad_input(),
        "a damaged policy is the user's input: {err}"
    );
    assert!(err.to_string().contains("model.bpk"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn init_from_copies_the_policy_and_its_statistics() {
    let mut t = pendulum_trainer(tiny_config(1), 2);
    t.run_update(&|| false).unwrap();
    let trained = t.policy(meta());
    let mut fresh = pendulum_trainer(tiny_config(1), 3);
    fresh.init_from(&trained).unwrap();
    let copy = fresh.policy(meta());
    // The statistics are the trained ones, not the fresh trainer's own (which differ: it
    // has seen other first observations).
    let own = pendulum_trainer(tiny_config(1), 3).policy(meta());
    let stats = |p: &Policy| format!("{:?}", p.meta.obs_norm);
    assert_ne!(stats(&own), stats(&trained));
    assert_eq!(stats(&copy), stats(&trained));
    // The reward scaling comes along too, so the inherited critic's scale holds.
    assert_ne!(own.meta.reward_stats, trained.meta.reward_stats);
    assert_eq!(copy.meta.reward_stats, trained.meta.reward_stats);
    assert_eq!(probe_actions(&copy), probe_actions(&trained));
    // And it trains on from there.
    fresh.run_update(&|| false).unwrap();
    assert_ne!(probe_actions(&fresh.policy(meta())), probe_actions(&copy));
}

#[test]
fn retrain_log_std_narrows_the_inherited_exploration_only() {
    let mut t = pendulum_trainer(tiny_config(1), 2);
    t.run_update(&|| false).unwrap();
    let trained = t.policy(meta());
    let config = PpoConfig {
        retrain_log_std: Some(-2.0),
        ..tiny_config(1)
    };
    let mut narrowed = pendulum_trainer(config, 3);
    narrowed.init_from(&trained).unwrap();
    let copy = narrowed.policy(meta());
    let log_std = |p: &Policy| {
        p.model
            .actor
            .log_std
            .val()
            .into_data()
            .try_to_vec::<f32>()
            .unwrap()
    };
    assert!(log_std(&trained).iter().all(|&v| v != -2.0));
    assert!(
        log_std(&copy).iter().all(|&v| v == -2.0),
        "{:?}",
        log_std(&copy)
    );
    // The deterministic policy is the trained one.
    assert_eq!(probe_actions(&copy), probe_actions(&trained));
}

#[test]
fn frozen_observation_statistics_stay_the_inherited_ones() {
    let mut t = pendulum_trainer(tiny_config(1), 2);
    t.run_update(&|| false).unwrap();
    let trained = t.policy(meta());
    let stats = |p: &Policy| format!("{:?}", p.meta.obs_norm);
    for freeze in [false, true] {
        let config = PpoConfig {
            freeze_obs_norm: freeze,
            ..tiny_config(1)
        };
        let mut retrained = pendulum_trainer(config, 3);
        retrained.init_from(&trained).unwrap();
        retrained.run_update(&|| false).unwrap();
        let after = retrained.policy(meta());
        assert_eq!(stats(&after) == stats(&trained), freeze, "frozen: {freeze}");
        // Either way it learns.
        assert_ne!(probe_actions(&after), probe_actions(&trained));
    }
}

/// Pendulum-v1 with the shipped settings, seed 0, for 49 152 steps (24 updates): the
/// issue's bar is −200 within 50 k steps, for the trainer's rollouts and then its
/// deterministic policy (random is about −1200).
#[test]
fn ppo_learns_pendulum_within_50k_steps() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/configs/pendulum.toml"
    ))
    .unwrap();
    let config = PpoConfig::from_toml(&text).unwrap();
    let envs = vec![PendulumEnv::default(); config.num_envs];
    let budget = Budget {
        steps: Some(49_152),
        episodes: None,
    };
    let mut t = Trainer::new(envs, config, 0, budget).unwrap();
    let mut returns = Vec::new();
    while !t.is_done() {
        returns.push(t.run_update(&|| false).unwrap().episodic_return);
    }
    assert!(t.global_step() <= 50_000, "{} steps", t.global_step());
    let (first, best) = (returns[0], returns.iter().copied().fold(f64::MIN, f64::max));
    eprintln!("Pendulum-v1 return per update: {returns:.0?}");
    assert!(first < -900.0, "a fresh policy is near random: {first}");
    assert!(
        best > -200.0,
        "no update's episodes reached −200: {returns:?}"
    );
    // The deterministic policy, as a user would run it, on episodes it never trained on.
    let policy = t.policy(meta());
    let mut env = PendulumEnv::default();
    let mut total = 0.0;
    for episode in 0..20 {
        let mut obs = env.reset(1000 + episode);
        loop {
            let s = env.step(&policy.act(&obs));
            total += s.reward;
            obs = s.observation;
            if s.truncated {
                break;
            }
        }
    }
    let mean = total / 20.0;
    eprintln!("deterministic return over 20 episodes: {mean:.0}");
    assert!(mean > -200.0, "deterministic return {mean}");
}

#[test]
fn the_learning_rate_anneals_from_the_full_rate_and_never_reaches_zero() {
    let config = tiny_config(1);
    let rollout = (config.num_envs * config.num_steps) as u64;
    let envs = vec![PendulumEnv::default(); config.num_envs];
    let budget = Budget {
        steps: Some(3 * rollout),
        episodes: None,
    };
    let mut t = Trainer::new(envs, config.clone(), 4, budget).unwrap();
    let rates: Vec<f64> = (0..3)
        .map(|_| t.run_update(&|| false).unwrap().learning_rate)
        .collect();
    // CleanRL: update k of n runs at lr (1 − (k − 1) / n).
    let lr = config.learning_rate;
    for (got, want) in rates.iter().zip([lr, lr * 2.0 / 3.0, lr / 3.0]) {
        assert!((got - want).abs() <= 1e-12 * lr, "{rates:?}");
    }
    assert!(t.is_done());
}

#[test]
fn a_dropped_rollout_leaves_the_state_as_the_last_update_left_it() {
    let mut t = pendulum_trainer(tiny_config(1), 5);
    t.run_update(&|| false).unwrap();
    let before = t.state();
    // Stop half-way through the next rollout (each poll is one vector step).
    let polls = std::cell::Cell::new(0);
    let stopped = t.run_update(&|| {
        polls.set(polls.get() + 1);
        polls.get() > 40
    });
    assert!(stopped.is_none());
    let after = t.state();
    let without_clock =
        |s: endonav::rl::TrainerState| endonav::rl::TrainerState { wall_s: 0.0, ..s };
    assert_eq!(without_clock(after), without_clock(before));
    // And training goes on from there.
    assert!(t.run_update(&|| false).is_some());
}
