//! MAVLink framing: a byte stream (TCP) or datagram (UDP) is split into frames, each decoded with
//! the `mavlink` crate's CRC-checked parser (dialect `ardupilotmega`, which includes `common`).
//! Garbage, bad CRCs and unknown message ids are skipped and counted, never fatal.

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MAVLinkV1MessageRaw, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message};

/// Largest MAVLink 2 frame: 10 header + 255 payload + 2 CRC + 13 signature bytes.
pub const MAX_FRAME: usize = 280;

/// Splits a byte stream into decoded messages.
#[derive(Debug, Default)]
pub struct Decoder {
    buf: Vec<u8>,
    /// Bytes skipped because they did not start or belong to a valid frame.
    pub skipped_bytes: u64,
    /// Frames that looked complete but failed CRC or decoding.
    pub bad_frames: u64,
}

/// Total length of the frame starting at `b[0]` (a magic byte), if the header is complete.
fn frame_len(b: &[u8]) -> Option<usize> {
    match b.first()? {
        0xFE => Some(*b.get(1)? as usize + 8),
        0xFD => {
            let len = *b.get(1)? as usize;
            let incompat = *b.get(2)?;
            Some(len + 12 + if incompat & 0x01 != 0 { 13 } else { 0 })
        }
        _ => None,
    }
}

impl Decoder {
    /// A decoder with an empty buffer.
    pub fn new() -> Self {
        Decoder::default()
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
        // A stream that never yields a frame must not grow without bound.
        if self.buf.len() > 64 * MAX_FRAME {
            let excess = self.buf.len() - MAX_FRAME;
            self.buf.drain(..excess);
            self.skipped_bytes += excess as u64;
        }
    }

    /// Drops any partial frame (end of a datagram).
    pub fn clear(&mut self) {
        self.skipped_bytes += self.buf.len() as u64;
        self.buf.clear();
    }

    /// The next decoded message with its raw frame, if a complete one is buffered.
    pub fn next_frame(&mut self) -> Option<(MavHeader, MavMessage, Vec<u8>)> {
        loop {
            let start = self.buf.iter().position(|b| *b == 0xFE || *b == 0xFD);
            match start {
                None => {
                    self.skipped_bytes += self.buf.len() as u64;
                    self.buf.clear();
                    return None;
                }
                Some(i) if i > 0 => {
                    self.buf.drain(..i);
                    self.skipped_bytes += i as u64;
                }
                _ => {}
            }
            let len = frame_len(&self.buf)?;
            if self.buf.len() < len {
                return None;
            }
            let frame = &self.buf[..len];
            match decode_frame(frame) {
                Some((h, m)) => {
                    let raw = frame.to_vec();
                    self.buf.drain(..len);
                    return Some((h, m, raw));
                }
                None => {
                    self.bad_frames += 1;
                    self.buf.drain(..1);
                    self.skipped_bytes += 1;
                }
            }
        }
    }
}

/// Decodes exactly one frame (magic byte first, `frame.len()` as the header says): CRC checked
/// with the dialect's extra CRC, then the payload parsed. `None` for anything invalid.
pub fn decode_frame(frame: &[u8]) -> Option<(MavHeader, MavMessage)> {
    match frame.first()? {
        0xFD => {
            let mut raw = MAVLinkV2MessageRaw::new();
            raw.as_mut_slice()
                .get_mut(..frame.len())?
                .copy_from_slice(frame);
            if !raw.has_valid_crc::<MavMessage>() {
                return None;
            }
            let h = MavHeader {
                system_id: raw.system_id(),
                component_id: raw.component_id(),
                sequence: raw.sequence(),
            };
            MavMessage::parse(MavlinkVersion::V2, raw.message_id(), raw.payload())
                .ok()
                .map(|m| (h, m))
        }
        0xFE => {
            let mut raw = MAVLinkV1MessageRaw::new();
            raw.as_mut_slice()
                .get_mut(..frame.len())?
                .copy_from_slice(frame);
            if !raw.has_valid_crc::<MavMessage>() {
                return None;
            }
            let h = MavHeader {
                system_id: raw.system_id() as u32,
                component_id: raw.component_id(),
                sequence: raw.sequence(),
            };
            MavMessage::parse(MavlinkVersion::V1, raw.message_id() as u32, raw.payload())
                .ok()
                .map(|m| (h, m))
        }
        _ => None,
    }
}

/// Encodes `msg` as a MAVLink 2 frame from (`sysid`, `compid`) with sequence `seq`.
pub fn encode(sysid: u8, compid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    let header = MavHeader {
        system_id: sysid as u32,
        component_id: compid,
        sequence: seq,
    };
    // Writing to a Vec cannot fail.
    let _ = mavlink::write_v2_msg(&mut out, header, msg);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{
        MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
    };

    fn hb() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 5,
            mavtype: MavType::MAV_TYPE_COAXIAL,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        })
    }

    #[test]
    fn splits_frames_across_garbage_and_fragments() {
        let f = encode(1, 1, 7, &hb());
        let mut bytes = vec![0x00, 0xFD, 0x02, 0xFE, 0x33];
        bytes.extend(&f);
        let mut bad = f.clone();
        let n = bad.len();
        bad[n - 1] ^= 0xFF; // broken CRC
        bytes.extend(&bad);
        bytes.extend(&f);
        let mut d = Decoder::new();
        let mut got = Vec::new();
        for chunk in bytes.chunks(5) {
            d.push(chunk);
            while let Some((h, m, _)) = d.next_frame() {
                got.push((h, m));
            }
        }
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].0.sequence, 7);
        assert!(matches!(got[0].1, MavMessage::HEARTBEAT(ref h) if h.custom_mode == 5));
        assert!(d.bad_frames >= 1 && d.skipped_bytes > 0);
    }
}
