//! The replay's check: the frames it sends, against the ones the live vehicle sent (the tlog's
//! records that are not the journal's inbound frames), in order. A frame is compared by who
//! sent it, which message and its payload; its sequence number, signature and the wall clock
//! of SYSTEM_TIME are set aside (they belong to the moment, not to the flight).

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavlinkVersion, Message};
use serde::Serialize;

use crate::link::wire::codec;

/// The SYSTEM_TIME message id: its first 8 payload bytes are the wall clock.
const SYSTEM_TIME: u32 = 2;

/// What of a frame a replay must reproduce.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Key<'a> {
    sysid: u8,
    compid: u8,
    msgid: u32,
    payload: std::borrow::Cow<'a, [u8]>,
}

/// The key of a MAVLink 1 or 2 frame (`None`: not a frame).
fn key(f: &[u8]) -> Option<Key<'_>> {
    let (sysid, compid, msgid, payload) = match *f.first()? {
        0xFD => {
            let len = *f.get(1)? as usize;
            let id =
                u32::from(*f.get(7)?) | u32::from(*f.get(8)?) << 8 | u32::from(*f.get(9)?) << 16;
            (*f.get(5)?, *f.get(6)?, id, f.get(10..10 + len)?)
        }
        0xFE => {
            let len = *f.get(1)? as usize;
            (
                *f.get(3)?,
                *f.get(4)?,
                u32::from(*f.get(5)?),
                f.get(6..6 + len)?,
            )
        }
        _ => return None,
    };
    let payload = if msgid == SYSTEM_TIME {
        let mut p = payload.to_vec();
        p.iter_mut().take(8).for_each(|b| *b = 0);
        std::borrow::Cow::Owned(p)
    } else {
        std::borrow::Cow::Borrowed(payload)
    };
    Some(Key {
        sysid,
        compid,
        msgid,
        payload,
    })
}

/// Where the replay first departs from the record.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Divergence {
    /// Which outbound frame (0-based, in the record's order).
    pub frame: usize,
    /// When the live vehicle sent it, s after the record's first frame.
    pub t_s: f64,
    /// The system that sent it.
    pub sysid: u8,
    /// The recorded message's name (and the replayed one's, when they differ).
    pub message: String,
    /// The first field that differs (or `message`, `sender`, `missing`).
    pub field: String,
    /// Its recorded value.
    pub recorded: String,
    /// Its replayed value.
    pub replayed: String,
}

/// The outcome of the check.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Comparison {
    /// Outbound frames compared (and equal up to the divergence, if any).
    pub compared: usize,
    /// Outbound frames in the record.
    pub recorded: usize,
    /// Frames the replay sent.
    pub replayed: usize,
    /// The first difference.
    pub divergence: Option<Divergence>,
}

impl Comparison {
    /// Whether every frame matched and both sides sent as many.
    pub fn identical(&self) -> bool {
        self.divergence.is_none()
    }
}

