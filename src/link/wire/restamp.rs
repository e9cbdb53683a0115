//! Sequence numbers per link, as ArduPilot numbers each channel on its own: a frame is encoded
//! once, then stamped with the next number of the link (a TCP connection, a UDP peer) it goes
//! out on, for its sender (system id; a fleet shares links), just before it is written. A ground
//! station that counts gaps by sequence then sees only what its own link lost, however many
//! other clients ask for other stream rates or get replies of their own.
//!
//! Stamping rewrites the sequence byte and the CRC (which covers it), and re-signs a signed
//! frame (the signature covers both).

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::Message;

use super::codec::frame_len;
use super::signing::Signer;

/// The next sequence number of each sender on one link.
#[derive(Debug, Clone)]
pub struct LinkSeq {
    next: Box<[u8; 256]>,
}

impl Default for LinkSeq {
    fn default() -> Self {
        LinkSeq {
            next: Box::new([0; 256]),
        }
    }
}

impl LinkSeq {
    /// Stamps one whole frame (MAVLink 1 or 2) in place with its sender's next number on this
    /// link; re-signs it with `signer` when it is signed. Anything that is not a whole frame of
    /// ours is left as it is.
    pub fn stamp(&mut self, frame: &mut [u8], signer: Option<&Signer>) {
        let Some(n) = frame_len(frame).filter(|n| *n == frame.len()) else {
            return;
        };
        match frame[0] {
            0xFD => {
                let len = usize::from(frame[1]);
                let id = u32::from_le_bytes([frame[7], frame[8], frame[9], 0]);
                frame[4] = self.take(frame[5]);
                let crc = mavlink::calculate_crc(&frame[1..10 + len], MavMessage::extra_crc(id));
                frame[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
                if frame[2] & 0x01 != 0 {
                    if let Some(s) = signer {
                        let signed = s.sign_raw(frame);
                        if signed.len() == n {
                            frame.copy_from_slice(&signed);
                        }
                    }
                }
            }
            0xFE => {
                let len = usize::from(frame[1]);
                frame[2] = self.take(frame[3]);
                let id = u32::from(frame[5]);
                let crc = mavlink::calculate_crc(&frame[1..6 + len], MavMessage::extra_crc(id));
                frame[6 + len..8 + len].copy_from_slice(&crc.to_le_bytes());
            }
            _ => {}
        }
    }

    /// Stamps every frame of `frames` (whole frames back to back) in place.
    pub fn stamp_all(&mut self, frames: &mut [u8], signer: Option<&Signer>) {
        let mut at = 0;
        while at < frames.len() {
            let Some(n) = frame_len(&frames[at..]).filter(|n| at + n <= frames.len()) else {
                return;
            };
            self.stamp(&mut frames[at..at + n], signer);
            at += n;
        }
    }

    fn take(&mut self, sysid: u8) -> u8 {
        let s = &mut self.next[usize::from(sysid)];
        let now = *s;
        *s = s.wrapping_add(1);
        now
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::wire::codec::{encode, Decoder, Frame};
    use crate::link::wire::signing::{Auth, SigningKey};
    use mavlink::dialects::ardupilotmega::{MavMessage, HEARTBEAT_DATA};

    fn decoded(bytes: &[u8]) -> Vec<(u8, u8)> {
        let mut d = Decoder::new();
        d.push(bytes);
        let mut out = Vec::new();
        while let Some((f, _)) = d.next_any() {
            match f {
                Frame::Message(h, _) => out.push((h.system_id as u8, h.sequence)),
                other => panic!("not a valid frame after stamping: {other:?}"),
            }
        }
        assert_eq!(d.bad_frames, 0, "every CRC is valid");
        out
    }

    #[test]
    fn each_link_counts_each_sender_on_its_own_and_crcs_stay_valid() {
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let mut batch = Vec::new();
        for (sys, seq) in [(1, 200), (2, 17), (1, 3), (1, 250)] {
            batch.extend_from_slice(&encode(sys, 1, seq, &hb));
        }
        let (mut a, mut b) = (LinkSeq::default(), LinkSeq::default());
        let mut first = batch.clone();
        a.stamp_all(&mut first, None);
        assert_eq!(decoded(&first), vec![(1, 0), (2, 0), (1, 1), (1, 2)]);
        let mut again = batch.clone();
        a.stamp_all(&mut again, None);
        assert_eq!(decoded(&again), vec![(1, 3), (2, 1), (1, 4), (1, 5)]);
        let mut other = batch[..first.len() / 4].to_vec();
        b.stamp_all(&mut other, None);
        assert_eq!(
            decoded(&other),
            vec![(1, 0)],
            "another link has its own numbers"
        );
        // Past 255 the number wraps.
        let mut c = LinkSeq::default();
        let mut last = 0;
        for _ in 0..257 {
            let mut f = encode(9, 1, 0, &hb);
            c.stamp(&mut f, None);
            last = decoded(&f)[0].1;
        }
        assert_eq!(last, 0);
    }

    #[test]
    fn a_signed_frame_is_signed_again() {
        let key = SigningKey::from_passphrase("restamp");
        let ours = Signer::new(&key, 0, false);
        let theirs = Signer::new(&key, 0, false);
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let mut f = ours.encode(1, 1, 77, &hb);
        LinkSeq::default().stamp(&mut f, Some(&ours));
        assert_eq!(f[4], 0);
        assert_eq!(theirs.check(&f), Auth::Signed);
        assert_eq!(decoded(&f), vec![(1, 0)]);
    }
}
