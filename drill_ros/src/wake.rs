//! Waking a node's loop when one of its DDS readers has data, instead of sleeping a fixed time
//! between polls. RustDDS signals each reader (and each service server, which is a reader of
//! requests) through mio; a node registers the readers it serves and blocks in [`Wake::wait`]
//! until one of them is readable or a timeout passes.
//!
//! The readiness is edge-triggered: a reader signals new data once. Every loop therefore drains
//! its readers (`take` until `None`) before it waits again, and data that arrives between the
//! last `take` and the wait is still seen, since the signal stays pending in the poll.
//!
//! A loop that cannot afford to drain every reader on every pass (the plant's 10 kHz physics
//! steps) asks [`Wake::take_signal`] instead, which is one non-blocking poll: it drains only
//! after a signal. A signal that a blocking [`Wake::wait`] consumed while waiting for one
//! particular reader is remembered for it, so the other readers are still served.

use std::io;
use std::time::Duration;

use mio::event::Source;
use mio::{Events, Interest, Poll, Token};

pub struct Wake {
    poll: Poll,
    events: Events,
    registered: usize,
    signalled: bool,
}

impl Wake {
    pub fn new() -> io::Result<Self> {
        Ok(Self {
            poll: Poll::new()?,
            events: Events::with_capacity(64),
            registered: 0,
            signalled: false,
        })
    }

    /// Wakes [`Wake::wait`] when `source` becomes readable.
    pub fn register<S: Source + ?Sized>(&mut self, source: &mut S) -> io::Result<()> {
        self.poll
            .registry()
            .register(source, Token(self.registered), Interest::READABLE)?;
        self.registered += 1;
        Ok(())
    }

    /// Blocks until a registered reader has data or `timeout` passes; returns whether one woke
    /// it. An interrupted wait (a signal, as Ctrl-C) returns early, so the caller sees the stop.
    pub fn wait(&mut self, timeout: Duration) -> bool {
        let woke = match self.poll.poll(&mut self.events, Some(timeout)) {
            Ok(()) => !self.events.is_empty(),
            Err(_) => false,
        };
        self.signalled |= woke;
        woke
    }

    /// Whether a registered reader has signalled data since the last call, without blocking:
    /// signals consumed by [`Wake::wait`] in between count. A failed poll counts as a signal,
    /// so the caller drains its readers rather than miss data.
    pub fn take_signal(&mut self) -> bool {
        let failed = self
            .poll
            .poll(&mut self.events, Some(Duration::ZERO))
            .is_err();
        let now = failed || !self.events.is_empty();
        std::mem::take(&mut self.signalled) || now
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn a_wait_with_nothing_registered_lasts_its_timeout() {
        let mut w = Wake::new().unwrap();
        let t0 = Instant::now();
        assert!(!w.wait(Duration::from_millis(20)));
        assert!(t0.elapsed() >= Duration::from_millis(19));
    }

    #[test]
    fn a_signal_is_taken_once_and_one_a_wait_consumed_is_not_lost() {
        let mut w = Wake::new().unwrap();
        let waker = mio::Waker::new(w.poll.registry(), Token(usize::MAX)).unwrap();
        assert!(!w.take_signal(), "nothing has signalled yet");
        waker.wake().unwrap();
        assert!(w.take_signal());
        assert!(!w.take_signal(), "the signal was taken");
        waker.wake().unwrap();
        assert!(w.wait(Duration::from_secs(5)), "a wait sees the signal");
        assert!(
            w.take_signal(),
            "the signal the wait consumed is remembered"
        );
        assert!(!w.take_signal());
        assert!(!w.wait(Duration::from_millis(1)));
        assert!(!w.take_signal(), "a wait that timed out signals nothing");
    }
}
