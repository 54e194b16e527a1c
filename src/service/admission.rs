//! Admission of plans: at most `max_concurrent_plans` run, at most `max_queued_plans` wait (each for
//! at most `queue_timeout_ms`), and every other request is shed at once with 503 and `Retry-After`.
//!
//! Shedding early keeps latency bounded for the cells that are admitted: a queue that grows without
//! bound only turns overload into timeouts for everybody.

use super::problem::ApiError;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

#[derive(Debug)]
pub struct Admission {
    running: Arc<Semaphore>,
    capacity: usize,
    queued: AtomicUsize,
    max_queued: usize,
    queue_timeout: Duration,
    retry_after_s: u64,
}

/// A plan slot; the plan runs while this lives (it moves into the blocking task, so a plan that
/// outlives its request still holds its slot until it stops).
#[derive(Debug)]
pub struct Slot {
    _permit: OwnedSemaphorePermit,
}

impl Admission {
    pub fn new(capacity: usize, max_queued: usize, queue_timeout: Duration, retry_after_s: u64) -> Self {
        let capacity = capacity.max(1);
        Self {
            running: Arc::new(Semaphore::new(capacity)),
            capacity,
            queued: AtomicUsize::new(0),
            max_queued,
            queue_timeout,
            retry_after_s,
        }
    }

    /// A slot now, or after a bounded wait in the queue, or 503.
    pub async fn admit(&self) -> Result<Slot, ApiError> {
        if let Ok(permit) = self.running.clone().try_acquire_owned() {
            return Ok(Slot { _permit: permit });
        }
        let shed = |why: String| ApiError::new("overloaded", why).retry_after(self.retry_after_s);
        // Reserve a queue place without ever going over max_queued, even under races.
        let reserved = self
            .queued
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |q| {
                (q < self.max_queued).then_some(q + 1)
            })
            .is_ok();
        if !reserved {
            return Err(shed(format!(
                "{} plans are running and {} waiting (max_concurrent_plans, max_queued_plans)",
                self.capacity, self.max_queued
            )));
        }
        let waited = tokio::time::timeout(self.queue_timeout, self.running.clone().acquire_owned()).await;
        self.queued.fetch_sub(1, Ordering::AcqRel);
        match waited {
            Ok(Ok(permit)) => Ok(Slot { _permit: permit }),
            Ok(Err(_closed)) => Err(ApiError::new("shutting_down", "the server is shutting down")),
            Err(_elapsed) => Err(shed(format!(
                "no plan slot became free within queue_timeout_ms = {}",
                self.queue_timeout.as_millis()
            ))),
        }
    }

    /// Plans running now.
    pub fn running(&self) -> usize {
        self.capacity - self.running.available_permits()
    }

    /// Plans waiting now.
    pub fn queued(&self) -> usize {
        self.queued.load(Ordering::Acquire)
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn a_full_server_with_a_full_queue_sheds_at_once_with_retry_after() {
        let a = Arc::new(Admission::new(1, 1, Duration::from_secs(10), 4));
        let first = a.admit().await.expect("first runs");
        let waiter = {
            let a = a.clone();
            tokio::spawn(async move { a.admit().await.map(|_| ()) })
        };
        // Bounded wait for the waiter to take the only queue place.
        for _ in 0..200 {
            if a.queued() == 1 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        assert_eq!(a.queued(), 1);
        let shed = a.admit().await.expect_err("third is shed");
        assert_eq!(shed.code, "overloaded");
        assert_eq!(shed.retry_after_s, Some(4));
        drop(first);
        waiter
            .await
            .expect("join")
            .expect("the queued plan gets the freed slot");
        assert_eq!(a.running(), 0);
    }

    #[tokio::test]
    async fn a_queued_plan_gives_up_after_the_queue_timeout() {
        let a = Admission::new(1, 4, Duration::from_millis(20), 1);
        let _running = a.admit().await.expect("first runs");
        let e = a.admit().await.expect_err("times out in the queue");
        assert_eq!(e.code, "overloaded");
        assert_eq!(a.queued(), 0);
    }
}
