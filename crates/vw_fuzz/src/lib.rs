//! The loaders' fuzz driver, for property tests run by `cargo test` on the stable
//! toolchain (cargo-fuzz needs nightly).
//!
//! A target is a function from an input to `Result<(), E>`: `Ok` when the input loaded,
//! `Err` when the loader refused it with a message. The driver feeds it seed inputs
//! mutated at random (bit flips, interesting integers and numbers, deleted, inserted and
//! duplicated ranges, dictionary tokens, splices, truncation, arbitrary bytes) until its
//! budget is spent, and fails on the first panic or empty error message, saving the input
//! and printing it. Inputs that load are kept as bases for later mutations, so the driver
//! drifts towards inputs that pass validation and reach deeper code.
//!
//! An input has one or more *parts* (the files of a checkpoint, say); a mutation changes
//! one part, so a small manifest is mutated as often as a large weights file.
//!
//! Budget, from the environment (each target separately):
//! - `VW_FUZZ_CASES=N`: exactly N executions;
//! - otherwise `VW_FUZZ_SECS=S` (default 10): executions for S seconds;
//! - `VW_FUZZ_SEED=N` (default 0) changes the random stream (the same seed replays the
//!   same inputs);
//! - `VW_FUZZ_REPLAY=DIR` runs the target whose saved input `DIR` is on that input only;
//! - `VW_FUZZ_LOG=FILE` appends `target,executions,loaded,errors,seconds` per run.

mod mutate;
mod rng;

use std::cell::{Cell, RefCell};
use std::fmt::Display;
use std::io::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

pub use mutate::INTERESTING_NUMBERS;
use mutate::Mutator;
use rng::Rng;

/// The separator of parts in a flat input (an AFL input file, say).
pub const PART_SEPARATOR: &[u8] = b"\n--vw-fuzz-part--\n";

/// A single case that runs longer than this ends the run: a loader that takes that long on
/// a small input is stuck, or will be on a larger one.
const SLOW_CASE: Duration = Duration::from_secs(10);

/// Most inputs that loaded kept as bases.
const POOL_CAP: usize = 512;

/// Splits a flat input at [`PART_SEPARATOR`].
pub fn split_parts(data: &[u8]) -> Vec<Vec<u8>> {
    let mut parts = Vec::new();
    let mut rest = data;
    while let Some(at) = find(rest, PART_SEPARATOR) {
        parts.push(rest[..at].to_vec());
        rest = &rest[at + PART_SEPARATOR.len()..];
    }
    parts.push(rest.to_vec());
    parts
}

/// Joins parts with [`PART_SEPARATOR`] (the inverse of [`split_parts`]).
pub fn join_parts(parts: &[Vec<u8>]) -> Vec<u8> {
    parts.join(PART_SEPARATOR)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// How long a target runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// This many executions.
    Cases(u64),
    /// Executions for this long.
    Time(Duration),
}

impl Budget {
    /// `VW_FUZZ_CASES`, else `VW_FUZZ_SECS`, else 10 s. Panics on a malformed value (this
    /// runs inside a test, where a panic is the failure report).
    pub fn from_env() -> Self {
        if let Some(n) = env_number::<u64>("VW_FUZZ_CASES") {
            return Self::Cases(n);
        }
        let secs = env_number::<f64>("VW_FUZZ_SECS").unwrap_or(10.0);
        if !(secs.is_finite() && secs >= 0.0) {
            panic!("VW_FUZZ_SECS={secs}: must be a non-negative number of seconds");
        }
        Self::Time(Duration::from_secs_f64(secs))
    }

    fn done(&self, executions: u64, started: Instant) -> bool {
        match *self {
            Self::Cases(n) => executions >= n,
            Self::Time(t) => started.elapsed() >= t,
        }
    }
}

fn env_number<T: std::str::FromStr>(name: &str) -> Option<T> {
    let text = std::env::var(name).ok()?;
    match text.trim().parse() {
        Ok(v) => Some(v),
        Err(_) => panic!("{name}={text:?} is not a number"),
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    /// The target's name.
    pub target: String,
    /// Inputs run.
    pub executions: u64,
    /// Inputs that loaded.
    pub loaded: u64,
    /// Inputs refused with an error.
    pub errors: u64,
    /// Wall time.
    pub elapsed: Duration,
}

impl Display for Stats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "fuzz {}: {} executions ({} loaded, {} errors) in {:.1} s, 0 panics",
            self.target,
            self.executions,
            self.loaded,
            self.errors,
            self.elapsed.as_secs_f64()
        )
    }
}

