//! Group commit: journal entries wait in [`Pending`] while the previous
//! batch is being written, then go to disk together in one transaction on a
//! writer thread, so the node's loop never blocks on fsync and a burst of
//! outcomes costs one fsync per batch, not per outcome.
//!
//! Commits start at most once per commit interval (the `commit_interval`
//! parameter), as PostgreSQL's `commit_delay` and Kafka's flush interval
//! do. Without it a fast disk commits as fast as it can fsync — 2,400
//! commits of two outcomes each per second under 5,000 outcomes/s — and on
//! a virtual machine an fsync can pause the whole guest for milliseconds,
//! service calls included. An entry that arrives after a quiet interval
//! still goes to disk at once.

use std::path::PathBuf;
use std::sync::mpsc as std_mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tokio::sync::mpsc;

use crate::persist::{Entry, PersistError, Snapshot, StateDb};

/// Journal entries with their sequence numbers, in commit order.
pub type Batch = Vec<(u64, Entry)>;

/// Work for the writer thread, done in order.
enum Job {
    Commit(Batch),
    Snapshot(Box<Snapshot>),
}

/// What the writer thread reports back.
pub enum Done {
    /// These entries are durable, in this order.
    Committed(Batch),
    /// A commit failed; nothing of that batch is durable.
    Failed(PersistError),
    /// A snapshot failed (the journal still has everything; only restarts get slower).
    SnapshotFailed(PersistError),
}

/// The writer thread and its queues.
pub struct Writer {
    jobs: Option<std_mpsc::Sender<Job>>,
    thread: Option<JoinHandle<()>>,
    path: PathBuf,
}

impl Writer {
    /// Moves `db` to a new writer thread; results arrive on the returned receiver.
    pub fn spawn(mut db: StateDb) -> std::io::Result<(Self, mpsc::UnboundedReceiver<Done>)> {
        let (jobs_tx, jobs_rx) = std_mpsc::channel::<Job>();
        let (done_tx, done_rx) = mpsc::unbounded_channel();
        let path = db.path().to_owned();
        let thread = std::thread::Builder::new()
            .name("state-writer".into())
            .spawn(move || {
                for job in jobs_rx {
                    let done = match job {
                        Job::Commit(batch) => match db.append(&batch) {
                            Ok(()) => Done::Committed(batch),
                            Err(e) => Done::Failed(e),
                        },
                        Job::Snapshot(s) => match db.save_snapshot(&s) {
                            Ok(()) => continue,
                            Err(e) => Done::SnapshotFailed(e),
                        },
                    };
                    if done_tx.send(done).is_err() {
                        break;
                    }
                }
            })?;
        Ok((
            Self {
                jobs: Some(jobs_tx),
                thread: Some(thread),
                path,
            },
            done_rx,
        ))
    }

    /// The database file.
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    fn send(&self, job: Job) {
        if let Some(jobs) = &self.jobs {
            // The thread only stops when told to (close), so this cannot fail earlier.
            let _ = jobs.send(job);
        }
    }

    /// Queues a batch for commit.
    pub fn commit(&self, batch: Batch) {
        self.send(Job::Commit(batch));
    }

    /// Queues a snapshot (written after every commit queued before it).
    pub fn snapshot(&self, snapshot: Snapshot) {
        self.send(Job::Snapshot(Box::new(snapshot)));
    }

