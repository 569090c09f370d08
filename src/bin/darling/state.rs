//! `darling export | import | recover | verify`: the feasibility node's
//! durable state (see docs/STATE.md) for inspection, backup and moves.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use clap::Args;
use darling_grasp::persist::entry::{parse_fleet, parse_params};
use darling_grasp::persist::{Entry, OutcomeRecord, PersistError, StateDb};
use darling_grasp::ros::feasibility::restore::{Restored, fresh, replay_journal, restore};
use darling_grasp::ros::feasibility::state::FeasibilityState;

/// Entries committed per transaction by `import` and `recover`.
const BATCH: usize = 10_000;

/// `darling export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// State directory of a feasibility node (holding state.sqlite3); the node must be stopped.
    #[arg(long)]
    state_dir: PathBuf,
    /// Where to write `exemplars_<orientation>_<approach>.csv` and journal.csv.
    #[arg(long)]
    out: PathBuf,
}

/// `darling import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// A journal.csv written by `darling export`.
    #[arg(long)]
    journal: PathBuf,
    /// A new (empty) state directory to replay it into.
    #[arg(long)]
    state_dir: PathBuf,
    /// Journal entries between snapshots.
    #[arg(long, default_value_t = 50_000)]
    snapshot_every: u64,
}

/// `darling recover`.
#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// A damaged state directory; nothing is written into it (it may be read-only).
    #[arg(long)]
    state_dir: PathBuf,
    /// A new state directory that gets what is intact: the newest intact
    /// snapshot and the journal after it, or the journal up to its first
    /// damaged entry when that holds more.
    #[arg(long)]
    out: PathBuf,
}

/// `darling verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// State directory to check (the node must be stopped).
    #[arg(long)]
    state_dir: PathBuf,
}

fn maps() -> anyhow::Result<String> {
    Ok(fresh()?.maps_fingerprint())
}

/// Opens a state for reading: in place (taking it exclusively, so a running
/// node is refused), or, when the directory cannot be written (a read-only
/// mount of a failing disk), through a private copy that writes nothing there.
fn open_for_reading(dir: &Path) -> anyhow::Result<StateDb> {
    match StateDb::open(dir, &maps()?) {
        Err(PersistError::Dir { .. }) if dir.join(darling_grasp::persist::db::DB_FILE).is_file() => {
            eprintln!(
                "darling: {} cannot be written; reading a private copy of its database",
                dir.display()
            );
            Ok(StateDb::open_copy(dir, &maps()?)?)
        }
        other => Ok(other?),
    }
}

