//! `vw ros sim` and `vw ros drive` in a closed loop over Debian's roscore on loopback
//! (`ROS_IP` / `ROS_HOSTNAME` = 127.0.0.1). Built and run with `--features ros`; needs
//! `roscore` on the PATH (`apt-get install ros-core`; CI installs it).
//!
//! Both nodes run in lockstep (`--lockstep`: the simulator's clock waits for the drive
//! node's answer at each decision instant), so the results do not depend on the load.
//! 1. The bundled residual (`assets/policy_residual`, `VW_ROS_TEST_POLICY` picks another
//!    policy directory) reaches the goal on at least 4 of the first 5 stage-2 trials that
//!    the same policy solves in the in-process environment (`vw eval`'s tasks and code),
//!    and a second run of a trial gives the same result to the millimetre.
//! 2. With the map publisher stopped mid-run, the node commands zero once the map is
//!    older than its age limit (0.6 s), at the next decision (0.1 s), and logs why.
//! 3. The real-time mode (a real robot's) still closes the loop.

#![cfg(feature = "ros")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{BufRead, BufReader, Read};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use vw_env::{EnvConfig, Policy, ResetOptions, RockCrawlEnv, Termination};
use vw_policy::{Agent, LearnedPolicy};

const VW: &str = env!("CARGO_BIN_EXE_vw");

fn assets() -> PathBuf {
    vw_terrain::asset_dir()
}

/// The policy the loop drives with: `VW_ROS_TEST_POLICY` if set, else the bundled
/// residual. The deployment criterion names the end-to-end `rl` once it meets its own
/// acceptance (docs/results/end_to_end.md) and the residual until then.
fn bundled_policy() -> PathBuf {
    std::env::var_os("VW_ROS_TEST_POLICY")
        .map(PathBuf::from)
        .unwrap_or_else(|| assets().join("policy_residual"))
}

/// A roscore on its own port, killed on drop.
struct Master {
    child: Child,
    uri: String,
}

impl Master {
    /// Each test its own `offset`, so tests running at once get different ports.
    fn start(offset: u16) -> Self {
        let port = 20_000 + (std::process::id() % 10_000) as u16 * 2 + offset;
        let child = Command::new("roscore")
            .args(["-p", &port.to_string()])
            .env("ROS_IP", "127.0.0.1")
            .env("ROS_HOSTNAME", "127.0.0.1")
            .env(
                "ROS_HOME",
                std::env::temp_dir().join(format!("vw-ros-{port}")),
            )
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("roscore not found: apt-get install ros-core");
        let t = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "roscore did not start"
            );
            std::thread::sleep(Duration::from_millis(200));
        }
        // The master answers before its parameter server is seeded.
        std::thread::sleep(Duration::from_secs(2));
        Self {
            child,
            uri: format!("http://127.0.0.1:{port}"),
        }
    }

    fn command(&self, args: &[&str]) -> Command {
        let mut c = Command::new(VW);
        c.args(args)
            .env("ROS_MASTER_URI", &self.uri)
            .env("ROS_IP", "127.0.0.1")
            .env("ROS_HOSTNAME", "127.0.0.1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        c
    }
}

impl Drop for Master {
    fn drop(&mut self) {
        terminate(&mut self.child);
    }
}

/// SIGTERM (the node writes its statistics on the way out), then SIGKILL after 5 s.
fn terminate(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(5) {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = child.kill();
    let _ = child.wait();
}

fn output_of(child: &mut Child) -> String {
    let mut text = String::new();
    if let Some(mut o) = child.stdout.take() {
        let _ = o.read_to_string(&mut text);
    }
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut text);
    }
    text
}