    /// Finishes the queued work and stops the thread.
    pub fn close(&mut self) {
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Writer {
    fn drop(&mut self) {
        self.close();
    }
}

/// Entries admitted but not yet committed, numbered in commit order.
#[derive(Debug, Default)]
pub struct Pending {
    next_seq: u64,
    waiting: Batch,
    in_flight: bool,
    /// Least time from the start of one commit to the start of the next.
    interval: Duration,
    last_start: Option<Instant>,
}

impl Pending {
    /// Numbering continues after `last_seq`; commits start at most once per `interval`.
    pub fn after(last_seq: u64, interval: Duration) -> Self {
        Self {
            next_seq: last_seq + 1,
            interval,
            ..Self::default()
        }
    }

    /// Queues an entry; returns its sequence number.
    pub fn push(&mut self, entry: Entry) -> u64 {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.waiting.push((seq, entry));
        seq
    }

    /// The next batch to write, when none is being written and the commit
    /// interval since the start of the last one has passed at `now`.
    pub fn take_batch(&mut self, now: Instant) -> Option<Batch> {
        if self.deferred_until().is_some_and(|at| now < at) {
            return None;
        }
        self.take_batch_now(now)
    }

    /// The next batch to write regardless of the commit interval (shutdown),
    /// when none is being written.
    pub fn take_batch_now(&mut self, now: Instant) -> Option<Batch> {
        if self.in_flight || self.waiting.is_empty() {
            return None;
        }
        self.in_flight = true;
        self.last_start = Some(now);
        Some(std::mem::take(&mut self.waiting))
    }

    /// When waiting entries may go to the writer, if they wait for the
    /// commit interval: `None` when nothing waits, a batch is being written,
    /// or no commit was started yet.
    pub fn deferred_until(&self) -> Option<Instant> {
        if self.in_flight || self.waiting.is_empty() {
            return None;
        }
        // An interval too large for `Instant` (the parameter's range
        // excludes it) would overflow; it defers nothing then.
        self.last_start.map(|t| t.checked_add(self.interval).unwrap_or(t))
    }

    /// Every waiting entry at once (no writer: nothing to wait for).
    pub fn take_all(&mut self) -> Batch {
        std::mem::take(&mut self.waiting)
    }

    /// The batch in flight was written.
    pub fn landed(&mut self) {
        self.in_flight = false;
    }

    /// Entries waiting for a commit (not the batch in flight).
    pub fn waiting(&self) -> impl Iterator<Item = &Entry> {
        self.waiting.iter().map(|(_, e)| e)
    }

    /// Entries waiting for a commit (not the batch in flight).
    pub fn backlog(&self) -> usize {
        self.waiting.len()
    }

    /// Whether nothing waits and nothing is being written.
    pub fn is_idle(&self) -> bool {
        self.waiting.is_empty() && !self.in_flight
    }

    /// Last sequence number handed out.
    pub fn last_seq(&self) -> u64 {
        self.next_seq.saturating_sub(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::LearnerValidParams;

    fn entry() -> Entry {
        Entry::Params(LearnerValidParams::default())
    }

    fn seqs(batch: Option<Batch>) -> Vec<u64> {
        batch.expect("a batch").into_iter().map(|(s, _)| s).collect()
    }

    #[test]
    fn commits_start_at_most_once_per_interval_and_take_what_waited() {
        let interval = Duration::from_millis(10);
        let mut p = Pending::after(4, interval);
        let t0 = Instant::now();
        p.push(entry());
        // Nothing committed before: at once.
        assert_eq!(seqs(p.take_batch(t0)), [5]);
        p.push(entry());
        assert_eq!(p.deferred_until(), None, "a batch is in flight");
        assert!(p.take_batch(t0).is_none());
        p.landed();
        p.push(entry());
        let due = t0 + interval;
        assert_eq!(p.deferred_until(), Some(due));
        assert!(p.take_batch(due - Duration::from_millis(1)).is_none());
        assert_eq!(seqs(p.take_batch(due)), [6, 7]);
        p.landed();
        // A quiet interval later an entry goes to disk at once.
        p.push(entry());
        assert_eq!(seqs(p.take_batch(due + interval * 5)), [8]);
        assert_eq!(p.last_seq(), 8);
    }

    #[test]
    fn shutdown_takes_the_batch_regardless_of_the_interval() {
        let mut p = Pending::after(0, Duration::from_secs(1));
        let t0 = Instant::now();
        p.push(entry());
        assert_eq!(seqs(p.take_batch(t0)), [1]);
        p.landed();
        p.push(entry());
        assert!(p.take_batch(t0).is_none());
        assert_eq!(seqs(p.take_batch_now(t0)), [2]);
        assert!(p.take_batch_now(t0).is_none(), "in flight");
        p.landed();
        assert!(p.is_idle());
        assert_eq!(p.deferred_until(), None, "nothing waits");
    }

    #[test]
    fn a_zero_interval_commits_back_to_back() {
        let mut p = Pending::after(0, Duration::ZERO);
        let t0 = Instant::now();
        for seq in 1..=3 {
            p.push(entry());
            assert_eq!(seqs(p.take_batch(t0)), [seq]);
            p.landed();
        }
    }
}