/// Writes every map's exemplars (from the restored state) and the whole journal as CSV.
pub fn export(args: &ExportArgs) -> anyhow::Result<()> {
    let db = open_for_reading(&args.state_dir)?;
    let restored = restore(&db)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    write_exemplars(&restored.state, &args.out)?;
    let path = args.out.join("journal.csv");
    let mut w = csv::Writer::from_path(&path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(JOURNAL_HEADER)?;
    let mut werr = None;
    let first = db.first_seq()?.unwrap_or(1);
    db.for_each_entry(first - 1, |seq, entry| {
        if werr.is_none()
            && let Err(e) = w.write_record(journal_row(seq, &entry))
        {
            werr = Some(e);
        }
        Ok(())
    })?;
    if let Some(e) = werr {
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    w.flush()?;
    eprintln!(
        "darling: exported {} maps and {} journal entries ({} outcomes) to {}",
        restored.state.maps().maps().len(),
        restored.seq,
        restored.state.counters.accepted,
        args.out.display()
    );
    Ok(())
}

fn write_exemplars(state: &FeasibilityState, out: &Path) -> anyhow::Result<()> {
    let names = state.maps().description();
    for m in state.maps().maps() {
        let path = out.join(format!("exemplars_{}_{}.csv", m.orientation(), m.approach()));
        let mut w =
            csv::Writer::from_path(&path).with_context(|| format!("cannot write {}", path.display()))?;
        let mut header = vec!["id".to_owned()];
        header.extend(m.attributes().iter().map(|&i| names[i].clone()));
        header.extend(["success".to_owned(), "weight".to_owned()]);
        w.write_record(&header)?;
        for e in m.learner().exemplars() {
            let mut row = vec![e.id.to_string()];
            row.extend(e.location.iter().map(f64::to_string));
            row.extend([u8::from(e.success).to_string(), e.weight.to_string()]);
            w.write_record(&row)?;
        }
        w.flush()?;
    }
    Ok(())
}

const JOURNAL_HEADER: [&str; 11] = [
    "seq",
    "kind",
    "source",
    "trial_id",
    "orientation",
    "approach",
    "a_x",
    "a_y",
    "a_z",
    "success",
    "params",
];

fn journal_row(seq: u64, entry: &Entry) -> Vec<String> {
    match entry {
        Entry::Outcome(o) => vec![
            seq.to_string(),
            "outcome".into(),
            o.source.clone(),
            o.trial_id.to_string(),
            o.orientation.clone(),
            o.approach.clone(),
            o.extents[0].to_string(),
            o.extents[1].to_string(),
            o.extents[2].to_string(),
            u8::from(o.success).to_string(),
            String::new(),
        ],
        Entry::Params(_) | Entry::Fleet(_) => {
            let kind = if matches!(entry, Entry::Params(_)) {
                "params"
            } else {
                "fleet"
            };
            let mut row = vec![seq.to_string(), kind.into()];
            row.extend(std::iter::repeat_n(String::new(), 8));
            row.push(entry.params_column().unwrap_or_default());
            row
        }
    }
}

fn parse_row(r: &csv::StringRecord) -> Result<(u64, Entry), String> {
    if r.len() != JOURNAL_HEADER.len() {
        return Err(format!(
            "expected {} columns, got {}",
            JOURNAL_HEADER.len(),
            r.len()
        ));
    }
    let num = |i: usize| -> Result<f64, String> {
        r[i].parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{}: expected a finite number, got {:?}", JOURNAL_HEADER[i], &r[i]))
    };
    let seq = r[0]
        .parse::<u64>()
        .map_err(|_| format!("seq: not a number: {:?}", &r[0]))?;
    let entry = match &r[1] {
        "outcome" => Entry::Outcome(OutcomeRecord {
            source: r[2].to_owned(),
            trial_id: r[3]
                .parse()
                .map_err(|_| format!("trial_id: not a number: {:?}", &r[3]))?,
            orientation: r[4].to_owned(),
            approach: r[5].to_owned(),
            extents: [num(6)?, num(7)?, num(8)?],
            success: match &r[9] {
                "0" => false,
                "1" => true,
                other => return Err(format!("success: expected 0 or 1, got {other:?}")),
            },
        }),
        "params" => Entry::Params(parse_params(&r[10])?),
        "fleet" => Entry::Fleet(parse_fleet(&r[10])?),
        other => return Err(format!("kind: expected outcome, params or fleet, got {other:?}")),
    };
    Ok((seq, entry))
}

fn empty_target(dir: &Path) -> anyhow::Result<StateDb> {
    if dir.join(darling_grasp::persist::db::DB_FILE).exists() {
        bail!(
            "{} already holds a state database; give a new directory",
            dir.display()
        );
    }
    Ok(StateDb::open(dir, &maps()?)?)
}

/// Replays a journal CSV into a new state directory, checking every entry
/// as the node would (no duplicate trial, known maps, valid parameters).
pub fn import(args: &ImportArgs) -> anyhow::Result<()> {
    let mut reader = csv::Reader::from_path(&args.journal)
        .with_context(|| format!("cannot read {}", args.journal.display()))?;
    let mut entries = Vec::new();
    let mut state = fresh()?;
    for (i, row) in reader.records().enumerate() {
        let line = i + 2;
        let row = row.map_err(|e| anyhow!("{}:{line}: {e}", args.journal.display()))?;
        let (seq, entry) = parse_row(&row).map_err(|e| anyhow!("{}:{line}: {e}", args.journal.display()))?;
        if seq != entries.len() as u64 + 1 {
            bail!(
                "{}:{line}: seq {seq} where {} was expected",
                args.journal.display(),
                entries.len() + 1
            );
        }
        state
            .replay(&entry)
            .map_err(|e| anyhow!("{}:{line}: {e}", args.journal.display()))?;
        entries.push((seq, entry));
    }
    let mut db = empty_target(&args.state_dir)?;
    let mut state = fresh()?;
    for chunk in entries.chunks(BATCH) {
        db.append(chunk)?;
        let before = chunk[0].0 - 1;
        for (_, e) in chunk {
            state.replay(e).map_err(|e| anyhow!(e))?;
        }
        let last = chunk[chunk.len() - 1].0;
        if last / args.snapshot_every.max(1) > before / args.snapshot_every.max(1)
            || last == entries.len() as u64
        {
            db.save_snapshot(&state.snapshot(last))?;
        }
    }
    eprintln!(
        "darling: imported {} entries ({} outcomes) into {}",
        entries.len(),
        state.counters.accepted,
        args.state_dir.display()
    );
    Ok(())
}

/// Copies what is intact into a new state directory, writing nothing into
/// the damaged one: the newest intact snapshot and the intact journal after
/// it, or, when it holds more (no intact snapshot, or damage only after
/// it), every journal entry before the first damaged one.
pub fn recover(args: &RecoverArgs) -> anyhow::Result<()> {
    let source = StateDb::open_copy(&args.state_dir, &maps()?)?;
    let (prefix, prefix_state, prefix_stop) = intact_run(&source, 0, fresh()?);
    let snapshot = source.first_snapshot(|stored| {
        let s = stored.snapshot.ok()?;
        FeasibilityState::from_snapshot(&s)
            .ok()
            .map(|state| (s.seq, state))
    })?;
    let mut db = empty_target(&args.out)?;
    let (base, entries, mut state, stop) = match snapshot {
        Some((seq, state)) if seq > prefix.len() as u64 => {
            // Kept too, so `verify` can replay the journal from it.
            db.save_snapshot(&state.snapshot(seq))?;
            let (after, state, stop) = intact_run(&source, seq, state);
            (seq, after, state, stop)
        }
        _ => (0, prefix, prefix_state, prefix_stop),
    };
    let last = base + entries.len() as u64;
    for chunk in entries.chunks(BATCH) {
        db.append(chunk)?;
    }
    db.save_snapshot(&state.snapshot(last))?;
    state.rebuild_all_now();
    let kept = if base > 0 {
        format!(
            "the snapshot at entry {base} and the {} entries after it",
            entries.len()
        )
    } else {
        format!("entries 1..={last}")
    };
    let lost = match (stop, source.last_seq()?) {
        (Some(why), end) => format!("; lost entries {}..={end}: {why}", last + 1),
        (None, _) => String::new(),
    };
    eprintln!(
        "darling: recovered {kept} ({} outcomes, up to entry {last}) into {}{lost}. Next: check \
         it with `darling verify --state-dir {}`, then run the node on it (state_dir:={}); the \
         damaged directory was not changed",
        state.counters.accepted,
        args.out.display(),
        args.out.display(),
        args.out.display(),
    );
    Ok(())
}

/// The intact journal entries after `after`, replayed into `state`, up to
/// the first damaged or missing one (whose reason is returned).
fn intact_run(
    db: &StateDb,
    after: u64,
    mut state: FeasibilityState,
) -> (Vec<(u64, Entry)>, FeasibilityState, Option<String>) {
    let mut entries = Vec::new();
    let stopped = db
        .for_each_entry(after, |seq, entry| {
            state.replay(&entry)?;
            entries.push((seq, entry));
            Ok(())
        })
        .err()
        .map(|e| match e {
            PersistError::CorruptEntry { seq, reason, .. } => format!("entry {seq} is damaged ({reason})"),
            other => other.to_string(),
        });
    (entries, state, stopped)
}

/// [`verify`] of a recovered state, whose journal starts at `first` after a
/// snapshot at `first - 1` that stands for the entries before: that
/// snapshot and the journal after it, replayed, must equal the restore.
fn verify_from_snapshot(db: &StateDb, restored: &Restored, first: u64) -> anyhow::Result<()> {
    let base = db.first_snapshot(|stored| {
        (stored.seq == first - 1).then(|| stored.snapshot.and_then(|s| FeasibilityState::from_snapshot(&s)))
    })?;
    let mut reference = match base {
        Some(Ok(state)) => state,
        Some(Err(reason)) => bail!(
            "{}: the snapshot at entry {} that stands for the journal before {first} is damaged \
             ({reason}); recover what is intact with `darling recover`",
            db.path().display(),
            first - 1
        ),
        None => bail!(
            "{}: the journal starts at entry {first} but no snapshot holds entry {}",
            db.path().display(),
            first - 1
        ),
    };
    let n = first - 1 + db.for_each_entry(first - 1, |_, e| reference.replay(&e))?;
    reference.rebuild_all_now();
    if n != restored.seq || restored.state.snapshot(n).encode() != reference.snapshot(n).encode() {
        bail!(
            "{}: the restored state differs from the snapshot at entry {} and the journal after it",
            db.path().display(),
            first - 1
        );
    }
    println!(
        "ok: snapshot at entry {} intact and the {} journal entries after it intact, {} outcomes; \
         restore equals their replay (entries before {first} are held by the snapshot only)",
        first - 1,
        n - (first - 1),
        reference.counters.accepted
    );
    Ok(())
}

/// Checks the whole journal and that restoring equals replaying it, bit for bit.
pub fn verify(args: &VerifyArgs) -> anyhow::Result<()> {
    let db = open_for_reading(&args.state_dir)?;
    let restored = restore(&db)?;
    if let Some(first) = db.first_seq()?.filter(|&f| f > 1) {
        return verify_from_snapshot(&db, &restored, first);
    }
    let (reference, n) = replay_journal(&db)?;
    let same_trees = restored
        .state
        .maps()
        .maps()
        .iter()
        .zip(reference.maps().maps())
        .all(|(a, b)| format!("{:?}", a.learner().tree()) == format!("{:?}", b.learner().tree()));
    if restored.state.snapshot(n).encode() != reference.snapshot(n).encode() || !same_trees {
        bail!(
            "{}: the restored state differs from a replay of the journal",
            db.path().display()
        );
    }
    for s in &restored.skipped {
        eprintln!("darling: warning: damaged {s}");
    }
    println!(
        "ok: {n} journal entries intact, {} outcomes; restore (snapshot at {}, {} replayed) equals the full replay",
        reference.counters.accepted,
        restored.snapshot_seq.map_or("none".to_owned(), |s| s.to_string()),
        restored.replayed
    );
    Ok(())
}
