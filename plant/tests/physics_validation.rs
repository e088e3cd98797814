//! Physics validation of the plant (DESIGN §5, STYLE 14): each model against an analytic result or
//! an independent method, with the tolerance justified where it is set. Run in `--release`.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use plant::scenario::Scenario;
use plant::sim::dynamics::gravity::{GravityModel, MU_M3_S2, RE_M};
use plant::sim::dynamics::state::{self, AVUM, DEBRIS};
use plant::sim::dynamics::world::G0_MPS2;
use plant::sim::dynamics::{BodyInit, HeldCommands, PlantParams, World};
use plant::sim::initial::{circular_orbit, initial_world, retrograde_attitude};

const MINOR_CYCLE_S: f64 = 0.02;

fn nominal() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/nominal.toml");
    Scenario::load(&path).expect("nominal scenario")
}

fn still(pos: Vector3<f64>, vel: Vector3<f64>, q: UnitQuaternion<f64>) -> BodyInit {
    BodyInit {
        pos_eci_m: pos,
        vel_eci_mps: vel,
        q_eci_from_body: q,
        rate_body_rad_s: Vector3::zeros(),
    }
}

/// Runs `world` for `duration_s` in minor cycles with `cmd` held, calling `probe` after each.
fn fly(world: &mut World, duration_s: f64, cmd: &HeldCommands, mut probe: impl FnMut(&World)) {
    let cycles = (duration_s / MINOR_CYCLE_S).round() as usize;
    for _ in 0..cycles {
        world.advance(MINOR_CYCLE_S, cmd, &[0.0; 6]);
        probe(world);
    }
}

/// The towed configuration of §6.1-§6.2: AVUM retrograde on a circular 800 km orbit, engine at
/// full thrust, debris on the thrust line behind the pivot (ahead along the orbit) with the
/// tether at its equilibrium stretch; AVUM turned by `psi0_rad` and the debris by `alpha0_rad`
/// about the orbit normal.
fn towed_world(params: PlantParams, psi0_rad: f64, alpha0_rad: f64, max_step_s: f64) -> World {
    let (r, v) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.0, 0.0);
    let q0 = retrograde_attitude(&r, &v);
    let fwd = -v.normalize();
    let (m1, m2) = (params.avum_mass_kg, params.debris_mass_kg);
    let tension_n = params.thrust_n * m2 / (m1 + m2);
    let stretch_m = tension_n / params.tether.stiffness_n_per_m;
    let gap_m = params.tether.length_m + stretch_m;
    let r_d = r - fwd * (params.pivot_arm_m + gap_m + params.debris_attach_arm_m);
    let turn = |a: f64| q0 * UnitQuaternion::from_scaled_axis(Vector3::z() * a);
    let mut w = World::new(
        params,
        still(r, v, turn(psi0_rad)),
        still(r_d, v, turn(alpha0_rad)),
        max_step_s,
    );
    // Put the debris' attachment back on the line after turning it, and start the engine lit.
    w.y[state::ENGINE] = 1.0;
    w.place_beads_on_the_line();
    w
}

fn engine_on() -> HeldCommands {
    HeldCommands {
        engine_on: true,
        ..HeldCommands::default()
    }
}

/// Signed angle from the tether line (debris attachment to AVUM pivot) to `body`'s x axis,
/// about the orbit normal `n`, rad.
fn angle_to_line(world: &World, body: state::BodyBlock, n: &Vector3<f64>) -> f64 {
    let [(p1, _), (p2, _)] = world.attachments(&world.y);
    let u = (p1 - p2).normalize();
    let x = body.q_eci_from_body(&world.y) * Vector3::x();
    u.cross(&x).dot(n).atan2(u.dot(&x))
}

/// Angular frequency from the zero crossings of a sampled signal (linear interpolation between
/// samples), rad/s; `None` with fewer than three crossings.
fn zero_crossing_frequency(t: &[f64], x: &[f64]) -> Option<f64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut crossings = Vec::new();
    for i in 1..x.len() {
        let (a, b) = (x[i - 1] - mean, x[i] - mean);
        if a == 0.0 || a * b < 0.0 {
            crossings.push(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
        }
    }
    (crossings.len() >= 3).then(|| {
        PI * (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0])
    })
}

fn specific_energy(r: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    0.5 * v.norm_squared() - MU_M3_S2 / r.norm()
}

/// Position on the Kepler orbit through `(r0, v0)` after `t_s`, by Kepler's equation.
fn kepler_position(r0: &Vector3<f64>, v0: &Vector3<f64>, t_s: f64) -> Vector3<f64> {
    let h = r0.cross(v0);
    let e_vec = v0.cross(&h) / MU_M3_S2 - r0.normalize();
    let e = e_vec.norm();
    let a = -MU_M3_S2 / (2.0 * specific_energy(r0, v0));
    let p_hat = e_vec / e;
    let q_hat = h.normalize().cross(&p_hat);
    let nu0 = r0.dot(&q_hat).atan2(r0.dot(&p_hat));
    let e0 = 2.0 * (((1.0 - e) / (1.0 + e)).sqrt() * (0.5 * nu0).tan()).atan();
    let n = (MU_M3_S2 / a.powi(3)).sqrt();
    let m = e0 - e * e0.sin() + n * t_s;
    let mut ea = m;
    for _ in 0..50 {
        ea -= (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
    }
    a * (ea.cos() - e) * p_hat + a * (1.0 - e * e).sqrt() * ea.sin() * q_hat
}

/// (a) Kepler orbit, J2 off, 10 revolutions.
#[test]
fn kepler_orbit_conserves_energy_and_momentum_and_follows_keplers_equation() {
    let mut params = nominal().plant_params();
    params.gravity = GravityModel { j2: false };
    let (r0, v) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.3, 0.7);
    // 1 % above circular speed: e = 0.02, so that Kepler's equation is really exercised.
    let v0 = 1.01 * v;
    let q = retrograde_attitude(&r0, &v0);
    // A 0.5 s step: RK4's global error on a 6000 s orbit is ~ (n h)^4 n t r ~ 1e-5 m, far
    // under what is tested, and 10 revolutions stay cheap. All other states (TVC, engine) are
    // at rest and stay exactly zero whatever the step.
    let mut w = World::new(params, still(r0, v0, q), still(-r0, -v0, q), 0.5);
    w.tether_cut = true;
    let a = -MU_M3_S2 / (2.0 * specific_energy(&r0, &v0));
    let period_s = 2.0 * PI * (a.powi(3) / MU_M3_S2).sqrt();
    let e0 = specific_energy(&r0, &v0);
    let h0 = r0.cross(&v0);
    let duration_s = 10.0 * period_s;
    let spans = 1000;
    let mut worst_pos_m: f64 = 0.0;
    for k in 1..=spans {
        w.advance(
            duration_s / spans as f64,
            &HeldCommands::default(),
            &[0.0; 6],
        );
        let t = duration_s * k as f64 / spans as f64;
        let err = (AVUM.pos_eci_m(&w.y) - kepler_position(&r0, &v0, t)).norm();
        worst_pos_m = worst_pos_m.max(err);
    }
    let (r, v) = (AVUM.pos_eci_m(&w.y), AVUM.vel_eci_mps(&w.y));
    let de = ((specific_energy(&r, &v) - e0) / e0).abs();
    let dh = (r.cross(&v) - h0).norm() / h0.norm();
    println!(
        "kepler 10 revs: energy {de:.2e}, momentum {dh:.2e} rel, position {worst_pos_m:.2e} m"
    );
    // Required: 1e-9 relative on both invariants.
    assert!(de < 1e-9, "energy drift {de:e}");
    assert!(dh < 1e-9, "angular momentum drift {dh:e}");
    // 1 cm over 4.5e8 m of arc (2e-11 relative): 1000 times the truncation estimate above,
    // while an error of 1e-10 in mu alone would already move the body by 0.3 m.
    assert!(worst_pos_m < 0.01, "position error {worst_pos_m} m");
}

