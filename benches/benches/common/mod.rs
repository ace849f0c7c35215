//! The harness shared by the criterion benches: per-call timing over a cycled set of states, and
//! reading criterion's estimates back for the summary tables.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use criterion::{BenchmarkGroup, BenchmarkId, measurement::WallTime};

/// Times `f` per call, cycling through `states` (a power-of-two number of them: the index is
/// `i & (len − 1)`).
pub fn bench<S, T>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    side: &str,
    name: &str,
    states: &[S],
    mut f: impl FnMut(&S) -> T,
) {
    assert!(states.len().is_power_of_two(), "{} states", states.len());
    let mask = states.len() - 1;
    group.bench_function(BenchmarkId::new(side, name), |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for i in 0..iters {
                let s = &states[i as usize & mask];
                black_box(f(black_box(s)));
            }
            start.elapsed()
        })
    });
}

/// Criterion's output directory, resolved as criterion does by default (`$CRITERION_HOME`, else
/// `$CARGO_TARGET_DIR/criterion`, else the workspace's `target/criterion`).
pub fn output_directory() -> PathBuf {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return PathBuf::from(home);
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| resgen_benches::workspace_root().join("target"));
    target.join("criterion")
}

/// Criterion's per-call estimate (slope of the linear sampling, else the mean) of benchmark
/// `group/side/name`, in ns.
pub fn estimate(dir: &Path, group: &str, side: &str, name: &str) -> Option<f64> {
    // Criterion turns the characters that paths cannot hold into '_' (spaces stay).
    let name: String = name.chars().map(|c| if r#"?"/\*<>:|^"#.contains(c) { '_' } else { c }).collect();
    let path = dir.join(group).join(side).join(name).join("new").join("estimates.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    v["slope"]["point_estimate"].as_f64().or_else(|| v["mean"]["point_estimate"].as_f64())
}

/// Prints the summary table: one row per `(label, generated benchmark, runtime benchmark)` with
/// both estimates and their ratio.
pub fn print_summary(dir: &Path, group: &str, rows: &[(&str, &str, &str)]) {
    let fmt = |x: Option<f64>| x.map_or("–".to_string(), |v| format!("{v:.1}"));
    println!("\n| function | generated (ns) | runtime (ns) | runtime / generated |");
    println!("|---|---:|---:|---:|");
    for (label, gen_name, rt_name) in rows {
        let (g, r) = (estimate(dir, group, "generated", gen_name), estimate(dir, group, "runtime", rt_name));
        let ratio = match (g, r) {
            (Some(g), Some(r)) => format!("{:.1}×", r / g),
            _ => "–".into(),
        };
        println!("| {label}: `{gen_name}` vs `{rt_name}` | {} | {} | {ratio} |", fmt(g), fmt(r));
    }
}
