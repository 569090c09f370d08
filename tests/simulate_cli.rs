//! `darling simulate` end to end: the files it promises, reproducibility from
//! a seed, agreement with `darling replay` on the stream it writes, and clear
//! errors on bad input. Runs are short (300 trials) to keep debug builds quick.

use std::path::Path;
use std::process::{Command, Output};

use darling_grasp::gripper::{FingerState, ParallelJawGripper, SelectionMapDef};

fn darling(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_darling"))
        .args(args)
        .output()
        .expect("the darling binary runs")
}

fn simulate(out: &Path, seed: &str) -> Output {
    let out = out.to_str().expect("a UTF-8 temp path");
    darling(&[
        "simulate",
        "--out",
        out,
        "--trials",
        "300",
        "--jam-at",
        "150",
        "--eval-every",
        "50",
        "--queries",
        "200",
        "--seed",
        seed,
    ])
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn writes_every_output_reproducibly() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let run = simulate(&a, "3");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stdout).contains("exemplars stored"));

    let stream = read(&a.join("stream.csv"));
    assert!(stream.starts_with("a_x,a_y,success\n"));
    assert_eq!(stream.lines().count(), 1 + 300);
    let queries = read(&a.join("queries.csv"));
    assert!(queries.starts_with("a_x,a_y\n"));
    assert_eq!(queries.lines().count(), 1 + 200);
    let curve = read(&a.join("learning_curve.csv"));
    let trials: Vec<&str> = curve
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(curve.lines().next(), Some("trial,error,store_size"));
    assert_eq!(trials, ["0", "50", "100", "150", "200", "250", "300"]);
    for png in [
        "learning_curve.png",
        "selectivity_trial_150.png",
        "selectivity_trial_300.png",
        "true_map_healthy.png",
        "true_map_jammed.png",
    ] {
        let bytes = std::fs::read(a.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }

    assert!(simulate(&b, "3").status.success());
    for csv in ["stream.csv", "queries.csv", "learning_curve.csv"] {
        assert_eq!(
            read(&a.join(csv)),
            read(&b.join(csv)),
            "{csv} differs between runs"
        );
    }
    replay_reproduces_the_final_error(&a);
}

/// `darling replay` of the stream and queries a run wrote gives the same store
/// size and, scored against the truth, the same final error.
fn replay_reproduces_the_final_error(dir: &Path) {
    let (stream, queries) = (dir.join("stream.csv"), dir.join("queries.csv"));
    let replay = darling(&[
        "replay",
        "--stream",
        stream.to_str().unwrap(),
        "--queries",
        queries.to_str().unwrap(),
        "--every",
        "300",
    ]);
    assert!(
        replay.status.success(),
        "{}",
        String::from_utf8_lossy(&replay.stderr)
    );
    let rows = String::from_utf8(replay.stdout).unwrap();

    let map = SelectionMapDef::new("z_up".parse().unwrap(), "z".parse().unwrap());
    let gripper = ParallelJawGripper::paper();
    let points: Vec<[f64; 2]> = read(&queries)
        .lines()
        .skip(1)
        .map(|l| {
            let mut v = l.split(',').map(|x| x.parse::<f64>().unwrap());
            [v.next().unwrap(), v.next().unwrap()]
        })
        .collect();
    let mut wrong = 0;
    let mut stored = None;
    for row in rows.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        stored = Some(f[1].to_owned());
        let q: usize = f[2].parse().unwrap();
        let object = map.object_at(points[q]).unwrap();
        let truth = gripper.feasible(&object, map.orientation, map.approach, FingerState::Jammed);
        wrong += usize::from((f[3] == "1") != truth);
    }
    let curve = read(&dir.join("learning_curve.csv"));
    let last: Vec<&str> = curve.lines().last().unwrap().split(',').collect();
    assert_eq!(last[0], "300");
    assert_eq!(stored.as_deref(), Some(last[2]), "store size differs from replay");
    let error = wrong as f64 / points.len() as f64;
    assert_eq!(error, last[1].parse::<f64>().unwrap(), "replayed error differs");
}

#[test]
fn bad_input_gets_one_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (args, needle) in [
        (vec!["--p-flip", "2"], "p_flip"),
        (vec!["--snapshot-at", "0"], "--snapshot-at 0"),
        (vec!["--tau", "0"], "tau"),
        (vec!["--orientation", "w_up"], "w_up"),
    ] {
        let mut all = vec!["simulate", "--out", out, "--trials", "50"];
        all.extend(args.iter().copied());
        let run = darling(&all);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{args:?} was accepted");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
