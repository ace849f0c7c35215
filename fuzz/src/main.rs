//! `resgen-fuzz`: fuzz one target or all of them, or replay inputs.
//!
//! A supervisor runs the fuzzing in a child process. When the child dies without reporting (an
//! abort, such as a stack overflow, which `catch_unwind` cannot catch), the supervisor runs the
//! target again with the same seed, the child writing every input to
//! `fuzz/artifacts/<target>/current.bin` before running it, and keeps the last one as the crash.
//! Exit codes: 0 no failure, 1 failures, 2 usage, 3 a hang.
//!
//! `resgen-fuzz --target urdf --execs 1000000` (or the target as the first argument, `all` for every
//! target); `resgen-fuzz list`; `resgen-fuzz replay TARGET FILES...`.

use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Duration;

use clap::{Parser, Subcommand};
use resgen_fuzz::engine::{self, Config, Report};
use resgen_fuzz::targets::{TARGETS, Target, target};

#[derive(Parser)]
#[command(name = "resgen-fuzz", about = "Fuzz resgen's readers (stable Rust, seeded, reproducible)")]
struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// A target (see `list`) or `all`.
    target: Option<String>,
    /// The same as the positional target.
    #[arg(long = "target", value_name = "TARGET", conflicts_with = "target")]
    target_opt: Option<String>,
    /// Executions per target.
    #[arg(long = "execs", alias = "runs", default_value_t = 100_000)]
    runs: u64,
    /// Seed of the mutator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Largest input, bytes.
    #[arg(long, default_value_t = 64 * 1024)]
    max_len: usize,
    /// An execution longer than this (seconds) is a hang.
    #[arg(long, default_value_t = 5.0)]
    timeout: f64,
    /// Stack of the fuzzing thread, KiB. Smaller than a main thread's 8 MiB, so that a recursion
    /// that grows with the input overflows it within the input size limit.
    #[arg(long, default_value_t = 512)]
    stack_kib: usize,
    /// Run in this process (no supervisor).
    #[arg(long)]
    no_fork: bool,
    /// Print every outcome signature seen (to check the feedback).
    #[arg(long)]
    show_outcomes: bool,
    /// Internal: the supervised child.
    #[arg(long, hide = true)]
    child: bool,
    /// Internal: write each input to artifacts/<target>/current.bin before running it.
    #[arg(long, hide = true)]
    trace: bool,
}

#[derive(Subcommand)]
enum Cmd {
    /// The targets.
    List,
    /// Runs a target on the given files and reports each outcome.
    Replay {
        /// The target.
        target: String,
        /// Input files.
        files: Vec<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match &cli.command {
        Some(Cmd::List) => {
            for t in TARGETS {
                println!("{:<14} {}", t.name, t.what);
            }
            return ExitCode::SUCCESS;
        }
        Some(Cmd::Replay { target: name, files }) => return replay(name, files),
        None => {}
    }
    let Some(name) = cli.target.as_deref().or(cli.target_opt.as_deref()) else {
        eprintln!("error: give a target (resgen-fuzz list) or all");
        return ExitCode::from(2);
    };
    let targets: Vec<&'static Target> = if name == "all" {
        TARGETS.iter().collect()
    } else if let Some(t) = target(name) {
        vec![t]
    } else {
        eprintln!("error: unknown target `{name}`; the targets are all, {}", names());
        return ExitCode::from(2);
    };
    if !cli.timeout.is_finite() || cli.timeout <= 0.0 {
        eprintln!("error: --timeout must be a positive number of seconds");
        return ExitCode::from(2);
    }
    if cli.child || cli.no_fork {
        return fuzz_here(&cli, &targets);
    }
    supervise(&cli, &targets)
}

fn names() -> String {
    TARGETS.iter().map(|t| t.name).collect::<Vec<_>>().join(", ")
}

fn config(cli: &Cli) -> Config {
    Config {
        runs: cli.runs,
        seed: cli.seed,
        max_len: cli.max_len,
        timeout: Duration::from_secs_f64(cli.timeout),
        artifacts: Some(resgen_fuzz::root().join("artifacts")),
        progress: Some(Duration::from_secs(60)),
        ..Config::default()
    }
}

/// This process's peak resident memory (`VmHWM` of `/proc/self/status`, Linux only).
fn peak_memory() -> Option<String> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.trim_start_matches("VmHWM:").trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(format!(", peak memory {:.0} MiB", kib as f64 / 1024.0))
}

fn print_report(r: &Report) {
    let secs = r.elapsed.as_secs_f64();
    println!(
        "{}: {} executions in {:.1} s ({:.0}/s), {} unique failures; {} seeds, {} outcomes, pool {}, slowest {:.1} ms{}",
        r.target,
        r.execs,
        secs,
        r.execs as f64 / secs.max(1e-9),
        r.failures.len(),
        r.seeds,
        r.outcomes,
        r.pool,
        r.slowest.as_secs_f64() * 1e3,
        peak_memory().unwrap_or_default()
    );
    for f in &r.failures {
        println!("  {}", f.message.lines().next().unwrap_or_default());
        println!("    input ({} bytes): {}", f.input.len(), engine::preview(&f.input, 200));
        if let Some(p) = &f.saved {
            println!("    saved to {}", p.display());
        }
    }
}

