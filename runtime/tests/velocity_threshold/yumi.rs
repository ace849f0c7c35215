//! The paper's claim (seed 004, §V-C, Table II) on a simulated YuMi arm: velocity-based
//! thresholds detect small collisions that constant thresholds with the same false-alarm rate
//! miss.

use super::*;

/// Options used for the comparison: the paper's rule widened by 2 bins of lag spread, half the
/// joint's residual level and 2 mN·m (see the module docs); the plain rule is reported too.
fn comparison_options() -> CalibrationOptions {
    CalibrationOptions { spread: 2, relative_margin: 0.5, margin: 2e-3, ..Default::default() }
}

/// 16 contacts of 4 N for 0.25 s at the CoM of links 2–5, one per 1.25 s slot; in slots 0–3 and
/// 8–11 at the slowest moment of the slot's first 0.85 s (largest reference speed among the
/// joints the contact loads), in slots 4–7 and 12–15 at the fastest. Returns the contacts and
/// those speeds.
fn contacts(plant: &Robot) -> (Vec<Contact>, Vec<f64>) {
    let mut rng = SplitMix64::new(3);
    let (_, _, reference) = validation_reference();
    let mut out = Vec::new();
    let mut speeds = Vec::new();
    for k in 0..16 {
        let body = 1 + k % 4;
        let slot = 1.0 + 1.25 * k as f64;
        let speed = |t: f64| reference.at(t, 7).1[..=body].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let times = (0..85).map(|m| slot + 0.01 * m as f64);
        let slow = (k / 4) % 2 == 0;
        let pick = times.fold(slot, |a, t| if (speed(t) < speed(a)) == slow && speed(t) != speed(a) { t } else { a });
        speeds.push(speed(pick));
        let point = plant.bodies()[body].inertia.com().unwrap();
        out.push(Contact { rise: 0.0, body, point, force: rng.unit_vec3() * 4.0, start: pick, end: pick + 0.25 });
    }
    (out, speeds)
}

/// Step 1: calibration on a collision-free sinusoidal run. Returns the widened and the plain
/// thresholds and constant thresholds with the same (zero) false-alarm rate on that run.
fn calibrate_on_a_free_run(plant: &Robot, model: &Robot) -> (VelocityThresholds, VelocityThresholds, Vec<f64>) {
    let cal = observe(plant, model, &scenario(20.0, calibration_reference(), vec![]));
    let mut data = CalibrationData::new(&observer_config()).unwrap();
    for (k, x) in cal.log.iter().enumerate() {
        data.push(&x.qd, &cal.r[k], &cal.h[k]).unwrap();
    }
    let th = VelocityThresholds::calibrate(&data, &comparison_options()).unwrap();
    let plain = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap();
    let eps: Vec<f64> = (0..7).map(|i| cal.r.iter().map(|r| r[i].abs()).fold(0.0, f64::max)).collect();
    eprintln!("joint   γ         τ̂_fme(−1)  true    τ̂_fme(+0.1)  true    variable band      constant ε");
    for (i, j) in th.joints().iter().enumerate() {
        let truth = |v: f64| (0.6 - 1.0) * FV[i] * v - FC[i] * v.signum();
        let (l, u) = j.envelope();
        eprintln!(
            "{:>5}  {:+.4}   {:+.3}     {:+.3}   {:+.3}       {:+.3}   [{l:+.3}, {u:+.3}]   {:.3}",
            i + 1,
            j.gamma(),
            j.fme(-1.0),
            truth(-1.0),
            j.fme(0.1),
            truth(0.1),
            eps[i]
        );
        if i < 4 {
            for v in [-1.0, -0.3, 0.3, 1.0] {
                assert!((j.fme(v) - truth(v)).abs() < 0.1 * truth(v).abs(), "joint {i}: τ̂_fme({v}) = {}", j.fme(v));
            }
            // Narrower than the constant band: the friction error is compensated.
            assert!(u - l < eps[i], "joint {i}: band [{l}, {u}] vs ε {}", eps[i]);
        }
    }
    for t in [&th, &plain] {
        let (_, fa, _) = score(&variable_alarms(t, &cal), &cal.log, &[], 0.0);
        assert_eq!(fa, 0, "the variable thresholds fire on their own calibration log");
    }
    (th, plain, eps)
}

/// Step 2: a second collision-free run with another motion; both kinds of thresholds stay quiet.
fn second_free_run(plant: &Robot, model: &Robot, th: &VelocityThresholds, plain: &VelocityThresholds, eps: &[f64]) {
    let val = observe(plant, model, &scenario(20.0, validation_reference(), vec![]));
    let n = val.log.len() as f64;
    let (_, fa_v, ep_v) = score(&variable_alarms(th, &val), &val.log, &[], 0.0);
    let (_, fa_p, ep_p) = score(&variable_alarms(plain, &val), &val.log, &[], 0.0);
    let (_, fa_c, ep_c) = score(&constant_alarms(eps, &val), &val.log, &[], 0.0);
    eprintln!(
        "second collision-free run ({n} samples): alarms variable {fa_v} samples / {ep_v} episodes, \
         constant {fa_c} / {ep_c}; the paper's unwidened rule {fa_p} / {ep_p} ({:.1} % of samples)",
        100.0 * fa_p as f64 / n
    );
    assert!(fa_v as f64 <= 1e-3 * n && fa_c as f64 <= 1e-3 * n, "false alarms: variable {fa_v}, constant {fa_c}");
}

