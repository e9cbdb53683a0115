//! The plan view's geofence and rally points over the mission protocol (types FENCE and RALLY):
//! uploaded, downloaded as sent, enforced on GUIDED targets, and used by RTL. Over real loopback
//! TCP against a real daemon.

mod common;

use std::time::Duration;

use coaxsim::model::Params;
use coaxsim::sim::geo::Home;
use common::{Client, Daemon};
use mavlink::dialects::ardupilotmega::*;

const FENCE: MavMissionType = MavMissionType::MAV_MISSION_TYPE_FENCE;
const RALLY: MavMissionType = MavMissionType::MAV_MISSION_TYPE_RALLY;

fn at(
    seq: u16,
    t: MavMissionType,
    command: MavCmd,
    p1: f32,
    n: f64,
    e: f64,
    alt: f32,
) -> MISSION_ITEM_INT_DATA {
    let (lat, lon, _) = Home::of(&Params::default()).to_global([n, e, 0.0]);
    MISSION_ITEM_INT_DATA {
        target_system: 1,
        target_component: 1,
        seq,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        command,
        param1: p1,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z: alt,
        mission_type: t,
        autocontinue: 1,
        ..Default::default()
    }
}

/// Uploads `items` of type `t` as a ground station does; the vehicle's MISSION_ACK result.
fn upload(c: &Client, t: MavMissionType, items: &[MISSION_ITEM_INT_DATA]) -> MavMissionResult {
    c.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: items.len() as u16,
        target_system: 1,
        target_component: 1,
        mission_type: t,
        opaque_id: 0,
    }));
    loop {
        let next = c
            .wait(Duration::from_secs(3), |_, m| match m {
                MavMessage::MISSION_REQUEST_INT(r) if r.mission_type == t => Some(Ok(r.seq)),
                MavMessage::MISSION_ACK(a) if a.mission_type == t => Some(Err(a.mavtype)),
                _ => None,
            })
            .expect("the vehicle drives the upload");
        match next {
            Ok(seq) => c.send(&MavMessage::MISSION_ITEM_INT(items[seq as usize].clone())),
            Err(result) => return result,
        }
    }
}

fn download(c: &Client, t: MavMissionType) -> Vec<MISSION_ITEM_INT_DATA> {
    c.send(&MavMessage::MISSION_REQUEST_LIST(
        MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: t,
        },
    ));
    let n = c
        .wait(Duration::from_secs(3), |_, m| match m {
            MavMessage::MISSION_COUNT(k) if k.mission_type == t => Some(k.count),
            _ => None,
        })
        .unwrap();
    (0..n)
        .map(|seq| {
            c.send(&MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq,
                target_system: 1,
                target_component: 1,
                mission_type: t,
            }));
            c.wait(Duration::from_secs(3), |_, m| match m {
                MavMessage::MISSION_ITEM_INT(i) if i.seq == seq && i.mission_type == t => {
                    Some(i.clone())
                }
                _ => None,
            })
            .unwrap()
        })
        .collect()
}

fn goto(c: &Client, n: f64, e: f64, alt: f32) -> Option<MavResult> {
    let (lat, lon, _) = Home::of(&Params::default()).to_global([n, e, 0.0]);
    c.send(&MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        command: MavCmd::MAV_CMD_DO_REPOSITION,
        param1: -1.0,
        param4: f32::NAN,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z: alt,
        ..Default::default()
    }));
    c.wait(Duration::from_secs(3), |_, m| match m {
        MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_DO_REPOSITION => Some(a.result),
        _ => None,
    })
}

#[test]
fn an_inclusion_polygon_bounds_targets_and_rtl_lands_at_the_nearest_rally_point() {
    let d = Daemon::start(4.0);
    let c = d.tcp_client();
    let v = MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
    let square: Vec<_> = [(-30.0, -30.0), (30.0, -30.0), (30.0, 30.0), (-30.0, 30.0)]
        .iter()
        .enumerate()
        .map(|(i, (n, e))| at(i as u16, FENCE, v, 4.0, *n, *e, 0.0))
        .collect();
    // A polygon of two vertices is refused, and nothing is stored.
    assert_eq!(
        upload(&c, FENCE, &square[..2]),
        MavMissionResult::MAV_MISSION_INVALID
    );
    assert!(download(&c, FENCE).is_empty());
    assert_eq!(
        upload(&c, FENCE, &square),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    let back = download(&c, FENCE);
    assert_eq!(back.len(), 4);
    assert_eq!(
        (back[2].x, back[2].y, back[2].command),
        (square[2].x, square[2].y, v)
    );
    let rally = [at(
        0,
        RALLY,
        MavCmd::MAV_CMD_NAV_RALLY_POINT,
        0.0,
        20.0,
        0.0,
        8.0,
    )];
    assert_eq!(
        upload(&c, RALLY, &rally),
        MavMissionResult::MAV_MISSION_ACCEPTED
    );
    assert_eq!(download(&c, RALLY)[0].x, rally[0].x);
    c.take_off(1, 5.0);
    c.wait_position(Duration::from_secs(20), |p| p.relative_alt > 4500)
        .expect("climbs");
    assert_eq!(
        goto(&c, 40.0, 0.0, 5.0),
        Some(MavResult::MAV_RESULT_DENIED),
        "outside the polygon"
    );
    assert_eq!(
        goto(&c, 25.0, 0.0, 5.0),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    let home = Home::of(&Params::default());
    let north = |p: &GLOBAL_POSITION_INT_DATA| {
        home.to_ned(p.lat as f64 * 1e-7, p.lon as f64 * 1e-7, home.alt_m)[0]
    };
    c.wait_position(Duration::from_secs(40), |p| north(p) > 24.0)
        .expect("reaches 25 m north");
    assert_eq!(c.set_mode(6), Some(MavResult::MAV_RESULT_ACCEPTED)); // RTL
    let landed = c.wait_disarmed(Duration::from_secs(90));
    assert!(landed, "RTL ends disarmed");
    let p = c.wait_position(Duration::from_secs(3), |_| true).unwrap();
    let n = north(&p);
    assert!(
        (n - 20.0).abs() < 1.5,
        "landed at the rally point 20 m north, not home: {n:.1} m"
    );
    d.stop();
}
