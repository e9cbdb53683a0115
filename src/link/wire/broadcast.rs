//! What an endpoint group's channel carries: batches of frames for every link of the group but
//! those listed (telemetry at default rates, events). The event loop gathers each send's frames
//! into one batch per group ([`Batcher`]) instead of one channel message per frame: at 5,000
//! vehicles that was half a million allocations and channel sends a second. A TCP link writes a
//! batch as it is; a UDP link sends each frame of it as a datagram of its own.
//!
//! A link that falls more than the channel's capacity behind skips batches; it counts the frames
//! it lost from the gap in the batches' frame numbers ([`Gaps`]).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use tokio::sync::broadcast;

use super::codec::{frame_len, MAX_FRAME};
use super::routes::LinkId;

/// Largest batch, bytes: a batch grows past it by at most one frame.
pub const BATCH_BYTES: usize = 2048;

/// Batches an endpoint group's channel holds (a link further behind skips some). At 5,000
/// vehicles a group's batch carries about 1 KB each millisecond, so this is seconds of
/// telemetry; the memory it can hold for a stalled link is bounded by it times [`BATCH_BYTES`].
pub const CHANNEL_BATCHES: usize = 4096;

/// Frames for every link of a group but `except`, back to back.
#[derive(Debug, Clone)]
pub struct Broadcast {
    /// Links that skip these frames (they have stream rates of their own).
    pub except: Arc<[LinkId]>,
    /// Whole MAVLink frames, in the order queued.
    pub frames: Vec<u8>,
    /// How many frames `frames` holds.
    pub count: u64,
    /// Frames the group's channel carried before these.
    pub first: u64,
}

impl Broadcast {
    /// Whether link `link` sends these frames.
    pub fn for_link(&self, link: LinkId) -> bool {
        !self.except.contains(&link)
    }

    /// Each frame on its own (for datagrams).
    pub fn each(&self) -> impl Iterator<Item = &[u8]> {
        let mut rest = &self.frames[..];
        std::iter::from_fn(move || {
            if rest.is_empty() {
                return None;
            }
            // Frames are our own encoding; should one not be, the rest goes out as it is.
            let n = frame_len(rest)
                .filter(|&n| n <= rest.len())
                .unwrap_or(rest.len());
            let (frame, tail) = rest.split_at(n);
            rest = tail;
            Some(frame)
        })
    }
}

/// Gathers one group's broadcast frames into batches and sends them on its channel.
#[derive(Debug, Default)]
pub struct Batcher {
    pending: Option<Broadcast>,
    /// Frames sent on the channel so far.
    sent: u64,
}

impl Batcher {
    /// Adds `frame` for every link but `except`; sends the batch first if it was for other
    /// links, and after adding if it has grown to [`BATCH_BYTES`].
    pub fn push(
        &mut self,
        except: &Arc<[LinkId]>,
        frame: &[u8],
        tx: &broadcast::Sender<Arc<Broadcast>>,
    ) {
        if self
            .pending
            .as_ref()
            .is_some_and(|b| !Arc::ptr_eq(&b.except, except) && b.except != *except)
        {
            self.flush(tx);
        }
        let first = self.sent;
        let b = self.pending.get_or_insert_with(|| Broadcast {
            except: except.clone(),
            frames: Vec::with_capacity(BATCH_BYTES + MAX_FRAME),
            count: 0,
            first,
        });
        b.frames.extend_from_slice(frame);
        b.count += 1;
        if b.frames.len() >= BATCH_BYTES {
            self.flush(tx);
        }
    }

    /// Sends what is gathered (nothing if nothing is). With no link subscribed the batch is
    /// dropped, as a frame was.
    pub fn flush(&mut self, tx: &broadcast::Sender<Arc<Broadcast>>) {
        if let Some(b) = self.pending.take() {
            self.sent += b.count;
            let _ = tx.send(Arc::new(b));
        }
    }
}

/// The frames a link skipped, from the gaps between the batches it received. A skipped batch
/// counts whole, also when it was for other links only (the link cannot know): only a link that
/// is already falling behind skips any.
#[derive(Debug, Default)]
pub struct Gaps {
    next: Option<u64>,
}