/// A fuzz target's seeds and dictionary.
#[derive(Debug, Clone)]
pub struct Fuzz {
    name: String,
    seeds: Vec<Vec<Vec<u8>>>,
    dict: Vec<Vec<u8>>,
    budget: Budget,
}

impl Fuzz {
    /// A target named `name` (in reports and saved inputs) with multi-part `seeds`.
    pub fn new(name: &str, seeds: Vec<Vec<Vec<u8>>>) -> Self {
        assert!(!seeds.is_empty(), "fuzz target {name} needs a seed");
        Self {
            name: name.into(),
            seeds,
            dict: Vec::new(),
            budget: Budget::from_env(),
        }
    }

    /// A target whose inputs are one part each.
    pub fn single(name: &str, seeds: Vec<Vec<u8>>) -> Self {
        Self::new(name, seeds.into_iter().map(|s| vec![s]).collect())
    }

    /// Adds tokens (key names, keywords) that mutations insert.
    pub fn dict<T: AsRef<[u8]>>(mut self, tokens: &[T]) -> Self {
        self.dict.extend(tokens.iter().map(|t| t.as_ref().to_vec()));
        self
    }

    /// Adds the words of the seeds (identifiers of 3 or more characters: key names, enum
    /// values) to the dictionary, so mutations duplicate, misplace and swap them.
    pub fn seed_words(mut self) -> Self {
        let mut words: Vec<Vec<u8>> = Vec::new();
        for part in self.seeds.iter().flatten() {
            for word in part.split(|b| !(b.is_ascii_alphanumeric() || *b == b'_')) {
                let is_word = word.len() >= 3 && !word[0].is_ascii_digit();
                if is_word && words.len() < 400 && !words.iter().any(|w| w == word) {
                    words.push(word.to_vec());
                }
            }
        }
        self.dict.extend(words);
        self
    }

    /// Overrides the budget from the environment (tests of the driver itself).
    pub fn budget(mut self, budget: Budget) -> Self {
        self.budget = budget;
        self
    }

    /// Runs a one-part target until the budget is spent; see [`run`](Self::run).
    pub fn run_bytes<E: Display>(self, mut target: impl FnMut(&[u8]) -> Result<(), E>) -> Stats {
        self.run(|parts: &[Vec<u8>]| target(parts.first().map_or(&[][..], Vec::as_slice)))
    }

    /// Runs `target` on the seeds, then on mutated inputs until the budget is spent.
    /// Panics (failing the test) when the target panics or returns an empty error
    /// message; the input is saved and printed. An input that runs longer than 10 s is
    /// saved and printed by a watchdog, which then ends the process (a hang).
    pub fn run<E: Display>(self, mut target: impl FnMut(&[Vec<u8>]) -> Result<(), E>) -> Stats {
        if let Some(stats) = self.replay(&mut target) {
            return stats;
        }
        let seed = env_number::<u64>("VW_FUZZ_SEED").unwrap_or(0);
        install_quiet_hook();
        let current = Mutex::new(Current::default());
        let finished = AtomicBool::new(false);
        std::thread::scope(|scope| {
            scope.spawn(|| self.watchdog(&current, &finished, seed));
            // Set on the way out, panics included: the scope waits for the watchdog.
            let _done = Done(&finished);
            self.cases(seed, &current, &mut target)
        })
    }

    /// With `VW_FUZZ_REPLAY=DIR` (a saved input's directory, named after its target),
    /// runs this target on that input alone, uncaught, and prints the outcome.
    fn replay<E: Display>(
        &self,
        target: &mut impl FnMut(&[Vec<u8>]) -> Result<(), E>,
    ) -> Option<Stats> {
        let dir = PathBuf::from(std::env::var_os("VW_FUZZ_REPLAY")?);
        let name = dir.file_name()?.to_string_lossy().into_owned();
        if !name.starts_with(&format!("{}-", self.name)) {
            return None;
        }
        let flat = std::fs::read(dir.join("flat.bin"))
            .unwrap_or_else(|e| panic!("VW_FUZZ_REPLAY: {}: {e}", dir.display()));
        let started = Instant::now();
        let outcome = target(&split_parts(&flat));
        let loaded = u64::from(outcome.is_ok());
        match outcome {
            Ok(()) => eprintln!("replay {name}: loaded"),
            Err(e) => eprintln!("replay {name}: error: {e}"),
        }
        Some(Stats {
            target: self.name.clone(),
            executions: 1,
            loaded,
            errors: 1 - loaded,
            elapsed: started.elapsed(),
        })
    }

