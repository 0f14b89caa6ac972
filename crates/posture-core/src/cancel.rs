//! Cancellation: the one way a long computation learns that the user stopped it.
//!
//! A front end owns an [`AtomicBool`] (the CLI's Ctrl-C / SIGTERM handler sets a static one,
//! Python's `run_interruptible` one per call) and hands the computation a [`Cancel`], a
//! borrowed, copyable view of it. Every loop that can run long (the closed loop's steps, the
//! NQR's Newton iterations, an ensemble's runs, a study's evaluations, the metrics' lag
//! loops) checks [`Cancel::is_cancelled`] at least once per unit of work of bounded length,
//! and a computation that stops returns [`Interrupted`] (always [`ErrorKind::Interrupted`]:
//! exit code 130, Python `KeyboardInterrupt`), never a partial result that looks like data.

use std::sync::atomic::{AtomicBool, Ordering};

use thiserror::Error;

use crate::{Classify, ErrorKind};

/// A borrowed stop flag (see the module docs); [`Cancel::NEVER`] for a computation nobody
/// can stop.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cancel<'a>(Option<&'a AtomicBool>);

impl<'a> Cancel<'a> {
    /// A token that is never cancelled.
    pub const NEVER: Cancel<'static> = Cancel(None);

    /// The token of `flag`: cancelled once `flag` is `true`.
    pub fn new(flag: &'a AtomicBool) -> Self {
        Self(Some(flag))
    }

    /// The token of an optional flag (`None`: never cancelled), the form the older
    /// `stop: Option<&AtomicBool>` parameters take.
    pub fn from_option(flag: Option<&'a AtomicBool>) -> Self {
        Self(flag)
    }

    /// The flag, if any (to hand on to an API that takes `Option<&AtomicBool>`).
    pub fn flag(self) -> Option<&'a AtomicBool> {
        self.0
    }

    /// Whether the flag is set.
    pub fn is_cancelled(self) -> bool {
        self.0.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Interrupted)` when the flag is set: `cancel.check()?` in a loop.
    pub fn check(self) -> Result<(), Interrupted> {
        if self.is_cancelled() {
            Err(Interrupted)
        } else {
            Ok(())
        }
    }
}

impl<'a> From<&'a AtomicBool> for Cancel<'a> {
    fn from(flag: &'a AtomicBool) -> Self {
        Self::new(flag)
    }
}

impl<'a> From<Option<&'a AtomicBool>> for Cancel<'a> {
    fn from(flag: Option<&'a AtomicBool>) -> Self {
        Self::from_option(flag)
    }
}

/// A computation stopped because its [`Cancel`] was set: it returns no result. Always
/// [`ErrorKind::Interrupted`].
#[derive(Debug, Error, Clone, Copy, PartialEq, Eq)]
#[error("interrupted")]
pub struct Interrupted;

impl Classify for Interrupted {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Interrupted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_follows_its_flag() {
        assert!(!Cancel::NEVER.is_cancelled());
        assert!(Cancel::NEVER.check().is_ok());
        let flag = AtomicBool::new(false);
        let c = Cancel::new(&flag);
        assert!(!c.is_cancelled());
        flag.store(true, Ordering::SeqCst);
        assert!(c.is_cancelled());
        assert_eq!(c.check(), Err(Interrupted));
        assert!(Cancel::from(Some(&flag)).is_cancelled());
        assert!(!Cancel::from(None).is_cancelled());
        assert_eq!(Interrupted.kind(), ErrorKind::Interrupted);
    }
}
