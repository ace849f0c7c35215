//! Bad inputs are rejected and leave the state unchanged; steps do not allocate.

use super::synthetic::*;
use super::*;

#[test]
fn bad_inputs_are_rejected_and_leave_the_state_unchanged() {
    let th = synthetic_thresholds();
    let mut det = th.detector();
    det.step(&[0.0, 0.0], &[0.3, -0.2], &[1.0, 0.5]).unwrap();
    det.step(&[0.1, 0.0], &[0.35, -0.25], &[1.0, 0.5]).unwrap();
    let before = (det.filtered_fme().to_vec(), det.lower().to_vec(), det.upper().to_vec());
    assert_eq!(
        det.step(&[0.0, 0.0], &[0.3, f64::NAN], &[1.0, 0.5]).unwrap_err(),
        ObserverError::NonFinite { input: "qd", index: 1 }
    );
    assert!(matches!(det.step(&[0.0], &[0.3, 0.1], &[1.0, 0.5]), Err(ObserverError::Dimension(_))));
    assert_eq!(before, (det.filtered_fme().to_vec(), det.lower().to_vec(), det.upper().to_vec()));

    let mut hh = ModelTorque::new(&observer_config()).unwrap();
    assert!(matches!(hh.step(&[0.0; 6], &[0.0; 7], &[0.0; 7], &[]), Err(ObserverError::Dimension(_))));
    assert!(matches!(hh.step(&[0.0; 7], &[0.0; 7], &[f64::INFINITY; 7], &[]), Err(ObserverError::NonFinite { .. })));
    let mut bad = observer_config();
    bad.gains[2] = 0.0;
    assert!(ModelTorque::new(&bad).is_err() && CalibrationData::new(&bad).is_err());

    let mut data = CalibrationData::new(&observer_config()).unwrap();
    assert!(data.is_empty());
    let e = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap_err();
    assert!(e.to_string().contains("no samples"), "{e}");
    assert!(data.push(&[0.0; 7], &[0.0; 6], &[0.0; 7]).is_err() && data.is_empty());
    for k in 0..10 {
        data.push(&[0.01 * k as f64; 7], &[0.0; 7], &[0.0; 7]).unwrap();
    }
    let e = VelocityThresholds::calibrate(&data, &CalibrationOptions { resolution: -1.0, ..Default::default() })
        .unwrap_err();
    assert!(e.to_string().contains("`resolution`"), "{e}");
    let e = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap_err();
    assert!(matches!(e, VelocityThresholdError::Calibration { joint: 0, .. }), "{e}");
    assert!(e.to_string().contains("samples"), "{e}");
    // Several runs: the filters restart at each.
    data.new_run();
    for k in 0..100 {
        data.push(&[0.001 * k as f64; 7], &[0.0; 7], &[0.0; 7]).unwrap();
    }
    assert_eq!(data.len(), 110);
    assert!(VelocityThresholds::calibrate(&data, &CalibrationOptions { min_samples: 5, ..Default::default() }).is_ok());
}

#[test]
fn detector_and_model_torque_steps_do_not_allocate() {
    let desc = description();
    let robot = desc.build().unwrap();
    let cal = observe(&robot, &robot, &scenario(2.0, calibration_reference(), vec![]));
    let mut data = CalibrationData::new(&observer_config()).unwrap();
    for (k, x) in cal.log.iter().enumerate() {
        data.push(&x.qd, &cal.r[k], &cal.h[k]).unwrap();
    }
    let th = VelocityThresholds::calibrate(&data, &CalibrationOptions::default()).unwrap();
    let mut obs = MomentumObserver::new(observer_config()).unwrap();
    let mut hh = ModelTorque::new(&observer_config()).unwrap();
    let mut det = th.detector();
    let mut d = RuntimeDynamics::new(robot);
    let x = &cal.log[100];
    let r = obs.step(&mut d, &x.q, &x.qd, &x.tau, &[]).unwrap().clone();
    let h = hh.step(r.as_slice(), &x.qd, &x.tau, &[]).unwrap().to_vec();
    det.step(r.as_slice(), &x.qd, &h).unwrap();
    let mut hits = 0;
    let info = allocation_counter::measure(|| {
        for x in &cal.log[101..200] {
            let r = obs.step(&mut d, &x.q, &x.qd, &x.tau, &[]).unwrap();
            let h = hh.step(r.as_slice(), &x.qd, &x.tau, &[]).unwrap();
            hits += det.step(r.as_slice(), &x.qd, h).unwrap().iter().filter(|&&e| e).count();
        }
    });
    assert_eq!(info.count_total, 0);
    std::hint::black_box(hits);
}