    fn cases<E: Display>(
        &self,
        seed: u64,
        current: &Mutex<Current>,
        target: &mut impl FnMut(&[Vec<u8>]) -> Result<(), E>,
    ) -> Stats {
        let mut rng = Rng::new(seed ^ rng::hash(self.name.as_bytes()));
        let mutator = Mutator::new(&self.dict, &self.seeds);
        let mut pool: Vec<Vec<Vec<u8>>> = Vec::new();
        let mut stats = Stats {
            target: self.name.clone(),
            executions: 0,
            loaded: 0,
            errors: 0,
            elapsed: Duration::ZERO,
        };
        let started = Instant::now();
        let n_seeds = self.seeds.len() as u64;
        while stats.executions < n_seeds || !self.budget.done(stats.executions, started) {
            let input = match self.seeds.get(stats.executions as usize) {
                Some(s) => s.clone(),
                None => {
                    let base = if !pool.is_empty() && rng.below(10) < 4 {
                        &pool[rng.below(pool.len())]
                    } else {
                        &self.seeds[rng.below(self.seeds.len())]
                    };
                    mutator.mutate(base, &mut rng)
                }
            };
            if let Ok(mut c) = current.lock() {
                *c = Current {
                    execution: stats.executions + 1,
                    since: Some(Instant::now()),
                    input: input.clone(),
                };
            }
            FUZZING.with(|f| f.set(true));
            let outcome = catch_unwind(AssertUnwindSafe(|| target(&input)));
            FUZZING.with(|f| f.set(false));
            if let Ok(mut c) = current.lock() {
                c.since = None;
            }
            stats.executions += 1;
            match outcome {
                Ok(Ok(())) => {
                    stats.loaded += 1;
                    keep(&mut pool, input, &mut rng);
                }
                Ok(Err(e)) if e.to_string().trim().is_empty() => {
                    panic!(
                        "{}",
                        self.fail(&input, seed, stats.executions, "an empty error message")
                    );
                }
                Ok(Err(_)) => stats.errors += 1,
                Err(payload) => {
                    let place = LAST_PANIC.with(|p| p.take()).unwrap_or_default();
                    let what = format!("a panic: {} {place}", panic_text(payload.as_ref()));
                    panic!("{}", self.fail(&input, seed, stats.executions, &what));
                }
            }
        }
        stats.elapsed = started.elapsed();
        report(&stats);
        stats
    }

    /// Ends the process when one input has run for longer than [`SLOW_CASE`]: a hang would
    /// otherwise stall the test run without saying on what.
    fn watchdog(&self, current: &Mutex<Current>, finished: &AtomicBool, seed: u64) {
        while !finished.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(200));
            let Ok(c) = current.lock() else { return };
            if c.since.is_some_and(|t| t.elapsed() > SLOW_CASE) {
                let what = format!("no result after {} s (a hang)", SLOW_CASE.as_secs());
                // Straight to stderr: the test harness captures eprintln!, and would drop
                // it when the process exits.
                let text = format!("{}\n", self.fail(&c.input, seed, c.execution, &what));
                let _ = std::io::stderr().write_all(text.as_bytes());
                std::process::exit(101);
            }
        }
    }

    /// Saves the input; the report says where it is and what it holds.
    fn fail(&self, input: &[Vec<u8>], seed: u64, execution: u64, what: &str) -> String {
        let dir = std::env::temp_dir()
            .join("vw-fuzz")
            .join(format!("{}-seed{seed}-exec{execution}", self.name));
        let saved = save(&dir, input).map_or_else(
            |e| format!("(could not save it: {e})"),
            |()| format!("saved in {}", dir.display()),
        );
        let preview: Vec<String> = input
            .iter()
            .map(|p| {
                let head = &p[..p.len().min(400)];
                format!("{} bytes: b\"{}\"", p.len(), head.escape_ascii())
            })
            .collect();
        format!(
            "fuzz target {} failed with {what} on execution {execution} (VW_FUZZ_SEED={seed}); \
             the input, {saved}:\n{}",
            self.name,
            preview.join("\n")
        )
    }
}

