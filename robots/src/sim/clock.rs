//! `SimClock`: the simulated time every machine of a simulating process reads (integer
//! nanoseconds, advanced only by the world's steps, so runs are reproducible).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// One world tick (§2.2): 10 ms.
pub const DT_NS: u64 = 10_000_000;
/// The tick in seconds.
pub const DT: f64 = 0.01;

/// A shared handle on the simulated time.
#[derive(Clone, Debug, Default)]
pub struct SimClock(Arc<AtomicU64>);

impl SimClock {
    pub fn new() -> SimClock {
        SimClock::default()
    }

    pub fn nanos(&self) -> u64 {
        self.0.load(Ordering::SeqCst)
    }

    /// Seconds since the world started.
    pub fn seconds(&self) -> f64 {
        self.nanos() as f64 * 1e-9
    }

    pub(crate) fn advance(&self, ns: u64) {
        self.0.fetch_add(ns, Ordering::SeqCst);
    }
}
