//! `darling export | import | recover | verify`: the feasibility node's
//! durable state (see README, "Durability") for inspection, backup and moves.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use clap::Args;
use darling_grasp::persist::entry::{params_text, parse_params};
use darling_grasp::persist::{Entry, OutcomeRecord, StateDb};
use darling_grasp::ros::feasibility::restore::{fresh, replay_journal, restore};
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
    /// A damaged state directory (read only).
    #[arg(long)]
    state_dir: PathBuf,
    /// A new state directory that gets every entry before the first damaged one.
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

/// Writes every map's exemplars (from the restored state) and the whole journal as CSV.
pub fn export(args: &ExportArgs) -> anyhow::Result<()> {
    let db = StateDb::open(&args.state_dir, &maps()?)?;
    let restored = restore(&db)?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    write_exemplars(&restored.state, &args.out)?;
    let path = args.out.join("journal.csv");
    let mut w = csv::Writer::from_path(&path).with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(JOURNAL_HEADER)?;
    let mut werr = None;
    db.for_each_entry(0, |seq, entry| {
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
        Entry::Params(p) => {
            let mut row = vec![seq.to_string(), "params".into()];
            row.extend(std::iter::repeat_n(String::new(), 8));
            row.push(params_text(p));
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
        other => return Err(format!("kind: expected outcome or params, got {other:?}")),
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

/// Copies every intact entry, up to the first damaged one, into a new state directory.
pub fn recover(args: &RecoverArgs) -> anyhow::Result<()> {
    let source = StateDb::open_read_only(&args.state_dir, Some(&maps()?))?;
    let mut entries = Vec::new();
    let mut state = fresh()?;
    let stopped = source
        .for_each_entry(0, |seq, entry| {
            state.replay(&entry)?;
            entries.push((seq, entry));
            Ok(())
        })
        .err();
    let mut db = empty_target(&args.out)?;
    for chunk in entries.chunks(BATCH) {
        db.append(chunk)?;
    }
    db.save_snapshot(&state.snapshot(entries.len() as u64))?;
    match stopped {
        Some(e) => eprintln!(
            "darling: recovered entries 1..={} into {}; stopped at: {e}",
            entries.len(),
            args.out.display()
        ),
        None => eprintln!(
            "darling: the journal is intact; copied all {} entries into {}",
            entries.len(),
            args.out.display()
        ),
    }
    Ok(())
}

/// Checks the whole journal and that restoring equals replaying it, bit for bit.
pub fn verify(args: &VerifyArgs) -> anyhow::Result<()> {
    let db = StateDb::open(&args.state_dir, &maps()?)?;
    let restored = restore(&db)?;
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
