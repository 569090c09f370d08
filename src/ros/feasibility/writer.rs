//! Group commit: journal entries wait in [`Pending`] while the previous
//! batch is being written, then go to disk together in one transaction on a
//! writer thread, so the node's loop never blocks on fsync and a burst of
//! outcomes costs one fsync per batch, not per outcome.

use std::path::PathBuf;
use std::sync::mpsc as std_mpsc;
use std::thread::JoinHandle;

use tokio::sync::mpsc;

use crate::persist::{Entry, PersistError, Snapshot, StateDb};

/// Work for the writer thread, done in order.
enum Job {
    Commit(Vec<(u64, Entry)>),
    Snapshot(Box<Snapshot>),
}

/// What the writer thread reports back.
pub enum Done {
    /// These entries are durable, in this order.
    Committed(Vec<(u64, Entry)>),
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
    pub fn commit(&self, batch: Vec<(u64, Entry)>) {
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
    waiting: Vec<(u64, Entry)>,
    in_flight: bool,
}

impl Pending {
    /// Numbering continues after `last_seq`.
    pub fn after(last_seq: u64) -> Self {
        Self {
            next_seq: last_seq + 1,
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

    /// The next batch to write, when none is being written.
    pub fn take_batch(&mut self) -> Option<Vec<(u64, Entry)>> {
        if self.in_flight || self.waiting.is_empty() {
            return None;
        }
        self.in_flight = true;
        Some(std::mem::take(&mut self.waiting))
    }

    /// Every waiting entry at once (no writer: nothing to wait for).
    pub fn take_all(&mut self) -> Vec<(u64, Entry)> {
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
