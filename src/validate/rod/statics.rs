//! Static equilibrium of a [`ClampedRod`] under gravity and a displacement-controlled
//! tendon: [`ClampedRod::solve_statics`] and its [`StaticSolution`].
//!
//! The tendon is a cable of rest length ℓ₀ − Δ along the path at offset r between s_a and
//! s_b: it only pulls, so it is slack when the rod's own path is no longer than that
//! (T = 0), and taut otherwise, with ℓ(q) = ℓ₀ − Δ and a tension T ≥ 0 (the multiplier of
//! that constraint). Newton solves the bordered system of equilibrium and constraint, first
//! stepping gravity up from zero, then the cable length from the path's length under
//! gravity to its target; a step whose Newton iteration fails is halved.
//!
//! With gravity stretching the rod (hanging) the path is longer than at rest, so the cable
//! carries tension even at Δ = 0, as the FEM's cables do; without gravity Δ ≤ 0 is slack.

use super::assembly::{HALF_BANDWIDTH, State, System, assemble};
use super::clamped::{ClampedRod, Mesh};
use super::error::{RodError, check_range};
use super::linsolve::solve_symmetric;
use nalgebra::{DVector, Vector2};

/// An equilibrium of the rod, in the rod frame (clamp at the origin, clamp axis +x, tendon
/// side +y).
#[derive(Clone, Debug, PartialEq)]
pub struct StaticSolution {
    /// Arc length s of each node in the rest configuration (m), 0 at the clamp.
    pub arc_length_m: Vec<f64>,
    /// Centre-line point of each node (m).
    pub centre_line_m: Vec<Vector2<f64>>,
    /// Angle of each node's cross-section (its normal) from the clamp axis (rad).
    pub section_angle_rad: Vec<f64>,
    /// Tendon tension T (N), 0 when slack or absent.
    pub tension_n: f64,
    /// The tendon path's length ℓ (m), `None` without a tendon.
    pub tendon_path_m: Option<f64>,
    /// Newton iterations over all load steps.
    pub newton_iterations: usize,
}

impl StaticSolution {
    /// The tip's centre (m).
    pub fn tip_m(&self) -> Vector2<f64> {
        *self.centre_line_m.last().expect("a rod has nodes")
    }

    /// Angle of the last section relative to the clamp axis (rad), positive toward the tendon.
    pub fn tip_angle_rad(&self) -> f64 {
        *self.section_angle_rad.last().expect("a rod has nodes")
    }

    pub(super) fn state(&self) -> State {
        State {
            x: self.centre_line_m.clone(),
            theta: self.section_angle_rad.clone(),
            tension: self.tension_n,
        }
    }
}

/// Newton iterations allowed per load step before the step is halved.
const MAX_ITERATIONS: usize = 30;
/// The smallest load step (a fraction of the whole load) before giving up.
const MIN_STEP: f64 = 1.0 / 4096.0;
/// Relative residual at which Newton stops.
const TOLERANCE: f64 = 1e-10;
/// Largest rotation of one Newton step (rad): larger steps are scaled down.
const MAX_ROTATION_STEP: f64 = 0.5;
/// Tendon rotation per first load step (rad).
const ROTATION_PER_STEP: f64 = 0.25;

impl ClampedRod {
    /// The equilibrium under gravity and, if the rod has a tendon, a cable shortened by
    /// `tendon_shortening_m` (Δ, m) relative to the rest path (ignored without a tendon).
    pub fn solve_statics(&self, tendon_shortening_m: f64) -> Result<StaticSolution, RodError> {
        let mesh = self.mesh()?;
        let rest = mesh.tendon_rest_length();
        check_range(
            "tendon_shortening_m",
            tendon_shortening_m,
            -rest,
            0.9 * rest,
        )?;
        let mut state = State::straight(&mesh);
        let mut iterations = 0;
        if self.gravity_m_s2 != 0.0 {
            let gravity = |s: &State, t: f64| self.newton(&mesh, s, t, None);
            state = continuation(state, 1.0, &mut iterations, gravity)?;
        }
        if self.tendon.is_some() {
            state = self.pull_tendon(&mesh, state, rest - tendon_shortening_m, &mut iterations)?;
        }
        let path = self
            .tendon
            .map(|_| assemble(self, &mesh, &state, 1.0).tendon_length);
        Ok(StaticSolution {
            arc_length_m: mesh.arc_length.clone(),
            centre_line_m: state.x,
            section_angle_rad: state.theta,
            tension_n: state.tension,
            tendon_path_m: path,
            newton_iterations: iterations,
        })
    }

