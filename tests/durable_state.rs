//! The durable state without ROS: a node-like driver admits outcomes,
//! commits them in batches, snapshots now and then and changes parameters;
//! restoring (snapshot + journal suffix) must equal both the live state and
//! a replay of the whole journal, bit for bit: every store slot by slot
//! (ids, weights, locations), the trial-id windows, and the trees built over
//! the restored stores. Damaged files must be refused or passed over.

use std::num::NonZeroUsize;

use darling_grasp::core::fleet::FleetValidParams;
use darling_grasp::core::{LearnerParams, LearnerValidParams, Variant};
use darling_grasp::persist::{Entry, PersistError, StateDb};
use darling_grasp::ros::feasibility::restore::{fresh, replay_journal, restore};
use darling_grasp::ros::feasibility::state::FeasibilityState;
use darling_grasp::ros::feasibility::state::fleet::node_fleet_params;
use darling_grasp::ros::msgs::GraspOutcome;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const COMBOS: [(&str, &str); 4] = [("z_up", "z"), ("z_up", "x"), ("x_up", "x"), ("y_up", "z")];

fn outcome(rng: &mut ChaCha8Rng, id: u64) -> GraspOutcome {
    let mut e = [
        rng.random_range(0.005..0.08),
        rng.random_range(0.005..0.08),
        rng.random_range(0.005..0.08),
    ];
    e.sort_by(f64::total_cmp);
    let (o, a) = COMBOS[rng.random_range(0..COMBOS.len())];
    GraspOutcome {
        source: format!("robot{}", id % 3),
        trial_id: id / 3,
        orientation: o.into(),
        approach: a.into(),
        object_extents: e.to_vec(),
        success: e[0] < 0.038,
        ..GraspOutcome::default()
    }
}

/// The comparable content of a state: the snapshot bytes (every slot, bit
/// for bit) and each map's tree as printed by Debug (f64 printed exactly).
/// The restored and the live state both equal the replay after entry `seq`.
fn assert_all_equal_the_replay(
    reference: &FeasibilityState,
    restored: &FeasibilityState,
    live: &FeasibilityState,
    seq: u64,
) {
    let want = fingerprint(reference, seq);
    assert!(
        fingerprint(restored, seq) == want,
        "restored differs from the replay"
    );
    assert!(
        fingerprint(live, seq) == want,
        "the live state differs from the replay"
    );
}

fn fingerprint(state: &FeasibilityState, seq: u64) -> (Vec<u8>, Vec<String>) {
    let trees = state
        .maps()
        .maps()
        .iter()
        .map(|m| format!("{:?}", m.learner().tree()))
        .collect();
    (state.snapshot(seq).encode(), trees)
}

/// The parameters a run starts with and changes to.
struct Schedule {
    first: LearnerValidParams,
    /// Outcome index after which `second` is journaled.
    change_at: u64,
    second: LearnerValidParams,
    /// The state's `max_sources`, when not the default.
    max_sources: Option<NonZeroUsize>,
    /// Every this many outcomes (0: never) one comes from a source name
    /// never used before, as from a publisher that invents one per message.
    new_source_every: u64,
    /// From this outcome index on, robot2's grasps all fail (a jammed finger).
    jam_at: Option<u64>,
    /// A change of the fleet's departure test journaled after this outcome index.
    fleet_change: Option<(u64, FleetValidParams)>,
}

impl Schedule {
    /// The paper's rules throughout, τ and β changed half way.
    fn paper(n: u64) -> Self {
        Self {
            first: LearnerParams::default().rebuild_every(20).check().unwrap(),
            change_at: n / 2,
            second: LearnerParams::default().tau(0.7).beta(0.02).check().unwrap(),
            max_sources: None,
            new_source_every: 0,
            jam_at: None,
            fleet_change: None,
        }
    }
}

