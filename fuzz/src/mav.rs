//! MAVLink bytes into a live vehicle: the link's decoder, the signature check and the
//! protocol, as `coaxsim run` has them ([`coaxsim::daemon::sandbox::Sandbox`]). The harness
//! makes the CRC and CRC_EXTRA of most frames valid (as PX4's `mavlink_receiver` fuzzer does)
//! so that the fuzzer reaches the handlers, can aim a frame at the vehicle, sign it, repeat or
//! corrupt it, and let simulated time pass between frames (mission, parameter and FTP
//! transfers time out and retry).
//!
//! Input: one byte of setup (bit 0: signing on; bit 1: unsigned read-only requests allowed;
//! bit 2: UDP datagrams, not a TCP stream; bit 3: two vehicles), then chunks, each a tag byte
//! whose low three bits say what follows:
//! - 0: raw bytes (a length byte, then that many), as received;
//! - 1: a frame of the dialect (two bytes choose the message: its id, or the n-th of the
//!   dialect for an id it lacks, then system, component, a
//!   length byte and the payload) with a valid CRC; tag bit 3: MAVLink 1 where the id fits;
//! - 2: the same payload parsed as its message, aimed at the vehicle (tag bit 3: broadcast),
//!   and encoded again; tag bit 4 signs it (with signing on);
//! - 3: a GCS heartbeat; 4: time passes (a byte × 4 ms, 4 s in all); 5: the last frame again;
//! - 6: the last frame with one byte flipped; 7: the last frame signed with another key.
//!
//! After the input, 1.2 simulated seconds pass, and then: every frame the vehicle sent since
//! decodes with a valid CRC, it still sends its HEARTBEAT, its state is finite, and every
//! message decoded from the input encodes to bytes that decode and encode to the same bytes.

use std::sync::OnceLock;

use coaxsim::daemon::sandbox::Sandbox;
use coaxsim::link::wire::codec::{self, Decoded, Frame};
use coaxsim::link::wire::signing::{Signer, SigningKey};
use coaxsim::model::Params;
use mavlink::dialects::ardupilotmega::{
    MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
};
use mavlink::{MavlinkVersion, Message};

use crate::Bytes;

/// Every message id of the dialect, ascending.
pub fn ids() -> &'static [u32] {
    static IDS: OnceLock<Vec<u32>> = OnceLock::new();
    IDS.get_or_init(|| {
        (0..=u16::MAX as u32)
            .filter(|&id| MavMessage::default_message_from_id(id).is_some())
            .collect()
    })
}

/// The key signed frames use (the fuzzer never needs to find it).
pub fn key() -> SigningKey {
    SigningKey::from_passphrase("coaxsim-fuzz")
}

/// A MAVLink 1 frame of `payload` (its CRC made valid).
fn v1(sys: u8, comp: u8, seq: u8, id: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = vec![0xFE, payload.len() as u8, seq, sys, comp, id as u8];
    out.extend_from_slice(payload);
    let crc = mavlink::calculate_crc(&out[1..], MavMessage::extra_crc(id));
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// What one input did.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Frames the vehicle decoded from the input.
    pub decoded: usize,
    /// Frames the vehicle sent.
    pub sent: usize,
    /// Replies that were not telemetry the vehicle sends anyway (ids seen).
    pub ids_sent: Vec<u32>,
}

