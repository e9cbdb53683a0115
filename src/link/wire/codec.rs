//! MAVLink framing: a byte stream (TCP) or datagram (UDP) is split into frames, each decoded with
//! the `mavlink` crate's CRC-checked parser (dialect `ardupilotmega`, which includes `common`).
//! Garbage, bad CRCs and unknown message ids are skipped and counted, never fatal.
//!
//! A frame whose CRC is right but whose payload the dialect cannot represent (an enum field
//! with a value newer than our message definitions: a new MAV_CMD, MAV_FRAME or mission type)
//! is not garbage: it is skipped whole, counted apart, and handed on as [`Unparsed`] so that
//! the protocol can answer it (COMMAND_ACK UNSUPPORTED, MISSION_ACK).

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
    /// Frames that looked complete but failed their CRC.
    pub bad_frames: u64,
    /// Frames with a valid CRC whose payload the dialect cannot represent.
    pub unparsed_frames: u64,
}

/// A frame with a valid CRC that the dialect cannot parse (an unknown enum value).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unparsed {
    /// Sender's header.
    pub header: MavHeader,
    /// Message id.
    pub msg_id: u32,
    /// Payload as received (MAVLink 2 may have trimmed trailing zeros).
    pub payload: Vec<u8>,
}

impl Unparsed {
    /// Payload byte `i` (0 beyond the received length, as MAVLink 2's trimming implies).
    pub fn byte(&self, i: usize) -> u8 {
        self.payload.get(i).copied().unwrap_or(0)
    }

    /// Little-endian u16 at byte `i`.
    pub fn u16_at(&self, i: usize) -> u16 {
        u16::from_le_bytes([self.byte(i), self.byte(i + 1)])
    }
}

/// One frame out of the decoder.
// A MavMessage is moved by value everywhere in this layer; boxing it would allocate per frame.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Frame {
    /// A message of the dialect.
    Message(MavHeader, MavMessage),
    /// A valid frame the dialect cannot represent.
    Unparsed(Unparsed),
}

/// What [`decode`] made of one frame.
// A MavMessage is moved by value everywhere in this layer; boxing it would allocate per frame.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Decoded {
    /// A frame, parsed or not.
    Frame(Frame),
    /// A bad CRC or an unknown message id.
    Bad,
}

/// Total length of the frame starting at `b[0]` (a magic byte), if the header is complete.
pub(crate) fn frame_len(b: &[u8]) -> Option<usize> {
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

    /// The next decoded message with its raw frame, if a complete one is buffered; frames the
    /// dialect cannot represent are skipped (counted in `unparsed_frames`).
    pub fn next_frame(&mut self) -> Option<(MavHeader, MavMessage, Vec<u8>)> {
        loop {
            match self.next_any()? {
                (Frame::Message(h, m), raw) => return Some((h, m, raw)),
                (Frame::Unparsed(_), _) => {}
            }
        }
    }

    /// The next frame with a valid CRC (parsed or not) and its raw bytes, if one is buffered.
    pub fn next_any(&mut self) -> Option<(Frame, Vec<u8>)> {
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
            match decode(&self.buf[..len]) {
                Decoded::Frame(f) => {
                    if matches!(f, Frame::Unparsed(_)) {
                        self.unparsed_frames += 1;
                    }
                    let raw: Vec<u8> = self.buf.drain(..len).collect();
                    return Some((f, raw));
                }
                Decoded::Bad => {
                    self.bad_frames += 1;
                    self.buf.drain(..1);
                    self.skipped_bytes += 1;
                }
            }
        }
    }
}

/// Decodes exactly one frame (magic byte first, `frame.len()` as the header says): CRC checked
/// with the dialect's extra CRC, then the payload parsed. `None` for anything unparsed.
pub fn decode_frame(frame: &[u8]) -> Option<(MavHeader, MavMessage)> {
    match decode(frame) {
        Decoded::Frame(Frame::Message(h, m)) => Some((h, m)),
        _ => None,
    }
}