    /// From the equilibrium under gravity, shortens the cable to `goal` if the path is longer.
    fn pull_tendon(
        &self,
        mesh: &Mesh,
        state: State,
        goal: f64,
        iterations: &mut usize,
    ) -> Result<State, RodError> {
        let free = assemble(self, mesh, &state, 1.0).tendon_length;
        if free <= goal {
            return Ok(state); // slack: the cable is longer than the path
        }
        let s = &self.section;
        let lever = s.tendon_offset_m + s.second_moment_m4 / (s.area_m2 * s.tendon_offset_m);
        let first_step = ROTATION_PER_STEP / ((free - goal) / lever).max(ROTATION_PER_STEP);
        let target = |t: f64| free + t * (goal - free);
        let pull = |s: &State, t: f64| self.newton(mesh, s, 1.0, Some(target(t)));
        let state = continuation(state, first_step, iterations, pull)?;
        if state.tension < 0.0 {
            return Err(RodError::NotConverged(format!(
                "the tendon would have to push (T = {} N)",
                state.tension
            )));
        }
        Ok(state)
    }

    /// Newton's method from `start` at gravity scale `gravity_scale`, with the cable length
    /// held at `tendon_target` when given.
    fn newton(
        &self,
        mesh: &Mesh,
        start: &State,
        gravity_scale: f64,
        tendon_target: Option<f64>,
    ) -> Result<(State, usize), RodError> {
        let mut state = start.clone();
        for iteration in 0..MAX_ITERATIONS {
            let sys = assemble(self, mesh, &state, gravity_scale);
            let mismatch = tendon_target.map_or(0.0, |t| sys.tendon_length - t);
            if self.converged(mesh, &sys, mismatch, state.tension) {
                return Ok((state, iteration));
            }
            let (dq, dt) = newton_step(&sys, mismatch, tendon_target.is_some())?;
            let largest_rotation = (2..dq.len())
                .step_by(3)
                .map(|k| dq[k].abs())
                .fold(0.0, f64::max);
            let scale = (MAX_ROTATION_STEP / largest_rotation).min(1.0);
            state.add(&(dq * scale));
            state.tension += dt * scale;
            if !state.tension.is_finite()
                || state.x.iter().any(|x| !x.iter().all(|c| c.is_finite()))
            {
                break;
            }
        }
        Err(RodError::NotConverged(format!(
            "no equilibrium after {MAX_ITERATIONS} iterations (gravity ×{gravity_scale})"
        )))
    }

    /// Whether the residual is small against the rod's force scale (weight, EI/L², tension)
    /// or at the rounding floor of the stretch forces, and the cable length matches to
    /// 1e-12 L.
    fn converged(&self, mesh: &Mesh, sys: &System, mismatch: f64, tension: f64) -> bool {
        let s = &self.section;
        let l = self.length_m;
        let weight = s.mass_per_length_kg_m() * self.gravity_m_s2.abs() * l;
        let force_scale = weight + s.bending_stiffness_n_m2() / (l * l) + tension.abs();
        // ε = d₁·Δx/h − 1 loses the digits of Δx/h relative to positions of size L.
        let shortest = mesh
            .element_length
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let rounding = 16.0 * f64::EPSILON * s.axial_stiffness_n() * l / shortest;
        // Moments divided by L to compare with forces.
        let largest = sys
            .residual
            .iter()
            .enumerate()
            .map(|(k, r)| if k % 3 == 2 { r.abs() / l } else { r.abs() })
            .fold(0.0, f64::max);
        largest <= (TOLERANCE * force_scale).max(rounding) && mismatch.abs() <= 1e-12 * l
    }
}