/// Right ascension of the node of the orbit through `(r, v)`, rad.
fn raan(r: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    let h = r.cross(v);
    h.x.atan2(-h.y)
}

/// (b) J2 nodal regression against `dOmega/dt = -1.5 n J2 (Re/p)^2 cos i`.
#[test]
fn j2_nodal_regression_matches_the_secular_rate() {
    let params = nominal().plant_params();
    assert!(params.gravity.j2);
    let (r0, v0) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.0, 0.0);
    let q = retrograde_attitude(&r0, &v0);
    let mut w = World::new(params, still(r0, v0, q), still(-r0, -v0, q), 2.0);
    w.tether_cut = true;
    let period_s = 2.0 * PI * ((RE_M + 800e3).powi(3) / MU_M3_S2).sqrt();
    let samples_per_rev = 200;
    let revs = 10;
    let dt = period_s / samples_per_rev as f64;
    let (mut raans, mut a_sum, mut i_sum) = (Vec::new(), 0.0, 0.0);
    for _ in 0..revs * samples_per_rev {
        w.advance(dt, &HeldCommands::default(), &[0.0; 6]);
        let (r, v) = (AVUM.pos_eci_m(&w.y), AVUM.vel_eci_mps(&w.y));
        raans.push(raan(&r, &v));
        a_sum += -MU_M3_S2 / (2.0 * specific_energy(&r, &v));
        i_sum += (r.cross(&v).z / r.cross(&v).norm()).acos();
    }
    // Mean node over the first and the last revolution: the short-period terms average out.
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let first = mean(&raans[..samples_per_rev]);
    let last = mean(&raans[(revs - 1) * samples_per_rev..]);
    let measured = (last - first) / ((revs - 1) as f64 * period_s);
    // Secular rate on the averaged osculating a and i (for a near-circular orbit the first-order
    // short-period terms of a average to zero, so this is the mean a).
    let n_samples = (revs * samples_per_rev) as f64;
    let (a, inc) = (a_sum / n_samples, i_sum / n_samples);
    let n = (MU_M3_S2 / a.powi(3)).sqrt();
    let expected = -1.5 * n * plant::sim::dynamics::gravity::J2 * (RE_M / a).powi(2) * inc.cos();
    let rel = (measured - expected).abs() / expected.abs();
    println!(
        "J2 nodal rate: measured {measured:.6e}, analytic {expected:.6e} rad/s, error {rel:.2e}"
    );
    // First-order secular theory leaves O(J2) ~ 1e-3 relative terms (second-order secular
    // rates, the mean-vs-osculating offset of e and i, the draconic vs Keplerian period in the
    // averaging): 0.5 % is a few times that, and a 10 % error in J2 or a wrong cos i fails.
    assert!(rel < 5e-3, "nodal regression error {rel:e}");
}

/// (c) Small oscillations about the towed equilibrium: the launcher and debris pendulum
/// frequencies of Eq. 6-7 (1.0 and 0.6 rad/s nominal).
#[test]
fn towed_pendulum_frequencies_match_equations_6_and_7() {
    let params = nominal().plant_params();
    let n = {
        let (r, v) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.0, 0.0);
        r.cross(&v).normalize()
    };
    for (name, psi0, alpha0, body) in [("launcher", 0.01, 0.0, AVUM), ("debris", 0.0, 0.01, DEBRIS)]
    {
        let mut w = towed_world(params, psi0, alpha0, 0.005);
        let (mut t, mut x, mut expected) = (Vec::new(), Vec::new(), Vec::new());
        fly(&mut w, 40.0, &engine_on(), |w| {
            t.push(w.t_s);
            x.push(angle_to_line(w, body, &n));
            // Eq. 6-7 at the current mass, l1 and J1 (the propellant burns: 31 kg in 40 s).
            let (m1, m2) = (w.y[state::MASS], w.params.debris_mass_kg);
            let eps = m2 / (m1 + m2);
            let f = w.params.thrust_n;
            expected.push(if body == AVUM {
                (f * eps * w.pivot_arm_m(&w.y) / w.avum_inertia(&w.y)[(1, 1)]).sqrt()
            } else {
                (f * eps * w.params.debris_attach_arm_m / w.params.debris_inertia_kg_m2[1]).sqrt()
            });
        });
        let measured = zero_crossing_frequency(&t, &x).expect("oscillation");
        let expected = expected.iter().sum::<f64>() / expected.len() as f64;
        let rel = (measured - expected) / expected;
        println!("{name} pendulum: {measured:.4} rad/s, Eq. 6-7 {expected:.4} rad/s, {rel:+.2e}");
        // Required: 2 % of Eq. 6-7 (paper §6.2). Eq. 6-7 neglect the coupling through the tether (terms of order
        // l/L ~ 3e-3) and the mass change within the window is averaged out.
        assert!(rel.abs() < 0.02, "{name}: {measured} vs {expected}");
    }
}

/// Total energy (J) and angular momentum about the Earth's centre (ECI, kg m^2/s) of the
/// world, J2 off: translational and rotational kinetic energy, point-mass and
/// gravity-gradient potential, tether elastic energy (massless or beads).
fn invariants(w: &World) -> (f64, Vector3<f64>) {
    let p = &w.params;
    let y = &w.y;
    let mut energy = 0.0;
    let mut momentum = Vector3::zeros();
    let bodies = [
        (AVUM, y[state::MASS], w.avum_inertia(y)),
        (
            DEBRIS,
            p.debris_mass_kg,
            nalgebra::Matrix3::from_diagonal(&Vector3::from(p.debris_inertia_kg_m2)),
        ),
    ];
    for (b, m, j) in bodies {
        let (r, v, q, om) = (
            b.pos_eci_m(y),
            b.vel_eci_mps(y),
            b.q_eci_from_body(y),
            b.rate_body_rad_s(y),
        );
        let rn = r.norm();
        let nb = q.inverse() * (r / rn);
        energy += 0.5 * m * v.norm_squared() - MU_M3_S2 * m / rn + 0.5 * om.dot(&(j * om));
        energy -= MU_M3_S2 / (2.0 * rn.powi(3)) * (j.trace() - 3.0 * nb.dot(&(j * nb)));
        momentum += m * r.cross(&v) + q * (j * om);
    }
    let mb = p.tether.bead_mass_kg();
    for i in 0..w.beads() {
        let (r, v) = w.bead(y, i);
        energy += 0.5 * mb * v.norm_squared() - MU_M3_S2 * mb / r.norm();
        momentum += mb * r.cross(&v);
    }
    let [(p1, _), (p2, _)] = w.attachments(y);
    if w.beads() == 0 {
        energy += p.tether.elastic_energy_j((p2 - p1).norm());
    } else {
        let seg = p.tether.segment();
        let mut prev = p1;
        for i in 0..=w.beads() {
            let next = if i == w.beads() { p2 } else { w.bead(y, i).0 };
            energy += seg.elastic_energy_j((next - prev).norm());
            prev = next;
        }
    }
    (energy, momentum)
}