/// Fuzzes in this process; with `--trace` every input is written out first (see the module docs).
fn fuzz_here(cli: &Cli, targets: &[&'static Target]) -> ExitCode {
    let mut failed = false;
    for &t in targets {
        println!("== {}", t.name);
        let cfg = config(cli);
        let trace = cli.trace;
        let run = move || if trace { traced(t, &cfg) } else { engine::fuzz(t, engine::corpus(t.name), &cfg) };
        let thread = std::thread::Builder::new().name(format!("fuzz {}", t.name)).stack_size(cli.stack_kib * 1024);
        let report = match thread.spawn(run).map(|h| h.join()) {
            Ok(Ok(report)) => report,
            _ => {
                eprintln!("error: the fuzzing thread of {} could not run", t.name);
                return ExitCode::from(2);
            }
        };
        print_report(&report);
        if cli.show_outcomes {
            for s in &report.signatures {
                println!("  outcome: {s}");
            }
        }
        failed |= !report.failures.is_empty();
    }
    if failed { ExitCode::from(1) } else { ExitCode::SUCCESS }
}

/// The same run as [`engine::fuzz`], each input written to `current.bin` before it runs.
fn traced(t: &'static Target, cfg: &Config) -> Report {
    static TRACED: std::sync::OnceLock<&'static Target> = std::sync::OnceLock::new();
    fn run(bytes: &[u8]) -> String {
        let t = TRACED.get().expect("set before the run");
        let dir = resgen_fuzz::root().join("artifacts").join(t.name);
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::write(dir.join("current.bin"), bytes);
        (t.run)(bytes)
    }
    let _ = TRACED.set(t);
    let wrapped: &'static Target =
        Box::leak(Box::new(Target { name: t.name, what: t.what, run, dictionary: t.dictionary }));
    engine::fuzz(wrapped, engine::corpus(t.name), cfg)
}

/// Runs each target in a child process and finds the input of a crash that kills it.
fn supervise(cli: &Cli, targets: &[&'static Target]) -> ExitCode {
    let Ok(exe) = std::env::current_exe() else {
        eprintln!("error: cannot find this program's path; use --no-fork");
        return ExitCode::from(2);
    };
    let mut code = 0u8;
    for t in targets {
        let args = |trace: bool| {
            let mut a = vec![
                t.name.to_string(),
                "--child".into(),
                format!("--execs={}", cli.runs),
                format!("--seed={}", cli.seed),
                format!("--max-len={}", cli.max_len),
                format!("--timeout={}", cli.timeout),
                format!("--stack-kib={}", cli.stack_kib),
            ];
            if trace {
                a.push("--trace".into());
            }
            a
        };
        let status = Command::new(&exe).args(args(false)).status();
        match status.as_ref().ok().and_then(|s| s.code()) {
            Some(0) => {}
            Some(c @ (1 | 3)) => code = code.max(c as u8),
            _ => {
                eprintln!("{}: the process died ({status:?}); running again to find the input", t.name);
                let _ = Command::new(&exe).args(args(true)).status();
                let current = resgen_fuzz::root().join("artifacts").join(t.name).join("current.bin");
                match std::fs::read(&current) {
                    Ok(input) => {
                        let saved = engine::save(&resgen_fuzz::root().join("artifacts"), t.name, "abort", &input);
                        let _ = std::fs::remove_file(&current);
                        println!(
                            "{}: the process dies on an input of {} bytes: {}\n    saved to {}",
                            t.name,
                            input.len(),
                            engine::preview(&input, 200),
                            saved.map_or_else(|| "(not saved)".into(), |p| p.display().to_string())
                        );
                    }
                    Err(e) => println!("{}: the input could not be found ({e})", t.name),
                }
                code = code.max(1);
            }
        }
    }
    ExitCode::from(code)
}

/// Runs `name` on each file.
fn replay(name: &str, files: &[PathBuf]) -> ExitCode {
    let Some(t) = target(name) else {
        eprintln!("error: unknown target `{name}`; the targets are {}", names());
        return ExitCode::from(2);
    };
    let mut failed = false;
    for f in files {
        match std::fs::read(f) {
            Ok(input) => match engine::execute(t, &input) {
                Ok(sig) => println!("{}: ok: {sig}", f.display()),
                Err(m) => {
                    println!("{}: FAILED: {m}", f.display());
                    failed = true;
                }
            },
            Err(e) => {
                eprintln!("error: {}: {e}", f.display());
                return ExitCode::from(2);
            }
        }
    }
    if failed { ExitCode::from(1) } else { ExitCode::SUCCESS }
}
