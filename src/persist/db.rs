//! The state database: one SQLite file, `state.sqlite3`, in the state
//! directory, in WAL mode with `synchronous = FULL`, so a transaction that
//! returned is on disk (fsync of the WAL) and survives a crash or power cut.

use std::path::{Path, PathBuf};

use rusqlite::{Connection, OpenFlags, OptionalExtension, params};

use super::entry::{Entry, OutcomeRecord, parse_fleet, parse_params};
use super::snapshot::{SNAPSHOT_VERSION, Snapshot};

/// Schema version in `meta`; a database of another version is refused.
pub const SCHEMA_VERSION: i64 = 1;
/// File name inside the state directory.
pub const DB_FILE: &str = "state.sqlite3";
/// Snapshots kept: the newest and one before it, for when the newest is damaged.
const SNAPSHOTS_KEPT: i64 = 2;

/// Why the state could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PersistError {
    /// SQLite refused (disk full, read-only, locked, not a database, damaged pages).
    #[error("{path}: {what}: {source}")]
    Sqlite {
        /// The database file.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// SQLite's error.
        source: rusqlite::Error,
    },
    /// The state directory cannot be created or written.
    #[error("{path}: cannot create or write the state directory: {source}")]
    Dir {
        /// The directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A journal entry fails its checksum or cannot be decoded.
    #[error(
        "{path}: journal entry {seq} is damaged ({reason}); entries before it are intact. \
         Refusing to run on it: copy what is intact with `darling recover --state-dir DIR --out NEW_DIR`"
    )]
    CorruptEntry {
        /// The database file.
        path: PathBuf,
        /// Sequence number of the bad entry.
        seq: u64,
        /// What is wrong.
        reason: String,
    },
    /// The database belongs to another schema or another set of maps.
    #[error("{path}: {reason}")]
    Incompatible {
        /// The database file.
        path: PathBuf,
        /// What differs.
        reason: String,
    },
}

/// The open state database.
pub struct StateDb {
    conn: Connection,
    path: PathBuf,
    /// For [`StateDb::open_copy`]: the private copy, removed after `conn` closes.
    _scratch: Option<Scratch>,
}