/// Splits `a, b: [1, 2], c` at its top-level commas.
fn top_level(s: &str) -> Vec<&str> {
    let (mut depth, mut start, mut out) = (0i32, 0usize, Vec::new());
    for (i, c) in s.char_indices() {
        match c {
            '[' | '(' | '{' => depth += 1,
            ']' | ')' | '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(s[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(s[start..].trim());
    out
}

/// The fields of a message as `Debug` prints them: (name, value).
fn fields(m: &MavMessage) -> Vec<(String, String)> {
    let mut m = m.clone();
    if let MavMessage::SYSTEM_TIME(t) = &mut m {
        t.time_unix_usec = 0;
    }
    let text = format!("{m:?}");
    let inner = text
        .find('{')
        .and_then(|a| text.rfind('}').map(|b| &text[a + 1..b]))
        .unwrap_or("");
    top_level(inner)
        .into_iter()
        .filter_map(|f| f.split_once(": "))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// What differs between two frames with different keys.
fn explain(frame: usize, t_s: f64, rec: &[u8], rep: &[u8]) -> Divergence {
    // Parsed from the payload as it stands (a record may be damaged: its CRC is not asked).
    let decode = |f: &[u8]| {
        let k = key(f)?;
        let v = if f[0] == 0xFD {
            MavlinkVersion::V2
        } else {
            MavlinkVersion::V1
        };
        MavMessage::parse(v, k.msgid, &k.payload)
            .ok()
            .map(|m| (k.sysid, m))
    };
    let d = |message: String, field: &str, recorded: String, replayed: String, sysid| Divergence {
        frame,
        t_s,
        sysid,
        message,
        field: field.to_string(),
        recorded,
        replayed,
    };
    match (decode(rec), decode(rep)) {
        (Some((sa, a)), Some((sb, b))) => {
            let (na, nb) = (a.message_name(), b.message_name());
            if na != nb {
                return d(format!("{na} / {nb}"), "message", na.into(), nb.into(), sa);
            }
            if sa != sb {
                return d(na.into(), "sender", sa.to_string(), sb.to_string(), sa);
            }
            let (fa, fb) = (fields(&a), fields(&b));
            for ((k, va), (_, vb)) in fa.iter().zip(&fb) {
                if va != vb {
                    return d(na.into(), k, va.clone(), vb.clone(), sa);
                }
            }
            d(na.into(), "payload", format!("{a:?}"), format!("{b:?}"), sa)
        }
        _ => d(
            "?".into(),
            "frame",
            format!("{rec:02x?}"),
            format!("{rep:02x?}"),
            0,
        ),
    }
}

/// The record's outbound frames with their times: the tlog's records that are not, in order,
/// the journal's inbound frames `inbound`.
pub fn outbound<'a>(tlog: &'a [(u64, Vec<u8>)], inbound: &[&[u8]]) -> Vec<(u64, &'a [u8])> {
    let mut next = inbound.iter().peekable();
    let mut out = Vec::with_capacity(tlog.len());
    for (ts, f) in tlog {
        if next.peek().is_some_and(|i| **i == f.as_slice()) {
            next.next();
        } else {
            out.push((*ts, f.as_slice()));
        }
    }
    out
}

/// Compares the record's outbound frames `recorded` (with their tlog times, µs) with the
/// replay's `replayed`; `cut`: the record ends early (a SIGKILL, a cap), so a shorter side
/// is not a difference.
pub fn compare(recorded: &[(u64, &[u8])], replayed: &[Vec<u8>], cut: bool) -> Comparison {
    let t0 = recorded.first().map_or(0, |r| r.0);
    let t = |i: usize| {
        recorded
            .get(i)
            .map_or(0.0, |r| r.0.saturating_sub(t0) as f64 / 1e6)
    };
    let mut c = Comparison {
        compared: 0,
        recorded: recorded.len(),
        replayed: replayed.len(),
        divergence: None,
    };
    for (i, ((_, a), b)) in recorded.iter().zip(replayed).enumerate() {
        if key(a) != key(b) {
            c.divergence = Some(explain(i, t(i), a, b));
            return c;
        }
        c.compared += 1;
    }
    let n = c.compared;
    if !cut && recorded.len() != replayed.len() {
        let (field, recorded_v, replayed_v, message) = if recorded.len() > n {
            let name = codec::decode_frame(recorded[n].1).map(|(_, m)| m.message_name());
            (
                "missing",
                "sent",
                "not sent",
                name.unwrap_or("?").to_string(),
            )
        } else {
            let name = codec::decode_frame(&replayed[n]).map(|(_, m)| m.message_name());
            ("extra", "not sent", "sent", name.unwrap_or("?").to_string())
        };
        c.divergence = Some(Divergence {
            frame: n,
            t_s: t(n.min(recorded.len().saturating_sub(1))),
            sysid: 0,
            message,
            field: field.into(),
            recorded: format!("{recorded_v} ({} frames in all)", recorded.len()),
            replayed: format!("{replayed_v} ({} frames in all)", replayed.len()),
        });
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{ATTITUDE_DATA, SYSTEM_TIME_DATA};

    fn att(roll: f32, seq: u8) -> Vec<u8> {
        let m = MavMessage::ATTITUDE(ATTITUDE_DATA {
            time_boot_ms: 10,
            roll,
            ..Default::default()
        });
        codec::encode(1, 1, seq, &m)
    }

    fn st(unix: u64) -> Vec<u8> {
        let m = MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
            time_unix_usec: unix,
            time_boot_ms: 20,
        });
        codec::encode(1, 1, 0, &m)
    }

    #[test]
    fn sequence_and_wall_clock_are_set_aside_and_a_field_change_is_named() {
        let rec = [att(0.5, 1), st(111)];
        let recorded: Vec<(u64, &[u8])> = rec.iter().map(|f| (5, f.as_slice())).collect();
        let same = compare(&recorded, &[att(0.5, 9), st(999)], false);
        assert!(same.identical(), "{same:?}");
        assert_eq!(same.compared, 2);
        let d = compare(&recorded, &[att(0.25, 1), st(111)], false)
            .divergence
            .expect("differs");
        assert_eq!((d.message.as_str(), d.field.as_str()), ("ATTITUDE", "roll"));
        assert_eq!((d.recorded.as_str(), d.replayed.as_str()), ("0.5", "0.25"));
        let short = compare(&recorded, &[att(0.5, 1)], false);
        assert_eq!(short.divergence.expect("missing").field, "missing");
        assert!(compare(&recorded, &[att(0.5, 1)], true).identical());
    }

    #[test]
    fn the_inbound_frames_are_taken_out_of_the_record_in_order() {
        let (a, b, c) = (att(0.1, 0), att(0.2, 0), att(0.3, 0));
        let tlog = vec![(1, a.clone()), (2, b.clone()), (3, c.clone())];
        let out = outbound(&tlog, &[b.as_slice()]);
        assert_eq!(out, vec![(1, a.as_slice()), (3, c.as_slice())]);
    }
}
