//! The protocol dispatcher driven directly, with a fake clock (no sockets, no sleeps): what it
//! sends, to whom, and what it asks of the physics.
#![allow(deprecated)] // MISSION_ITEM_INT frames as ground stations send them

use std::net::SocketAddr;
use std::sync::mpsc::{channel, Receiver};
use std::sync::Arc;
use std::time::{Duration, Instant};

use coaxsim::link::protocol::Protocol;
use coaxsim::link::vehicle::modes::{AutopilotKind, Identity};
use coaxsim::link::vehicle::physics::Physics;
use coaxsim::link::wire::codec::{self, Decoder};
use coaxsim::link::wire::signing::Auth;
use coaxsim::link::wire::transport::{Body, Dest, Incoming};
use coaxsim::model::Params;
use coaxsim::sim::port::{Addressed, Request, Status};
use coaxsim::sim::{MissionState, Mode, Snapshot};
use mavlink::dialects::ardupilotmega::*;
use mavlink::{MavHeader, Message};
use tokio::sync::watch;

const GCS: (u8, u8) = (255, 190);

fn status(finite: bool) -> Status {
    let snap = if finite {
        Snapshot::default()
    } else {
        Snapshot {
            pos_n: [f64::NAN; 3],
            euler: [f64::NAN; 3],
            ..Default::default()
        }
    };
    Status {
        snap,
        mode: Mode::Loiter,
        armed: finite,
        mission_seq: 0,
        mission_len: 0,
        mission_state: MissionState::NoMission,
        landing: false,
        realtime_factor: 1.0,
        steps: 10,
        overruns: 0,
        physics_busy_share: 0.0,
        finite,
        requests: 0,
        world_steps: 10,
        external: false,
        target_n: [0.0; 3],
        sensed: Default::default(),
    }
}

/// A protocol for system 1 over a fake physics whose status is `st`; the physics' request
/// queue is returned to be read.
fn protocol(
    st: Status,
    t0: Instant,
) -> (
    Protocol,
    Receiver<Addressed>,
    watch::Sender<Arc<Vec<Status>>>,
) {
    let (tx, rx) = watch::channel(Arc::new(vec![st]));
    let (req, requests) = channel();
    let id = Identity {
        sysid: 1,
        compid: 1,
        autopilot: AutopilotKind::ArduPilot,
    };
    let p = Protocol::new(id, Params::default(), Physics::new(0, req, rx), t0);
    (p, requests, tx)
}

fn from_gcs(m: MavMessage, from: SocketAddr) -> Incoming {
    let header = MavHeader {
        system_id: GCS.0 as u32,
        component_id: GCS.1,
        sequence: 0,
    };
    Incoming {
        header,
        raw: Arc::new(codec::encode(GCS.0, GCS.1, 0, &m)),
        body: Body::Msg(m),
        from,
        auth: Auth::Unsigned,
        group: 0,
        link: 1,
    }
}

/// What the protocol queued: (destination, message), decoded from the frames.
fn sent(p: &mut Protocol) -> Vec<(Dest, MavMessage)> {
    p.out
        .take_frames()
        .into_iter()
        .map(|f| {
            let mut d = Decoder::new();
            d.push(&f.frame);
            let (_, m, _) = d.next_frame().expect("one frame");
            (f.to, m)
        })
        .collect()
}

fn mission_requests(out: &[(Dest, MavMessage)]) -> Vec<(Dest, u16)> {
    out.iter()
        .filter_map(|(d, m)| match m {
            MavMessage::MISSION_REQUEST_INT(r) => Some((d.clone(), r.seq)),
            _ => None,
        })
        .collect()
}

/// Item `seq`: a waypoint 5 m up, `seq` × 1e-5° (about 1.1 m) North of the default home.
fn waypoint(seq: u16) -> MavMessage {
    let home = coaxsim::sim::geo::Home::of(&Params::default());
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        seq,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        x: (home.lat_deg * 1e7) as i32 + 100 * seq as i32,
        y: (home.lon_deg * 1e7) as i32,
        z: 5.0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        ..Default::default()
    })
}

