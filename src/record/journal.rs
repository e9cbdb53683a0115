//! The replay journal written beside a `--record` tlog (`FLIGHT.tlog.journal`): what a replay
//! needs that the tlog does not hold. The session it started from (version, parameters, fleet,
//! mission: one header), then, in the order the daemon met them, each event of its event loop
//! with its time since the session began (an inbound frame with the link it came on, a
//! telemetry tick, a flight event handed on, a notice to every vehicle, the links open when
//! closed ones were forgotten), and from the physics port each request sent, the step it took
//! effect at, and the step of each status read (see [`crate::sim::journal`]).
//!
//! A file is the magic line `coaxsim-journal 1\n` and records of `kind: u8, len: u32 LE,
//! payload, check: u32 LE` (FNV-1a over kind, len and payload): a reader stops at the first
//! record cut short or altered and says where. Written through a buffer flushed on the
//! tlog's clock, capped in size like it, and synced at shutdown.

use std::net::SocketAddr;
use std::path::Path;

use crate::sim::journal::Note;

/// The first bytes of a journal.
pub const MAGIC: &[u8] = b"coaxsim-journal 1\n";

/// The journal of `tlog`: the same path with `.journal` added.
pub fn path_for(tlog: &Path) -> std::path::PathBuf {
    let mut p = tlog.as_os_str().to_owned();
    p.push(".journal");
    p.into()
}

/// One record.
#[derive(Debug, Clone, PartialEq)]
pub enum Entry {
    /// The session (JSON: see `daemon::replay::Session`).
    Header(String),
    /// An inbound frame handed to the protocol at `now_ns` after the session began.
    Incoming {
        /// Time since the session began, ns.
        now_ns: u64,
        /// The link it came on.
        link: u32,
        /// Its endpoint group.
        group: u32,
        /// Its sender.
        from: SocketAddr,
        /// The frame.
        frame: Vec<u8>,
    },
    /// A telemetry tick.
    Tick {
        /// Time since the session began, ns.
        now_ns: u64,
    },
    /// A flight event of `vehicle` handed to its protocol (`what`: the event, for the check).
    Event {
        /// The vehicle (fleet index).
        vehicle: u32,
        /// The event as `Debug` prints it.
        what: String,
    },
    /// A notice told to every vehicle's links.
    Notice {
        /// MAV_SEVERITY.
        severity: u8,
        /// The text.
        text: String,
    },
    /// The links open when the closed ones' stream rates were forgotten.
    Open {
        /// Their ids.
        links: Vec<u32>,
    },
    /// A request was sent to `vehicle` (`note`: kept whole).
    Sent {
        /// The vehicle.
        vehicle: u32,
        /// The request, when no frame makes it again.
        note: Option<Note>,
    },
    /// The physics applied its next request with `step` steps taken.
    Applied {
        /// The vehicle.
        vehicle: u32,
        /// Steps taken.
        step: u64,
    },
    /// The physics emitted a flight event of `vehicle` in its step to `step` steps.
    Emitted {
        /// The vehicle.
        vehicle: u32,
        /// Steps taken.
        step: u64,
    },
    /// The protocol read a status published after `step` steps and `requests` requests.
    Read {
        /// Steps.
        step: u64,
        /// Requests applied.
        requests: u64,
    },
    /// The physics stopped after `step` steps.
    End {
        /// Steps.
        step: u64,
    },
}

fn fnv(bytes: &[&[u8]]) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for b in bytes.iter().flat_map(|s| s.iter()) {
        h ^= u32::from(*b);
        h = h.wrapping_mul(0x0100_0193);
    }
    h
}

/// Appends `e`, framed, to `out`.
pub fn encode(e: &Entry, out: &mut Vec<u8>) {
    let mut p = Vec::new();
    let kind = match e {
        Entry::Header(json) => {
            p.extend_from_slice(json.as_bytes());
            0
        }
        Entry::Incoming {
            now_ns,
            link,
            group,
            from,
            frame,
        } => {
            p.extend_from_slice(&now_ns.to_le_bytes());
            p.extend_from_slice(&link.to_le_bytes());
            p.extend_from_slice(&group.to_le_bytes());
            let a = from.to_string();
            p.push(a.len() as u8);
            p.extend_from_slice(a.as_bytes());
            p.extend_from_slice(frame);
            1
        }
        Entry::Tick { now_ns } => {
            p.extend_from_slice(&now_ns.to_le_bytes());
            2
        }
        Entry::Event { vehicle, what } => {
            p.extend_from_slice(&vehicle.to_le_bytes());
            p.extend_from_slice(what.as_bytes());
            3
        }
        Entry::Notice { severity, text } => {
            p.push(*severity);
            p.extend_from_slice(text.as_bytes());
            4
        }
        Entry::Open { links } => {
            links
                .iter()
                .for_each(|l| p.extend_from_slice(&l.to_le_bytes()));
            5
        }
        Entry::Sent { vehicle, note } => {
            p.extend_from_slice(&vehicle.to_le_bytes());
            match note {
                None => p.push(0),
                Some(Note::Arm { arm, force }) => {
                    p.extend_from_slice(&[1, *arm as u8, *force as u8])
                }
                Some(Note::SetMode(m)) => {
                    p.push(2);
                    p.extend_from_slice(&m.to_le_bytes());
                }
                Some(Note::Takeoff(alt)) => {
                    p.push(3);
                    p.extend_from_slice(&alt.to_bits().to_le_bytes());
                }
            }
            6
        }
        Entry::Applied { vehicle, step } => {
            p.extend_from_slice(&vehicle.to_le_bytes());
            p.extend_from_slice(&step.to_le_bytes());
            7
        }
        Entry::Read { step, requests } => {
            p.extend_from_slice(&step.to_le_bytes());
            p.extend_from_slice(&requests.to_le_bytes());
            8
        }
        Entry::End { step } => {
            p.extend_from_slice(&step.to_le_bytes());
            9
        }
        Entry::Emitted { vehicle, step } => {
            p.extend_from_slice(&vehicle.to_le_bytes());
            p.extend_from_slice(&step.to_le_bytes());
            10
        }
    };
    let len = (p.len() as u32).to_le_bytes();
    let check = fnv(&[&[kind], &len, &p]);
    out.push(kind);
    out.extend_from_slice(&len);
    out.extend_from_slice(&p);
    out.extend_from_slice(&check.to_le_bytes());
}

