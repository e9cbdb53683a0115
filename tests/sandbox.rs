//! The socketless vehicle of `daemon::sandbox` (what the fuzz targets drive): bytes in as a
//! transport receives them, every frame out in order, the same bytes giving the same frames.
// PING is marked deprecated in the dialect; link tools still send it and vehicles answer it.
#![allow(deprecated)]

use coaxsim::daemon::sandbox::Sandbox;
use coaxsim::link::wire::codec::{self, Decoded, Frame};
use coaxsim::link::wire::signing::SigningKey;
use coaxsim::model::Params;
use mavlink::dialects::ardupilotmega::*;

fn gcs(seq: u8, m: &MavMessage) -> Vec<u8> {
    codec::encode(255, 190, seq, m)
}

fn messages(frames: &[Vec<u8>]) -> Vec<MavMessage> {
    frames
        .iter()
        .filter_map(|f| match codec::decode(f) {
            Decoded::Frame(Frame::Message(_, m)) => Some(m),
            _ => None,
        })
        .collect()
}

fn param_list() -> MavMessage {
    MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    })
}

#[test]
fn a_sandbox_vehicle_answers_a_request_streams_telemetry_and_repeats_itself() {
    let session = || {
        let mut sb = Sandbox::new(Params::default(), 1, None).expect("sandbox");
        let mut bytes = gcs(0, &param_list());
        bytes.extend(gcs(
            1,
            &MavMessage::PING(PING_DATA {
                time_usec: 77,
                seq: 5,
                target_system: 0,
                target_component: 0,
            }),
        ));
        // A TCP stream split mid-frame: the decoder keeps the partial frame.
        let (a, b) = bytes.split_at(7);
        assert_eq!(sb.receive(3, a), 0);
        assert_eq!(sb.receive(3, b), 2);
        sb.run(6.0);
        sb.take_frames()
    };
    let frames = session();
    let msgs = messages(&frames);
    assert_eq!(msgs.len(), frames.len(), "every frame sent decodes");
    let values: Vec<&PARAM_VALUE_DATA> = msgs
        .iter()
        .filter_map(|m| match m {
            MavMessage::PARAM_VALUE(v) => Some(v),
            _ => None,
        })
        .collect();
    let count = values.first().map_or(0, |v| v.param_count) as usize;
    assert!(count > 100, "a parameter table: {count}");
    assert_eq!(values.len(), count, "the whole parameter list, once");
    assert!(msgs
        .iter()
        .any(|m| matches!(m, MavMessage::PING(p) if p.time_usec == 77 && p.target_system == 255)));
    let beats = msgs
        .iter()
        .filter(|m| matches!(m, MavMessage::HEARTBEAT(_)))
        .count();
    assert!(
        (6..=7).contains(&beats),
        "1 Hz heartbeats over 6 s: {beats}"
    );
    // The same bytes give the same frames (SYSTEM_TIME carries the wall clock, and a
    // signature, none here, its own clock).
    let again = session();
    assert_eq!(frames.len(), again.len());
    let wall = |f: &Vec<u8>| f.get(7) == Some(&2); // message id 2: SYSTEM_TIME
    for (k, (a, b)) in frames.iter().zip(&again).enumerate() {
        assert!(
            a == b || (wall(a) && wall(b)),
            "frame {k} differs: {a:?} / {b:?}"
        );
    }
}

#[test]
fn a_signed_sandbox_refuses_unsigned_commands_and_obeys_signed_ones() {
    let key = SigningKey::from_passphrase("sandbox");
    let mut sb = Sandbox::new(Params::default(), 1, Some((&key, false))).expect("sandbox");
    let arm = |seq| {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            target_system: 1,
            target_component: 1,
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            param2: 21196.0,
            confirmation: seq,
            ..Default::default()
        })
    };
    sb.datagram(1, &gcs(0, &arm(0)));
    sb.run(0.1);
    let acks = |f: &[Vec<u8>]| {
        messages(f)
            .into_iter()
            .filter_map(|m| match m {
                MavMessage::COMMAND_ACK(a) => Some(a.result),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    assert!(
        acks(&sb.take_frames()).is_empty(),
        "an unsigned command is not answered"
    );
    let signed = sb
        .signer()
        .expect("signing on")
        .encode(255, 190, 1, &arm(1));
    sb.datagram(1, &signed);
    assert_eq!(
        acks(&sb.take_frames()),
        vec![MavResult::MAV_RESULT_ACCEPTED]
    );
    assert!(sb.status(0).armed);
    let again = sb.datagram(1, &signed);
    assert_eq!(again, 1, "the replayed frame decodes");
    assert!(
        acks(&sb.take_frames()).is_empty(),
        "but is refused as a replay"
    );
}

#[test]
#[ignore = "timing, run by hand: cargo test --release --test sandbox -- --ignored"]
fn sandbox_cost() {
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let mut sb = Sandbox::new(Params::default(), 1, None).expect("sandbox");
        let built = t.elapsed();
        sb.run(2.0);
        println!("new {:?}, 2 s run {:?}", built, t.elapsed() - built);
    }
}

#[test]
fn every_retransmission_of_a_command_is_answered() {
    // The command protocol: a sender that saw no COMMAND_ACK sends the command again with
    // `confirmation` one higher; each copy that arrives is answered (the first ACK may be the
    // one a radio lost).
    let mut sb = Sandbox::new(Params::default(), 1, None).expect("sandbox");
    for (k, (command, p)) in [
        (MavCmd::MAV_CMD_REQUEST_MESSAGE, [148.0, 0.0]), // AUTOPILOT_VERSION
        (MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0]),
        (MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0]),
    ]
    .into_iter()
    .enumerate()
    {
        for confirmation in 0..3u8 {
            let m = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                target_system: 1,
                target_component: 1,
                command,
                param1: p[0],
                param2: p[1],
                confirmation,
                ..Default::default()
            });
            let seq = (k * 3) as u8 + confirmation;
            sb.datagram(1, &gcs(seq, &m));
            let acks: Vec<MavResult> = messages(&sb.take_frames())
                .into_iter()
                .filter_map(|m| match m {
                    MavMessage::COMMAND_ACK(a) if a.command == command => Some(a.result),
                    _ => None,
                })
                .collect();
            assert_eq!(
                acks,
                [MavResult::MAV_RESULT_ACCEPTED],
                "{:?} confirmation {confirmation}",
                command
            );
            sb.run(0.05);
        }
    }
    assert!(sb.status(0).armed);
}