/// A private directory removed when dropped.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A snapshot row as stored, checked or not.
#[derive(Debug)]
pub struct StoredSnapshot {
    /// Last journal entry it includes.
    pub seq: u64,
    /// The decoded snapshot, or why it cannot be used.
    pub snapshot: Result<Snapshot, String>,
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS journal (
  seq INTEGER PRIMARY KEY,
  kind INTEGER NOT NULL,
  source TEXT, trial_id INTEGER, orientation TEXT, approach TEXT,
  a_x REAL, a_y REAL, a_z REAL, success INTEGER,
  params TEXT,
  crc INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS snapshots (
  seq INTEGER PRIMARY KEY, version INTEGER NOT NULL, body BLOB NOT NULL, crc INTEGER NOT NULL);
";

impl StateDb {
    /// Opens (creating if needed) the database in `dir` for writing, and
    /// takes it exclusively: a second process on the same directory is refused.
    /// `maps` names the selection maps; a database made for others is refused.
    pub fn open(dir: &Path, maps: &str) -> Result<Self, PersistError> {
        std::fs::create_dir_all(dir).map_err(|source| PersistError::Dir {
            path: dir.to_owned(),
            source,
        })?;
        probe_writable(dir)?;
        let path = dir.join(DB_FILE);
        let conn = Connection::open(&path).map_err(sql(&path, "cannot open"))?;
        let db = Self {
            conn,
            path,
            _scratch: None,
        };
        // BEGIN IMMEDIATE takes the write lock now and, in exclusive mode, keeps it.
        db.conn
            .execute_batch(&format!(
                "PRAGMA locking_mode = EXCLUSIVE; PRAGMA journal_mode = WAL; PRAGMA synchronous = FULL; \
                 BEGIN IMMEDIATE; {SCHEMA}"
            ))
            .map_err(db.err(
                "cannot take and set up the database (when locked: another node uses this state_dir)",
            ))?;
        db.check_meta(maps, true)?;
        db.conn
            .execute_batch("COMMIT")
            .map_err(db.err("cannot write the schema"))?;
        Ok(db)
    }

    /// Opens an existing database without writing to it (export, inspection).
    pub fn open_read_only(dir: &Path, maps: Option<&str>) -> Result<Self, PersistError> {
        let path = dir.join(DB_FILE);
        if !path.is_file() {
            return Err(PersistError::Incompatible {
                reason: "no state database here".into(),
                path,
            });
        }
        let conn = Connection::open_with_flags(&path, OpenFlags::SQLITE_OPEN_READ_ONLY)
            .map_err(sql(&path, "cannot open"))?;
        let db = Self {
            conn,
            path,
            _scratch: None,
        };
        if let Some(maps) = maps {
            db.check_meta(maps, false)?;
        }
        Ok(db)
    }

    /// Opens a private copy of the database in `dir` (and of its write-ahead
    /// log, whose committed transactions it holds), writing nothing into
    /// `dir`: for a read-only or failing medium and for `darling recover`.
    ///
    /// SQLite cannot open a WAL database read-only in a directory where it
    /// cannot create the `-shm` index, and where it can, it leaves `-shm`
    /// and `-wal` files behind, so the copy is the way to read without
    /// writing. The copy goes away when the returned handle is dropped.
    /// Errors name the source file.
    pub fn open_copy(dir: &Path, maps: &str) -> Result<Self, PersistError> {
        let source = dir.join(DB_FILE);
        if !source.is_file() {
            return Err(PersistError::Incompatible {
                reason: "no state database here".into(),
                path: source,
            });
        }
        let scratch = Scratch(scratch_dir());
        std::fs::create_dir_all(&scratch.0).map_err(|e| PersistError::Dir {
            path: scratch.0.clone(),
            source: e,
        })?;
        let copy = scratch.0.join(DB_FILE);
        let copy_file = |from: &Path, to: &Path| {
            std::fs::copy(from, to).map_err(|e| PersistError::Dir {
                path: from.to_owned(),
                source: e,
            })
        };
        copy_file(&source, &copy)?;
        let wal = dir.join(format!("{DB_FILE}-wal"));
        if wal.is_file() {
            copy_file(&wal, &scratch.0.join(format!("{DB_FILE}-wal")))?;
        }
        let conn = Connection::open_with_flags(&copy, OpenFlags::SQLITE_OPEN_READ_WRITE)
            .map_err(sql(&source, "cannot open"))?;
        let db = Self {
            conn,
            path: source,
            _scratch: Some(scratch),
        };
        db.check_meta(maps, false)?;
        Ok(db)
    }

    /// Lowest sequence number in the journal (`None` when it is empty). A
    /// recovered state's journal may start after 1: its newest snapshot
    /// stands for the entries before.
    pub fn first_seq(&self) -> Result<Option<u64>, PersistError> {
        self.conn
            .query_row("SELECT MIN(seq) FROM journal", [], |r| r.get::<_, Option<i64>>(0))
            .map(|s| s.map(|s| s as u64))
            .map_err(self.err("cannot read the journal"))
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn err(&self, what: &'static str) -> impl FnOnce(rusqlite::Error) -> PersistError + '_ {
        sql(&self.path, what)
    }

    fn check_meta(&self, maps: &str, create: bool) -> Result<(), PersistError> {
        let get = |key: &str| -> Result<Option<String>, PersistError> {
            self.conn
                .query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
                .optional()
                .map_err(self.err("cannot read the schema version"))
        };
        let incompatible = |reason: String| PersistError::Incompatible {
            path: self.path.clone(),
            reason,
        };
        match get("schema_version")? {
            None if create => {
                self.conn
                    .execute(
                        "INSERT INTO meta (key, value) VALUES ('schema_version', ?1), ('maps', ?2)",
                        params![SCHEMA_VERSION.to_string(), maps],
                    )
                    .map_err(self.err("cannot write the schema version"))?;
                return Ok(());
            }
            None => {
                return Err(incompatible(
                    "no schema version: not a darling_grasp state database".into(),
                ));
            }
            Some(v) if v != SCHEMA_VERSION.to_string() => {
                return Err(incompatible(format!(
                    "schema version {v}, this program reads {SCHEMA_VERSION}"
                )));
            }
            Some(_) => {}
        }
        match get("maps")? {
            Some(m) if m == maps => Ok(()),
            other => Err(incompatible(format!(
                "made for the selection maps {other:?}, this program has {maps:?}"
            ))),
        }
    }

    /// Highest committed sequence number (0 when the journal is empty).
    pub fn last_seq(&self) -> Result<u64, PersistError> {
        self.conn
            .query_row("SELECT COALESCE(MAX(seq), 0) FROM journal", [], |r| {
                r.get::<_, i64>(0)
            })
            .map(|s| s as u64)
            .map_err(self.err("cannot read the journal"))
    }

    /// Commits `entries` as one transaction (group commit): when this
    /// returns Ok, all of them are durable; on error, none is.
    pub fn append(&mut self, entries: &[(u64, Entry)]) -> Result<(), PersistError> {
        let path = self.path.clone();
        let tx = self
            .conn
            .transaction()
            .map_err(sql(&path, "cannot begin a commit"))?;
        {
            let mut stmt = tx
                .prepare_cached(
                    "INSERT INTO journal (seq, kind, source, trial_id, orientation, approach, a_x, a_y, a_z, \
                     success, params, crc) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)",
                )
                .map_err(sql(&path, "cannot prepare a commit"))?;
            for (seq, entry) in entries {
                let crc = i64::from(entry.checksum(*seq));
                let r = match entry {
                    Entry::Outcome(o) => stmt.execute(params![
                        *seq as i64,
                        entry.kind(),
                        o.source,
                        o.trial_id as i64,
                        o.orientation,
                        o.approach,
                        o.extents[0],
                        o.extents[1],
                        o.extents[2],
                        o.success,
                        None::<String>,
                        crc
                    ]),
                    Entry::Params(_) | Entry::Fleet(_) => stmt.execute(params![
                        *seq as i64,
                        entry.kind(),
                        None::<String>,
                        None::<i64>,
                        None::<String>,
                        None::<String>,
                        None::<f64>,
                        None::<f64>,
                        None::<f64>,
                        None::<bool>,
                        entry.params_column(),
                        crc
                    ]),
                };
                r.map_err(sql(&path, "cannot write a journal entry"))?;
            }
        }
        tx.commit().map_err(sql(&path, "cannot commit"))
    }

    /// Calls `f` on every entry after `after`, in order, checking each one's
    /// checksum and that sequence numbers have no gap.
    pub fn for_each_entry(
        &self,
        after: u64,
        mut f: impl FnMut(u64, Entry) -> Result<(), String>,
    ) -> Result<u64, PersistError> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT seq, kind, source, trial_id, orientation, approach, a_x, a_y, a_z, success, params, crc \
                 FROM journal WHERE seq > ?1 ORDER BY seq",
            )
            .map_err(self.err("cannot read the journal"))?;
        let mut rows = stmt
            .query([after as i64])
            .map_err(self.err("cannot read the journal"))?;
        let mut expected = after + 1;
        let mut count = 0;
        loop {
            let row = match rows.next() {
                Ok(Some(row)) => row,
                Ok(None) => break,
                Err(e) => {
                    return Err(PersistError::CorruptEntry {
                        path: self.path.clone(),
                        seq: expected,
                        reason: format!("SQLite: {e}"),
                    });
                }
            };
            let corrupt = |seq: u64, reason: String| PersistError::CorruptEntry {
                path: self.path.clone(),
                seq,
                reason,
            };
            let seq = row
                .get::<_, i64>(0)
                .map_err(|e| corrupt(expected, e.to_string()))? as u64;
            if seq != expected {
                return Err(corrupt(expected, format!("missing (the next entry is {seq})")));
            }
            let (entry, crc) = decode_row(row).map_err(|e| corrupt(seq, e))?;
            if entry.checksum(seq) != crc {
                return Err(corrupt(seq, "checksum mismatch".into()));
            }
            f(seq, entry).map_err(|e| corrupt(seq, e))?;
            expected += 1;
            count += 1;
        }
        Ok(count)
    }

    /// Stores a snapshot and drops all but the newest `SNAPSHOTS_KEPT` (2).
    pub fn save_snapshot(&mut self, snapshot: &Snapshot) -> Result<(), PersistError> {
        let body = snapshot.encode();
        let crc = i64::from(crc32fast::hash(&body));
        let path = self.path.clone();
        let tx = self
            .conn
            .transaction()
            .map_err(sql(&path, "cannot begin a snapshot"))?;
        tx.execute(
            "INSERT OR REPLACE INTO snapshots (seq, version, body, crc) VALUES (?1, ?2, ?3, ?4)",
            params![snapshot.seq as i64, SNAPSHOT_VERSION, body, crc],
        )
        .map_err(sql(&path, "cannot write a snapshot"))?;
        tx.execute(
            "DELETE FROM snapshots WHERE seq NOT IN (SELECT seq FROM snapshots ORDER BY seq DESC LIMIT ?1)",
            [SNAPSHOTS_KEPT],
        )
        .map_err(sql(&path, "cannot drop old snapshots"))?;
        tx.commit().map_err(sql(&path, "cannot commit a snapshot"))
    }

    /// Offers the stored snapshots to `accept`, newest first, each decoded
    /// and checked, until it takes one; returns what it made of that one.
    /// An older snapshot is read only when every newer one was refused, so a
    /// restart with an intact newest snapshot decodes that one alone.
    pub fn first_snapshot<T>(
        &self,
        mut accept: impl FnMut(StoredSnapshot) -> Option<T>,
    ) -> Result<Option<T>, PersistError> {
        let mut stmt = self
            .conn
            .prepare("SELECT seq, version, body, crc FROM snapshots ORDER BY seq DESC")
            .map_err(self.err("cannot read the snapshots"))?;
        let rows = stmt
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, Vec<u8>>(2)?,
                    r.get::<_, i64>(3)?,
                ))
            })
            .map_err(self.err("cannot read the snapshots"))?;
        for row in rows {
            let (seq, version, body, crc) = row.map_err(self.err("cannot read a snapshot"))?;
            let snapshot = if !super::snapshot::readable_version(version) {
                Err(super::snapshot::unreadable_version(version))
            } else if i64::from(crc32fast::hash(&body)) != crc {
                Err("checksum mismatch".into())
            } else {
                Snapshot::decode(&body).and_then(|s| {
                    if s.seq == seq as u64 {
                        Ok(s)
                    } else {
                        Err(format!("holds entry {} but is filed under {seq}", s.seq))
                    }
                })
            };
            if let Some(taken) = accept(StoredSnapshot {
                seq: seq as u64,
                snapshot,
            }) {
                return Ok(Some(taken));
            }
        }
        Ok(None)
    }
}