/// Prints one row per contact: its time, link, speed, peak external torque and both delays.
fn print_contacts(hit: &Observed, contacts: &[Contact], speeds: &[f64], dv: &[Option<f64>], dc: &[Option<f64>]) {
    eprintln!(
        "contact  start (s)  link  speed (rad/s)  peak |τ_ext| (N·m)  variable delay  constant delay  const − var"
    );
    for (k, c) in contacts.iter().enumerate() {
        let peak = hit
            .log
            .iter()
            .filter(|x| x.t >= c.start && x.t < c.end)
            .flat_map(|x| x.tau_ext.iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
        let delay = |d: Option<f64>| d.map_or("does not detect".to_string(), |t| format!("{:.3} s", t - c.start));
        let rel = match (dv[k], dc[k]) {
            (Some(a), Some(b)) => format!("{:+.3} s", b - a),
            _ => "-".into(),
        };
        eprintln!(
            "{:>7}  {:>9.2}  {:>4}  {:>13.2}  {:>18.3}  {:>14}  {:>15}  {rel}",
            k + 1,
            c.start,
            c.body + 1,
            speeds[k],
            peak,
            delay(dv[k]),
            delay(dc[k])
        );
    }
}

#[test]
fn velocity_thresholds_detect_what_constant_thresholds_miss() {
    let desc = description();
    let plant = desc.build().unwrap();
    // The observer's (and controller's) model: 1.5–3 % errors on masses, CoMs and inertias, and
    // the friction model of `observer_config` (60 % of the viscous term, no Coulomb term).
    let model = with_model_error(&desc, 0.015, 0.03, 11).unwrap();
    let (th, plain, eps) = calibrate_on_a_free_run(&plant, &model);
    second_free_run(&plant, &model, &th, &plain, &eps);

    // 3. Small collisions on the second motion, at slow and fast moments.
    let (contacts, speeds) = contacts(&plant);
    let hit = observe(&plant, &model, &scenario(21.5, validation_reference(), contacts.clone()));
    let grace = 5.0 / GAIN;
    let (dv, fav, epv) = score(&variable_alarms(&th, &hit), &hit.log, &contacts, grace);
    let (dc, fac, epc) = score(&constant_alarms(&eps, &hit), &hit.log, &contacts, grace);
    let (dp, fap, epp) = score(&variable_alarms(&plain, &hit), &hit.log, &contacts, grace);
    print_contacts(&hit, &contacts, &speeds, &dv, &dc);
    let count = |d: &[Option<f64>], slow: bool| {
        d.iter().zip(&speeds).filter(|(x, s)| x.is_some() && (**s < 0.6) == slow).count()
    };
    let slow_total = speeds.iter().filter(|&&s| s < 0.6).count();
    let (nv, nc, np) = (dv.iter().flatten().count(), dc.iter().flatten().count(), dp.iter().flatten().count());
    let mean_delay = |d: &[Option<f64>]| {
        let v: Vec<f64> = d.iter().zip(&contacts).filter_map(|(t, c)| t.map(|t| t - c.start)).collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    eprintln!(
        "detected: variable {nv}/16 (slow {}/{slow_total}, fast {}/{}), mean delay {:.0} ms; constant {nc}/16 \
         (slow {}, fast {}), mean delay {:.0} ms; paper's unwidened rule {np}/16",
        count(&dv, true),
        count(&dv, false),
        16 - slow_total,
        1e3 * mean_delay(&dv),
        count(&dc, true),
        count(&dc, false),
        1e3 * mean_delay(&dc)
    );
    eprintln!(
        "false alarms outside the contacts: variable {fav} samples / {epv} episodes, constant {fac} / {epc}, \
         unwidened {fap} / {epp}"
    );
    assert!(nv >= 12, "variable thresholds detect {nv}/16");
    assert!(nc <= 9, "constant thresholds detect {nc}/16");
    assert!(nv >= nc + 5, "variable {nv} vs constant {nc}");
    assert!(count(&dv, true) > count(&dc, true) && count(&dv, false) > count(&dc, false));
    for k in 0..16 {
        assert!(dc[k].is_none() || dv[k].is_some(), "contact {} detected only by the constant thresholds", k + 1);
    }
    let m = hit.log.len() as f64;
    assert!(fav as f64 <= 1e-3 * m && fac as f64 <= 1e-3 * m, "false alarms: variable {fav}, constant {fac}");
}