/// Feeds `data` to a vehicle and checks it afterwards (panics on a broken promise).
pub fn run(data: &[u8]) -> Outcome {
    let mut b = Bytes(data);
    let setup = b.u8();
    let k = key();
    let signing = setup & 1 != 0;
    let key = signing.then_some((&k, setup & 2 != 0));
    let vehicles = if setup & 8 != 0 { 2 } else { 1 };
    let udp = setup & 4 != 0;
    let mut sb = match Sandbox::new(Params::default(), vehicles, key) {
        Ok(s) => s,
        Err(e) => panic!("the default vehicle does not start: {e}"),
    };
    let mut out = Outcome::default();
    let other = Signer::new(&SigningKey::from_passphrase("another key"), 1, false);
    let mut last: Vec<u8> = Vec::new();
    let mut seq = 0u8;
    let mut frames = Vec::new();
    let mut time_left = 4.0;
    while !b.is_empty() {
        let tag = b.u8();
        let bytes = match tag & 7 {
            0 => {
                let n = b.u8() as usize;
                b.take(n).to_vec()
            }
            1 | 2 => {
                let ids = ids();
                let raw = b.u16() as u32;
                let id = if MavMessage::default_message_from_id(raw).is_some() {
                    raw
                } else {
                    ids[raw as usize % ids.len()]
                };
                let (sys, comp) = (b.u8(), b.u8());
                let n = b.u8() as usize;
                let payload = b.take(n).to_vec();
                seq = seq.wrapping_add(1);
                if tag & 7 == 1 {
                    if tag & 8 != 0 && id < 256 {
                        v1(sys, comp, seq, id, &payload)
                    } else {
                        codec::encode_raw(
                            sys,
                            comp,
                            seq,
                            id,
                            MavMessage::extra_crc(id),
                            &payload,
                            0,
                        )
                    }
                } else {
                    let Ok(mut m) = MavMessage::parse(MavlinkVersion::V2, id, &payload) else {
                        continue;
                    };
                    let (ts, tc) = if tag & 8 != 0 { (0, 0) } else { (1, 1) };
                    if let Some(t) = m.target_system_id_mut() {
                        *t = ts;
                    }
                    if let Some(t) = m.target_component_id_mut() {
                        *t = tc;
                    }
                    match sb.signer() {
                        Some(s) if tag & 16 != 0 => s.encode(sys, comp, seq, &m),
                        _ => codec::encode(sys, comp, seq, &m),
                    }
                }
            }
            3 => {
                seq = seq.wrapping_add(1);
                match sb.signer() {
                    Some(s) => s.encode(255, 190, seq, &gcs_heartbeat()),
                    None => codec::encode(255, 190, seq, &gcs_heartbeat()),
                }
            }
            4 => {
                // At most 4 s of simulated time in all: an input is a moment of a session,
                // and a slow input is a fuzzer that finds less.
                let dt = (b.u8() as f64 * 0.004).min(time_left);
                time_left -= dt;
                sb.run(dt);
                continue;
            }
            5 => last.clone(),
            6 => {
                let mut f = last.clone();
                let i = b.u8() as usize % f.len().max(1);
                if let Some(x) = f.get_mut(i) {
                    *x ^= 1 << (b.u8() % 8);
                }
                f
            }
            _ => {
                let mut f = last.clone();
                if f.first() == Some(&0xFD) && f.len() > 2 && f[2] & 1 == 0 {
                    f[2] |= 1;
                    f.extend_from_slice(&[0; 13]);
                }
                other.sign_raw(&f)
            }
        };
        out.decoded += if udp {
            sb.datagram(7, &bytes)
        } else {
            sb.receive(7, &bytes)
        };
        if let Decoded::Frame(Frame::Message(h, m)) = codec::decode(&bytes) {
            frames.push((h, m));
        }
        last = bytes;
    }
    let before = sb.take_frames();
    sb.run(1.2);
    let after = sb.take_frames();
    check_sent(before.iter().chain(&after), &mut out);
    assert!(
        after.iter().any(|f| is_heartbeat_of(f, 1)),
        "the vehicle sent no HEARTBEAT (1 Hz) in the 1.2 s after the input ({} frames)",
        after.len()
    );
    let s = sb.status(0);
    let x = s.snap;
    let finite = std::iter::once(x.t)
        .chain(x.pos_n)
        .chain(x.vel_n)
        .chain(x.euler)
        .chain(x.quat)
        .chain(x.rates_b)
        .chain([x.thrust, x.batt_voltage])
        .all(f64::is_finite);
    assert!(finite, "the vehicle's state is not finite: {x:?}");
    for (h, m) in frames {
        round_trip(h, &m);
    }
    out
}

const COMMAND_ACK: u32 = 77;
const MISSION_ACK: u32 = 47;

/// Every frame sent decodes with a valid CRC and comes from one of the vehicles.
fn check_sent<'a>(frames: impl Iterator<Item = &'a Vec<u8>>, out: &mut Outcome) {
    for f in frames {
        out.sent += 1;
        match codec::decode(f) {
            Decoded::Frame(Frame::Message(h, m)) => {
                assert!(
                    (1..=2).contains(&h.system_id),
                    "sent as system {}",
                    h.system_id
                );
                out.ids_sent.push(m.message_id());
            }
            // The one frame sent that the dialect cannot parse: the answer owed to a command or
            // mission message it could not parse, which echoes the unknown number it carried.
            Decoded::Frame(Frame::Unparsed(u)) => assert!(
                [COMMAND_ACK, MISSION_ACK].contains(&u.msg_id),
                "the vehicle sent a message {} its own dialect cannot parse",
                u.msg_id
            ),
            Decoded::Bad => panic!("the vehicle sent a frame with a bad CRC: {f:02x?}"),
        }
    }
}

fn is_heartbeat_of(f: &[u8], sys: u32) -> bool {
    matches!(codec::decode(f), Decoded::Frame(Frame::Message(h, MavMessage::HEARTBEAT(_))) if h.system_id == sys)
}

/// A decoded message encodes to a frame that decodes to a message encoding to the same bytes.
fn round_trip(h: mavlink::MavHeader, m: &MavMessage) {
    let once = codec::encode(h.system_id as u8, h.component_id, h.sequence, m);
    let Some((h2, m2)) = codec::decode_frame(&once) else {
        panic!(
            "{} encoded to a frame that does not decode",
            m.message_name()
        );
    };
    let twice = codec::encode(h2.system_id as u8, h2.component_id, h2.sequence, &m2);
    assert_eq!(
        once,
        twice,
        "{} does not survive encode → decode",
        m.message_name()
    );
}