#[test]
fn a_mission_upload_survives_a_lost_request_on_a_fake_clock() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .unwrap();
    let t0 = Instant::now();
    let at = |ms: u64| t0 + Duration::from_millis(ms);
    let (mut p, requests, _status) = protocol(status(true), t0);
    let gcs: SocketAddr = "127.0.0.1:14550".parse().unwrap();
    let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 3,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    });
    rt.block_on(p.handle(from_gcs(count, gcs), at(0)));
    assert_eq!(mission_requests(&sent(&mut p)), [(Dest::Peer(gcs), 0)]);
    rt.block_on(p.handle(from_gcs(waypoint(0), gcs), at(20)));
    assert_eq!(mission_requests(&sent(&mut p)), [(Dest::Peer(gcs), 1)]);
    // The request for item 1 is lost. The 20 ms round trip of item 0 puts the re-request
    // time at its floor, 250 ms: ticks before it ask nothing; the one at it asks again (to
    // every link: the requester may have come back on another).
    for ms in [100, 200, 269] {
        p.tick(at(ms));
        assert!(
            mission_requests(&sent(&mut p)).is_empty(),
            "asked at {ms} ms"
        );
    }
    p.tick(at(270));
    let again = mission_requests(&sent(&mut p));
    assert_eq!(again.len(), 1);
    assert_eq!(again[0].1, 1);
    assert!(matches!(again[0].0, Dest::All { .. }));
    // The ground station answers the retry; the upload completes.
    rt.block_on(p.handle(from_gcs(waypoint(1), gcs), at(1600)));
    assert_eq!(mission_requests(&sent(&mut p)), [(Dest::Peer(gcs), 2)]);
    rt.block_on(p.handle(from_gcs(waypoint(2), gcs), at(1610)));
    let out = sent(&mut p);
    let acks: Vec<_> = out
        .iter()
        .filter_map(|(d, m)| match m {
            MavMessage::MISSION_ACK(a) => Some((d.clone(), a.mavtype)),
            _ => None,
        })
        .collect();
    assert_eq!(
        acks,
        [(Dest::Peer(gcs), MavMissionResult::MAV_MISSION_ACCEPTED)]
    );
    let missions: Vec<usize> = requests
        .try_iter()
        .filter_map(|(_, r)| match r {
            Request::Mission(e) => Some(e.len()),
            _ => None,
        })
        .collect();
    assert_eq!(
        missions,
        [2],
        "the physics gets the two waypoints (home is not flown)"
    );
    // Nothing is pending any more: a much later tick asks for nothing.
    p.tick(at(20_000));
    assert!(mission_requests(&sent(&mut p)).is_empty());
}

#[test]
fn a_non_finite_state_is_reported_and_never_sent() {
    let t0 = Instant::now();
    let (mut p, _requests, _status) = protocol(status(false), t0);
    p.tick(t0 + Duration::from_secs(2));
    let out = sent(&mut p);
    let mut critical = false;
    let mut ids = Vec::new();
    for (_, m) in &out {
        if let MavMessage::STATUSTEXT(t) = m {
            critical |= t.severity == MavSeverity::MAV_SEVERITY_CRITICAL;
        }
        if let MavMessage::HEARTBEAT(h) = m {
            assert_eq!(h.system_status, MavState::MAV_STATE_CRITICAL);
        }
        ids.push(m.message_id());
    }
    assert!(critical && ids.contains(&0));
    for state in [24u32, 30, 31, 32, 33, 74, 105, 141] {
        assert!(
            !ids.contains(&state),
            "message {state} sent with a non-finite state"
        );
    }
}

#[test]
fn a_command_is_answered_to_its_sender_only_and_counted() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .unwrap();
    let t0 = Instant::now();
    let (mut p, _requests, _status) = protocol(status(true), t0);
    let gcs: SocketAddr = "127.0.0.1:14551".parse().unwrap();
    let c = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
        param1: 148.0,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    });
    rt.block_on(p.handle(from_gcs(c, gcs), t0));
    let out = sent(&mut p);
    assert!(
        matches!(&out[0], (Dest::Peer(a), MavMessage::COMMAND_ACK(ack))
        if *a == gcs && ack.result == MavResult::MAV_RESULT_ACCEPTED && ack.target_system == 255)
    );
    assert!(matches!(&out[1], (Dest::Peer(a), MavMessage::AUTOPILOT_VERSION(_)) if *a == gcs));
    assert_eq!(out.len(), 2);
    assert_eq!(p.commands_acked, 1);
}