/// A new directory path under the system's temporary directory.
fn scratch_dir() -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    std::env::temp_dir().join(format!("darling-state-{}-{nanos}", std::process::id()))
}

/// Names a read-only or full directory plainly, before SQLite's own
/// (vaguer) error for it.
fn probe_writable(dir: &Path) -> Result<(), PersistError> {
    let probe = dir.join(".write_probe");
    let written = std::fs::write(&probe, b"x");
    let _ = std::fs::remove_file(&probe);
    written.map_err(|source| PersistError::Dir {
        path: dir.to_owned(),
        source,
    })
}

fn sql(path: &Path, what: &'static str) -> impl FnOnce(rusqlite::Error) -> PersistError {
    let path = path.to_owned();
    move |source| PersistError::Sqlite { path, what, source }
}

fn decode_row(row: &rusqlite::Row<'_>) -> Result<(Entry, u32), String> {
    let e = |e: rusqlite::Error| e.to_string();
    let crc =
        u32::try_from(row.get::<_, i64>(11).map_err(e)?).map_err(|_| "bad checksum value".to_owned())?;
    let entry = match row.get::<_, i64>(1).map_err(e)? {
        0 => Entry::Outcome(OutcomeRecord {
            source: row.get(2).map_err(e)?,
            trial_id: row.get::<_, i64>(3).map_err(e)? as u64,
            orientation: row.get(4).map_err(e)?,
            approach: row.get(5).map_err(e)?,
            extents: [
                row.get(6).map_err(e)?,
                row.get(7).map_err(e)?,
                row.get(8).map_err(e)?,
            ],
            success: row.get(9).map_err(e)?,
        }),
        1 => Entry::Params(parse_params(&row.get::<_, String>(10).map_err(e)?)?),
        2 => Entry::Fleet(parse_fleet(&row.get::<_, String>(10).map_err(e)?)?),
        k => return Err(format!("unknown entry kind {k}")),
    };
    Ok((entry, crc))
}
