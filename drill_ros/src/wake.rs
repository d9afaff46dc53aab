//! Waking a node's loop when one of its DDS readers has data, instead of sleeping a fixed time
//! between polls. RustDDS signals each reader (and each service server, which is a reader of
//! requests) through mio; a node registers the readers it serves and blocks in [`Wake::wait`]
//! until one of them is readable or a timeout passes.
//!
//! The readiness is edge-triggered: a reader signals new data once. Every loop therefore drains
//! its readers (`take` until `None`) before it waits again, and data that arrives between the
//! last `take` and the wait is still seen, since the signal stays pending in the poll.

use std::io;
use std::time::Duration;

use mio::event::Source;
use mio::{Events, Interest, Poll, Token};

pub struct Wake {
    poll: Poll,
    events: Events,
    registered: usize,
}

impl Wake {
    pub fn new() -> io::Result<Self> {
        Ok(Self {
            poll: Poll::new()?,
            events: Events::with_capacity(64),
            registered: 0,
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
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Ok(()) => !self.events.is_empty(),
            Err(_) => false,
        }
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
}
