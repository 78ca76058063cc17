//! Damping in implicit dynamics (issue 13, Done-when 3e): the logarithmic decrement of a
//! cantilever plate's free vibration in its first mode against the damping coefficient's
//! prediction, for Kelvin–Voigt (strain-rate, `Q_d = η K(d) ḋ`, modal damping ratio
//! `ζ = η ω / 2`) and mass-proportional Rayleigh damping (`C = α M`, `ζ = α / (2ω)`).
//! Closed form for a viscously damped mode: successive peaks of `e^{−ζωt} cos(ω_d t)` are
//! one damped period apart and in the ratio `e^{δ}`, `δ = 2π ζ / √(1 − ζ²)`.
use ancf::scene::SceneFile;
use ancf_core::interpolation::Functional;
use ancf_core::model::Model;
use ancf_core::system::StaticSystem;
use ancf_solvers::dynamics::{integrate, DynamicsOptions, StepControl};
use ancf_solvers::eigen::{solve_eigen, EigenOptions};
use std::path::Path;

const RHO: f64 = 7200.0;

/// The unknown holding component `c` of the position of `node`.
fn unknown_of(model: &Model, node: usize, c: usize) -> usize {
    let v = model.vector_index(node, Functional::new(0, 0, 0)).unwrap();
    (0..model.n_unknowns())
        .find(|&i| model.coordinate_of_unknown(i) == Some(3 * v + c))
        .unwrap()
}

/// The peaks (parabola through the three samples around each discrete maximum) of `(t, x)`.
fn peaks(history: &[(f64, f64)]) -> Vec<(f64, f64)> {
    history
        .windows(3)
        .filter(|w| w[1].1 > w[0].1 && w[1].1 >= w[2].1 && w[1].1 > 0.0)
        .map(|w| {
            let (y0, y1, y2) = (w[0].1, w[1].1, w[2].1);
            let hstep = w[1].0 - w[0].0;
            let denom = y0 - 2.0 * y1 + y2;
            let s = 0.5 * (y0 - y2) / denom;
            (w[1].0 + s * hstep, y1 - 0.25 * (y0 - y2) * s)
        })
        .collect()
}

/// The measured decrement `ln(A₀/A_N)/N` over the peaks of the tip deflection of the
/// cantilever released from its first mode shape (amplitude 1e-5 of its length), with
/// mass damping `alpha` or Kelvin–Voigt `eta`, ρ∞ = 1 (no numerical dissipation), 400
/// steps per period; and the first circular frequency.
fn decrement(alpha: f64, eta: f64, periods: f64) -> (f64, f64) {
    let text = format!(
        "[geometry]\nkind = \"rectangle\"\nlx = 1.0\nly = 1.0\nthickness = 0.01\n[mesh]\nnx = 2\nny = 2\n\
         [element]\nvariant = \"shell8\"\nremedy = \"ri-membrane-shear\"\n[material]\nyoung = 2.1e11\npoisson = 0.3\n\
         density = {RHO}\n[[support]]\nat = \"west\"\nkinds = [\"all\"]\n"
    );
    let built = SceneFile::parse(Path::new("damping.toml"), text)
        .unwrap()
        .build()
        .unwrap();
    let model = &built.model;
    let d_ref = model.initial_unknowns();
    let mode = solve_eigen(
        model,
        &d_ref,
        0.0,
        RHO,
        &EigenOptions {
            modes: 1,
            ..Default::default()
        },
    )
    .unwrap()
    .modes
    .remove(0);
    let omega = 2.0 * std::f64::consts::PI * mode.frequency;
    let tip = unknown_of(model, built.mesh.points["ne"], 2);
    let scale = 1e-5 / mode.shape[tip];
    let d0: Vec<f64> = d_ref
        .iter()
        .zip(&mode.shape)
        .map(|(d, p)| d + scale * p)
        .collect();
    let v0 = vec![0.0; d0.len()];
    let options = DynamicsOptions {
        time_step: 2.0 * std::f64::consts::PI / (omega * 400.0),
        end_time: periods * 2.0 * std::f64::consts::PI / omega,
        spectral_radius: 1.0,
        mass_damping: alpha,
        stiffness_damping: eta,
        ..Default::default()
    };
    let mut history = Vec::new();
    let mut last = None;
    let mut first_total = f64::NAN;
    integrate(model, RHO, &d0, &v0, &|_| 0.0, &options, &mut |s, e| {
        history.push((s.time, s.displacement[tip] - d_ref[tip]));
        if s.time == 0.0 {
            first_total = e.total;
        }
        last = Some(*e);
        StepControl::Continue
    })
    .unwrap();
    let p = peaks(&history);
    // The first sample (t = 0) is a peak the window filter cannot see: use it as A₀.
    let a0 = history[0].1;
    let n = p.len();
    assert!(n >= 1, "{n} peaks");
    let e = last.unwrap();
    eprintln!(
        "α = {alpha}, η = {eta}: {n} peaks, last at t = {:.4} s; kinetic + strain + dissipated = {:.6e} J \
         (dissipated {:.3e} J) against the initial energy {:.6e} J",
        p[n - 1].0,
        e.total,
        e.dissipated,
        first_total
    );
    ((a0 / p[n - 1].1).ln() / n as f64, omega)
}

fn predicted(zeta: f64) -> f64 {
    2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()
}

/// Kelvin–Voigt with `η = 2ζ/ω₁` for `ζ = 0.02`: `δ = 2πζ/√(1 − ζ²)` within 1 %.
#[test]
fn kelvin_voigt_damping_gives_the_predicted_decrement() {
    let (_, omega) = decrement(0.0, 0.0, 1.2);
    let zeta = 0.02;
    let eta = 2.0 * zeta / omega;
    let (delta, _) = decrement(0.0, eta, 5.2);
    let error = delta / predicted(zeta) - 1.0;
    eprintln!(
        "Kelvin–Voigt η = {eta:.4e} s: δ = {delta:.6}, predicted {:.6}, error {error:+.3e}",
        predicted(zeta)
    );
    assert!(error.abs() < 0.01, "decrement error {error:e}");
    // Without damping the amplitude stays (the decrement measures the damping, not the integrator).
    let (undamped, _) = decrement(0.0, 0.0, 3.2);
    assert!(
        undamped.abs() < 1e-3 * predicted(zeta),
        "undamped decrement {undamped:e}"
    );
}

/// Mass-proportional damping `α = 2ζω₁` for `ζ = 0.02`: `δ = 2πζ/√(1 − ζ²)` within 1 %.
#[test]
fn mass_proportional_damping_gives_the_predicted_decrement() {
    let (_, omega) = decrement(0.0, 0.0, 1.2);
    let zeta = 0.02;
    let alpha = 2.0 * zeta * omega;
    let (delta, _) = decrement(alpha, 0.0, 5.2);
    let error = delta / predicted(zeta) - 1.0;
    eprintln!(
        "mass damping α = {alpha:.4e} 1/s: δ = {delta:.6}, predicted {:.6}, error {error:+.3e}",
        predicted(zeta)
    );
    assert!(error.abs() < 0.01, "decrement error {error:e}");
}
