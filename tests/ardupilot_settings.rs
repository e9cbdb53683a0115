//! The ArduCopter settings QGroundControl's setup pages show, acting as ArduCopter's do: the
//! radio's channel mapping and calibration read RC_CHANNELS_OVERRIDE, the mode switch picks
//! `FLTMODEn`, a low throttle PWM is a radio failsafe, the fence's breach acts, and the pre-arm
//! checks gate arming. Over real loopback TCP against a real daemon.

mod common;

use std::time::Duration;

use common::{Client, Daemon};
use mavlink::dialects::ardupilotmega::*;

/// An override of channels 1–8 (0 = unused).
fn rc(ch: [u16; 8]) -> MavMessage {
    MavMessage::RC_CHANNELS_OVERRIDE(coaxsim::link::pilot::rc::override_of(ch))
}

/// The mode of the latest heartbeat (read for 1.2 s, past what the socket buffered).
fn mode(c: &Client) -> u32 {
    c.latest(Duration::from_millis(1200), |h, m| match m {
        MavMessage::HEARTBEAT(hb)
            if h.component_id == 1 && hb.mavtype == MavType::MAV_TYPE_COAXIAL =>
        {
            Some(hb.custom_mode)
        }
        _ => None,
    })
    .expect("heartbeat")
}

/// Whether a STATUSTEXT containing `what` arrives within `secs`.
fn text(c: &Client, what: &str, secs: u64) -> Option<()> {
    c.said(what, secs).then_some(())
}

/// The altitude above home the vehicle reports now, m.
fn altitude(c: &Client) -> f64 {
    c.latest(Duration::from_millis(600), |_, m| match m {
        MavMessage::GLOBAL_POSITION_INT(p) => Some(f64::from(p.relative_alt) / 1000.0),
        _ => None,
    })
    .expect("GLOBAL_POSITION_INT")
}

#[test]
fn the_mode_switch_picks_fltmode_and_rcmap_moves_the_throttle() {
    let d = Daemon::start(2.0);
    let c = d.tcp_client();
    // Switch position 6 (≥ 1750 µs) is FLTMODE6, GUIDED (4); position 2 is LAND (9).
    assert_eq!(c.set_param("FLTMODE6", 4.0), Some(4.0));
    c.send(&rc([0, 0, 0, 0, 1900, 0, 0, 0]));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(mode(&c), 4, "position 6: GUIDED");
    // The same position again changes nothing (a mode set by command stays).
    assert_eq!(c.set_mode(0), Some(MavResult::MAV_RESULT_ACCEPTED));
    c.send(&rc([0, 0, 0, 0, 1900, 0, 0, 0]));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(mode(&c), 0);
    // A mode we do not fly is refused as a setting.
    assert_eq!(
        c.set_param("FLTMODE2", 7.0),
        Some(9.0),
        "CIRCLE refused, LAND kept"
    );
    // Throttle mapped to channel 1 (and roll to 3): in STABILIZE, channel 1 high climbs.
    assert_eq!(
        c.set_param("RCMAP_THROTTLE", 1.0),
        Some(3.0),
        "channel 1 is roll's: refused"
    );
    assert_eq!(
        c.set_param("RCMAP_ROLL", 3.0),
        Some(1.0),
        "channel 3 is throttle's: refused"
    );
    assert_eq!(c.set_param("RCMAP_ROLL", 6.0), Some(6.0));
    assert_eq!(c.set_param("RCMAP_THROTTLE", 1.0), Some(1.0));
    assert_eq!(c.set_param("RCMAP_ROLL", 3.0), Some(3.0));
    assert_eq!(c.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    for _ in 0..20 {
        c.send(&rc([1000, 1500, 2000, 1500, 0, 0, 0, 0])); // throttle low on its channel
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(altitude(&c) < 0.05, "channel 3 high is roll now: no climb");
    for _ in 0..40 {
        c.send(&rc([1900, 1500, 1500, 1500, 0, 0, 0, 0]));
        std::thread::sleep(Duration::from_millis(50));
    }
    let alt = altitude(&c);
    assert!(
        alt > 0.3,
        "channel 1 high is throttle now: climbed to {alt} m"
    );
    d.stop();
}

#[test]
fn a_throttle_below_fs_thr_value_in_flight_is_a_radio_failsafe() {
    let d = Daemon::start(3.0);
    let c = d.tcp_client();
    c.take_off(1, 4.0);
    c.wait_position(Duration::from_secs(20), |p| p.relative_alt > 3500)
        .expect("climbs to 4 m");
    c.send(&rc([1500, 1500, 950, 1500, 0, 0, 0, 0]));
    assert!(text(&c, "Radio Failsafe", 3).is_some());
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(mode(&c), 6, "FS_THR_ENABLE 1: RTL");
    d.stop();

    // Off, the same throttle is only a stick.
    let d = Daemon::start(3.0);
    let c = d.tcp_client();
    assert_eq!(c.set_param("FS_THR_ENABLE", 0.0), Some(0.0));
    c.take_off(1, 3.0);
    c.wait_position(Duration::from_secs(20), |p| p.relative_alt > 2500)
        .expect("climbs");
    c.send(&rc([1500, 1500, 950, 1500, 0, 0, 0, 0]));
    assert!(text(&c, "Radio Failsafe", 2).is_none());
    assert_eq!(mode(&c), 4, "still GUIDED");
    d.stop();
}

#[test]
fn leaving_an_enabled_fence_returns_and_arming_needs_the_checks() {
    let d = Daemon::start(4.0);
    let c = d.tcp_client();
    c.take_off(1, 14.0);
    c.wait_position(Duration::from_secs(30), |p| p.relative_alt > 13_000)
        .expect("climbs to 14 m");
    // A ceiling below the vehicle: disabled, nothing happens; enabled, it is a breach.
    assert_eq!(c.set_param("FENCE_ALT_MAX", 10.0), Some(10.0));
    assert!(text(&c, "Fence breached", 2).is_none());
    assert_eq!(c.set_param("FENCE_ENABLE", 1.0), Some(1.0));
    assert!(text(&c, "Fence breached", 3).is_some());
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(mode(&c), 6, "FENCE_ACTION 1: RTL");
    d.stop();

    let d = Daemon::start(1.0);
    let c = d.tcp_client();
    // A low-voltage threshold above a full battery's 12.6 V fails the battery check.
    assert_eq!(c.set_param("BATT_LOW_VOLT", 13.0), Some(13.0));
    assert_eq!(c.arm(true), Some(MavResult::MAV_RESULT_FAILED));
    assert!(text(&c, "PreArm: Battery below failsafe", 2).is_some());
    // Forced (21196), or with ARMING_CHECK 0, it arms.
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert_eq!(c.arm(false), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(c.set_param("ARMING_CHECK", 0.0), Some(0.0));
    assert_eq!(c.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    d.stop();
}
