//! Why an outcome or a query is refused, and the checks on object extents.

/// Why an outcome was rejected. Each reason has its own counter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Rejection {
    /// `source` is empty.
    #[error("empty source")]
    EmptySource,
    /// `source` is longer than [`MAX_SOURCE_BYTES`].
    #[error("source is {0} bytes long, at most {MAX_SOURCE_BYTES} allowed")]
    SourceTooLong(usize),
    /// `object_extents` does not hold exactly three values.
    #[error("object_extents must hold 3 values (a_x, a_y, a_z), got {0}")]
    WrongLength(usize),
    /// A NaN or infinite extent.
    #[error("object_extents[{index}] is not finite: {value}")]
    NotFinite {
        /// Position in the array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A zero or negative extent.
    #[error("object_extents[{index}] must be > 0 m, got {value}")]
    NotPositive {
        /// Position in the array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An extent beyond [`MAX_EXTENT_M`].
    #[error("object_extents[{index}] must be at most {MAX_EXTENT_M} m, got {value:e}")]
    TooLarge {
        /// Position in the array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Extents not in canonical order.
    #[error("object_extents must be sorted a_x <= a_y <= a_z, got {0:?}")]
    NotSorted(Vec<f64>),
    /// No selection map has this orientation.
    #[error("unknown orientation '{given}', expected one of {known}")]
    UnknownOrientation {
        /// The orientation given (cut to 64 characters).
        given: String,
        /// The known ones.
        known: String,
    },
    /// No selection map has this approach (for this orientation).
    #[error("unknown approach '{given}', expected one of {known}")]
    UnknownApproach {
        /// The approach given (cut to 64 characters).
        given: String,
        /// The known ones.
        known: String,
    },
    /// The (source, trial_id) pair was seen before.
    #[error("duplicate trial id {trial_id} from source '{source_name}'")]
    Duplicate {
        /// The source (cut to 64 characters).
        source_name: String,
        /// The repeated trial id.
        trial_id: u64,
    },
    /// A source not seen before, while
    /// [`FeasibilityState::max_sources`](super::FeasibilityState::max_sources)
    /// sources are tracked already.
    #[error(
        "new source '{source_name}' refused: {limit} sources are tracked already (parameter \
         max_sources), each with a window of trial ids for duplicate detection"
    )]
    TooManySources {
        /// The new source (cut to 64 characters).
        source_name: String,
        /// The limit in force.
        limit: usize,
    },
    /// [`MAX_UNLEARNED`] outcomes wait for their commit or to be learned
    /// already: this one is dropped unseen (its trial id stays free, so it is
    /// learned when re-sent).
    #[error(
        "dropped: {MAX_UNLEARNED} outcomes wait for their commit or to be learned already (the \
         node is overloaded); re-send it"
    )]
    Overloaded,
}

impl Rejection {
    /// Short name of the reason, used as a counter key in /diagnostics.
    pub fn kind(&self) -> &'static str {
        match self {
            Rejection::EmptySource => "empty_source",
            Rejection::SourceTooLong(_) => "source_too_long",
            Rejection::WrongLength(_) => "wrong_length",
            Rejection::NotFinite { .. } => "not_finite",
            Rejection::NotPositive { .. } => "not_positive",
            Rejection::TooLarge { .. } => "too_large",
            Rejection::NotSorted(_) => "not_sorted",
            Rejection::UnknownOrientation { .. } => "unknown_orientation",
            Rejection::UnknownApproach { .. } => "unknown_approach",
            Rejection::Duplicate { .. } => "duplicate",
            Rejection::TooManySources { .. } => "too_many_sources",
            Rejection::Overloaded => "overloaded",
        }
    }
}

/// Largest object extent accepted, in meters.
///
/// No gripper closes on an object this long; a larger value is an encoding
/// or unit error. It also keeps learned points far inside the core's
/// numeric limit ([`crate::core::exemplar::MAX_ABS_ATTRIBUTE`]).
pub const MAX_EXTENT_M: f64 = 100.0;

/// Longest `source` accepted, in bytes (UTF-8).
///
/// The source is stored with every outcome (journal and snapshots) and kept
/// as a key of the duplicate filter, so an unbounded one is unbounded memory
/// and disk: 5,000 outcomes with a 64 KiB source grew the state by 407 MB.
/// A robot or gripper name, even a fully qualified ROS name with a host
/// prefix, fits in 256 bytes.
pub const MAX_SOURCE_BYTES: usize = 256;

/// Default of the `max_unlearned` parameter: most outcomes admitted but not
/// learned yet (waiting for their commit, in it, or committed and waiting to
/// be learned): 100,000, about 3 s of the highest rate measured
/// (docs/DURABILITY.md) and at most about 60 MB.
///
/// The node takes outcomes off the DDS reader as they arrive, before any
/// long work; while this many wait it takes none, so the outcome reader
/// (keep-all, acknowledging only what the node took) holds them
/// unacknowledged and the publishers' send windows push back on them
/// (`crate::ros::qos::outcomes`). [`Rejection::Overloaded`] is the guard
/// behind that: an outcome taken beyond the limit would be refused, counted
/// and logged rather than lost silently.
pub const MAX_UNLEARNED: u64 = 100_000;

/// Longest name echoed back in a rejection; a hostile multi-megabyte name
/// would otherwise be copied into every log line and response.
const ECHO_MAX_CHARS: usize = 64;

/// `s` as echoed in a message: cut to `ECHO_MAX_CHARS` characters.
pub fn echo(s: &str) -> String {
    match s.char_indices().nth(ECHO_MAX_CHARS) {
        Some((end, _)) => format!("{}... ({} bytes)", &s[..end], s.len()),
        None => s.to_owned(),
    }
}

/// Checks extents: exactly 3 finite values in (0, [`MAX_EXTENT_M`]] in
/// ascending order.
pub fn check_extents(extents: &[f64]) -> Result<[f64; 3], Rejection> {
    let [a, b, c] = extents else {
        return Err(Rejection::WrongLength(extents.len()));
    };
    for (index, &value) in extents.iter().enumerate() {
        if !value.is_finite() {
            return Err(Rejection::NotFinite { index, value });
        }
        if value <= 0.0 {
            return Err(Rejection::NotPositive { index, value });
        }
        if value > MAX_EXTENT_M {
            return Err(Rejection::TooLarge { index, value });
        }
    }
    if !(a <= b && b <= c) {
        return Err(Rejection::NotSorted(extents.to_vec()));
    }
    Ok([*a, *b, *c])
}
