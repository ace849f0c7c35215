//! Generation at scale: time, peak memory and output size of `resgen_codegen::generate` for one
//! synthetic serial chain of `n` DoF (`random_tree(n, 7, chain: 1.0, oblique axes)`), per stage
//! (derivation, then emission), printed as one markdown table row. Run one process per size so
//! that each peak is its own:
//!
//! ```sh
//! cargo build --release -p resgen-benches --bin generate_scale
//! for n in 10 20 30 50 100; do /usr/bin/time -v target/release/generate_scale $n 2>&1 | grep -E '^\||Maximum resident'; done
//! ```
//!
//! The peak resident set of each stage is read from `/proc/self/status` (`VmHWM`), reset between
//! stages through `/proc/self/clear_refs` (Linux); elsewhere the columns are empty.

use std::time::Instant;

use resgen_benches::serial_chain;
use resgen_codegen::emit::krate::{Mode, lib_rs};
use resgen_codegen::estimate::estimate;
use resgen_codegen::model::{Selection, derive};

/// Peak resident set size of this process (MB), if the platform reports it.
fn peak_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Resets the peak resident set size to the current one (Linux ≥ 4.0).
fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn mb(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.0}"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = match args.first().map(|a| a.parse()) {
        Some(Ok(n)) => n,
        _ => {
            eprintln!("usage: generate_scale N [--header]");
            std::process::exit(2);
        }
    };
    if args.iter().any(|a| a == "--header") {
        println!(
            "| DoF | graph nodes | derive (s) | derive peak (MB) | generate (s) | generate peak (MB) | lib.rs (MB) | lib.rs lines | estimate (MB) |"
        );
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    }
    let robot = serial_chain(n, true);
    reset_peak();
    let start = Instant::now();
    let d = derive(&robot, Selection::default());
    let derive_s = start.elapsed().as_secs_f64();
    let derive_peak = peak_mb();
    let nodes = d.graph.len();
    reset_peak();
    let start = Instant::now();
    let src = match lib_rs(&robot, &d, "<sample_models>", Mode::Crate) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let emit_s = start.elapsed().as_secs_f64();
    let emit_peak = peak_mb();
    let bytes = src.lib_rs.len();
    println!(
        "| {n} | {nodes} | {derive_s:.2} | {} | {emit_s:.2} | {} | {:.1} | {} | {:.1} |",
        mb(derive_peak),
        mb(emit_peak),
        bytes as f64 / 1e6,
        src.lib_rs.lines().count(),
        estimate(&robot).lib_rs_bytes as f64 / 1e6,
    );
}
