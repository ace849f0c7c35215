//! Thresholds files: exact round trip, and malformed files named with their field.

use super::synthetic::*;
use super::*;

fn temp_path(tag: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("resgen-velocity-thresholds-{}-{tag}.json", std::process::id()))
}

#[test]
fn save_load_round_trip_is_exact() {
    let th = synthetic_thresholds();
    let path = temp_path("roundtrip");
    calibration::write(&th, &path).unwrap();
    let back = calibration::read(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    assert_eq!(back, th);
    let text = calibration::to_json_string(&th).unwrap();
    assert_eq!(calibration::parse(&text, "mem").unwrap(), th);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "resgen-velocity-thresholds");
    assert_eq!(v["version"], 1);
    assert_eq!(v["discretization"], "exact");
}

#[test]
fn malformed_files_name_the_file_and_the_field() {
    let th = synthetic_thresholds();
    let good: serde_json::Value = serde_json::from_str(&calibration::to_json_string(&th).unwrap()).unwrap();
    let path = temp_path("malformed");
    let file = path.display().to_string();
    let check = |text: String, field: &str, words: &str| {
        std::fs::write(&path, text).unwrap();
        let e = calibration::read(&path).unwrap_err();
        let msg = e.to_string();
        match &e {
            CalibrationFileError::Field { file: f, field: got, .. } => {
                assert_eq!((f.as_str(), got.as_str()), (file.as_str(), field), "{msg}")
            }
            other => panic!("expected a field error for {field}, got {other:?}"),
        }
        assert!(msg.contains(&file) && msg.contains(field) && msg.contains(words), "{msg}");
    };
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        f(&mut v);
        serde_json::to_string_pretty(&v).unwrap()
    };
    check(edit(&|v| drop(v["joints"][1].as_object_mut().unwrap().remove("gamma"))), "joints[1].gamma", "missing");
    check(edit(&|v| v["joints"][0]["bins"][3]["upper"] = "abc".into()), "joints[0].bins[3].upper", "finite number");
    check(edit(&|v| v["joints"][0]["bins"][2]["lower"] = 1e3.into()), "joints[0].bins[2].lower", "exceeds upper");
    check(edit(&|v| v["joints"][1]["bins"][0]["samples"] = (-3).into()), "joints[1].bins[0].samples", "integer");
    check(edit(&|v| v["joints"][1]["bin_width"] = 0.0.into()), "joints[1].bin_width", "> 0");
    check(edit(&|v| v["joints"][0]["gain"] = serde_json::Value::Null), "joints[0].gain", "null");
    check(edit(&|v| v["joints"][0]["bins"] = serde_json::json!([])), "joints[0].bins", "empty");
    check(edit(&|v| v["joints"] = serde_json::json!([])), "joints", "empty");
    check(edit(&|v| v["dt"] = (-1.0).into()), "dt", "> 0");
    check(edit(&|v| v["joints"][0]["gamma_"] = 1.0.into()), "joints[0].gamma_", "unknown field");
    check(edit(&|v| v["version"] = 2.into()), "version", "unsupported version 2");
    check(edit(&|v| v["format"] = "other".into()), "format", "resgen-velocity-thresholds");
    check(edit(&|v| v["discretization"] = "rk4".into()), "discretization", "\"exact\" or \"euler\"");
    check(edit(&|v| drop(v.as_object_mut().unwrap().remove("dt"))), "dt", "missing");
    check("[1, 2]".into(), "", "expected an object");
    // Not JSON: line and column.
    std::fs::write(&path, "{\"format\": \"resgen-velocity-thresholds\",\n  \"version\": 1,,\n}").unwrap();
    let msg = calibration::read(&path).unwrap_err().to_string();
    assert!(msg.contains(&file) && msg.contains("line 2"), "{msg}");
    let _ = std::fs::remove_file(&path);
    // Missing file.
    let msg = calibration::read(&path).unwrap_err().to_string();
    assert!(msg.contains(&file), "{msg}");
}
