//! How far one step of the paper's action disturbance moves the tip once it is inside the
//! 1 mm tolerance: the bound that episodes going on inside the ball meet at 30 % noise
//! (`rl::precise`, "What the disturbance allows").
//!
//! For each fresh free-cylinder target the given policy drives the tip, without noise, to
//! its first step within 1 mm. From that state it takes one more step `draws` times: once
//! with its own action, then with that action disturbed as `eval --noise N` disturbs it (a
//! uniform draw in ±N % on each component, clipped). The kick is where the disturbed step
//! leaves the tip less where the undisturbed one does. The policy chooses its action before
//! the draw, so no policy can keep the tip inside the ball after that step more often than
//! the best-centred kick cloud fits in it: the mean over the targets of the share of kicks
//! within 1 mm of their own mean bounds the success of a one-step settle from above.
//!
//! ```sh
//! cargo run --release --example noise_kick -- assets/policies/pi1-precise 200 64 30
//! ```
//! (policy folder, targets, draws per target, noise in percent; the file lives under
//! `tests/` so that the top level stays as mandated, see `Cargo.toml`).

use endonav::rl::environment::disturb;
use endonav::rl::tasks::nav_env;
use endonav::rl::{NavEnv, Policy, Task};
use endonav::util::stats::{median, quantile};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or(default.into());
    let policy_dir = arg(0, "assets/policies/pi1-precise");
    let (targets, draws, noise): (usize, usize, f64) = match (
        arg(1, "200").parse(),
        arg(2, "64").parse(),
        arg(3, "30").parse(),
    ) {
        (Ok(t), Ok(d), Ok(n)) => (t, d, n),
        _ => {
            eprintln!("usage: noise_kick [POLICY] [TARGETS] [DRAWS] [NOISE_PERCENT]");
            std::process::exit(2);
        }
    };
    let policy = match Policy::load(Path::new(&policy_dir)) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{policy_dir}: {e}");
            std::process::exit(2);
        }
    };
    let mut env = match nav_env(Task::FreeCylinder, 1.0, None) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(0x4B1C_0001);
    let (mut kicks, mut drifts, mut aims, mut best) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut fits, mut own_inside, mut landed) = (0.0, 0.0, 0usize);
    for i in 0..targets {
        env.reset(10_000 + i as u64);
        let Some(obs) = first_step_inside(&mut env, &policy) else {
            continue;
        };
        landed += 1;
        let action = policy.act(&obs);
        let undisturbed = tip_after(&env, &action);
        let ends: Vec<[f64; 3]> = (0..draws)
            .map(|_| {
                let mut a = action.clone();
                disturb(&mut a, noise, &mut rng);
                tip_after(&env, &a)
            })
            .collect();
        let here = env.world().tip_mm();
        drifts.push(dist(tip_after(&env, &[0.0; 5]), here));
        aims.push(dist(undisturbed, env.target_mm()));
        best.push(best_step_distance(&env, &action));
        let mean = centroid(&ends);
        fits += share_within(&ends, mean, 1.0);
        own_inside += share_within(&ends, env.target_mm(), 1.0);
        kicks.extend(ends.iter().map(|p| dist(*p, undisturbed)));
    }
    let q = |f: f64| quantile(&kicks, f);
    let n = landed.max(1) as f64;
    println!(
        "policy {policy_dir}, noise {noise} %, {landed} of {targets} targets reached within 1 mm, {draws} draws each"
    );
    println!(
        "kick (mm): median {:.3}, quartiles {:.3}-{:.3}, 95th percentile {:.3}",
        q(0.5),
        q(0.25),
        q(0.75),
        q(0.95)
    );
    println!(
        "undisturbed step from there (mm from the target): median {:.3}; best single action (Gauss-Newton on the step): median {:.3}; the tip's own motion in a step with the controls held: median {:.3}",
        median(&aims),
        median(&best),
        median(&drifts)
    );
    println!(
        "correlation over the targets between that motion and the undisturbed step's miss: {:.2}",
        correlation(&drifts, &aims)
    );
    println!(
        "share of kicks within 1 mm of their mean (the bound on a one-step settle): {:.1} %",
        100.0 * fits / n
    );
    println!(
        "share of disturbed steps that end within 1 mm of the target (this policy): {:.1} %",
        100.0 * own_inside / n
    );
}

/// The smallest tip-target distance (mm) one step from `env` reaches, starting from the
/// policy's `action`: three Gauss-Newton iterations on the 5-d action, the Jacobian by
/// forward differences, the action kept in [-1, 1].
fn best_step_distance(env: &NavEnv, action: &[f32]) -> f64 {
    let target = env.target_mm();
    let residual = |a: &[f32]| {
        let tip = tip_after(env, a);
        nalgebra::Vector3::from_fn(|k, _| tip[k] - target[k])
    };
    let mut a: Vec<f32> = action.to_vec();
    let mut r = residual(&a);
    for _ in 0..3 {
        let h = 0.02f32;
        let jac = nalgebra::Matrix3x5::from_fn(|k, j| {
            let mut b = a.clone();
            b[j] += h;
            (residual(&b)[k] - r[k]) / f64::from(h)
        });
        // Minimum-norm least-squares step: 3 equations, 5 unknowns.
        let Some(inv) = (jac * jac.transpose()).try_inverse() else {
            break;
        };
        let da = -(jac.transpose() * inv * r);
        let next: Vec<f32> = a
            .iter()
            .zip(da.iter())
            .map(|(x, d)| (f64::from(*x) + d).clamp(-1.0, 1.0) as f32)
            .collect();
        let rn = residual(&next);
        if rn.norm() >= r.norm() {
            break;
        }
        (a, r) = (next, rn);
    }
    r.norm()
}

/// Pearson's correlation coefficient of two equally long samples.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// Drives the policy without noise to the first step within the tolerance; the
/// observation there, or `None` when the step limit or an error came first.
fn first_step_inside(env: &mut NavEnv, policy: &Policy) -> Option<Vec<f32>> {
    let mut obs = env.observation().to_vec();
    loop {
        let a = to_action(&policy.act(&obs));
        let r = env.step(&a);
        if r.error.is_some() || r.truncated {
            return None;
        }
        obs = r.observation.to_vec();
        if r.terminated {
            return Some(obs);
        }
    }
}

/// The tip (mm) after one step with `action` from a copy of `env`.
fn tip_after(env: &NavEnv, action: &[f32]) -> [f64; 3] {
    let mut copy = env.clone();
    copy.step(&to_action(action));
    copy.world().tip_mm()
}

fn to_action(a: &[f32]) -> [f32; 5] {
    let mut out = [0.0; 5];
    out.iter_mut().zip(a).for_each(|(d, s)| *d = *s);
    out
}

fn centroid(points: &[[f64; 3]]) -> [f64; 3] {
    let n = points.len() as f64;
    let mut c = [0.0; 3];
    for p in points {
        (0..3).for_each(|k| c[k] += p[k] / n);
    }
    c
}

fn share_within(points: &[[f64; 3]], centre: [f64; 3], radius_mm: f64) -> f64 {
    let inside = points
        .iter()
        .filter(|p| dist(**p, centre) <= radius_mm)
        .count();
    inside as f64 / points.len() as f64
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}