/// One Newton step (dq, dT): H dq + ∇ℓ dT = −R and, with a cable, ∇ℓ·dq = −(ℓ − target),
/// by block elimination: dq = a − b dT with H a = −R, H b = ∇ℓ.
fn newton_step(sys: &System, mismatch: f64, taut: bool) -> Result<(DVector<f64>, f64), RodError> {
    let minus_r = -&sys.residual;
    if !taut {
        let dq = solve_symmetric(&sys.tangent, HALF_BANDWIDTH, &[&minus_r])?.remove(0);
        return Ok((dq, 0.0));
    }
    let g = &sys.tendon_gradient;
    let mut sol = solve_symmetric(&sys.tangent, HALF_BANDWIDTH, &[&minus_r, g])?;
    let (a, b) = (sol.remove(0), sol.remove(0));
    let dt = (g.dot(&a) + mismatch) / g.dot(&b);
    Ok((a - b * dt, dt))
}

/// Steps a load parameter t from 0 to 1, starting with `first_step`, doubling after each
/// success and halving after each failure, down to [`MIN_STEP`].
fn continuation<F>(
    mut state: State,
    first_step: f64,
    iterations: &mut usize,
    mut solve: F,
) -> Result<State, RodError>
where
    F: FnMut(&State, f64) -> Result<(State, usize), RodError>,
{
    let (mut t, mut step) = (0.0, first_step.min(1.0));
    while t < 1.0 {
        let next = (t + step).min(1.0);
        match solve(&state, next) {
            Ok((solved, used)) => {
                (state, t, step) = (solved, next, step * 2.0);
                *iterations += used;
            }
            Err(_) if step > MIN_STEP => step /= 2.0,
            Err(e) => return Err(e),
        }
    }
    Ok(state)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::config::Material;
    use crate::validate::rod::{RodSection, TendonSpan};
    use std::f64::consts::FRAC_PI_2;

    fn robot_section() -> RodSection {
        RodSection::solid_circle(&Material::default(), 5.9e-3, 4.5e-3).unwrap()
    }

    /// Gravity giving q L³/(E I) = `load` for a rod of length `l`.
    fn gravity_for(section: &RodSection, l: f64, load: f64) -> f64 {
        load * section.bending_stiffness_n_m2() / (section.mass_per_length_kg_m() * l.powi(3))
    }

    #[test]
    fn small_cantilever_sag_is_euler_bernoulli_plus_timoshenko_shear() {
        // Slender (L/R ≈ 34) and thick (L/R ≈ 5, shear 11 % of the sag). At qL³/EI = 1e-4
        // the geometric nonlinearity is ~1e-9 relative. In this linear limit the
        // midpoint-integrated element is nodally exact (1e-10 even at 8 elements), so this
        // checks the continuum theory; the convergence test below measures the
        // discretisation where it is not exact.
        for (length, n) in [(0.2, 200), (0.03, 200), (0.2, 8)] {
            let section = robot_section();
            let g = gravity_for(&section, length, 1e-4);
            let rod = ClampedRod::new(section.clone(), length, n).with_gravity(g, FRAC_PI_2);
            let sag = -rod.solve_statics(0.0).unwrap().tip_m().y;
            let q = section.mass_per_length_kg_m() * g;
            let bending = q * length.powi(4) / (8.0 * section.bending_stiffness_n_m2());
            let shear = q * length * length / (2.0 * section.shear_stiffness_n());
            let expected = bending + shear;
            let error = (sag / expected - 1.0).abs();
            println!(
                "L = {length}: sag {sag:.6e} m, closed form {expected:.6e} (shear {:.1} %), error {error:.1e}",
                100.0 * shear / expected
            );
            assert!(error < 1e-4, "L = {length}: {sag} against {expected}");
        }
    }

    #[test]
    fn tendon_bending_matches_the_closed_form_exactly_at_any_element_count() {
        // Without gravity only the tendon span is strained, uniformly: the discrete rod holds
        // that state exactly, so θ = Δ/(r + I/(A r)) and T = Δ/(L_t (1/EA + r²/EI)) hold
        // to solver precision, even at 1.1 rad.
        let section = robot_section();
        let span = TendonSpan::endonav(0.12);
        let lt = span.end_m - span.start_m;
        for elements in [8, 200] {
            let rod = ClampedRod::new(section.clone(), 0.12, elements).with_tendon(span);
            for delta in [1e-3, 3e-3, 7e-3] {
                let sol = rod.solve_statics(delta).unwrap();
                let theta = section.tendon_bending_closed_form_rad(delta);
                let r = section.tendon_offset_m;
                let compliance =
                    1.0 / section.axial_stiffness_n() + r * r / section.bending_stiffness_n_m2();
                let tension = delta / (lt * compliance);
                assert!(
                    (sol.tip_angle_rad() / theta - 1.0).abs() < 1e-9,
                    "{elements} {delta}"
                );
                assert!((sol.tension_n / tension - 1.0).abs() < 1e-9);
                assert!((sol.tendon_path_m.unwrap() - (lt - delta)).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn a_slack_tendon_leaves_the_weightless_rod_straight() {
        let rod = ClampedRod::new(robot_section(), 0.12, 20).with_tendon(TendonSpan::endonav(0.12));
        for delta in [0.0, -1e-3] {
            let sol = rod.solve_statics(delta).unwrap();
            assert_eq!(sol.tension_n, 0.0);
            assert!((sol.tip_m() - Vector2::new(0.12, 0.0)).norm() < 1e-15);
        }
    }

    #[test]
    fn a_hanging_rod_stretches_as_a_bar_under_its_own_weight() {
        // Tip displacement of a hanging bar: ρ g L²/(2E), exact for the linear stretch
        // energy with lumped loads at the nodes (the axial force is piecewise constant).
        let section = robot_section();
        let rod = ClampedRod::new(section.clone(), 0.2, 50).with_gravity(9.81, 0.0);
        let tip = rod.solve_statics(0.0).unwrap().tip_m();
        let m = &section.material;
        let expected = m.density_kg_m3 * 9.81 * 0.2 * 0.2 / (2.0 * m.young_modulus_pa);
        assert!(tip.y.abs() < 1e-15);
        assert!(
            ((tip.x - 0.2) / expected - 1.0).abs() < 1e-9,
            "{} {expected}",
            tip.x - 0.2
        );
    }

    #[test]
    fn statics_converge_as_one_over_n_squared() {
        // A large, nonlinear case: the 200 mm robot horizontal (sag about half its length),
        // its tendon pulled 4 mm; tip height at N, 2N, 4N.
        let tip = |n: usize| {
            let rod = ClampedRod::new(robot_section(), 0.2, n)
                .with_gravity(9.81, FRAC_PI_2)
                .with_tendon(TendonSpan::endonav(0.2));
            let sol = rod.solve_statics(4e-3).unwrap();
            (sol.tip_m(), sol.tip_angle_rad())
        };
        let (a, b, c) = (tip(50), tip(100), tip(200));
        let ratio = (a.0 - b.0).norm() / (b.0 - c.0).norm();
        let change = (b.0 - c.0).norm() / c.0.norm();
        println!(
            "tip at N = 50, 100, 200: {:?} {:?} {:?}; difference ratio {ratio:.2}, last change {change:.1e}",
            a.0, b.0, c.0
        );
        assert!((3.5..4.5).contains(&ratio), "ratio {ratio}");
        assert!(
            change < 2e-5,
            "N = 100 → 200 moves the tip by {change:e} of its distance"
        );
        println!("tip angle {:.6} {:.6} {:.6} rad", a.1, b.1, c.1);
        assert!((b.1 - c.1).abs() < 1e-4);
    }

    #[test]
    fn non_physical_inputs_are_errors_not_panics() {
        let rod = ClampedRod::new(robot_section(), 0.12, 20).with_tendon(TendonSpan::endonav(0.12));
        assert!(matches!(
            rod.solve_statics(f64::NAN),
            Err(RodError::Input(_))
        ));
        assert!(matches!(rod.solve_statics(0.1), Err(RodError::Input(_))));
        let negative = ClampedRod::new(robot_section(), -1.0, 20);
        assert!(matches!(
            negative.solve_statics(0.0),
            Err(RodError::Input(_))
        ));
    }
}
