//! The fuzz loop of one target: mutate an input of the pool, run the target under
//! [`catch_unwind`], keep the input when its outcome's signature is new (feedback by outcome, on
//! stable Rust without instrumentation), and record each unique panic (by location and message)
//! with its input, minimized. A watchdog thread ends the process when one execution exceeds the
//! time limit, after saving the input that hangs.
//!
//! Everything but the clock is deterministic: the same corpus, seed and number of runs give the
//! same inputs and the same findings.

use std::cell::RefCell;
use std::collections::HashSet;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, Once};
use std::time::{Duration, Instant};

use crate::mutate::Mutator;
use crate::targets::{Target, signature};

/// How one target is fuzzed.
#[derive(Clone, Debug)]
pub struct Config {
    /// Executions (the seeds included).
    pub runs: u64,
    /// Seed of the mutator.
    pub seed: u64,
    /// Largest input, in bytes.
    pub max_len: usize,
    /// One execution longer than this is a hang.
    pub timeout: Duration,
    /// Where failing inputs are saved (`<dir>/<target>/`), if anywhere.
    pub artifacts: Option<PathBuf>,
    /// Executions spent minimizing each new failure.
    pub minimize: u64,
    /// Largest pool of inputs (seeds and inputs with new signatures).
    pub pool: usize,
    /// Print the executions so far to stderr at this interval, if at all.
    pub progress: Option<Duration>,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            runs: 10_000,
            seed: 1,
            max_len: 64 * 1024,
            timeout: Duration::from_secs(5),
            artifacts: None,
            minimize: 2_000,
            pool: 512,
            progress: None,
        }
    }
}

/// One unique failure.
#[derive(Clone, Debug)]
pub struct Failure {
    /// The panic's location and message.
    pub message: String,
    /// The (minimized) input.
    pub input: Vec<u8>,
    /// Where the input was saved.
    pub saved: Option<PathBuf>,
}

/// How many signatures a [`Report`] lists.
pub const KEPT_SIGNATURES: usize = 10_000;

/// What a run found.
#[derive(Clone, Debug)]
pub struct Report {
    /// The target.
    pub target: &'static str,
    /// Executions, the minimization's included.
    pub execs: u64,
    /// Unique failures.
    pub failures: Vec<Failure>,
    /// Wall time.
    pub elapsed: Duration,
    /// Seeds.
    pub seeds: usize,
    /// How many distinct outcome signatures were seen.
    pub outcomes: usize,
    /// The first [`KEPT_SIGNATURES`] distinct signatures seen, sorted.
    pub signatures: Vec<String>,
    /// Pool size at the end.
    pub pool: usize,
    /// The longest execution.
    pub slowest: Duration,
}

thread_local! {
    /// Whether this thread is inside [`execute`], and the last panic it had there.
    static CAUGHT: RefCell<Option<Option<String>>> = const { RefCell::new(None) };
}

/// Installs (once) a panic hook that records panics inside [`execute`] instead of printing them,
/// and forwards the others to the previous hook.
fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let inside = CAUGHT.with(|c| c.borrow().is_some());
            if !inside {
                return previous(info);
            }
            let payload = info.payload();
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "(non-string panic payload)".into());
            let location = info.location().map_or_else(|| "?".into(), |l| format!("{}:{}", l.file(), l.line()));
            CAUGHT.with(|c| *c.borrow_mut() = Some(Some(format!("panicked at {location}: {message}"))));
        }));
    });
}

/// Runs `target` on `input`: its signature, or the panic's message.
pub fn execute(target: &Target, input: &[u8]) -> Result<String, String> {
    install_hook();
    CAUGHT.with(|c| *c.borrow_mut() = Some(None));
    let result = catch_unwind(AssertUnwindSafe(|| (target.run)(input)));
    let caught = CAUGHT.with(|c| c.borrow_mut().take()).flatten();
    result.map_err(|_| caught.unwrap_or_else(|| "panicked".into()))
}

/// The key that makes a failure unique: its location and message, values blanked.
fn failure_key(message: &str) -> String {
    signature(message)
}

fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
}

/// The execution being timed, for the watchdog.
struct Watch {
    /// Milliseconds since `start` when the current execution began, plus one (0: none).
    began: AtomicU64,
    input: Mutex<Vec<u8>>,
    done: AtomicBool,
    start: Instant,
}