/// Drives a state like the node: admit, commit a batch, learn it; snapshot
/// every `snapshot_every` entries; one parameter change on `schedule`.
fn run(db: &mut StateDb, n: u64, batch: usize, snapshot_every: u64, seed: u64) -> (FeasibilityState, u64) {
    run_with(db, n, batch, snapshot_every, seed, Schedule::paper(n))
}

fn run_with(
    db: &mut StateDb,
    n: u64,
    batch: usize,
    snapshot_every: u64,
    seed: u64,
    schedule: Schedule,
) -> (FeasibilityState, u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let params = schedule.first;
    let mut live = FeasibilityState::new(params.clone()).unwrap();
    if let Some(limit) = schedule.max_sources {
        live.set_max_sources(limit);
    }
    let mut seq = 0;
    let mut last_snapshot = 0;
    let mut pending = vec![(1, Entry::Params(params))];
    seq += 1;
    for i in 0..n {
        let mut o = outcome(&mut rng, i);
        if i % 97 == 5 {
            o.trial_id = o.trial_id.saturating_sub(1); // a duplicate delivery
        }
        if schedule.new_source_every > 0 && i % schedule.new_source_every == 0 {
            o.source = format!("once-{i}");
        }
        if schedule.jam_at.is_some_and(|at| i >= at) && o.source == "robot2" {
            o.success = false;
        }
        if let Some((at, f)) = schedule.fleet_change
            && at == i
        {
            seq += 1;
            pending.push((seq, Entry::Fleet(f)));
        }
        if let Ok(rec) = live.admit(&o) {
            seq += 1;
            pending.push((seq, Entry::Outcome(rec)));
        }
        if i == schedule.change_at {
            seq += 1;
            pending.push((seq, Entry::Params(schedule.second.clone())));
        }
        if pending.len() >= batch {
            db.append(&pending).unwrap();
            for (_, e) in pending.drain(..) {
                for job in live.apply_committed(&e) {
                    let (m, t) = job.build();
                    live.install(m, t, 0.0);
                }
            }
            if seq - last_snapshot >= snapshot_every {
                db.save_snapshot(&live.snapshot(seq)).unwrap();
                last_snapshot = seq;
            }
        }
    }
    db.append(&pending).unwrap();
    for (_, e) in pending.drain(..) {
        live.apply_committed(&e);
    }
    (live, seq)
}

#[test]
fn restore_equals_replay_and_the_live_state_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let maps = fresh().unwrap().maps_fingerprint();
    let mut db = StateDb::open(dir.path(), &maps).unwrap();
    let (mut live, seq) = run(&mut db, 6000, 37, 1000, 7);
    drop(db);
    let db = StateDb::open(dir.path(), &maps).unwrap();
    let restored = restore(&db).unwrap();
    assert_eq!(restored.seq, seq);
    assert!(
        restored.snapshot_seq.is_some_and(|s| s > seq - 1100),
        "{:?}",
        restored.snapshot_seq
    );
    assert!(restored.replayed < 1100 && restored.skipped.is_empty());
    let (reference, n) = replay_journal(&db).unwrap();
    assert_eq!(n, seq);
    live.rebuild_all_now();
    let want = fingerprint(&reference, seq);
    assert_eq!(fingerprint(&restored.state, seq), want);
    assert_eq!(fingerprint(&live, seq), want);
    assert!(
        reference.counters.accepted > 5500,
        "{}",
        reference.counters.accepted
    );
    // Duplicates stay duplicates across the restart.
    let mut again = restored.state;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let first = outcome(&mut rng, 0);
    assert_eq!(again.admit(&first).unwrap_err().kind(), "duplicate");
}

