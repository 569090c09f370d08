//! Whether a test that needs private namespaces can have them here.
//!
//! The DDS tests re-run themselves under `unshare` so their traffic stays on
//! loopback; that needs root. A contributor's plain `cargo test` skips them
//! with a visible line; `scripts/test.sh` (root, the whole suite) sets
//! [`FULL_SUITE`], and there nothing is skipped: a missing prerequisite fails
//! the test.

use std::io::Write as _;
use std::process::{Command, Stdio};

/// Set by `scripts/test.sh`, which runs every test as root in a private
/// network namespace.
pub const FULL_SUITE: &str = "DARLING_TEST_IN_NETNS";

/// Whether `test` can re-run itself under `unshare <flags>`: always under
/// the full suite (which then fails loudly if it cannot), otherwise when
/// `unshare <flags> true` succeeds. When it cannot, prints
/// `<test>: skipped: ...` and returns false.
pub fn can_unshare(test: &str, flags: &[&str]) -> bool {
    if std::env::var_os(FULL_SUITE).is_some() {
        return true;
    }
    let probe = Command::new("unshare")
        .args(flags)
        .arg("true")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
    let why = match probe {
        Ok(status) if status.success() => return true,
        Ok(status) => format!("`unshare {}` refused ({status})", flags.join(" ")),
        Err(e) => format!("cannot run `unshare` ({e})"),
    };
    // Straight to the process's stderr: libtest hides `eprintln!` output of
    // a passing test.
    let _ = writeln!(
        std::io::stderr(),
        "{test}: skipped: needs root for unshare {} ({why}); run scripts/test.sh",
        flags.join(" ")
    );
    false
}