/// Saves `input` as `<dir>/<target>/<kind>-<hash>.bin`.
pub fn save(dir: &Path, target: &str, kind: &str, input: &[u8]) -> Option<PathBuf> {
    let dir = dir.join(target);
    std::fs::create_dir_all(&dir).ok()?;
    let path = dir.join(format!("{kind}-{:016x}.bin", fnv(input)));
    std::fs::write(&path, input).ok()?;
    Some(path)
}

/// Ends the process (exit code 3) when an execution exceeds `timeout`, after saving its input.
fn watchdog(watch: Arc<Watch>, target: &'static str, timeout: Duration, artifacts: Option<PathBuf>) {
    std::thread::spawn(move || {
        while !watch.done.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
            let began = watch.began.load(Ordering::Relaxed);
            let now = watch.start.elapsed().as_millis() as u64 + 1;
            if began != 0 && now.saturating_sub(began) > timeout.as_millis() as u64 {
                let input = watch.input.lock().map(|i| i.clone()).unwrap_or_default();
                let saved = artifacts.as_deref().and_then(|d| save(d, target, "hang", &input));
                eprintln!(
                    "{target}: an execution took more than {timeout:?} (a hang); input of {} bytes{}",
                    input.len(),
                    saved.map_or_else(String::new, |p| format!(" saved to {}", p.display()))
                );
                std::process::exit(3);
            }
        }
    });
}

/// Removes chunks of `input` while the target still fails with the same key, within `budget`
/// executions; returns the smallest input found and the executions spent.
pub fn minimize(target: &Target, input: &[u8], key: &str, budget: u64) -> (Vec<u8>, u64) {
    let mut best = input.to_vec();
    let mut spent = 0;
    let mut chunk = best.len().div_ceil(2).max(1);
    while spent < budget {
        let mut at = 0;
        let mut shrunk = false;
        while at < best.len() && spent < budget {
            let mut candidate = best[..at].to_vec();
            candidate.extend_from_slice(&best[(at + chunk).min(best.len())..]);
            spent += 1;
            match execute(target, &candidate) {
                Err(m) if failure_key(&m) == key => {
                    best = candidate;
                    shrunk = true;
                }
                _ => at += chunk,
            }
        }
        if chunk == 1 && !shrunk {
            break;
        }
        chunk = (chunk / 2).max(1);
    }
    (best, spent)
}

/// Fuzzes `target` from `seeds` as `cfg` says.
pub fn fuzz(target: &'static Target, seeds: Vec<Vec<u8>>, cfg: &Config) -> Report {
    let started = Instant::now();
    let watch = Arc::new(Watch {
        began: AtomicU64::new(0),
        input: Mutex::new(Vec::new()),
        done: AtomicBool::new(false),
        start: started,
    });
    watchdog(Arc::clone(&watch), target.name, cfg.timeout, cfg.artifacts.clone());
    let mut mutator = Mutator::new(cfg.seed, target.dictionary, cfg.max_len);
    let seeds: Vec<Vec<u8>> = if seeds.is_empty() { vec![Vec::new()] } else { seeds };
    let n_seeds = seeds.len();
    let mut pool = seeds.clone();
    // Hashes of the signatures, so that the memory stays small however many there are.
    let mut seen: HashSet<u64> = HashSet::new();
    let mut kept: Vec<String> = Vec::new();
    let mut keys: HashSet<String> = HashSet::new();
    let mut failures = Vec::new();
    let mut slowest = Duration::ZERO;
    let mut execs = 0u64;
    let mut run = |input: Vec<u8>, execs: &mut u64, pool: &mut Vec<Vec<u8>>, mutator: &mut Mutator| {
        if let Ok(mut slot) = watch.input.lock() {
            slot.clear();
            slot.extend_from_slice(&input);
        }
        let t0 = Instant::now();
        watch.began.store(watch.start.elapsed().as_millis() as u64 + 1, Ordering::Relaxed);
        let outcome = execute(target, &input);
        watch.began.store(0, Ordering::Relaxed);
        slowest = slowest.max(t0.elapsed());
        *execs += 1;
        match outcome {
            Ok(sig) => {
                let new = seen.insert(fnv(sig.as_bytes()));
                if new && kept.len() < KEPT_SIGNATURES {
                    kept.push(sig);
                }
                if new && *execs > n_seeds as u64 {
                    if pool.len() < cfg.pool {
                        pool.push(input);
                    } else {
                        let i = n_seeds + mutator.below(pool.len() - n_seeds);
                        pool[i] = input;
                    }
                }
            }
            Err(message) => {
                let key = failure_key(&message);
                if keys.insert(key.clone()) {
                    let (small, spent) = minimize(target, &input, &key, cfg.minimize);
                    *execs += spent;
                    let saved = cfg.artifacts.as_deref().and_then(|d| save(d, target.name, "crash", &small));
                    failures.push(Failure { message, input: small, saved });
                }
            }
        }
    };
    for s in seeds {
        run(s, &mut execs, &mut pool, &mut mutator);
    }
    let mut shown = Instant::now();
    while execs < cfg.runs {
        if let Some(every) = cfg.progress.filter(|e| execs.is_multiple_of(1024) && shown.elapsed() >= *e) {
            shown += every;
            let secs = started.elapsed().as_secs_f64();
            eprintln!("{}: {execs} executions in {secs:.0} s", target.name);
        }
        let base = pool[mutator.below(pool.len())].clone();
        let input = mutator.mutate(&base, &pool);
        run(input, &mut execs, &mut pool, &mut mutator);
    }
    watch.done.store(true, Ordering::Relaxed);
    Report {
        target: target.name,
        execs,
        failures,
        elapsed: started.elapsed(),
        seeds: n_seeds,
        outcomes: seen.len(),
        signatures: {
            kept.sort();
            kept
        },
        pool: pool.len(),
        slowest,
    }
}

