//! `--record` under load and failure: refused frames are not recorded, the file is capped, a
//! SIGKILL loses at most 0.1 s, and a failing disk is reported to the ground station.

use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

mod support;

use coaxsim::link::wire::codec::{decode_frame, encode};
use coaxsim::record::tlog::read;
use mavlink::dialects::ardupilotmega::*;

fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// `coaxsim run` on a udpin endpoint with `extra` flags, stderr piped.
fn daemon(port: u16, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .args(["run", "--no-default-endpoints", "--endpoint"])
        .arg(format!("udpin:127.0.0.1:{port}"))
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn gcs_heartbeat(sys: u8) -> Vec<u8> {
    encode(
        sys,
        190,
        0,
        &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            ..Default::default()
        }),
    )
}

/// Sends `n` copies of `frame` to `port` in bursts, over about `secs`.
fn flood(port: u16, frame: &[u8], n: usize, secs: f64) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    let per_ms = (n as f64 / (secs * 1000.0)).ceil() as usize;
    let mut sent = 0;
    while sent < n {
        for _ in 0..per_ms.min(n - sent) {
            let _ = s.send_to(frame, ("127.0.0.1", port));
            sent += 1;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn stop(child: Child, signal: &str) -> String {
    Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The system ids of the recorded frames.
fn senders(path: &Path) -> Vec<u8> {
    read(&std::fs::read(path).unwrap())
        .iter()
        .map(|(_, f)| if f[0] == 0xFD { f[5] } else { f[3] })
        .collect()
}

#[test]
fn an_unsigned_flood_is_counted_not_recorded() {
    let dir = support::tmp("rec-unsigned");
    let (port, path) = (free_udp_port(), dir.join("unsigned.tlog"));
    let child = daemon(
        port,
        &[
            "--signing-passphrase",
            "test",
            "--record",
            path.to_str().unwrap(),
        ],
    );
    std::thread::sleep(Duration::from_millis(500));
    // 60,000 unsigned heartbeats: 1.7 MB if they were recorded.
    flood(port, &gcs_heartbeat(251), 60_000, 2.0);
    std::thread::sleep(Duration::from_millis(300));
    let log = stop(child, "-TERM");
    let size = std::fs::metadata(&path).unwrap().len();
    let from_flood = senders(&path).iter().filter(|s| **s == 251).count();
    eprintln!(
        "unsigned flood of 60,000 frames: tlog {size} bytes, {from_flood} flood frames in it"
    );
    assert!(size < 1_000_000, "{size} bytes");
    assert_eq!(from_flood, 0, "refused frames are not recorded");
    assert!(log.contains("refused"), "{log}");
}

#[test]
fn the_record_is_capped_and_the_cap_is_announced() {
    let dir = support::tmp("rec-capped");
    let (port, path) = (free_udp_port(), dir.join("capped.tlog"));
    let child = daemon(
        port,
        &["--record-max-mb", "1", "--record", path.to_str().unwrap()],
    );
    std::thread::sleep(Duration::from_millis(500));
    // A listener, to hear the STATUSTEXT.
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.send_to(&gcs_heartbeat(255), ("127.0.0.1", port))
        .unwrap();
    // 50,000 valid frames (1.4 MB recorded): past the 1 MB cap.
    flood(port, &gcs_heartbeat(252), 50_000, 2.0);
    gcs.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut said = false;
    let mut buf = [0u8; 2048];
    let end = Instant::now() + Duration::from_secs(3);
    while !said && Instant::now() < end {
        if let Ok(n) = gcs.recv(&mut buf) {
            if let Some((_, MavMessage::STATUSTEXT(t))) = decode_frame(&buf[..n]) {
                said = String::from_utf8_lossy(&t.text.to_vec()).contains("Recording stopped");
            }
        }
    }
    let log = stop(child, "-TERM");
    let size = std::fs::metadata(&path).unwrap().len();
    eprintln!("capped record: {size} bytes at --record-max-mb 1");
    assert!(size <= 1_000_000 && size > 900_000, "{size} bytes");
    assert!(said, "the ground station is told");
    assert_eq!(log.matches("Recording stopped").count(), 1, "{log}");
    // Every record whole.
    let records = read(&std::fs::read(&path).unwrap());
    assert!(records.iter().all(|(_, f)| decode_frame(f).is_some()));
}

/// Frames a ground station on `port` receives until `until`, with the wall time of each, µs.
fn listen(port: u16, until: Instant) -> std::thread::JoinHandle<Vec<(u64, Vec<u8>)>> {
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.send_to(&gcs_heartbeat(255), ("127.0.0.1", port))
        .unwrap();
    gcs.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    std::thread::spawn(move || {
        let mut got = Vec::new();
        let mut buf = [0u8; 2048];
        while Instant::now() < until {
            if let Ok(n) = gcs.recv(&mut buf) {
                got.push((wall_us(), buf[..n].to_vec()));
            }
        }
        got
    })
}

/// A frame with its sequence number and CRC blanked: the link stamps its own sequence numbers
/// on what it sends (and so a new CRC), the record keeps the vehicle's.
fn unsequenced(f: &[u8]) -> Vec<u8> {
    let mut f = f.to_vec();
    match f.first() {
        Some(0xFD) if f.len() >= 12 => {
            let len = usize::from(f[1]);
            f[4] = 0;
            if f.len() >= 12 + len {
                f[10 + len] = 0;
                f[11 + len] = 0;
            }
        }
        Some(0xFE) if f.len() >= 8 => {
            let len = usize::from(f[1]);
            f[2] = 0;
            if f.len() >= 8 + len {
                f[6 + len] = 0;
                f[7 + len] = 0;
            }
        }
        _ => {}
    }
    f
}

fn wall_us() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_micros() as u64
}

#[test]
fn a_sigkill_loses_at_most_a_tenth_of_a_second() {
    // What is lost: the frames a ground station received that the tlog does not hold; the
    // loss is the time from the first of them to the kill.
    let mut lost = Vec::new();
    for round in 0..3 {
        let dir = support::tmp(&format!("rec-kill{round}"));
        let (port, path) = (free_udp_port(), dir.join("kill.tlog"));
        let child = daemon(port, &["--record", path.to_str().unwrap()]);
        std::thread::sleep(Duration::from_millis(300));
        let run = Duration::from_millis(1500 + 137 * round);
        let heard = listen(port, Instant::now() + run);
        std::thread::sleep(run - Duration::from_millis(100));
        let kill_us = wall_us();
        stop(child, "-KILL");
        let heard = heard.join().unwrap();
        let recorded: std::collections::HashSet<Vec<u8>> = read(&std::fs::read(&path).unwrap())
            .into_iter()
            .map(|(_, f)| unsequenced(&f))
            .collect();
        assert!(heard.len() > 50, "telemetry flowed: {}", heard.len());
        let first_missing = heard
            .iter()
            .filter(|(t, f)| *t <= kill_us && !recorded.contains(&unsequenced(f)))
            .map(|(t, _)| *t)
            .min()
            .unwrap_or(kill_us);
        lost.push((kill_us - first_missing) as f64 / 1e6);
    }
    eprintln!("SIGKILL lost the last {lost:.3?} s of frames sent");
    assert!(lost.iter().all(|s| *s < 0.1), "{lost:?}");
}

#[test]
fn a_failing_disk_is_reported_and_the_vehicle_flies_on() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let port = free_udp_port();
    let child = daemon(port, &["--record", "/dev/full"]);
    std::thread::sleep(Duration::from_millis(300));
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.send_to(&gcs_heartbeat(255), ("127.0.0.1", port))
        .unwrap();
    gcs.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let (mut failed, mut heartbeats_after) = (false, 0);
    let mut buf = [0u8; 2048];
    // The first failure may come before the ground station joined: reminded every 5 s.
    let end = Instant::now() + Duration::from_secs(7);
    while Instant::now() < end && heartbeats_after < 2 {
        let Ok(n) = gcs.recv(&mut buf) else { continue };
        match decode_frame(&buf[..n]) {
            Some((_, MavMessage::STATUSTEXT(t))) => {
                failed |= String::from_utf8_lossy(&t.text.to_vec()).contains("Recording failed");
            }
            Some((_, MavMessage::HEARTBEAT(_))) if failed => heartbeats_after += 1,
            _ => {}
        }
    }
    let log = stop(child, "-TERM");
    assert!(failed, "the ground station is told: {log}");
    assert!(
        heartbeats_after >= 2,
        "the daemon runs on ({heartbeats_after} heartbeats)"
    );
    assert_eq!(
        log.matches("Recording failed").count(),
        1,
        "said once: {log}"
    );
}
