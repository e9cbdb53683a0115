//! What one vehicle is about to send: messages with an explicit destination each, encoded with
//! the vehicle's sequence numbers (and signed, when signing is on) when the daemon takes them.
//! Handlers say who a message is for ([`To`]); the dispatcher turns that into a [`Dest`].

use std::sync::Arc;

use mavlink::dialects::ardupilotmega::*;
use mavlink::MavHeader;

use crate::link::wire::signing::Signer;
use crate::link::wire::transport::{Dest, Outgoing};

/// Who a message is for, as a handler sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum To {
    /// The peer whose message is being answered.
    Requester,
    /// Everyone (a request the vehicle repeats on its own, when nobody is being answered).
    All,
}

/// Something a handler wants said: a message, or a text for the ground station (STATUSTEXT).
// A MavMessage is moved by value everywhere in this layer; boxing it would allocate per frame.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Say {
    /// A message of the dialect.
    Msg(MavMessage),
    /// A STATUSTEXT (chunked when longer than 50 bytes).
    Text(MavSeverity, String),
}

/// One vehicle's outgoing queue, sequence number and signer.
#[derive(Debug)]
pub struct Outbox {
    sysid: u8,
    compid: u8,
    seq: u8,
    /// Frames encoded in the order queued (each message is encoded when queued: a frame is
    /// a few dozen bytes, a message of the dialect several hundred).
    queued: Vec<Outgoing>,
    signer: Option<Arc<Signer>>,
    text_id: u16,
}

impl Outbox {
    /// An empty queue for the vehicle with these ids.
    pub fn new(sysid: u8, compid: u8) -> Outbox {
        Outbox {
            sysid,
            compid,
            seq: 0,
            queued: Vec::new(),
            signer: None,
            text_id: 0,
        }
    }

    /// Signs every frame queued from now on with `signer`.
    pub fn set_signer(&mut self, signer: Arc<Signer>) {
        self.signer = Some(signer);
    }

    /// Queues `m` for `to` (encoded now, with the next sequence number).
    pub fn push(&mut self, to: Dest, m: MavMessage) {
        let (sys, comp, seq) = (self.sysid, self.compid, self.seq);
        let frame = match &self.signer {
            Some(s) => s.encode(sys, comp, seq, &m),
            None => crate::link::wire::codec::encode(sys, comp, seq, &m),
        };
        self.queue(to, frame);
    }

    /// Queues a frame from raw parts (message id, extra CRC, payload) for `to`: answers that
    /// the dialect cannot represent, such as a COMMAND_ACK for an unknown command number.
    pub fn push_raw(&mut self, to: Dest, (msg_id, extra_crc): (u32, u8), payload: Vec<u8>) {
        let (sys, comp, seq) = (self.sysid, self.compid, self.seq);
        let flags = u8::from(self.signer.is_some());
        let f = crate::link::wire::codec::encode_raw(
            sys, comp, seq, msg_id, extra_crc, &payload, flags,
        );
        let frame = match &self.signer {
            Some(s) => s.sign_raw(&f),
            None => f,
        };
        self.queue(to, frame);
    }

    /// Queues an encoded frame for `to`; the next one takes the next sequence number.
    fn queue(&mut self, to: Dest, frame: Vec<u8>) {
        self.seq = self.seq.wrapping_add(1);
        self.queued.push(Outgoing { to, frame });
    }

    /// Queues what a handler said, for `to`.
    pub fn say(&mut self, to: Dest, s: Say) {
        match s {
            Say::Msg(m) => self.push(to, m),
            Say::Text(severity, text) => self.statustext(to, severity, &text),
        }
    }