/// Decodes exactly one frame: a message, a valid frame the dialect cannot represent, or bad.
pub fn decode(frame: &[u8]) -> Decoded {
    match frame.first() {
        Some(0xFD) => {
            let mut raw = MAVLinkV2MessageRaw::new();
            let Some(dst) = raw.as_mut_slice().get_mut(..frame.len()) else {
                return Decoded::Bad;
            };
            dst.copy_from_slice(frame);
            if !raw.has_valid_crc::<MavMessage>() {
                return Decoded::Bad;
            }
            let h = MavHeader {
                system_id: raw.system_id(),
                component_id: raw.component_id(),
                sequence: raw.sequence(),
            };
            parsed(h, raw.message_id(), raw.payload(), MavlinkVersion::V2)
        }
        Some(0xFE) => {
            let mut raw = MAVLinkV1MessageRaw::new();
            let Some(dst) = raw.as_mut_slice().get_mut(..frame.len()) else {
                return Decoded::Bad;
            };
            dst.copy_from_slice(frame);
            if !raw.has_valid_crc::<MavMessage>() {
                return Decoded::Bad;
            }
            let h = MavHeader {
                system_id: raw.system_id() as u32,
                component_id: raw.component_id(),
                sequence: raw.sequence(),
            };
            parsed(
                h,
                raw.message_id() as u32,
                raw.payload(),
                MavlinkVersion::V1,
            )
        }
        _ => Decoded::Bad,
    }
}

/// A CRC-checked payload parsed; copied out only when the dialect cannot represent it.
fn parsed(header: MavHeader, msg_id: u32, payload: &[u8], version: MavlinkVersion) -> Decoded {
    match MavMessage::parse(version, msg_id, payload) {
        Ok(m) => Decoded::Frame(Frame::Message(header, m)),
        Err(_) => Decoded::Frame(Frame::Unparsed(Unparsed {
            header,
            msg_id,
            payload: payload.to_vec(),
        })),
    }
}

/// Encodes a MAVLink 2 frame from raw parts: message `msg_id` with extra CRC `extra_crc` and
/// `payload` (trailing zero bytes trimmed, as MAVLink 2 requires), from (`sysid`, `compid`)
/// with sequence `seq`; `incompat` is the incompatibility-flags byte (1 = to be signed: room
/// for the 13-byte signature is added, zeroed).
pub fn encode_raw(
    sysid: u8,
    compid: u8,
    seq: u8,
    msg_id: u32,
    extra_crc: u8,
    payload: &[u8],
    incompat: u8,
) -> Vec<u8> {
    let mut len = payload.len();
    while len > 1 && payload[len - 1] == 0 {
        len -= 1;
    }
    let id = msg_id.to_le_bytes();
    let mut out = vec![
        0xFD, len as u8, incompat, 0, seq, sysid, compid, id[0], id[1], id[2],
    ];
    out.extend_from_slice(&payload[..len]);
    let crc = mavlink::calculate_crc(&out[1..], extra_crc);
    out.extend_from_slice(&crc.to_le_bytes());
    if incompat & 0x01 != 0 {
        out.extend_from_slice(&[0; 13]);
    }
    out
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

    #[test]
    fn a_valid_frame_with_an_unknown_enum_is_skipped_whole_and_counted_apart() {
        // COMMAND_LONG (76, extra CRC 152) with command 65000, not in the dialect.
        let mut payload = vec![0u8; 33];
        payload[28..30].copy_from_slice(&65000u16.to_le_bytes());
        payload[30] = 1;
        payload[31] = 1;
        let unknown = encode_raw(255, 190, 3, 76, 152, &payload, 0);
        let good = encode(255, 190, 4, &hb());
        let mut d = Decoder::new();
        d.push(&unknown);
        d.push(&good);
        let (f, raw) = d.next_any().unwrap();
        assert_eq!(raw, unknown);
        match f {
            Frame::Unparsed(u) => {
                assert_eq!((u.msg_id, u.u16_at(28), u.byte(30)), (76, 65000, 1));
                assert_eq!(u.header.sequence, 3);
            }
            other => panic!("{other:?}"),
        }
        let (f, _) = d.next_any().unwrap();
        assert!(matches!(f, Frame::Message(h, MavMessage::HEARTBEAT(_)) if h.sequence == 4));
        assert_eq!(
            (d.unparsed_frames, d.bad_frames, d.skipped_bytes),
            (1, 0, 0)
        );
        // next_frame skips it.
        d.push(&unknown);
        d.push(&good);
        assert!(matches!(
            d.next_frame(),
            Some((_, MavMessage::HEARTBEAT(_), _))
        ));
    }

    #[test]
    fn raw_encoding_matches_the_crate_for_a_known_message() {
        let m = hb();
        let crate_frame = encode(7, 1, 9, &m);
        let mut payload = [0u8; 255];
        let n = m.ser(MavlinkVersion::V2, &mut payload);
        let ours = encode_raw(
            7,
            1,
            9,
            m.message_id(),
            MavMessage::extra_crc(0),
            &payload[..n],
            0,
        );
        assert_eq!(ours, crate_frame);
    }
}