/// Restores after `run_with(schedule)` and checks it against the full replay
/// and the live state; returns the restore's snapshot entry.
fn restore_equals_replay(schedule: Schedule, n: u64, seed: u64) -> u64 {
    let dir = tempfile::tempdir().unwrap();
    let maps = fresh().unwrap().maps_fingerprint();
    let mut db = StateDb::open(dir.path(), &maps).unwrap();
    let (mut live, seq) = run_with(&mut db, n, 37, 1000, seed, schedule);
    drop(db);
    let db = StateDb::open(dir.path(), &maps).unwrap();
    let restored = restore(&db).unwrap();
    let snapshot_seq = restored.snapshot_seq.expect("a snapshot was used");
    assert!(restored.replayed > 0 && restored.skipped.is_empty());
    let (reference, _) = replay_journal(&db).unwrap();
    live.rebuild_all_now();
    // The stores slot by slot, compared without the snapshot codec first
    // (a short message when they differ), then everything as above.
    for (r, w) in restored.state.maps().maps().iter().zip(reference.maps().maps()) {
        let (r_parts, w_parts) = (r.learner().store_parts(), w.learner().store_parts());
        assert!(
            r_parts == w_parts,
            "map {}/{}: the restored store ({} exemplars, next id {}) differs from the replay's ({}, {})",
            w.orientation(),
            w.approach(),
            r.learner().len(),
            r_parts.next_id,
            w.learner().len(),
            w_parts.next_id
        );
    }
    assert_all_equal_the_replay(&reference, &restored.state, &live, seq);
    snapshot_seq
}

#[test]
fn with_the_improved_variant_restore_equals_replay_bit_for_bit() {
    // Regression: the snapshot lacked the exemplars recently reached by
    // forgetting, so a restored improved store chose other neighbourhood
    // sizes than the replay and the stores drifted apart.
    let improved = |beta: f64, tau_c: f64| {
        LearnerParams::default()
            .rebuild_every(20)
            .beta(beta)
            .tau_contradicted(tau_c)
            .variant(Variant::Improved)
            .check()
            .unwrap()
    };
    restore_equals_replay(
        Schedule {
            first: improved(0.01, 0.5),
            change_at: 3000,
            second: improved(0.02, 0.3),
            max_sources: None,
            new_source_every: 0,
            jam_at: None,
            fleet_change: None,
        },
        6000,
        11,
    );
}

#[test]
fn a_switch_to_improved_after_the_snapshot_continues_exactly() {
    // The recently-reached state is kept under the paper's rules too, and
    // the improved rules read it from the first outcome after the switch:
    // a snapshot taken under `paper` must carry it.
    let n = 6000;
    let snapshot_seq = restore_equals_replay(
        Schedule {
            first: LearnerParams::default().rebuild_every(20).check().unwrap(),
            change_at: n - 150,
            second: LearnerParams::default()
                .rebuild_every(20)
                .variant(Variant::Improved)
                .check()
                .unwrap(),
            max_sources: None,
            new_source_every: 0,
            jam_at: None,
            fleet_change: None,
        },
        n,
        5,
    );
    assert!(
        snapshot_seq < n - 150,
        "the snapshot predates the switch: {snapshot_seq}"
    );
}