/// A free dumbbell in orbit, J2 and damping off, spinning in the orbit plane at 0.01 rad/s
/// with its tether stretched 0.1 m (it stays taut: the spin alone needs 0.057 m).
fn free_dumbbell(beads: usize) -> World {
    let mut params = nominal().plant_params();
    params.gravity = GravityModel { j2: false };
    params.tether.damping_n_s_per_m = 0.0;
    params.tether.beads = beads;
    let (r, v) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.0, 0.0);
    let q = retrograde_attitude(&r, &v);
    let n = r.cross(&v).normalize();
    let fwd = -v.normalize();
    let span_m = params.pivot_arm_m + params.tether.length_m + 0.1 + params.debris_attach_arm_m;
    let spin = 0.01 * n;
    let m1 = params.avum_mass_kg;
    let m2 = params.debris_mass_kg;
    // Centre of mass on the orbit; each body moves with the spin about it.
    let r1 = r + fwd * span_m * m2 / (m1 + m2);
    let r2 = r - fwd * span_m * m1 / (m1 + m2);
    let body = |p: Vector3<f64>| BodyInit {
        pos_eci_m: p,
        vel_eci_mps: v + spin.cross(&(p - r)),
        q_eci_from_body: q,
        rate_body_rad_s: Vector3::z() * 0.01,
    };
    let mut w = World::new(params, body(r1), body(r2), 0.005);
    // Beads on the line with the rigid spin's velocity.
    for i in 0..beads {
        let (p, _) = w.bead(&w.y, i);
        let vel = v + spin.cross(&(p - r));
        state::set_vec3(&mut w.y, state::BEADS + 6 * i + 3, &vel);
    }
    w
}

/// (d) Free tethered dumbbell, damping off: energy and angular momentum conserved.
#[test]
fn free_dumbbell_conserves_energy_and_angular_momentum() {
    for beads in [0, 5] {
        let mut w = free_dumbbell(beads);
        let (e0, h0) = invariants(&w);
        let spin_ke_j = 0.5 * 1600.0 * (0.01_f64 * 1004.0).powi(2);
        let (mut worst_e, mut worst_h, mut min_tension): (f64, f64, f64) = (0.0, 0.0, f64::MAX);
        fly(&mut w, 300.0, &HeldCommands::default(), |w| {
            let (e, h) = invariants(w);
            worst_e = worst_e.max((e - e0).abs());
            worst_h = worst_h.max((h - h0).norm() / h0.norm());
            min_tension = min_tension.min(w.derived().tension_n);
        });
        println!(
            "dumbbell, {beads} beads: |dE| {worst_e:.2e} J ({:.2e} of |E|, {:.2e} of the spin \
             energy), |dH|/|H| {worst_h:.2e}, min tension {min_tension:.1} N",
            worst_e / e0.abs(),
            worst_e / spin_ke_j
        );
        assert!(min_tension > 0.0, "the test means a taut tether throughout");
        // |E| = 2.8e11 J: its rounding alone is ~1e-4 J per evaluation. 1e-12 of |E| (0.3 J)
        // is 4e-6 of the spin's kinetic energy (8e4 J) and 2 % of the tether's elastic energy
        // (14 J): a missing term, a non-conservative tether or a wrong arm fails it.
        assert!(worst_e < 1e-12 * e0.abs(), "energy drift {worst_e} J");
        // The only external torque about the Earth's centre is the gravity-gradient torque's
        // missing orbital counterpart, ~1e-2 N m over 300 s against |H| = 5e14: 1e-13.
        assert!(worst_h < 1e-12, "angular momentum drift {worst_h:e}");
    }
}

/// (e) A slack tether carries no tension: the bodies move exactly as if it were cut.
#[test]
fn slack_tether_leaves_the_bodies_free() {
    for (beads, duration_s) in [(0, 100.0), (20, 10.0)] {
        let mut params = nominal().plant_params();
        params.tether.beads = beads;
        let (r, v) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.0, 0.0);
        let q = retrograde_attitude(&r, &v);
        let fwd = -v.normalize();
        // 10 m of slack, closing at 5 mm/s.
        let gap = params.pivot_arm_m + params.tether.length_m - 10.0 + params.debris_attach_arm_m;
        let debris = still(r - fwd * gap, v + 0.005 * fwd, q);
        let mut slack = World::new(params, still(r, v, q), debris, 0.005);
        let mut free_params = params;
        free_params.tether.beads = 0;
        // The same step as the lumped world's (its beads impose a shorter one).
        let mut free = World::new(free_params, still(r, v, q), debris, slack.step_s());
        free.tether_cut = true;
        let mut worst_m: f64 = 0.0;
        let cycles = (duration_s / MINOR_CYCLE_S) as usize;
        for _ in 0..cycles {
            slack.advance(MINOR_CYCLE_S, &HeldCommands::default(), &[0.0; 6]);
            free.advance(MINOR_CYCLE_S, &HeldCommands::default(), &[0.0; 6]);
            assert_eq!(slack.derived().tension_n, 0.0);
            for b in [AVUM, DEBRIS] {
                worst_m = worst_m.max((b.pos_eci_m(&slack.y) - b.pos_eci_m(&free.y)).norm());
            }
        }
        println!("slack tether, {beads} beads: largest deviation from free bodies {worst_m:.1e} m");
        // With no segment taut the same arithmetic runs on both bodies: equal to rounding.
        assert!(worst_m < 1e-9, "{worst_m} m");
    }
}

/// Lateral offset of bead `i` from the straight line between the attachments, m.
fn lateral_offset_m(w: &World, i: usize, dir: &Vector3<f64>) -> f64 {
    let [(p1, _), (p2, _)] = w.attachments(&w.y);
    let u = (p2 - p1).normalize();
    let d = w.bead(&w.y, i).0 - p1;
    (d - u * u.dot(&d)).dot(dir)
}

