//! Tests of the mission transfer handler, with a fake clock.
use super::*;
use crate::link::mission::retry;
use std::time::Duration;

fn item(seq: u16) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        seq,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        x: 473_977_420,
        y: 85_455_940,
        z: 5.0,
        mission_type: MISSION,
        autocontinue: 1,
        ..Default::default()
    }
}

fn count_of(count: u16) -> MISSION_COUNT_DATA {
    MISSION_COUNT_DATA {
        count,
        target_system: 1,
        target_component: 1,
        mission_type: MISSION,
        opaque_id: 0,
    }
}

fn requested(o: &Outcome) -> Vec<(To, u16)> {
    o.send
        .iter()
        .filter_map(|(to, m)| match m {
            MavMessage::MISSION_REQUEST_INT(r) => Some((*to, r.seq)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_lost_request_is_asked_again_after_the_request_time_of_a_fake_clock() {
    let home = Home {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_m: 488.0,
    };
    let mut m = MissionTransfer::new(home, AutopilotKind::ArduPilot);
    let fence = Fence::default();
    let gcs = (255, 190);
    let t0 = Instant::now();
    let count = count_of(3);
    assert_eq!(requested(&m.count(&count, gcs, t0)), [(To::Requester, 0)]);
    let o = m.item(item(0), gcs, t0 + Duration::from_millis(10), &fence);
    assert_eq!(requested(&o), [(To::Requester, 1)]);
    // The request for item 1 is lost: nothing until the request time after it (the 10 ms
    // round trip measured gives the floor, 250 ms), then it is asked again.
    let asked = t0 + Duration::from_millis(10);
    assert_eq!(m.next_due(), Some(asked + retry::MIN_REQUEST_TIMEOUT));
    assert!(m.tick(asked + Duration::from_millis(249)).send.is_empty());
    let again = m.tick(asked + Duration::from_millis(250));
    assert_eq!(requested(&again), [(To::All, 1)]);
    // A late answer to an earlier request (item 0 again) is not answered: item 1 is asked
    // for again when its time comes, not at once (or every late item would breed another).
    let late = m.item(item(0), gcs, asked + Duration::from_millis(300), &fence);
    assert!(late.send.is_empty());
    assert_eq!(m.next_due(), Some(asked + 2 * retry::MIN_REQUEST_TIMEOUT));
    // A second peer cannot take the upload over meanwhile.
    let o = m.count(&count, (250, 190), asked + Duration::from_millis(1600));
    assert!(matches!(o.send[0].1, MavMessage::MISSION_ACK(ref a)
        if a.mavtype == MavMissionResult::MAV_MISSION_DENIED));
    // The upload completes from the retry.
    let t = asked + Duration::from_millis(1700);
    assert_eq!(
        requested(&m.item(item(1), gcs, t, &fence)),
        [(To::Requester, 2)]
    );
    let done = m.item(item(2), gcs, t, &fence);
    assert!(matches!(done.send[0].1, MavMessage::MISSION_ACK(ref a)
        if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED));
    assert_eq!(done.mission.map(|e| e.len()), Some(2), "home is not flown");
    // The ACK was lost: the client sends its last item again and gets the same ACK; an
    // earlier item gets nothing.
    let again = m.item(item(2), gcs, t + Duration::from_millis(1500), &fence);
    assert!(
        matches!(again.send[..], [(To::Requester, MavMessage::MISSION_ACK(ref a))]
        if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED)
    );
    assert!(again.mission.is_none(), "the mission is not flown anew");
    assert!(m.item(item(1), gcs, t, &fence).send.is_empty());
    assert_eq!(m.store.items.len(), 3);
    assert!(
        m.tick(t + Duration::from_secs(10)).send.is_empty(),
        "no upload left"
    );
}

#[test]
fn a_stored_mission_counts_its_changes_and_gives_its_waypoints() {
    let home = Home {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_m: 488.0,
    };
    let mut m = MissionTransfer::new(home, AutopilotKind::ArduPilot);
    assert_eq!((m.generation, m.waypoints().len()), (0, 0), "home only");
    m.preload(vec![item(0), item(1), item(2)]).unwrap();
    assert_eq!(m.generation, 1);
    let w = m.waypoints();
    assert_eq!(w.len(), 2, "the two waypoints, not home");
    assert!(
        w.iter()
            .all(|p| p[0].abs() < 1.0 && (p[2] + 5.0).abs() < 1e-9),
        "{w:?}"
    );
    m.clear(MISSION, (255, 190));
    assert_eq!((m.generation, m.waypoints().len()), (2, 0));
}

#[test]
fn an_upload_is_asked_again_every_second_and_cancelled_after_8_s_without_an_item() {
    let home = Home {
        lat_deg: 0.0,
        lon_deg: 0.0,
        alt_m: 0.0,
    };
    let mut m = MissionTransfer::new(home, AutopilotKind::Generic);
    let t0 = Instant::now();
    assert_eq!(m.next_due(), None, "no upload, nothing due");
    let count = count_of(2);
    m.count(&count, (255, 190), t0);
    let mut t = t0;
    // No round trip measured: ArduPilot's 1 s, as often as it takes, until 8 s pass.
    for _ in 0..7 {
        // The daemon ticks this vehicle at the retry time, not earlier, not later.
        assert_eq!(m.next_due(), Some(t + retry::MAX_REQUEST_TIMEOUT));
        assert!(requested(&m.tick(t + retry::MAX_REQUEST_TIMEOUT / 2)).is_empty());
        t += retry::MAX_REQUEST_TIMEOUT;
        assert_eq!(requested(&m.tick(t)).len(), 1);
    }
    let end = t0 + retry::UPLOAD_TIMEOUT;
    assert_eq!(
        m.next_due(),
        Some(end),
        "the cancel is due before another request"
    );
    assert!(requested(&m.tick(end - Duration::from_millis(1))).is_empty());
    let o = m.tick(end);
    assert_eq!(m.next_due(), None, "nothing due once abandoned");
    assert!(matches!(o.send[0].1, MavMessage::MISSION_ACK(ref a)
        if a.mavtype == MavMissionResult::MAV_MISSION_OPERATION_CANCELLED));
    assert!(m.store.upload.is_none());
}

#[test]
fn an_item_now_and_then_keeps_an_upload_alive_however_many_requests_it_takes() {
    let home = Home {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_m: 488.0,
    };
    let mut m = MissionTransfer::new(home, AutopilotKind::Generic);
    let fence = Fence::default();
    let gcs = (255, 190);
    let t0 = Instant::now();
    m.count(&count_of(4), gcs, t0);
    let mut t = t0;
    for seq in 0..4u16 {
        // Each item comes only after 7 s of requests lost: 7 requests, no cancel.
        for _ in 0..7 {
            t += retry::MAX_REQUEST_TIMEOUT;
            assert_eq!(requested(&m.tick(t)), [(To::All, seq)]);
        }
        let o = m.item(item(seq), gcs, t + Duration::from_millis(500), &fence);
        t += Duration::from_millis(500);
        if seq < 3 {
            assert_eq!(requested(&o), [(To::Requester, seq + 1)]);
        } else {
            assert!(matches!(o.send[0].1, MavMessage::MISSION_ACK(ref a)
                if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED));
        }
    }
    assert_eq!(m.store.items.len(), 4);
}
