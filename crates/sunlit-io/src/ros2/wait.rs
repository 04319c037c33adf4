//! Waiting on subscriptions: a thread sleeps until one of them has a sample (or a timeout passes) instead of
//! polling them.

use super::{mw, Subscription};
use crate::Result;
use serde::de::DeserializeOwned;
use std::time::Duration;

/// A set of subscriptions to wait on.
pub struct Waiter {
    poll: mio::Poll,
    events: mio::Events,
    next: usize,
}

impl Waiter {
    /// An empty set.
    pub fn new() -> Result<Self> {
        Ok(Self {
            poll: mio::Poll::new().map_err(|e| mw("poll", e))?,
            events: mio::Events::with_capacity(16),
            next: 0,
        })
    }

    /// Wakes [`Waiter::wait`] when `sub` has samples.
    pub fn add<M: DeserializeOwned + 'static>(&mut self, sub: &mut Subscription<M>) -> Result<()> {
        self.poll
            .registry()
            .register(sub, mio::Token(self.next), mio::Interest::READABLE)
            .map_err(|e| mw("poll registration", e))?;
        self.next += 1;
        Ok(())
    }

    /// Sleeps until a subscription added has samples, or `timeout` passes. Readiness is edge-triggered: take
    /// everything waiting after it returns.
    pub fn wait(&mut self, timeout: Duration) -> Result<()> {
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(()),
            Err(e) => Err(mw("waiting on subscriptions", e)),
        }
    }
}