/// (f) The lumped-mass tether tends to the massless one as its mass tends to zero.
#[test]
fn lumped_tether_tends_to_the_massless_one() {
    let mut params = nominal().plant_params();
    // Damping off: with Kelvin-Voigt damping the beads' overdamped roots scale as 1/mass and
    // the stable step with it; the limit is the same with or without it.
    params.tether.damping_n_s_per_m = 0.0;
    let run = |p: PlantParams| {
        let mut w = towed_world(p, 0.01, 0.01, 0.005);
        let mut tensions = Vec::new();
        fly(&mut w, 20.0, &engine_on(), |w| {
            tensions.push(w.derived().tension_n)
        });
        (DEBRIS.pos_eci_m(&w.y), AVUM.q_eci_from_body(&w.y), tensions)
    };
    let (pos0, q0, t0) = run(params);
    let mut errors = Vec::new();
    for scale in [1.0, 0.1, 0.01] {
        let mut p = params;
        p.tether.beads = 10;
        p.tether.line_density_kg_per_m *= scale;
        let (pos, q, t) = run(p);
        let dpos = (pos - pos0).norm();
        let dq = q.angle_to(&q0);
        let dt_mean = t.iter().zip(&t0).map(|(a, b)| (a - b).abs()).sum::<f64>() / t.len() as f64;
        println!(
            "lumped {:.1e} kg/m vs massless after 20 s: debris {dpos:.2e} m, AVUM attitude \
             {dq:.2e} rad, mean |dT| {dt_mean:.2e} N",
            p.tether.line_density_kg_per_m
        );
        errors.push((dpos, dq, dt_mean));
    }
    // The difference is the inertia of the beads, m_b = N rho L / (N + 1): the whole system
    // accelerates at F / (M + m_b) instead of F / M, so after t the debris lags by
    // a t^2 m_b / 2M. Left out of that formula: the propellant burnt in 20 s (15.5 kg, 0.16 %
    // of M: F / M^2 grows by 0.3 % at the end, about 0.1 % on the lag) and the bead waves
    // (their amplitude also in proportion to the mass). Measured 0.14-0.16 % at every scale;
    // 1 % is six times that, and a bead mass 2 % off (the lag is in proportion to it) fails.
    // (It was 5 %, which a bead mass 4 % off would have passed.)
    for (k, scale) in [1.0, 0.1, 0.01].into_iter().enumerate() {
        let m_total = params.avum_mass_kg + params.debris_mass_kg;
        let m_beads = 10.0 / 11.0 * params.tether.line_density_kg_per_m * scale * 1000.0;
        let lag_m = 0.5 * params.thrust_n / m_total * 400.0 * m_beads / m_total;
        let rel = (errors[k].0 - lag_m).abs() / lag_m;
        println!(
            "  debris lag {:.3e} m vs the beads' inertia {lag_m:.3e} m: {rel:.1e}",
            errors[k].0
        );
        assert!(rel < 0.01, "{errors:?}");
    }
    // And the tension differs by an amount in proportion to the mass: a factor 8 (not 10) per
    // decade, for the same reason.
    for k in 1..errors.len() {
        assert!(errors[k].2 < errors[k - 1].2 / 8.0, "tension: {errors:?}");
    }
}

/// The towed bead chain between the two end bodies, linearized in the plane of `lateral`:
/// an independent model of the same beads (same masses, segment tensions and lengths), for
/// the string-mode test. Coordinates `q = [y1, psi, u_1..u_N, y2, alpha]`: AVUM lateral
/// position (m) and attitude (rad), bead lateral positions (m), debris lateral position and
/// attitude; `q'' = -A q`.
///
/// The stack accelerates at `a0 = F / (m1 + m2 + N m_b)`, so segment `k` (0 at the AVUM)
/// carries `T_k = (m2 + (N - k) m_b) a0` over its stretched length `a_k = L / (N + 1) +
/// T_k / k_s`. A segment pulls its two ends laterally by `T_k / a_k` times their offset. The
/// attachments sit at `y1 - l1 psi` (AVUM pivot, `l1` aft) and `y2 + l2 alpha` (debris, `l2`
/// forward); the thrust follows the AVUM's axis (lateral `F psi`, no torque, TVC at zero);
/// the axial pull at an attachment turned by the body's angle adds the pendulum's restoring
/// torque `-l T psi` (Eq. 6-7). Orbital terms (`3 n^2`, 4e-6 of `omega^2`) are left out.
struct BeadChain {
    a: nalgebra::DMatrix<f64>,
    beads: usize,
    /// Attachment arms (AVUM pivot aft, debris forward), m.
    arms_m: (f64, f64),
}

impl BeadChain {
    fn new(
        thrust_n: f64,
        (m1, l1, j1): (f64, f64, f64),
        (m2, l2, j2): (f64, f64, f64),
        beads: usize,
        bead_mass_kg: f64,
        length_m: f64,
        segment_stiffness_n_per_m: f64,
    ) -> Self {
        let n = beads;
        let dim = n + 4;
        let a0 = thrust_n / (m1 + m2 + n as f64 * bead_mass_kg);
        // Lateral stiffness of each segment, T_k / a_k, N/m.
        let tension = |k: usize| (m2 + (n - k) as f64 * bead_mass_kg) * a0;
        let s: Vec<f64> = (0..=n)
            .map(|k| {
                let t = tension(k);
                t / (length_m / (n + 1) as f64 + t / segment_stiffness_n_per_m)
            })
            .collect();
        // Stiffness K (force = -K q) row by row; the lateral offset of node j in q:
        // node 0 = y1 - l1 psi, node j = u_j, node N+1 = y2 + l2 alpha.
        let node = |j: usize| -> Vec<(usize, f64)> {
            if j == 0 {
                vec![(0, 1.0), (1, -l1)]
            } else if j == n + 1 {
                vec![(n + 2, 1.0), (n + 3, l2)]
            } else {
                vec![(j + 1, 1.0)]
            }
        };
        // f_k, the lateral pull of segment k on its AVUM-side node: s_k (node_{k+1} - node_k).
        let pull = |k: usize| -> Vec<(usize, f64)> {
            let mut f: Vec<(usize, f64)> = node(k + 1)
                .into_iter()
                .map(|(i, c)| (i, s[k] * c))
                .collect();
            f.extend(node(k).into_iter().map(|(i, c)| (i, -s[k] * c)));
            f
        };
        let mut force = nalgebra::DMatrix::<f64>::zeros(dim, dim);
        let mut add = |row: usize, terms: &[(usize, f64)], scale: f64| {
            for &(i, c) in terms {
                force[(row, i)] += scale * c;
            }
        };
        // AVUM: m1 y1'' = F psi + f_0; J1 psi'' = -l1 f_0 - l1 T_0 psi.
        add(0, &[(1, thrust_n)], 1.0);
        add(0, &pull(0), 1.0);
        add(1, &pull(0), -l1);
        add(1, &[(1, -l1 * tension(0))], 1.0);
        // Bead i: m_b u_i'' = f_i - f_(i-1).
        for i in 1..=n {
            add(i + 1, &pull(i), 1.0);
            add(i + 1, &pull(i - 1), -1.0);
        }
        // Debris: m2 y2'' = -f_N; J2 alpha'' = -l2 f_N - l2 T_N alpha.
        add(n + 2, &pull(n), -1.0);
        add(n + 3, &pull(n), -l2);
        add(n + 3, &[(n + 3, -l2 * tension(n))], 1.0);
        let mut inertia = vec![bead_mass_kg; dim];
        inertia[0] = m1;
        inertia[1] = j1;
        inertia[n + 2] = m2;
        inertia[n + 3] = j2;
        let mut a = -force;
        for (r, m) in inertia.iter().enumerate() {
            for c in 0..dim {
                a[(r, c)] /= m;
            }
        }
        Self {
            a,
            beads: n,
            arms_m: (l1, l2),
        }
    }

