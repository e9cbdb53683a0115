//! Hostile input, bounded so that it runs in CI: arbitrary bytes into the frame decoder, and
//! arbitrary well-formed messages of every message id of the dialect into a running daemon.
//! Nothing may panic, the vehicle state must stay finite, and the daemon must keep its pace and
//! keep answering.

mod common;

use std::time::Duration;

use coaxsim::link::wire::codec::{encode, Decoder};
use common::*;
use mavlink::dialects::ardupilotmega::*;
use mavlink::{MavlinkVersion, Message};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn all_ids() -> Vec<u32> {
    (0..=u16::MAX as u32)
        .filter(|id| MavMessage::default_message_from_id(*id).is_some())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn arbitrary_bytes_never_panic_the_decoder(chunks in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..400), 1..20)) {
        let mut d = Decoder::new();
        for c in &chunks {
            d.push(c);
            while d.next_frame().is_some() {}
        }
    }
}

#[test]
fn arbitrary_messages_of_every_id_leave_the_vehicle_sane() {
    let ids = all_ids();
    assert!(ids.len() > 200, "dialect ids: {}", ids.len());
    let d = Daemon::start(1.0);
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut runner = TestRunner::new(Config {
        cases: 6000,
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        0..ids.len(),
        prop::collection::vec(any::<u8>(), 0..255),
        any::<bool>(),
    );
    let sent = std::cell::Cell::new(0u32);
    runner
        .run(&strategy, |(i, payload, to_us)| {
            let id = ids[i];
            if let Ok(mut msg) = MavMessage::parse(MavlinkVersion::V2, id, &payload) {
                if to_us {
                    // Address it to the vehicle where the message has a target, so it is handled.
                    if let Some(t) = msg.target_system_id_mut() {
                        *t = 1;
                    }
                }
                let frame = encode(250, 190, (sent.get() % 256) as u8, &msg);
                let _ = sock.send_to(&frame, d.udp);
                sent.set(sent.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    // Every command of the dialect with arbitrary parameters (NaN and ±∞ included), as
    // COMMAND_LONG and COMMAND_INT.
    let before = sent.get();
    let cmds: Vec<MavCmd> = (0..=u16::MAX as u32)
        .filter_map(<MavCmd as num_traits::FromPrimitive>::from_u32)
        .collect();
    let strategy = (
        0..cmds.len(),
        prop::array::uniform7(any::<f32>()),
        any::<bool>(),
        any::<i32>(),
    );
    // A fresh runner: a finished one has used up its cases.
    let mut runner = TestRunner::new(Config {
        cases: 6000,
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&strategy, |(i, p, long, xy)| {
            let msg = if long {
                command_long(1, cmds[i], p)
            } else {
                MavMessage::COMMAND_INT(COMMAND_INT_DATA {
                    param1: p[0],
                    param2: p[1],
                    param3: p[2],
                    param4: p[3],
                    x: xy,
                    y: xy.wrapping_mul(3),
                    z: p[6],
                    command: cmds[i],
                    target_system: 1,
                    target_component: 1,
                    frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    current: 0,
                    autocontinue: 0,
                })
            };
            let _ = sock.send_to(&encode(250, 190, 0, &msg), d.udp);
            sent.set(sent.get() + 1);
            std::thread::sleep(Duration::from_micros(50));
            Ok(())
        })
        .unwrap();
    let sent = sent.get();
    eprintln!("commands: {} kinds, {} sent", cmds.len(), sent - before);
    assert!(sent > 9000, "sent {sent}");
    let c = d.tcp_client();
    c.vehicle_heartbeat().expect("heartbeat after the fuzz");
    assert!(c.set_mode(0).is_some(), "answers a command afterwards");
    // The fuzz may legitimately have switched streams off (SET_MESSAGE_INTERVAL −1): ask for
    // the messages, and collect ACKs and messages in one pass (each message follows its ACK).
    for id in [30.0f32, 33.0] {
        c.send(&command_long(
            1,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [id, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ));
    }
    let mut att = None;
    let mut pos = None;
    let mut acks = 0;
    c.wait(Duration::from_secs(3), |_, m| {
        match m {
            MavMessage::ATTITUDE(a) => att = Some(a.clone()),
            MavMessage::GLOBAL_POSITION_INT(p) => pos = Some(p.clone()),
            MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                assert_eq!(a.result, MavResult::MAV_RESULT_ACCEPTED);
                acks += 1;
            }
            _ => {}
        }
        (att.is_some() && pos.is_some() && acks == 2).then_some(())
    })
    .expect("attitude and position on request");
    let att = att.unwrap();
    assert!([
        att.roll,
        att.pitch,
        att.yaw,
        att.rollspeed,
        att.pitchspeed,
        att.yawspeed
    ]
    .iter()
    .all(|v| v.is_finite()));
    let pos = pos.unwrap();
    assert!(
        pos.relative_alt > -1000,
        "not below ground: {}",
        pos.relative_alt
    );
    let r = d.stop();
    assert_eq!(r.overruns, 0, "kept its pace");
    assert!(
        r.commands_acked > 3000,
        "commands answered: {}",
        r.commands_acked
    );
    eprintln!("fuzz: {sent} messages; report {r:?}");
}