impl Gaps {
    /// Takes the next batch received; returns the frames skipped before it (none before the
    /// first batch a link receives: it was not subscribed).
    pub fn skipped(&mut self, b: &Broadcast) -> u64 {
        let lost = self.next.map_or(0, |n| b.first.saturating_sub(n));
        self.next = Some(b.first + b.count);
        lost
    }

    /// [`Gaps::skipped`], added to a link's count of frames skipped (`lagged`).
    pub fn count_into(&mut self, b: &Broadcast, lagged: &AtomicU64) {
        let lost = self.skipped(b);
        if lost > 0 {
            lagged.fetch_add(lost, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::wire::codec::encode;
    use mavlink::dialects::ardupilotmega::{MavMessage, HEARTBEAT_DATA};

    fn frame(seq: u8) -> Vec<u8> {
        encode(1, 1, seq, &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()))
    }

    #[test]
    fn frames_for_the_same_links_go_in_one_batch_in_order_and_come_apart_again() {
        let (tx, mut rx) = broadcast::channel(16);
        let all: Arc<[LinkId]> = Arc::from(vec![]);
        let but_3: Arc<[LinkId]> = Arc::from(vec![3]);
        let mut b = Batcher::default();
        b.push(&all, &frame(0), &tx);
        b.push(&all.clone(), &frame(1), &tx);
        b.push(&but_3, &frame(2), &tx); // other links: the first batch goes
        b.flush(&tx);
        b.flush(&tx); // nothing more
        let one = rx.try_recv().unwrap();
        let two = rx.try_recv().unwrap();
        assert!(rx.try_recv().is_err());
        assert_eq!((one.count, one.first, two.count, two.first), (2, 0, 1, 2));
        assert!(one.for_link(3) && !two.for_link(3) && two.for_link(4));
        let seqs: Vec<u8> = one.each().chain(two.each()).map(|f| f[4]).collect();
        assert_eq!(seqs, [0, 1, 2]);
        assert!(one.each().all(|f| f == frame(f[4]).as_slice()));
    }

    #[test]
    fn a_batch_is_sent_once_it_reaches_its_size() {
        let (tx, mut rx) = broadcast::channel(64);
        let all: Arc<[LinkId]> = Arc::from(vec![]);
        let mut b = Batcher::default();
        let n = BATCH_BYTES / frame(0).len() + 1;
        for i in 0..n {
            b.push(&all, &frame(i as u8), &tx);
        }
        let full = rx.try_recv().expect("sent without a flush");
        assert_eq!(full.count as usize, n);
        assert!(full.frames.len() >= BATCH_BYTES);
    }

    #[test]
    fn a_link_behind_counts_the_frames_it_skipped() {
        let (tx, mut rx) = broadcast::channel(2);
        let all: Arc<[LinkId]> = Arc::from(vec![]);
        let mut b = Batcher::default();
        let mut gaps = Gaps::default();
        // Batches of 1, 2, 3 and 4 frames; the channel keeps the last two.
        for n in 1..=4u8 {
            for i in 0..n {
                b.push(&all, &frame(i), &tx);
            }
            b.flush(&tx);
            if n == 1 {
                let first = rx.try_recv().unwrap();
                assert_eq!(gaps.skipped(&first), 0);
            }
        }
        assert!(matches!(
            rx.try_recv(),
            Err(broadcast::error::TryRecvError::Lagged(1))
        ));
        let third = rx.try_recv().unwrap();
        assert_eq!(gaps.skipped(&third), 2, "the batch of 2 frames was skipped");
        let fourth = rx.try_recv().unwrap();
        assert_eq!(gaps.skipped(&fourth), 0);
    }

    #[test]
    fn a_cut_frame_goes_out_as_it_is() {
        let mut f = frame(0);
        f.truncate(f.len() - 2);
        let b = Broadcast {
            except: Arc::from(vec![]),
            frames: f.clone(),
            count: 1,
            first: 0,
        };
        assert_eq!(b.each().collect::<Vec<_>>(), [f.as_slice()]);
    }
}