    /// Oscillation frequencies `sqrt(eig(A))`, rad/s, ascending (the rigid-body zeros left out).
    fn frequencies(&self) -> Vec<f64> {
        let mut w: Vec<f64> = self
            .a
            .complex_eigenvalues()
            .iter()
            .filter(|l| l.re > 1e-6)
            .map(|l| l.re.sqrt())
            .collect();
        w.sort_by(f64::total_cmp);
        w
    }

    /// The middle bead's offset from the line between the attachments, sampled every
    /// `MINOR_CYCLE_S` for `duration_s` from the beads in the first string shape of amplitude
    /// `amp_m` (RK4 at 5 ms, the plant's step).
    fn middle_bead_response(&self, amp_m: f64, duration_s: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.beads;
        let dim = n + 4;
        let mut q = nalgebra::DVector::<f64>::zeros(dim);
        for i in 0..n {
            q[i + 2] = amp_m * (PI * (i + 1) as f64 / (n + 1) as f64).sin();
        }
        let mut v = nalgebra::DVector::<f64>::zeros(dim);
        let h = 0.005;
        let (mut t, mut x) = (Vec::new(), Vec::new());
        let steps_per_cycle = (MINOR_CYCLE_S / h).round() as usize;
        let cycles = (duration_s / MINOR_CYCLE_S).round() as usize;
        for k in 1..=cycles {
            for _ in 0..steps_per_cycle {
                let acc = |q: &nalgebra::DVector<f64>| -(&self.a * q);
                let (k1q, k1v) = (v.clone(), acc(&q));
                let (k2q, k2v) = (&v + &k1v * (h / 2.0), acc(&(&q + &k1q * (h / 2.0))));
                let (k3q, k3v) = (&v + &k2v * (h / 2.0), acc(&(&q + &k2q * (h / 2.0))));
                let (k4q, k4v) = (&v + &k3v * h, acc(&(&q + &k3q * h)));
                q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
                v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
            }
            // Offset from the chord between the two attachments (as `lateral_offset_m`).
            let mid = n / 2;
            let (l1, l2) = self.arms_m;
            let (u_avum, u_debris) = (q[0] - l1 * q[1], q[n + 2] + l2 * q[n + 3]);
            let along = (mid + 1) as f64 / (n + 1) as f64;
            t.push(k as f64 * MINOR_CYCLE_S);
            x.push(q[mid + 2] - (u_avum + (u_debris - u_avum) * along));
        }
        (t, x)
    }
}

/// (f) The first lateral mode of the lumped-mass tether is the taut string's,
/// `omega = (pi / L) sqrt(T / rho)`, and, to the error budget, that of an independent
/// linear model of the same beads between the two end bodies ([`BeadChain`]).
#[test]
fn lumped_tether_first_lateral_mode_is_the_taut_string() {
    let mut params = nominal().plant_params();
    params.tether.beads = 20;
    let mut w = towed_world(params, 0.0, 0.0, 0.005);
    let (r, v) = (AVUM.pos_eci_m(&w.y), AVUM.vel_eci_mps(&w.y));
    let lateral = r.cross(&v).normalize().cross(&v.normalize());
    // 0.5 m in the first mode shape: lengthens the line by (pi A)^2 / 4L = 0.6 mm (0.1 % of
    // the stretch), a negligible change of tension.
    let amp_m = 0.5;
    let n = w.beads();
    for i in 0..n {
        let s = (PI * (i + 1) as f64 / (n + 1) as f64).sin();
        let at = state::BEADS + 6 * i;
        let p = state::vec3(&w.y, at) + amp_m * s * lateral;
        state::set_vec3(&mut w.y, at, &p);
    }
    let duration_s = 30.0;
    let (mut t, mut x, mut tension) = (Vec::new(), Vec::new(), Vec::new());
    let (mut m1, mut l1, mut j1) = (0.0, 0.0, 0.0);
    fly(&mut w, duration_s, &engine_on(), |w| {
        t.push(w.t_s);
        x.push(lateral_offset_m(w, n / 2, &lateral));
        tension.push(w.derived().tension_n);
        // The AVUM's mass, arm and inertia about the orbit normal (body z) as they burn.
        m1 += w.y[state::MASS];
        l1 += w.pivot_arm_m(&w.y);
        j1 += w.avum_inertia(&w.y)[(2, 2)];
    });
    let samples = t.len() as f64;
    let (m1, l1, j1) = (m1 / samples, l1 / samples, j1 / samples);
    let measured = zero_crossing_frequency(&t, &x).expect("oscillation");
    let p = &w.params.tether;
    let tension_n = tension.iter().sum::<f64>() / tension.len() as f64;
    let stretched_m = p.length_m + tension_n / p.stiffness_n_per_m;
    let rho_stretched = p.line_density_kg_per_m * p.length_m / stretched_m;
    let string = PI / stretched_m * (tension_n / rho_stretched).sqrt();
    let rel_string = (measured - string) / string;

    let chain = |bead_mass_kg: f64| {
        BeadChain::new(
            w.params.thrust_n,
            (m1, l1, j1),
            (
                w.params.debris_mass_kg,
                w.params.debris_attach_arm_m,
                w.params.debris_inertia_kg_m2[2],
            ),
            n,
            bead_mass_kg,
            p.length_m,
            p.stiffness_n_per_m * (n + 1) as f64,
        )
    };
    let model = chain(p.bead_mass_kg());
    let (tm, xm) = model.middle_bead_response(amp_m, duration_s);
    let independent = zero_crossing_frequency(&tm, &xm).expect("model oscillation");
    let rel = (measured - independent) / independent;
    // The same model with beads 10 % heavy: the error the tolerance must catch.
    let (th, xh) = chain(1.1 * p.bead_mass_kg()).middle_bead_response(amp_m, duration_s);
    let heavy = zero_crossing_frequency(&th, &xh).expect("model oscillation");
    let rel_heavy = (heavy - independent) / independent;
    println!(
        "taut string, 20 beads: {measured:.5} rad/s; (pi/L) sqrt(T/rho) = {string:.5} rad/s at \
         T = {tension_n:.0} N, {rel_string:+.2e}; bead chain between the end bodies \
         {independent:.5} rad/s, {rel:+.2e} (its lowest modes {:.4?} rad/s); 10 % heavier \
         beads {heavy:.5} rad/s, {rel_heavy:+.2e}",
        model.frequencies().get(..4).unwrap_or_default()
    );
    // Against the independent chain: the plant and the model share the beads, tensions and
    // lengths, so what is left is the plant's nonlinearity (0.5 m on 50 m segments, 1e-4 of
    // the tension), the orbit (3 n^2 over omega^2, 4e-6), the propellant burnt in 30 s
    // (averaged here; 0.2 % of the stack mass over the run) and the zero-crossing estimator,
    // the same on both sides. Measured 2.3e-4. 0.25 % is ten times that; beads 10 % off in
    // mass move the frequency by 4.0 % (sqrt(1.1) - 1 = 4.9 % less the end bodies' share of
    // the mode), 16 times the tolerance, and the check below proves that error fails.
    const TOL: f64 = 2.5e-3;
    assert!(
        rel.abs() < TOL,
        "{measured} vs the bead chain {independent}"
    );
    assert!(
        rel_heavy.abs() > 2.0 * TOL,
        "a 10 % bead mass error must fail: {rel_heavy}"
    );
    // Against the ideal taut string (fixed ends, continuous line) the physics the formula
    // leaves out: the discretization lowers the first mode by 1 - sin(x)/x with
    // x = pi / 2(N+1) (0.09 % for 20 beads); the ends are 2 t and 8 t bodies on pendulum
    // modes (0.6 and 1.0 rad/s) on either side of this one, which lowers the chain's string
    // eigenfrequency by 0.5 % (0.8336 vs 0.8378 rad/s), and those modes in the middle bead's
    // motion move its zero crossings by 0.2 % more. Measured -0.73 %; 1.5 % is twice that.
    assert!(
        rel_string.abs() < 0.015,
        "{measured} vs the string {string}"
    );
}