#[test]
fn the_source_limit_refuses_new_sources_and_restore_still_equals_replay() {
    let limit = NonZeroUsize::new(8).unwrap();
    let n = 6000;
    let dir = tempfile::tempdir().unwrap();
    let maps = fresh().unwrap().maps_fingerprint();
    let mut db = StateDb::open(dir.path(), &maps).unwrap();
    let schedule = Schedule {
        max_sources: Some(limit),
        new_source_every: 10,
        ..Schedule::paper(n)
    };
    let (mut live, seq) = run_with(&mut db, n, 37, 1000, 13, schedule);
    // robot0..2 and the first five invented names; the other 595 refused.
    assert_eq!(live.sources_tracked(), 8);
    assert_eq!(live.counters.rejected.get("too_many_sources"), Some(&595));
    drop(db);
    let db = StateDb::open(dir.path(), &maps).unwrap();
    let restored = restore(&db).unwrap();
    assert!(restored.snapshot_seq.is_some() && restored.skipped.is_empty());
    let (reference, _) = replay_journal(&db).unwrap();
    live.rebuild_all_now();
    assert_all_equal_the_replay(&reference, &restored.state, &live, seq);
    // After the restart (the node sets the limit again) the same holds.
    let mut again = restored.state;
    again.set_max_sources(limit);
    assert_eq!(again.sources_tracked(), 8);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let new = GraspOutcome {
        source: "yet-another".into(),
        ..outcome(&mut rng, 1)
    };
    assert_eq!(again.admit(&new).unwrap_err().kind(), "too_many_sources");
    // Outcome 10 came from "once-10" with trial id 10 / 3.
    let known = GraspOutcome {
        source: "once-10".into(),
        trial_id: 3,
        ..new.clone()
    };
    assert_eq!(again.admit(&known).unwrap_err().kind(), "duplicate");
    assert!(again.admit(&GraspOutcome { trial_id: 7, ..known }).is_ok());
    // A limit lowered below the sources known keeps them all and refuses new ones.
    again.set_max_sources(NonZeroUsize::new(2).unwrap());
    assert_eq!(again.admit(&new).unwrap_err().kind(), "too_many_sources");
    assert!(
        again
            .admit(&GraspOutcome {
                source: "robot1".into(),
                trial_id: 1 << 40,
                ..new
            })
            .is_ok()
    );
    assert_eq!(again.sources_tracked(), 8);
}

/// Three robots, one of which jams: it departs on the maps where its
/// outcomes changed, and the restore (from a snapshot taken while it had
/// departed) equals the replay with every source's own store, window and
/// held-back outcomes, under both variants.
#[test]
fn a_jammed_source_departs_and_restore_equals_replay_with_the_per_source_state() {
    for variant in [Variant::Paper, Variant::Improved] {
        let n = 9000;
        let dir = tempfile::tempdir().unwrap();
        let maps = fresh().unwrap().maps_fingerprint();
        let mut db = StateDb::open(dir.path(), &maps).unwrap();
        let first = LearnerParams::default()
            .rebuild_every(20)
            .variant(variant)
            .check()
            .unwrap();
        let schedule = Schedule {
            first: first.clone(),
            second: first,
            jam_at: Some(4000),
            fleet_change: Some((1000, node_fleet_params(5.5).unwrap())),
            ..Schedule::paper(n)
        };
        let (mut live, seq) = run_with(&mut db, n, 50, 700, 21, schedule);
        let departed = live.fleet().departures(live.maps());
        assert!(!departed.is_empty(), "{variant:?}: the jam was not detected");
        assert!(
            departed.iter().all(|d| d.starts_with("robot2, ")),
            "{variant:?}: {departed:?}"
        );
        assert_eq!(live.fleet().params().z_raise(), 5.5);
        drop(db);
        let db = StateDb::open(dir.path(), &maps).unwrap();
        let restored = restore(&db).unwrap();
        assert!(restored.snapshot_seq.is_some_and(|s| s > 6000) && restored.skipped.is_empty());
        let (reference, _) = replay_journal(&db).unwrap();
        live.rebuild_all_now();
        assert_all_equal_the_replay(&reference, &restored.state, &live, seq);
        assert_eq!(restored.state.fleet().departures(restored.state.maps()), departed);
        assert_eq!(restored.state.fleet().params().z_raise(), 5.5);
    }
}

#[test]
fn a_snapshot_of_the_previous_format_is_passed_over_for_the_journal() {
    let dir = tempfile::tempdir().unwrap();
    let maps = fresh().unwrap().maps_fingerprint();
    let mut db = StateDb::open(dir.path(), &maps).unwrap();
    let (_, seq) = run(&mut db, 2000, 50, 500, 9);
    drop(db);
    let conn = rusqlite::Connection::open(dir.path().join("state.sqlite3")).unwrap();
    conn.execute("UPDATE snapshots SET version = 1", []).unwrap();
    drop(conn);
    let db = StateDb::open(dir.path(), &maps).unwrap();
    let restored = restore(&db).unwrap();
    assert_eq!(restored.skipped.len(), 2, "{:?}", restored.skipped);
    assert!(
        restored.skipped[0].contains("format version 1 is from an older program"),
        "{:?}",
        restored.skipped
    );
    assert_eq!((restored.snapshot_seq, restored.replayed), (None, seq));
    let (reference, _) = replay_journal(&db).unwrap();
    assert!(fingerprint(&restored.state, seq) == fingerprint(&reference, seq));
}