    /// Queues a STATUSTEXT for `to`. Texts longer than 50 bytes go out in chunks with a common
    /// nonzero `id` and increasing `chunk_seq`, as the MAVLink spec describes (QGroundControl
    /// and pymavlink join them).
    pub fn statustext(&mut self, to: Dest, severity: MavSeverity, text: &str) {
        let chunks = statustext_chunks(&ascii(text));
        let id = if chunks.len() > 1 {
            self.text_id = self.text_id.wrapping_add(1).max(1);
            self.text_id
        } else {
            0
        };
        for (k, c) in chunks.iter().enumerate() {
            let m = MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity,
                text: c.as_str().into(),
                id,
                chunk_seq: k as u8,
            });
            self.push(to.clone(), m);
        }
    }

    /// Removes the queued frames (in the order queued, sequence numbers increasing).
    pub fn take_frames(&mut self) -> Vec<Outgoing> {
        std::mem::take(&mut self.queued)
    }

    /// [`Outbox::take_frames`] as a draining iterator: the queue keeps its allocation.
    pub fn drain_frames(&mut self) -> std::vec::Drain<'_, Outgoing> {
        self.queued.drain(..)
    }

    /// The header the next frame will carry.
    pub fn header(&self) -> MavHeader {
        MavHeader {
            system_id: self.sysid as u32,
            component_id: self.compid,
            sequence: self.seq,
        }
    }
}

/// `text` in ASCII, as ground stations show STATUSTEXT (pymavlink prints other bytes as
/// U+FFFD): units and symbols written out (`m/s^2`, `kg*m^2`, `deg`), anything else as `?`.
pub fn ascii(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            c if c.is_ascii() => out.push(c),
            '²' => out.push_str("^2"),
            '³' => out.push_str("^3"),
            '·' | '×' => out.push('*'),
            '°' => out.push_str("deg"),
            'µ' | 'μ' => out.push('u'),
            '−' | '–' | '—' => out.push('-'),
            '≤' => out.push_str("<="),
            '≥' => out.push_str(">="),
            'θ' => out.push_str("theta"),
            'ψ' => out.push_str("psi"),
            'Ω' => out.push_str("ohm"),
            _ => out.push('?'),
        }
    }
    out
}

/// `text` cut into STATUSTEXT chunks of at most 50 bytes on character boundaries (at most 255);
/// a text that fills its last chunk exactly gets an empty chunk to end it.
pub fn statustext_chunks(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for ch in text.chars() {
        if cur.len() + ch.len_utf8() > 50 {
            out.push(std::mem::take(&mut cur));
        }
        cur.push(ch);
    }
    let full = cur.len() == 50;
    out.push(cur);
    if full && out.len() > 1 {
        out.push(String::new());
    }
    out.truncate(255);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statustext_is_ascii() {
        assert_eq!(
            ascii("`vehicle.inertia_xx` = 20 is out of range [1e-5, 10] (kg·m²), 9.81 m/s² at 14°"),
            "`vehicle.inertia_xx` = 20 is out of range [1e-5, 10] (kg*m^2), 9.81 m/s^2 at 14deg"
        );
        assert_eq!(ascii("−1 ≤ ψ ≤ 1 あ"), "-1 <= psi <= 1 ?");
    }

    #[test]
    fn long_statustexts_are_chunked() {
        assert_eq!(statustext_chunks("short"), vec!["short".to_string()]);
        let t = "é".repeat(30); // 60 bytes, 2-byte characters
        let c = statustext_chunks(&t);
        assert_eq!(c.len(), 2);
        assert!(c.iter().all(|x| x.len() <= 50));
        assert_eq!(c.concat(), t);
        let exact = "x".repeat(100);
        let c = statustext_chunks(&exact);
        assert_eq!(c.len(), 3, "two full chunks and an empty end");
        assert_eq!(c[2], "");
    }

    #[test]
    fn frames_carry_consecutive_sequence_numbers_and_their_destination() {
        let mut o = Outbox::new(7, 1);
        let all = Dest::All {
            except: Arc::from(Vec::new()),
        };
        o.statustext(all.clone(), MavSeverity::MAV_SEVERITY_INFO, &"y".repeat(60));
        o.push_raw(
            Dest::Link(3),
            crate::link::wire::unparsed::COMMAND_ACK,
            vec![0; 10],
        );
        let f = o.take_frames();
        assert_eq!(f.len(), 3);
        assert_eq!(f.iter().map(|x| x.frame[4]).collect::<Vec<_>>(), [0, 1, 2]);
        assert!(matches!(f[2].to, Dest::Link(3)));
        assert_eq!(o.header().sequence, 3);
        assert!(o.take_frames().is_empty());
    }
}
