//! A short fuzz run of every target (a few thousand executions each, seconds in a release build),
//! and a replay of the checked-in corpus, which holds the minimized inputs of past findings: every
//! input must be handled without a panic. Long campaigns are run with the binary (README.md,
//! "Fuzzing").

use std::time::Duration;

use resgen_fuzz::engine::{self, Config};
use resgen_fuzz::targets::TARGETS;

/// Executions per target of the smoke run.
const SMOKE_EXECS: u64 = 3_000;

#[test]
fn every_target_has_a_corpus() {
    for t in TARGETS {
        assert!(!engine::corpus(t.name).is_empty(), "fuzz/corpus/{}/ is empty", t.name);
    }
}

#[test]
fn the_corpus_is_handled_without_a_panic() {
    let mut failed = Vec::new();
    for t in TARGETS {
        for (path, input) in engine::files(&resgen_fuzz::root().join("corpus").join(t.name)) {
            if let Err(message) = engine::execute(t, &input) {
                failed.push(format!("{}: {message}", path.display()));
            }
        }
    }
    assert!(failed.is_empty(), "corpus inputs that fail:\n{}", failed.join("\n"));
}

#[test]
fn a_short_run_of_every_target_finds_nothing() {
    let findings = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-findings");
    let cfg = Config {
        runs: SMOKE_EXECS,
        seed: 1,
        timeout: Duration::from_secs(60),
        artifacts: Some(findings),
        ..Config::default()
    };
    let mut failed = Vec::new();
    for t in TARGETS {
        let report = engine::fuzz(t, engine::corpus(t.name), &cfg);
        assert!(report.execs >= SMOKE_EXECS, "{}: {} executions", t.name, report.execs);
        for f in report.failures {
            let saved = f.saved.map_or_else(String::new, |p| format!(" (saved to {})", p.display()));
            failed.push(format!("{}: {}{saved}\n  input: {}", t.name, f.message, engine::preview(&f.input, 300)));
        }
    }
    assert!(failed.is_empty(), "findings:\n{}", failed.join("\n"));
}
