//! The time the step spends in sections that run on one thread, for `spheroflow bench`: on a
//! machine with more cores those sections do not get faster, so their share of the step bounds
//! the gain from more threads (Amdahl).
//!
//! A section is timed with [`on_one_thread`]. The clock is kept per thread: a step's systems all
//! run on the one thread that runs the schedule (parallel loops inside them fan out from it), so
//! the sections of one simulation add up on that thread, and [`take`] hands them to the phase
//! timing of the same schedule. It counts only once [`start`] was called on that thread (the
//! phase timing does that), so that runs without timings pay nothing but a flag test.

use std::cell::Cell;
use std::time::Instant;

thread_local! {
    /// Whether sections are timed on this thread.
    static TIMING: Cell<bool> = const { Cell::new(false) };
    /// Seconds in sections since the last [`take`].
    static SECONDS: Cell<f64> = const { Cell::new(0.0) };
}

/// Time sections on this thread from now on.
pub fn start() {
    TIMING.with(|t| t.set(true));
}

/// Run `f`, a section that runs on this thread alone, charging its wall time to this thread's
/// clock when timing is on.
#[inline]
pub fn on_one_thread<R>(f: impl FnOnce() -> R) -> R {
    if !TIMING.with(Cell::get) {
        return f();
    }
    let start = Instant::now();
    let result = f();
    let elapsed = start.elapsed().as_secs_f64();
    SECONDS.with(|s| s.set(s.get() + elapsed));
    result
}

/// The seconds spent in sections on this thread since the last call.
pub fn take() -> f64 {
    SECONDS.with(|s| s.replace(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sections count only once timing is on, add up, and are handed out once.
    #[test]
    fn sections_add_up_once_timing_is_on() {
        let sleep = || std::thread::sleep(std::time::Duration::from_millis(5));
        on_one_thread(sleep);
        assert_eq!(take(), 0.0, "counted before timing was on");
        start();
        on_one_thread(sleep);
        on_one_thread(sleep);
        let seconds = take();
        assert!(seconds >= 0.010, "two sleeps of 5 ms took {seconds} s");
        assert_eq!(take(), 0.0, "handed out twice");
    }
}