/// One episode through ROS: the simulator on `trial`, then the drive node, in lockstep
/// unless `extra` holds `--real-time`; the sim's result and the drive node's log.
fn ros_episode(
    master: &Master,
    policy: &Path,
    trial: usize,
    extra: &[&str],
) -> (serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let result = dir.path().join("result.json");
    let trial = trial.to_string();
    let lockstep = !extra.contains(&"--real-time");
    let mut args = vec!["ros", "sim", "--stage", "2", "--trial", &trial];
    args.extend_from_slice(&["--result", result.to_str().unwrap()]);
    args.extend(extra.iter().filter(|a| **a != "--real-time"));
    if lockstep {
        args.push("--lockstep");
    }
    let mut sim = master.command(&args).spawn().unwrap();
    // The simulator says when it has set /use_sim_time and advertised its topics.
    let mut lines = BufReader::new(sim.stderr.take().unwrap()).lines();
    let ready = lines
        .by_ref()
        .any(|l| l.is_ok_and(|l| l.contains("vw ros sim: ready")));
    assert!(
        ready,
        "the simulator did not start: {}",
        output_of(&mut sim)
    );
    std::thread::spawn(move || lines.for_each(drop));
    let mut drive_args = vec!["ros", "drive", "--policy", policy.to_str().unwrap()];
    if lockstep {
        drive_args.push("--lockstep");
    }
    let mut drive = master.command(&drive_args).spawn().unwrap();
    let t = Instant::now();
    let status = loop {
        if let Some(s) = sim.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > Duration::from_secs(120) {
            terminate(&mut sim);
            panic!("the simulated episode did not end in 120 s");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    terminate(&mut drive);
    let log = output_of(&mut drive);
    assert!(
        status.success(),
        "vw ros sim failed: {}\ndrive: {log}",
        output_of(&mut sim)
    );
    let text = std::fs::read_to_string(&result).unwrap();
    (serde_json::from_str(&text).unwrap(), log)
}

/// The first `n` stage-2 trials the policy solves in the in-process environment.
fn solved_trials(policy: &Path, n: usize) -> Vec<usize> {
    let agent = Arc::new(Agent::load(policy, &assets()).unwrap());
    let eval = vw_eval::EvalConfig::default();
    let mut env = RockCrawlEnv::new(EnvConfig::stage(2), &assets()).unwrap();
    let mut solved = Vec::new();
    for trial in 0..25 {
        let mut p = LearnedPolicy::new(Arc::clone(&agent), "policy");
        let (mut obs, _) = env
            .reset(Some(eval.trial_seed(2, trial)), ResetOptions::default())
            .unwrap();
        p.reset();
        loop {
            let s = env.step(p.act(&obs).unwrap()).unwrap();
            obs = s.obs;
            if s.terminated || s.truncated {
                if s.info.termination == Some(Termination::Goal) {
                    solved.push(trial);
                }
                break;
            }
        }
        if solved.len() == n {
            break;
        }
    }
    assert_eq!(
        solved.len(),
        n,
        "the policy solves only {solved:?} of 25 stage-2 trials"
    );
    solved
}

#[test]
fn ros_closed_loop_reaches_the_goal_on_stage_2_tasks_the_env_solves() {
    let policy = bundled_policy();
    let trials = solved_trials(&policy, 5);
    let master = Master::start(0);
    let mut goals = 0;
    let mut first = None;
    for &trial in &trials {
        let (r, log) = ros_episode(&master, &policy, trial, &[]);
        println!("trial {trial}: {r}");
        if r["outcome"] == "goal" {
            goals += 1;
        } else {
            println!("drive log: {log}");
        }
        first.get_or_insert(r);
    }
    assert!(
        goals >= 4,
        "{goals} of 5 trials {trials:?} reached the goal through ROS"
    );
    // Lockstep: the same trial again gives the same episode, command for command.
    let (again, _) = ros_episode(&master, &policy, trials[0], &[]);
    assert_eq!(first, Some(again), "trial {} ran differently", trials[0]);
}

#[test]
fn ros_a_stopped_map_publisher_stops_the_vehicle_within_the_age_limit() {
    let policy = bundled_policy();
    let master = Master::start(1);
    let (r, log) = ros_episode(&master, &policy, 0, &["--stop-map-after", "1.0"]);
    println!("{r}");
    let last_map = r["last_map_s"].as_f64().expect("the map was stopped");
    let stopped = r["stopped_s"]
        .as_f64()
        .expect("the node stopped the vehicle");
    // Default map age limit 0.6 s: the first decision (every 0.1 s) past it stops.
    let late = stopped - last_map;
    assert!(late > 0.6 - 1e-6 && late <= 0.7 + 1e-6, "{r}");
    assert!(log.contains("elevation map is"), "{log}");
}

#[test]
fn ros_the_real_time_mode_closes_the_loop() {
    let policy = bundled_policy();
    let master = Master::start(2);
    let (r, _) = ros_episode(&master, &policy, 0, &["--real-time"]);
    println!("{r}");
    // Paced in wall time the outcome may vary with the load; that it drives does not.
    assert!(r["commands"].as_u64().unwrap() > 20, "{r}");
    assert!(r["episode_s"].as_f64().unwrap() > 1.0, "{r}");
}