/// (h) A boost to depletion: the sensed delta-v is the rocket equation's, and the engine stops.
#[test]
fn boost_delta_v_matches_the_rocket_equation() {
    let params = nominal().plant_params();
    let (r, v) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.0, 0.0);
    let q = retrograde_attitude(&r, &v);
    let mut w = World::new(params, still(r, v, q), still(-r, -v, q), 0.005);
    w.tether_cut = true;
    let burn_s =
        (params.avum_mass_kg - params.avum_dry_mass_kg) * params.isp_s * G0_MPS2 / params.thrust_n;
    let mut dv_mps = 0.0;
    let mut w_ref = w.clone();
    fly(&mut w, burn_s + 20.0, &engine_on(), |_| ());
    // Axial sensed increments per cycle, as an accelerometer on the thrust axis gives them
    // (the gravity-gradient torque turns AVUM slowly, so the vector sum would be shorter).
    let cycles = ((burn_s + 20.0) / MINOR_CYCLE_S).round() as usize;
    for _ in 0..cycles {
        w_ref.advance(MINOR_CYCLE_S, &engine_on(), &[0.0; 6]);
        let dv = w_ref.take_sensed_dv_eci();
        dv_mps += (AVUM.q_eci_from_body(&w_ref.y).inverse() * dv).x;
    }
    let expected = params.isp_s * G0_MPS2 * (params.avum_mass_kg / params.avum_dry_mass_kg).ln();
    let rel = (dv_mps - expected) / expected;
    println!("boost to depletion: {dv_mps:.3} m/s, rocket equation {expected:.3} m/s, {rel:+.2e}");
    // Required: 0.1 %. Expected error: the step in which the propellant runs out (one 5 ms
    // step of full thrust, 6e-6 relative) and the rounding of 2.6e5 steps.
    assert!(rel.abs() < 1e-3, "{dv_mps} vs {expected}");
    assert_eq!(w.y[state::MASS], params.avum_dry_mass_kg);
    assert_eq!(w.derived().thrust_n, 0.0, "engine stops on depletion");
}

/// Largest position (m) and attitude (rad) difference of the two bodies between two worlds.
fn difference(a: &World, b: &World) -> (f64, f64) {
    let dpos = [AVUM, DEBRIS]
        .map(|x| (x.pos_eci_m(&a.y) - x.pos_eci_m(&b.y)).norm())
        .into_iter()
        .fold(0.0, f64::max);
    let datt = [AVUM, DEBRIS]
        .map(|x| x.q_eci_from_body(&a.y).angle_to(&x.q_eci_from_body(&b.y)))
        .into_iter()
        .fold(0.0, f64::max);
    (dpos, datt)
}

/// Flies 100 s with the engine on and the TVC swept by a 0.01 rad, 1 rad/s sine held per minor
/// cycle (as the flight program would command it); returns the world and the peak tension.
fn swept_tvc_run(mut w: World) -> (World, f64) {
    let mut max_tension: f64 = 0.0;
    for k in 0..5000 {
        let t = f64::from(k) * MINOR_CYCLE_S;
        let cmd = HeldCommands {
            tvc_cmd_rad: [0.01 * t.sin(), 0.01 * t.cos()],
            ..engine_on()
        };
        w.advance(MINOR_CYCLE_S, &cmd, &[0.0; 6]);
        max_tension = max_tension.max(w.derived().tension_n);
    }
    (w, max_tension)
}

/// DESIGN §2: the integration step is chosen by convergence: steps from 0.02 s down against a
/// reference at 1.25 ms, over 100 s of towed boost with the TVC swept, open loop.
#[test]
fn integration_step_is_converged() {
    let params = nominal().plant_params();
    let (reference, t_ref) = swept_tvc_run(towed_world(params, 0.0, 0.0, 0.01 / 8.0));
    for h in [0.02, 0.01, 0.005] {
        let (w, t_max) = swept_tvc_run(towed_world(params, 0.0, 0.0, h));
        let (dpos, datt) = difference(&w, &reference);
        let dt = (t_max - t_ref).abs();
        println!(
            "taut tow, step {h} s vs 1.25 ms after 100 s: position {dpos:.2e} m, attitude \
             {datt:.2e} rad, max tension {dt:.2e} N"
        );
        if h <= 0.01 {
            // The scenario's run.integrator_max_step_s = 0.01 s: 10 um, 0.1 urad and 1 uN are
            // 2e-6 of the GNSS noise, 1e-5 of the attitude the flight program holds (0.6 deg
            // peak) and 2e-10 of the peak tension, far below anything judged. Observed:
            // 1.4e-7 m, 6.5e-9 rad, 4e-9 N (0.02 s also passes; 0.01 s keeps a factor 2, and
            // the 25 rad/s TVC actuator at omega h = 0.25).
            assert!(dpos < 1e-5, "position {dpos} m at {h} s");
            assert!(datt < 1e-7, "attitude {datt} rad at {h} s");
            assert!(dt < 1e-6, "tension {dt} N at {h} s");
        }
    }
}