thread_local! {
    /// Whether this thread is running a target (its panics are the driver's to report).
    static FUZZING: Cell<bool> = const { Cell::new(false) };
    /// Where the last caught panic happened.
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// A panic hook that, on a thread running a target, records where the panic happened
/// instead of printing it with a backtrace (symbolising one takes seconds, and the driver
/// reports the panic itself); other threads keep the previous hook.
fn install_quiet_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if FUZZING.with(Cell::get) {
                let place = info
                    .location()
                    .map(|l| format!("at {}:{}", l.file(), l.line()));
                LAST_PANIC.with(|p| *p.borrow_mut() = place);
            } else {
                previous(info);
            }
        }));
    });
}

/// Tells the watchdog to stop when dropped.
struct Done<'a>(&'a AtomicBool);

impl Drop for Done<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The input being run, for the watchdog.
#[derive(Debug, Default)]
struct Current {
    execution: u64,
    since: Option<Instant>,
    input: Vec<Vec<u8>>,
}

fn keep(pool: &mut Vec<Vec<Vec<u8>>>, input: Vec<Vec<u8>>, rng: &mut Rng) {
    if pool.len() < POOL_CAP {
        pool.push(input);
    } else {
        let i = rng.below(POOL_CAP);
        pool[i] = input;
    }
}

fn save(dir: &std::path::Path, input: &[Vec<u8>]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for (i, part) in input.iter().enumerate() {
        std::fs::write(dir.join(format!("part{i}.bin")), part)?;
    }
    std::fs::write(dir.join("flat.bin"), join_parts(input))
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a non-text panic payload)".into()
    }
}

fn report(stats: &Stats) {
    eprintln!("{stats}");
    let Some(path) = std::env::var_os("VW_FUZZ_LOG").map(PathBuf::from) else {
        return;
    };
    let line = format!(
        "{},{},{},{},{:.1}\n",
        stats.target,
        stats.executions,
        stats.loaded,
        stats.errors,
        stats.elapsed.as_secs_f64()
    );
    let written = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| f.write_all(line.as_bytes()));
    if let Err(e) = written {
        panic!("VW_FUZZ_LOG: cannot append to {}: {e}", path.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_split_and_join_back() {
        let parts = vec![b"a".to_vec(), Vec::new(), b"xyz".to_vec()];
        assert_eq!(split_parts(&join_parts(&parts)), parts);
        assert_eq!(split_parts(b"plain"), vec![b"plain".to_vec()]);
    }

    #[test]
    fn a_budget_of_cases_runs_exactly_that_many() {
        let stats = Fuzz::single("count", vec![b"seed = 1".to_vec()])
            .budget(Budget::Cases(500))
            .run_bytes(|b| if b.is_empty() { Err("empty") } else { Ok(()) });
        assert_eq!(stats.executions, 500);
        assert_eq!(stats.loaded + stats.errors, 500);
    }

    #[test]
    fn mutations_find_a_magic_prefix_panic() {
        // The magic word is in the dictionary, so an insertion at 0 finds it quickly.
        let result = catch_unwind(|| {
            Fuzz::single("magic", vec![b"hello".to_vec()])
                .dict(&["FUZ"])
                .budget(Budget::Cases(200_000))
                .run_bytes(|b: &[u8]| -> Result<(), String> {
                    assert!(!b.starts_with(b"FUZ"), "found the magic word");
                    Ok(())
                })
        });
        let err = result.expect_err("the panic is found");
        let text = panic_text(err.as_ref());
        assert!(text.contains("found the magic word"), "{text}");
        assert!(text.contains("saved in"), "{text}");
    }

    #[test]
    fn an_empty_error_message_fails() {
        let result = catch_unwind(|| {
            Fuzz::single("silent", vec![b"x".to_vec()])
                .budget(Budget::Cases(10))
                .run_bytes(|_| Err(""))
        });
        let text = panic_text(result.expect_err("fails").as_ref());
        assert!(text.contains("an empty error message"), "{text}");
    }
}
