//! At most one execution per frame, as a hand wrapper: a grasp planned from frame n is sent only if no
//! grasp from frame n or later was sent before. The frame is claimed before sending, so a failed or
//! interrupted attempt is not retried either (a stale motion is never replayed).

use super::{Ack, Hand, HandError};
use crate::BoxFuture;
use crate::safety::CheckedGrasp;
use std::sync::Mutex;

pub struct OncePerFrame<H> {
    inner: H,
    last_claimed_frame: Mutex<Option<u64>>,
}

impl<H: Hand> OncePerFrame<H> {
    pub fn new(inner: H) -> Self {
        Self {
            inner,
            last_claimed_frame: Mutex::new(None),
        }
    }

    fn claim(&self, frame_seq: u64) -> Result<(), HandError> {
        let mut last = self
            .last_claimed_frame
            .lock()
            .map_err(|_| HandError::AlreadyExecuted { frame_seq })?;
        match *last {
            Some(done) if frame_seq <= done => Err(HandError::AlreadyExecuted { frame_seq }),
            _ => {
                *last = Some(frame_seq);
                Ok(())
            }
        }
    }
}

impl<H: Hand> Hand for OncePerFrame<H> {
    fn grasp<'a>(&'a self, grasp: &'a CheckedGrasp) -> BoxFuture<'a, Result<Ack, HandError>> {
        Box::pin(async move {
            if let Some(reason) = self.inner.paused() {
                // Paused: not sent, so the frame is not used up.
                return Err(HandError::Paused { reason });
            }
            self.claim(grasp.frame_seq())?;
            self.inner.grasp(grasp).await
        })
    }
    fn open(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        self.inner.open()
    }
    fn heartbeat(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        self.inner.heartbeat()
    }
    fn paused(&self) -> Option<String> {
        self.inner.paused()
    }
    fn describe(&self) -> String {
        self.inner.describe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::sim::SimHand;
    use crate::safety::testing::checked;

    #[tokio::test]
    async fn same_frame_is_never_executed_twice_nor_an_older_one() {
        let hand = std::sync::Arc::new(SimHand::new());
        let once = OncePerFrame::new(hand.clone());
        once.grasp(&checked(5)).await.expect("first");
        let again = once.grasp(&checked(5)).await.expect_err("same frame");
        assert_eq!(again, HandError::AlreadyExecuted { frame_seq: 5 });
        assert!(once.grasp(&checked(4)).await.is_err(), "older frame");
        once.grasp(&checked(6)).await.expect("newer frame");
        assert_eq!(hand.commands().len(), 2);
    }
}
