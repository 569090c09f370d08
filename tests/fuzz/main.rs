//! Hostile-input fuzzing of every path that takes outside input.
//!
//! One test per target. Each runs `DARLING_FUZZ_CASES` proptest cases
//! (default 2,000; `scripts/fuzz.sh` runs 100,000) from a fixed seed
//! (`DARLING_FUZZ_SEED` overrides it), so a run can be repeated exactly.
//! A watchdog aborts the process, printing the input, if any one case runs
//! longer than `DARLING_FUZZ_CASE_LIMIT_S` seconds (default 10, 60 in debug
//! builds): a hang is a failure, never a stuck CI job. Each test prints its
//! case count and time.
//!
//! The properties, per target: no panic, no hang, every rejection carries a
//! non-empty reason that names the offending field or argument, and nothing
//! rejected changes what was learned (compared bit for bit).

mod csv;
mod generators;
mod outcome;
mod params;
mod params_file;
mod query;
mod ros_args;
mod snapshot;
mod state_file;
mod urdf;

use std::fmt::Debug;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use proptest::strategy::Strategy;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

/// Cases per target: `DARLING_FUZZ_CASES`, else 2,000.
fn cases() -> u32 {
    env_or("DARLING_FUZZ_CASES", 2_000)
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v:?} is not a valid number")),
        Err(_) => default,
    }
}

/// A fixed seed per target (FNV-1a of its name) unless `DARLING_FUZZ_SEED` is set.
fn seed(target: &str) -> u64 {
    env_or(
        "DARLING_FUZZ_SEED",
        target.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
        }),
    )
}

/// Longest a case may run before it counts as a hang: an alias bomb takes
/// the YAML parser up to 0.6 s to refuse in release builds and about ten
/// times that unoptimised, on a busy machine.
const DEFAULT_CASE_LIMIT_S: f64 = if cfg!(debug_assertions) { 60.0 } else { 10.0 };

/// The case being run, for the watchdog.
struct Running {
    started: Instant,
    input: String,
}

/// Runs `body` on `cases()` inputs drawn from `strategy`, under a watchdog.
pub fn fuzz<S>(target: &str, strategy: S, body: impl Fn(S::Value) -> Result<(), TestCaseError>)
where
    S: Strategy,
    S::Value: Debug,
{
    let cases = cases();
    let seed = seed(target);
    let limit = Duration::from_secs_f64(env_or("DARLING_FUZZ_CASE_LIMIT_S", DEFAULT_CASE_LIMIT_S));
    let mut config = Config::with_cases(cases);
    config.failure_persistence = None;
    config.rng_seed = RngSeed::Fixed(seed);
    config.max_shrink_iters = 4_096;
    let mut runner = TestRunner::new(config);

    let current: Arc<Mutex<Option<Running>>> = Arc::new(Mutex::new(None));
    let done = Arc::new(AtomicBool::new(false));
    let watchdog = {
        let (current, done, target) = (Arc::clone(&current), Arc::clone(&done), target.to_owned());
        std::thread::spawn(move || {
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(100));
                let guard = current.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(r) = guard.as_ref()
                    && r.started.elapsed() > limit
                {
                    eprintln!(
                        "fuzz {target}: a case ran longer than {limit:?} (hang); input:\n{}",
                        r.input
                    );
                    std::process::abort();
                }
            }
        })
    };

    let run = AtomicU64::new(0);
    let slowest = Mutex::new(Duration::ZERO);
    let start = Instant::now();
    let result = runner.run(&strategy, |value| {
        run.fetch_add(1, Ordering::Relaxed);
        let input = shown(&value);
        *current.lock().unwrap_or_else(|e| e.into_inner()) = Some(Running {
            started: Instant::now(),
            input,
        });
        let t = Instant::now();
        let outcome = body(value);
        let took = t.elapsed();
        *current.lock().unwrap_or_else(|e| e.into_inner()) = None;
        let mut s = slowest.lock().unwrap_or_else(|e| e.into_inner());
        *s = (*s).max(took);
        outcome
    });
    done.store(true, Ordering::Relaxed);
    let _ = watchdog.join();
    let elapsed = start.elapsed();
    let n = run.load(Ordering::Relaxed);
    eprintln!(
        "fuzz {target}: {n} cases in {:.1} s ({:.0} us/case, slowest {:.1} ms), seed {seed}",
        elapsed.as_secs_f64(),
        elapsed.as_secs_f64() * 1e6 / n.max(1) as f64,
        slowest.lock().unwrap_or_else(|e| e.into_inner()).as_secs_f64() * 1e3,
    );
    if let Err(e) = result {
        panic!("fuzz {target} (seed {seed}): {e}");
    }
    assert!(
        n >= u64::from(cases),
        "fuzz {target}: only {n} of {cases} cases ran"
    );
}

/// The input as the watchdog prints it: its Debug form, cut to 4,000 characters.
fn shown(value: &impl Debug) -> String {
    // Formatting a megabyte-long input for every case would dominate the run;
    // the watchdog only needs enough to reproduce it by eye.
    struct Cut(String, usize);
    impl std::fmt::Write for Cut {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            if self.0.len() + s.len() > self.1 {
                let room = self.1.saturating_sub(self.0.len());
                let end = (0..=room.min(s.len()))
                    .rev()
                    .find(|&i| s.is_char_boundary(i))
                    .unwrap_or(0);
                self.0.push_str(&s[..end]);
                return Err(std::fmt::Error);
            }
            self.0.push_str(s);
            Ok(())
        }
    }
    let mut cut = Cut(String::new(), 4_000);
    let _ = std::fmt::write(&mut cut, format_args!("{value:?}"));
    cut.0
}

/// Fails the case with `msg` unless `cond` holds (like `prop_assert!`, usable in helpers).
pub fn check(cond: bool, msg: impl FnOnce() -> String) -> Result<(), TestCaseError> {
    if cond {
        Ok(())
    } else {
        Err(TestCaseError::fail(msg()))
    }
}

/// A rejection reason must be non-empty and name the field (one of `names`).
pub fn check_reason(reason: &str, names: &[&str]) -> Result<(), TestCaseError> {
    check(!reason.trim().is_empty(), || "empty rejection reason".into())?;
    check(names.iter().any(|n| reason.contains(n)), || {
        format!("reason {:?} names none of {names:?}", cut(reason))
    })
}

/// At most 300 characters of `s`, for failure messages.
pub fn cut(s: &str) -> String {
    s.chars().take(300).collect()
}