/// The take-up of the slack at ignition: here the differences between steps do not shrink with
/// the step. At the instant the tether turns taut the damper force `c s'` appears at once, and
/// RK4 places that instant only to within a step (no event location on the tether), so every
/// slack-to-taut switch leaves an error of the order of the step. This bounds them.
#[test]
fn slack_take_up_is_reproduced_within_bounds_at_any_step() {
    let run = |h: f64| {
        let mut s = nominal();
        s.run.integrator_max_step_s = h;
        swept_tvc_run(initial_world(&s))
    };
    let (reference, t_ref) = run(0.01 / 8.0);
    for h in [0.02, 0.01, 0.005, 0.0025] {
        let (w, t_max) = run(h);
        let (dpos, datt) = difference(&w, &reference);
        let dt = (t_max - t_ref).abs();
        println!(
            "take-up, step {h} s vs 1.25 ms after 100 s: position {dpos:.2e} m, attitude \
             {datt:.2e} rad, max tension {dt:.2e} N"
        );
        // 2 cm (4e-3 of the GNSS noise), 1e-3 rad (10 % of the attitude held; open loop, where
        // nothing damps the launcher mode) and 1 N: observed 1.4 cm, 7.7e-4 rad, 0.8 N at most.
        assert!(dpos < 0.02 && datt < 1e-3 && dt < 1.0, "step {h} s");
    }
}

/// Thrust fraction of the engine's first-order build-up `t_s` after the valve opened from rest.
fn rise_fraction(t_s: f64, tau_s: f64) -> f64 {
    if tau_s > 0.0 {
        -(-t_s / tau_s).exp_m1()
    } else {
        1.0
    }
}

/// Impulse of a build-up from rest over `t_s` at full thrust `thrust_n`, N s:
/// `F (t - tau (1 - e^(-t/tau)))`, i.e. the full-thrust impulse minus the rise's own loss.
fn rise_impulse_n_s(thrust_n: f64, t_s: f64, tau_s: f64) -> f64 {
    thrust_n * (t_s - tau_s * rise_fraction(t_s, tau_s))
}

/// What 130 s of engine on from rest gives AVUM alone (tether cut) at the nominal 10 ms step
/// with an engine time constant `tau_s` (rise and tail-off): the axial sensed delta-v (m/s), the
/// propellant used (kg), and the largest difference (N) between the logged thrust at a cycle and
/// the closed form `F (1 - e^(-t/tau))`, through the boost and 1 s of tail-off after it (whose
/// propellant, `F f tau (1 - e^(-1 s/tau)) / (Isp g0)`, is checked here).
fn lag_boost(tau_s: f64, burn_s: f64) -> (f64, f64, f64) {
    let mut s = nominal();
    s.avum.engine_rise_time_s = tau_s;
    s.avum.engine_tail_off_s = tau_s;
    let params = s.plant_params();
    let (r, v) = circular_orbit(RE_M + 800e3, 98.6_f64.to_radians(), 0.0, 0.0);
    let q = retrograde_attitude(&r, &v);
    let mut w = World::new(params, still(r, v, q), still(-r, -v, q), 0.01);
    w.tether_cut = true;
    let (mut dv_mps, mut worst_thrust_n) = (0.0, 0.0_f64);
    let cycles = (burn_s / MINOR_CYCLE_S).round() as usize;
    for k in 1..=cycles {
        w.advance(MINOR_CYCLE_S, &engine_on(), &[0.0; 6]);
        let dv = w.take_sensed_dv_eci();
        dv_mps += (AVUM.q_eci_from_body(&w.y).inverse() * dv).x;
        let t = k as f64 * MINOR_CYCLE_S;
        let expected_n = params.thrust_n * rise_fraction(t, tau_s);
        worst_thrust_n = worst_thrust_n.max((w.derived().thrust_n - expected_n).abs());
    }
    let used_kg = params.avum_mass_kg - w.y[state::MASS];
    // Cut-off: the thrust tails off as F f(t1) e^(-t/tau); the log shows it, the mass flows
    // with it, and nothing stays on.
    let f_cutoff = rise_fraction(burn_s, tau_s);
    let cut_s = 1.0;
    for k in 1..=(cut_s / MINOR_CYCLE_S).round() as usize {
        w.advance(MINOR_CYCLE_S, &HeldCommands::default(), &[0.0; 6]);
        let t = k as f64 * MINOR_CYCLE_S;
        let expected_n = params.thrust_n * f_cutoff * (-t / tau_s).exp();
        worst_thrust_n = worst_thrust_n.max((w.derived().thrust_n - expected_n).abs());
    }
    let tail_kg = params.avum_mass_kg - w.y[state::MASS] - used_kg;
    let tail_expected_kg =
        params.thrust_n * f_cutoff * tau_s * -(-cut_s / tau_s).exp_m1() / (params.isp_s * G0_MPS2);
    assert!(
        (tail_kg - tail_expected_kg).abs() < 1e-9 * used_kg,
        "tail-off propellant {tail_kg} kg, expected {tail_expected_kg} kg"
    );
    (dv_mps, used_kg, worst_thrust_n)
}

/// The engine's first-order lag is advanced in closed form (DESIGN §5): a 2 ms build-up at a 10 ms
/// step applies the thrust the log shows, and the delta-v of a 130 s boost is the rocket
/// equation's on the impulse `F (t - tau (1 - e^(-t/tau)))`, for a 0.3 s and a 2 ms lag alike.
#[test]
fn engine_lag_is_exact_for_any_time_constant() {
    let params = nominal().plant_params();
    let c_mps = params.isp_s * G0_MPS2;
    let burn_s = 130.0;
    let mut flown = Vec::new();
    for tau_s in [0.3, 0.002] {
        let (dv_mps, used_kg, worst_thrust_n) = lag_boost(tau_s, burn_s);
        let used_expected_kg = rise_impulse_n_s(params.thrust_n, burn_s, tau_s) / c_mps;
        let dv_expected_mps =
            c_mps * (params.avum_mass_kg / (params.avum_mass_kg - used_expected_kg)).ln();
        println!(
            "engine lag {tau_s} s, {burn_s} s on: delta-v {dv_mps:.6} m/s (rocket equation on \
             the lagged impulse {dv_expected_mps:.6}), propellant {used_kg:.6} kg (expected \
             {used_expected_kg:.6}), logged thrust off the closed form by {worst_thrust_n:.2e} N"
        );
        // The logged thrust is the closed form at every cycle: only rounding separates them
        // (1e-9 of 2400 N).
        assert!(
            worst_thrust_n < 1e-6,
            "logged thrust off by {worst_thrust_n} N"
        );
        // The propellant is the integral of that thrust over c, exactly per step: 1e-9 relative
        // is the rounding of 6500 steps of 1e-12.
        assert!(
            ((used_kg - used_expected_kg) / used_expected_kg).abs() < 1e-9,
            "{used_kg} vs {used_expected_kg} kg"
        );
        // The delta-v is the rocket equation's on that propellant: RK4 on dv = F/m dt with the
        // mass linear in each step, 1e-9 relative (the 0.1 % of the issue, with room).
        assert!(
            ((dv_mps - dv_expected_mps) / dv_expected_mps).abs() < 1e-9,
            "{dv_mps} vs {dv_expected_mps} m/s"
        );
        flown.push((dv_mps, dv_expected_mps));
    }
    // Issue 10's acceptance: the 2 ms case is the 0.3 s case plus the 0.298 s less of rise loss,
    // within 0.1 % (here within 1e-6 of the difference itself).
    let (slow, fast) = (flown[0], flown[1]);
    let gain_expected_mps = fast.1 - slow.1;
    let gain_mps = fast.0 - slow.0;
    println!(
        "2 ms vs 0.3 s: {gain_mps:.6} m/s more, expected {gain_expected_mps:.6} m/s \
         (F (0.3 - 0.002) s / m = {:.6} m/s)",
        params.thrust_n * 0.298 / (params.avum_mass_kg - 100.8)
    );
    assert!(((fast.0 - (slow.0 + gain_expected_mps)) / fast.0).abs() < 1e-3);
    assert!(((gain_mps - gain_expected_mps) / gain_expected_mps).abs() < 1e-6);
}