#[test]
fn a_damaged_snapshot_is_passed_over_and_a_damaged_entry_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let maps = fresh().unwrap().maps_fingerprint();
    let mut db = StateDb::open(dir.path(), &maps).unwrap();
    let (_, seq) = run(&mut db, 3000, 50, 500, 3);
    drop(db);
    let path = dir.path().join("state.sqlite3");
    let conn = rusqlite::Connection::open(&path).unwrap();
    // Flip one byte in the newest snapshot.
    conn.execute(
        "UPDATE snapshots SET body = CAST(substr(body, 1, 100) || X'FF' || substr(body, 102) AS BLOB) \
         WHERE seq = (SELECT MAX(seq) FROM snapshots)",
        [],
    )
    .unwrap();
    drop(conn);
    let db = StateDb::open(dir.path(), &maps).unwrap();
    let restored = restore(&db).unwrap();
    assert_eq!(restored.skipped.len(), 1, "{:?}", restored.skipped);
    assert!(restored.skipped[0].contains("checksum"), "{:?}", restored.skipped);
    let (reference, _) = replay_journal(&db).unwrap();
    assert_eq!(fingerprint(&restored.state, seq), fingerprint(&reference, seq));
    drop(db);
    // Change one learned outcome behind the checksum's back.
    let conn = rusqlite::Connection::open(&path).unwrap();
    conn.execute("UPDATE journal SET success = 1 - success WHERE seq = 1234", [])
        .unwrap();
    drop(conn);
    // The restore does not need entry 1234 (a snapshot covers it), so it
    // runs; a full replay reads it and refuses.
    let db = StateDb::open(dir.path(), &maps).unwrap();
    assert!(restored.snapshot_seq.is_some_and(|s| s > 1234));
    assert!(restore(&db).is_ok());
    let err = replay_journal(&db).err().expect("refused");
    assert!(err.to_string().contains("journal entry 1234 is damaged"), "{err}");
    drop(db);
    // Damage in the suffix a restore replays: refused, naming the entry.
    let conn = rusqlite::Connection::open(&path).unwrap();
    conn.execute("UPDATE journal SET a_x = a_x * 2 WHERE seq = ?1", [seq as i64])
        .unwrap();
    drop(conn);
    let db = StateDb::open(dir.path(), &maps).unwrap();
    let err = restore(&db).err().expect("a damaged entry must be refused");
    assert!(
        matches!(err, PersistError::CorruptEntry { seq: s, .. } if s == seq),
        "{err}"
    );
    assert!(err.to_string().contains("darling recover"), "{err}");
}

#[test]
fn a_second_opener_a_foreign_file_and_other_maps_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let maps = fresh().unwrap().maps_fingerprint();
    let db = StateDb::open(dir.path(), &maps).unwrap();
    let err = StateDb::open(dir.path(), &maps).err().expect("locked");
    assert!(err.to_string().contains("another node"), "{err}");
    drop(db);
    let err = StateDb::open(dir.path(), "z_up/z(a_x)")
        .err()
        .expect("other maps");
    assert!(err.to_string().contains("selection maps"), "{err}");
    let other = tempfile::tempdir().unwrap();
    std::fs::write(
        other.path().join("state.sqlite3"),
        b"this is not a database, just text",
    )
    .unwrap();
    let err = StateDb::open(other.path(), &maps).err().expect("not a database");
    assert!(err.to_string().contains("state.sqlite3"), "{err}");
}