/// The files of `dir`, sorted by name (none when it does not exist).
pub fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    paths.sort();
    paths.into_iter().filter_map(|p| std::fs::read(&p).ok().map(|b| (p, b))).collect()
}

/// The checked-in corpus of `target` (`fuzz/corpus/<target>/`).
pub fn corpus(target: &str) -> Vec<Vec<u8>> {
    files(&crate::root().join("corpus").join(target)).into_iter().map(|(_, b)| b).collect()
}

/// An input as text for messages: escaped, cut to `max` characters.
pub fn preview(input: &[u8], max: usize) -> String {
    let s: String = String::from_utf8_lossy(input).escape_debug().collect();
    if s.chars().count() > max { format!("{}…", s.chars().take(max).collect::<String>()) } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Panics on any input that holds `!!`, like a reader with a bug.
    fn buggy(bytes: &[u8]) -> String {
        if bytes.windows(2).any(|w| w == b"!!") {
            panic!("a bug at byte {}", bytes.len());
        }
        format!("ok {}", bytes.len().min(3))
    }

    const BUGGY: Target = Target { name: "buggy", what: "a reader with a bug", run: buggy, dictionary: &["!"] };

    #[test]
    fn a_panic_is_caught_with_its_location_and_message() {
        assert_eq!(execute(&BUGGY, b"abc"), Ok("ok 3".into()));
        let e = execute(&BUGGY, b"a!!b").unwrap_err();
        assert!(e.starts_with("panicked at ") && e.contains("engine.rs:"), "{e}");
        assert!(e.ends_with(": a bug at byte 4"), "{e}");
    }

    #[test]
    fn a_failure_is_found_minimized_and_saved() {
        static TARGET: Target = BUGGY;
        let dir = std::env::temp_dir().join(format!("resgen-fuzz-engine-{}", std::process::id()));
        let cfg = Config { runs: 5_000, artifacts: Some(dir.clone()), ..Config::default() };
        let report = fuzz(&TARGET, vec![b"a seed without the bug".to_vec()], &cfg);
        assert_eq!(report.failures.len(), 1, "one unique failure: {:?}", report.failures);
        let f = &report.failures[0];
        assert_eq!(f.input, b"!!", "minimized");
        let saved = f.saved.as_ref().expect("saved");
        assert_eq!(std::fs::read(saved).expect("the saved input"), b"!!");
        assert!(saved.starts_with(dir.join("buggy")));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_minimizer_keeps_the_failure() {
        let input = b"xxxxxxxx!!yyyyyyyy";
        let key = failure_key(&execute(&BUGGY, input).unwrap_err());
        let (small, spent) = minimize(&BUGGY, input, &key, 500);
        assert_eq!(small, b"!!");
        assert!(spent <= 500);
    }
}
