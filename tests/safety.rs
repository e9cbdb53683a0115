//! Vehicle-level safety over MAVLink: the crash check disarms a vehicle that has tipped over,
//! and the battery failsafe returns or lands it.

mod common;

use std::time::Duration;

use common::Daemon;
use mavlink::dialects::ardupilotmega::*;

/// Waits for a STATUSTEXT containing `text`.
fn said(c: &common::Client, text: &str, secs: u64) -> bool {
    c.said(text, secs)
}

/// The vehicle's next heartbeat: (armed, custom mode).
fn state(c: &common::Client) -> (bool, u32) {
    let (_, hb) = c.vehicle_heartbeat().expect("heartbeat");
    (
        hb.base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
        hb.custom_mode,
    )
}

#[test]
fn a_vehicle_that_tips_over_is_disarmed() {
    let d = Daemon::start(4.0);
    let c = d.tcp_client();
    assert_eq!(c.set_mode(0), Some(MavResult::MAV_RESULT_ACCEPTED)); // STABILIZE
    assert_eq!(c.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    // Full gimbal roll with the thrust for a climb and no feedback: it rolls over.
    let stick = MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        x: 0,
        y: 1000,
        z: 700,
        r: 0,
        ..Default::default()
    });
    let mut crashed = false;
    for _ in 0..40 {
        c.send(&stick);
        if said(&c, "Crash: Disarming", 0) {
            crashed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(
        crashed || said(&c, "Crash: Disarming", 5),
        "crash announced"
    );
    assert!(!state(&c).0, "disarmed");
    d.stop();
}

#[test]
fn a_low_battery_returns_and_a_critical_one_lands_where_it_is() {
    let d = Daemon::start(4.0);
    let c = d.tcp_client();
    c.take_off(1, 5.0);
    c.wait_position(Duration::from_secs(20), |p| p.relative_alt > 4000)
        .expect("airborne");
    // The remaining charge is below any threshold of 100 Ah.
    assert_eq!(c.set_param("BATT_LOW_MAH", 100_000.0), Some(100_000.0));
    assert!(said(&c, "Battery failsafe: low, RTL", 3));
    assert_eq!(state(&c), (true, 6), "armed, in RTL");
    assert!(
        said(&c, "Disarmed (landed)", 30),
        "it returns, lands and disarms"
    );
    d.stop();
    // BATT_FS_LOW_ACT 0 only warns; the critical failsafe then lands.
    let d = Daemon::start(4.0);
    let c = d.tcp_client();
    assert_eq!(c.set_param("BATT_FS_LOW_ACT", 0.0), Some(0.0));
    c.take_off(1, 3.0);
    assert_eq!(c.set_param("BATT_LOW_MAH", 100_000.0), Some(100_000.0));
    assert!(said(&c, "Battery failsafe: low", 3));
    assert_eq!(state(&c), (true, 4), "still GUIDED");
    assert_eq!(c.set_param("BATT_CRT_MAH", 100_000.0), Some(100_000.0));
    assert!(said(&c, "Battery failsafe: critical, LAND", 3));
    assert_eq!(state(&c).1, 9, "LAND");
    d.stop();
}
