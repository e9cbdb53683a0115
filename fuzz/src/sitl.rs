//! ArduPilot SITL's JSON backend input: servo datagrams into the lockstep state machine
//! ([`coaxsim::sitl::lockstep::Lockstep`]) around the default vehicle, as `coaxsim run --sitl`
//! has it.
//!
//! Input: one byte of setup (bit 0: a fixed step, not the packets' frame rate; bit 1: no time
//! sync), then datagrams, each a tag byte: 0 a 16-channel packet and 1 a 32-channel one (the
//! harness writes the magic; the rest of its 38 or 70 bytes from the input), 2 a raw datagram
//! (a length byte, then the bytes).
//!
//! Checked: a packet that parses encodes to the same bytes; every reply is one JSON object of
//! finite numbers with the fields ArduPilot reads; the counters add up (each datagram is a
//! packet or malformed; each packet a step or a duplicate).

use coaxsim::model::{Params, Vehicle};
use coaxsim::sitl::lockstep::{Lockstep, StepSize};
use coaxsim::sitl::mapping::ChannelMap;
use coaxsim::sitl::packet::{ServoPacket, MAGIC_16, MAGIC_32};

use crate::Bytes;

/// Feeds the datagrams of `data` to the lockstep (panics on a broken promise).
pub fn run(data: &[u8]) {
    let mut b = Bytes(data);
    let setup = b.u8();
    let p = Params::default();
    let step = if setup & 1 != 0 {
        StepSize::Fixed(p.simulation.dt)
    } else {
        StepSize::FrameRate
    };
    let mut ls = Lockstep::new(
        Vehicle::new(p.clone()),
        ChannelMap::coax(&p),
        step,
        setup & 2 != 0,
    );
    let mut datagrams = 0u64;
    while !b.is_empty() {
        let tag = b.u8();
        let d: Vec<u8> = match tag % 3 {
            0 | 1 => {
                let (size, magic) = if tag % 3 == 0 {
                    (40, MAGIC_16)
                } else {
                    (72, MAGIC_32)
                };
                let mut d = magic.to_le_bytes().to_vec();
                d.extend_from_slice(b.take(size - 2));
                d.resize(size, 0);
                d
            }
            _ => {
                let n = b.u8() as usize;
                b.take(n).to_vec()
            }
        };
        datagrams += 1;
        if let Ok(pkt) = ServoPacket::parse(&d) {
            assert_eq!(
                pkt.encode(),
                d,
                "a servo packet does not encode to its own bytes"
            );
        }
        if let Some(reply) = ls.handle(&d) {
            check_reply(reply);
        }
    }
    let s = ls.stats;
    assert_eq!(
        s.packets + s.malformed,
        datagrams,
        "datagrams miscounted: {s:?}"
    );
    assert_eq!(
        s.steps + s.duplicates,
        s.packets,
        "packets miscounted: {s:?}"
    );
}

fn check_reply(reply: &str) {
    let v: serde_json::Value = match serde_json::from_str(reply.trim()) {
        Ok(v) => v,
        Err(e) => panic!("a reply that is not JSON ({e}): {reply}"),
    };
    for key in ["timestamp", "imu", "position", "velocity"] {
        assert!(v.get(key).is_some(), "the reply has no `{key}`: {reply}");
    }
    fn finite(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
            serde_json::Value::Array(a) => a.iter().all(finite),
            serde_json::Value::Object(o) => o.values().all(finite),
            _ => true,
        }
    }
    assert!(
        finite(&v),
        "a reply with a number that is not finite: {reply}"
    );
}
