//! What the node notices while taking outcomes off its DDS reader: samples a
//! publisher numbered that never arrived.
//!
//! A reliable DDS writer numbers its samples 1, 2, 3, ... and a reliable
//! reader receives them in order. A sample that never reaches the node
//! leaves a hole in that numbering: overwritten in the reader's bounded
//! history before it was taken, declared lost by the writer (its own
//! history was full), or sent while the node was paused long enough for the
//! writer to drop it. Each is an outcome the node can never learn unless it
//! is re-sent, so the node counts them (`outcomes_missed` in /diagnostics)
//! and logs them instead of losing them without a trace.

use std::collections::HashMap;

use ros2_client::Gid;

/// Publishers followed at once; beyond it the oldest record is dropped
/// (a publisher seen again then starts over, missing nothing in between).
pub const MAX_TRACKED_PUBLISHERS: usize = 4096;

/// The last sequence number received from each publisher.
#[derive(Debug, Default)]
pub struct SequenceWatch {
    last: HashMap<Gid, (i64, u64)>,
    seen: u64,
}

impl SequenceWatch {
    /// Notes sample `sn` from `publisher`; returns how many of its samples
    /// before this one were never received (0 for the first one seen).
    pub fn note(&mut self, publisher: Gid, sn: i64) -> u64 {
        self.seen += 1;
        if !self.last.contains_key(&publisher) && self.last.len() >= MAX_TRACKED_PUBLISHERS {
            self.forget_oldest();
        }
        let seen = self.seen;
        match self.last.insert(publisher, (sn, seen)) {
            Some((prev, _)) if sn > prev => u64::try_from(sn - prev - 1).unwrap_or(0),
            Some((prev, at)) => {
                // Out of order or repeated: not a hole; keep the highest.
                self.last.insert(publisher, (prev, at.max(seen)));
                0
            }
            None => 0,
        }
    }

    fn forget_oldest(&mut self) {
        if let Some(oldest) = self.last.iter().min_by_key(|(_, (_, at))| *at).map(|(g, _)| *g) {
            self.last.remove(&oldest);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gid(n: u8) -> Gid {
        let mut b = [0u8; 16];
        b[0] = n;
        Gid::from(b)
    }

    #[test]
    fn holes_are_counted_per_publisher() {
        let mut w = SequenceWatch::default();
        assert_eq!(w.note(gid(1), 5), 0, "a volatile reader may start anywhere");
        assert_eq!(w.note(gid(1), 6), 0);
        assert_eq!(w.note(gid(2), 1), 0);
        assert_eq!(w.note(gid(1), 10), 3);
        assert_eq!(w.note(gid(2), 2), 0);
        assert_eq!(w.note(gid(1), 9), 0, "late or repeated samples are no hole");
        assert_eq!(w.note(gid(1), 11), 0);
    }

    #[test]
    fn the_record_stays_bounded() {
        let mut w = SequenceWatch::default();
        for i in 0..(MAX_TRACKED_PUBLISHERS as u32 + 100) {
            let mut b = [0u8; 16];
            b[..4].copy_from_slice(&i.to_be_bytes());
            w.note(Gid::from(b), 1);
        }
        assert_eq!(w.last.len(), MAX_TRACKED_PUBLISHERS);
    }
}
