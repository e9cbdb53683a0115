//! MAVLink 2 signing over loopback, with the `mavlink` crate's signing connections as the clients:
//! unsigned, wrongly signed and replayed frames are refused and counted, telemetry is signed,
//! and a daemon without a key behaves as before.

mod common;

use std::net::UdpSocket;
use std::time::Duration;

use coaxsim::link::wire::signing::{Signer, SigningKey, SigningSetup};
use common::{param_set, Client, Daemon};
use mavlink::dialects::ardupilotmega::*;

const KEY: [u8; 32] = [0x5A; 32];

fn setup(allow_unsigned_read: bool) -> SigningSetup {
    SigningSetup {
        key: SigningKey::from_hex(&hex(&KEY)).unwrap(),
        allow_unsigned_read,
    }
}

fn hex(k: &[u8; 32]) -> String {
    k.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn signed_clients_are_obeyed_and_unsigned_ones_refused() {
    let d = Daemon::start_signed(1.0, setup(false));
    let signed = d.signed_udp_client(200, KEY, 1);
    // This client accepts only frames signed with KEY: the vehicle's telemetry is.
    assert!(signed.vehicle_heartbeat().is_some(), "signed heartbeat");
    assert_eq!(signed.read_param("VEH_MASS"), Some(0.9));

    let plain = d.udp_client(201);
    // An unsigned UDP peer earns no telemetry (nothing is reflected to a spoofable address)...
    assert!(plain.vehicle_heartbeat().is_none());
    // ...and it cannot command, write or (strict mode) read.
    assert_eq!(plain.arm(true), None, "unsigned arm must get no answer");
    assert_eq!(plain.set_param("VEH_MASS", 1.5), None);
    assert_eq!(plain.read_param("VEH_MASS"), None);
    // The peers that are served hear about the refusals.
    let told = signed.wait(Duration::from_secs(7), |_, m| match m {
        MavMessage::STATUSTEXT(t) => {
            let s = t.text.to_str().unwrap_or("").to_string();
            s.starts_with("Signing: refused").then_some(s)
        }
        _ => None,
    });
    assert!(told.is_some(), "a STATUSTEXT reports the refusals");

    assert_eq!(signed.read_param("VEH_MASS"), Some(0.9), "unchanged");
    assert_eq!(signed.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(signed.set_param("VEH_MASS", 1.0), Some(1.0));
    let r = d.stop();
    // arm, param set, param read, plus the client's heartbeats.
    assert!(r.refused_unsigned >= 3, "{r:?}");
    assert_eq!(r.refused_bad_signature, 0);
    assert_eq!(r.refused_replayed, 0);
}

#[test]
fn a_wrong_key_is_refused_both_ways() {
    let d = Daemon::start_signed(1.0, setup(false));
    let wrong = d.signed_udp_client(202, [0x11; 32], 1);
    // Our frames do not verify with its key, and its frames do not verify with ours.
    assert!(wrong.vehicle_heartbeat().is_none());
    assert_eq!(wrong.arm(true), None);
    assert_eq!(wrong.set_param("VEH_MASS", 1.5), None);
    let signed = d.signed_udp_client(200, KEY, 1);
    assert_eq!(signed.read_param("VEH_MASS"), Some(0.9));
    let r = d.stop();
    assert!(r.refused_bad_signature >= 2, "{r:?}");
}

#[test]
fn replayed_signed_frames_are_refused() {
    let d = Daemon::start_signed(1.0, setup(false));
    let reader = d.signed_udp_client(200, KEY, 1);
    reader.vehicle_heartbeat().unwrap();
    // An attacker who captured two correctly signed PARAM_SETs resends the first one.
    let key = SigningKey::from_hex(&hex(&KEY)).unwrap();
    let gcs = Signer::new(&key, 3, false);
    let first = gcs.encode(203, 190, 0, &param_set("VEH_MASS", 1.0));
    let second = gcs.encode(203, 190, 1, &param_set("VEH_MASS", 1.1));
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.send_to(&first, d.udp).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(reader.read_param("VEH_MASS"), Some(1.0));
    sock.send_to(&second, d.udp).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(reader.read_param("VEH_MASS"), Some(1.1));
    sock.send_to(&first, d.udp).unwrap();
    sock.send_to(&second, d.udp).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(reader.read_param("VEH_MASS"), Some(1.1), "replay refused");
    let r = d.stop();
    assert_eq!(r.refused_replayed, 2, "{r:?}");
}

#[test]
fn unsigned_reads_can_be_allowed_but_not_writes() {
    let d = Daemon::start_signed(1.0, setup(true));
    let plain = d.udp_client(201);
    assert_eq!(plain.read_param("VEH_MASS"), Some(0.9));
    assert_eq!(plain.set_param("VEH_MASS", 1.5), None);
    assert_eq!(plain.arm(true), None);
    assert_eq!(plain.read_param("VEH_MASS"), Some(0.9));
    let r = d.stop();
    assert!(r.refused_unsigned >= 2, "{r:?}");
}

#[test]
fn without_a_key_signed_and_unsigned_clients_both_work() {
    let d = Daemon::start(1.0);
    // Signs its frames; accepts the vehicle's unsigned ones.
    let cfg = mavlink::SigningConfig::new(KEY, 1, true, true);
    let signed = Client::with_signing(&format!("udpout:{}", d.udp), 200, Some(cfg));
    assert_eq!(signed.set_param("VEH_MASS", 1.0), Some(1.0));
    let plain = d.udp_client(201);
    assert_eq!(plain.read_param("VEH_MASS"), Some(1.0));
    assert_eq!(plain.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    let r = d.stop();
    assert_eq!(
        r.refused_unsigned + r.refused_bad_signature + r.refused_replayed,
        0
    );
}