/// Issue 10: an integration that diverges in flight is a physics error naming the state, found
/// within the minor cycle it happens in. The stiff tether (10 m, EA 1e9: axial mode
/// 330 rad/s, h omega = 3.3 at 10 ms, beyond RK4's 2.8) flown past `plant check`'s refusal.
#[test]
fn a_diverging_integration_is_a_physics_error_naming_the_state() {
    let mut s = nominal();
    s.tether.length_m = 10.0;
    s.tether.axial_stiffness_n = 1e9;
    assert!(
        plant::scenario::step_rule::stability(&s).is_err(),
        "check refuses it"
    );
    let mut w = initial_world(&s);
    let mut failed = None;
    for _ in 0..(100.0 / MINOR_CYCLE_S) as usize {
        if let Err(e) = w.advance_checked(MINOR_CYCLE_S, &engine_on(), &[0.0; 6]) {
            failed = Some(e);
            break;
        }
    }
    let e = failed.expect("the stiff tether diverges");
    println!("{e}");
    // The AVUM's rate runs away first (1e4 rad/s within a few cycles of the tether's tension
    // reaching 1e9 N), about 40 s after the engine lit.
    let named = ["tether", "AVUM", "debris"];
    assert!(named.iter().any(|n| e.what.starts_with(n)), "{e}");
    assert!(
        e.to_string().contains(&format!("t = {:.2} s", w.t_s)),
        "{e}"
    );
    // Caught before anything became non-finite elsewhere: the bodies are still numbers.
    assert!(AVUM.pos_eci_m(&w.y).iter().all(|v| v.is_finite()));

    // The nominal flies through the same checks.
    let mut w = initial_world(&nominal());
    for _ in 0..(100.0 / MINOR_CYCLE_S) as usize {
        w.advance_checked(MINOR_CYCLE_S, &engine_on(), &[0.0; 6])
            .expect("nominal stays physical");
    }
}

/// Validation of the re-entry propagation term by term (issue 13): with `reentry.drag = false`
/// and J2 off, the impact must be where the analytic Kepler ellipse meets the WGS-84
/// ellipsoid. The reference: the conic `r(nu) = p / (1 + e cos nu)` from the start state's
/// elements, its first crossing of altitude 0 after the start found by bisection in the true
/// anomaly, the time by Kepler's equation, the longitude with the Earth's rotation at that
/// time. Tolerance 10 m and 10 ms: 1 % of the 1 km the IIP is judged to; the step control at
/// the nominal's 1 mm over the 2000 s arc and the crossing's root to a millimetre are good to
/// centimetres here.
#[test]
fn vacuum_reentry_lands_on_the_kepler_ellipse() {
    use plant::sim::earth::{
        altitude_m, earth_rotation_angle_rad, eci_to_ecef, geodetic_from_ecef,
    };
    use plant::sim::reentry::{PointMass, ReentryConfig, impact_report, propagate};
    // 800 km circular, 98.6 deg, then 270 m/s retrograde: perigee below the ground.
    let (r0, v0) = circular_orbit(RE_M + 800.0e3, 98.6_f64.to_radians(), 1.2, 1.9);
    let v0 = v0 * (1.0 - 270.0 / v0.norm());
    let era0 = 0.4;
    let cfg = ReentryConfig {
        drag: false,
        j2: false,
        ..ReentryConfig::nominal(125.0, 1.0e-3, era0)
    };
    let start = PointMass {
        t_s: 100.0,
        pos_eci_m: r0,
        vel_eci_mps: v0,
    };
    let tr = propagate(&start, &cfg).unwrap();
    let imp = impact_report(&tr, &cfg, (-90.0, 90.0), interfaces::IipPass::Either);

    // The analytic conic.
    let h = r0.cross(&v0);
    let e_vec = v0.cross(&h) / MU_M3_S2 - r0.normalize();
    let e = e_vec.norm();
    let p = h.norm_squared() / MU_M3_S2;
    let a = p / (1.0 - e * e);
    let pp = e_vec / e;
    let qq = h.normalize().cross(&pp);
    let nu0 = r0.dot(&qq).atan2(r0.dot(&pp));
    let at = |nu: f64| (pp * nu.cos() + qq * nu.sin()) * (p / (1.0 + e * nu.cos()));
    let (mut lo, mut hi) = (nu0, nu0);
    while altitude_m(&at(hi)) > 0.0 {
        lo = hi;
        hi += 1.0e-3;
        assert!(hi < nu0 + 2.0 * PI);
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if altitude_m(&at(mid)) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let nu = 0.5 * (lo + hi);
    let mean = |nu: f64| {
        let ea = 2.0 * (((1.0 - e) / (1.0 + e)).sqrt() * (nu / 2.0).tan()).atan();
        ea - e * ea.sin()
    };
    let n = (MU_M3_S2 / a.powi(3)).sqrt();
    let dm = (mean(nu) - mean(nu0)).rem_euclid(2.0 * PI);
    let t_ref = start.t_s + dm / n;
    let r_ref = at(nu);
    let g = geodetic_from_ecef(&eci_to_ecef(&r_ref, earth_rotation_angle_rad(era0, t_ref)));
    let d_m = (tr.impact.pos_eci_m - r_ref).norm();
    let dt = tr.impact.t_s - t_ref;
    println!(
        "vacuum impact vs Kepler: {d_m:.3} m, {dt:.5} s; lat {:.6} / {:.6} deg",
        imp.lat_deg,
        g.lat_rad.to_degrees()
    );
    assert!(d_m < 10.0, "{d_m} m");
    assert!(dt.abs() < 0.01, "{dt} s");
    assert!((imp.lat_deg - g.lat_rad.to_degrees()).abs() < 1e-4);
    assert!((imp.lon_deg - g.lon_rad.to_degrees()).abs() < 1e-4);
}