/// Why reading stopped before the end of the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cut {
    /// Byte offset of the record that could not be read.
    pub offset: usize,
    /// Records read before it.
    pub records: usize,
    /// What was wrong.
    pub why: String,
}

/// A journal read back: its records up to the last whole one, and where it stopped if early.
#[derive(Debug, Clone, Default)]
pub struct Journal {
    /// The records.
    pub entries: Vec<Entry>,
    /// Set when the file ended in a record cut short or altered (a SIGKILL, a full disk).
    pub cut: Option<Cut>,
}

/// Reads a journal (its magic line first).
pub fn read(bytes: &[u8]) -> Result<Journal, String> {
    let Some(mut rest) = bytes.strip_prefix(MAGIC) else {
        return Err("not a coaxsim replay journal (no `coaxsim-journal 1` line)".into());
    };
    let mut j = Journal::default();
    let mut offset = MAGIC.len();
    while !rest.is_empty() {
        let cut = |why: &str, j: &Journal| Cut {
            offset,
            records: j.entries.len(),
            why: why.to_string(),
        };
        if rest.len() < 9 {
            j.cut = Some(cut("the last record is cut short", &j));
            break;
        }
        let len = u32::from_le_bytes(rest[1..5].try_into().unwrap_or_default()) as usize;
        let Some(whole) = rest.get(..9 + len) else {
            j.cut = Some(cut("the last record is cut short", &j));
            break;
        };
        let (body, check) = whole.split_at(5 + len);
        let check = u32::from_le_bytes(check.try_into().unwrap_or_default());
        if fnv(&[body]) != check {
            j.cut = Some(cut(
                "a record fails its check (altered or half written)",
                &j,
            ));
            break;
        }
        match decode(body[0], &body[5..]) {
            Some(e) => j.entries.push(e),
            None => {
                j.cut = Some(cut("a record of an unknown kind or shape", &j));
                break;
            }
        }
        offset += whole.len();
        rest = &rest[whole.len()..];
    }
    Ok(j)
}

fn decode(kind: u8, p: &[u8]) -> Option<Entry> {
    let u64_at = |i: usize| Some(u64::from_le_bytes(p.get(i..i + 8)?.try_into().ok()?));
    let u32_at = |i: usize| Some(u32::from_le_bytes(p.get(i..i + 4)?.try_into().ok()?));
    let text = |i: usize| String::from_utf8(p.get(i..)?.to_vec()).ok();
    Some(match kind {
        0 => Entry::Header(text(0)?),
        1 => {
            let n = *p.get(16)? as usize;
            let from = std::str::from_utf8(p.get(17..17 + n)?).ok()?.parse().ok()?;
            Entry::Incoming {
                now_ns: u64_at(0)?,
                link: u32_at(8)?,
                group: u32_at(12)?,
                from,
                frame: p.get(17 + n..)?.to_vec(),
            }
        }
        2 => Entry::Tick { now_ns: u64_at(0)? },
        3 => Entry::Event {
            vehicle: u32_at(0)?,
            what: text(4)?,
        },
        4 => Entry::Notice {
            severity: *p.first()?,
            text: text(1)?,
        },
        5 if p.len().is_multiple_of(4) => Entry::Open {
            links: (0..p.len() / 4).filter_map(|i| u32_at(4 * i)).collect(),
        },
        6 => Entry::Sent {
            vehicle: u32_at(0)?,
            note: match *p.get(4)? {
                0 => None,
                1 => Some(Note::Arm {
                    arm: *p.get(5)? != 0,
                    force: *p.get(6)? != 0,
                }),
                2 => Some(Note::SetMode(u32_at(5)?)),
                3 => Some(Note::Takeoff(f64::from_bits(u64_at(5)?))),
                _ => return None,
            },
        },
        7 => Entry::Applied {
            vehicle: u32_at(0)?,
            step: u64_at(4)?,
        },
        8 => Entry::Read {
            step: u64_at(0)?,
            requests: u64_at(8)?,
        },
        9 => Entry::End { step: u64_at(0)? },
        10 => Entry::Emitted {
            vehicle: u32_at(0)?,
            step: u64_at(4)?,
        },
        _ => return None,
    })
}
