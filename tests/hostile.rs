//! Hostile networks: a UDP peer must earn telemetry (no reflection or amplification).

mod common;

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use coaxsim::link::wire::codec::encode;
use coaxsim::link::wire::signing::{SigningKey, SigningSetup};
use common::Daemon;

/// Bytes received on `s` within `secs` s.
fn received(s: &UdpSocket, secs: f64) -> usize {
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let (mut buf, mut n) = ([0u8; 2048], 0);
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end {
        if let Ok(k) = s.recv(&mut buf) {
            n += k;
        }
    }
    n
}

fn gcs_heartbeat() -> Vec<u8> {
    encode(255, 190, 0, &common::gcs_heartbeat())
}

fn fresh(d: &Daemon) -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.connect(d.udp).unwrap();
    s
}

#[test]
fn a_udp_peer_earns_telemetry_with_a_valid_frame_only() {
    let d = Daemon::start(1.0);
    let junk = fresh(&d);
    junk.send(&[0x42]).unwrap();
    junk.send(&[0xFD, 9, 0, 0, 1, 2, 3]).unwrap(); // a truncated frame
    assert_eq!(received(&junk, 2.0), 0, "junk is answered with nothing");
    let gcs = fresh(&d);
    gcs.send(&gcs_heartbeat()).unwrap();
    assert!(
        received(&gcs, 1.5) > 500,
        "a valid heartbeat earns telemetry"
    );
    d.stop();
}

#[test]
fn with_signing_only_a_verified_frame_earns_telemetry() {
    let key = SigningKey::from_passphrase("test");
    let d = Daemon::start_signed(
        1.0,
        SigningSetup {
            key: key.clone(),
            allow_unsigned_read: false,
        },
    );
    let junk = fresh(&d);
    junk.send(&[0x42]).unwrap();
    let unsigned = fresh(&d);
    unsigned.send(&gcs_heartbeat()).unwrap();
    assert_eq!(
        received(&junk, 2.0),
        0,
        "a 1-byte datagram gets nothing back"
    );
    assert_eq!(
        received(&unsigned, 0.5),
        0,
        "an unsigned heartbeat gets nothing back"
    );
    // A client with the key is served (tests/signing.rs covers what it may do).
    let c = d.signed_udp_client(255, key.bytes(), 1);
    assert!(
        c.vehicle_heartbeat().is_some(),
        "a signed client hears the vehicle"
    );
    d.stop();
}

/// CPU time (user + system) of process `pid` so far, s (Linux /proc).
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = after.split(' ').collect();
    let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
    ticks / 100.0 // USER_HZ
}

#[test]
fn out_of_file_descriptors_the_accept_loop_backs_off() {
    let probe = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = probe.local_addr().unwrap().port();
    drop(probe);
    let bin = env!("CARGO_BIN_EXE_coaxsim");
    let mut child = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -n 64 && exec {bin} run --no-default-endpoints --endpoint tcpin:127.0.0.1:{port}"
        ))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let deadline = Instant::now() + Duration::from_secs(10);
    let mut first = None;
    while first.is_none() && Instant::now() < deadline {
        first = std::net::TcpStream::connect(("127.0.0.1", port)).ok();
        std::thread::sleep(Duration::from_millis(50));
    }
    let first = first.expect("the daemon listens");
    first
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    // The daemon's CPU while it serves the first client, and the bytes that client reads, over
    // `secs` (the same work before and at the limit: only the accept loop differs).
    let serve = |secs: u64| {
        let (c0, t0) = (cpu_seconds(pid), Instant::now());
        let mut got = 0;
        let mut buf = [0u8; 4096];
        while t0.elapsed() < Duration::from_secs(secs) {
            use std::io::Read;
            if let Ok(n) = (&first).read(&mut buf) {
                got += n;
            }
        }
        ((cpu_seconds(pid) - c0) / t0.elapsed().as_secs_f64(), got)
    };
    std::thread::sleep(Duration::from_millis(300));
    let (before, _) = serve(2);
    // 100 more connections: past 64 descriptors, accept fails with EMFILE.
    let extra: Vec<_> = (0..100)
        .filter_map(|_| std::net::TcpStream::connect(("127.0.0.1", port)).ok())
        .collect();
    std::thread::sleep(Duration::from_millis(500));
    // The first client is still served meanwhile.
    let (cpu, got) = serve(3);
    eprintln!(
        "CPU {:.1} % of a core before the limit, {:.1} % at it",
        before * 100.0,
        cpu * 100.0
    );
    drop(extra);
    child.kill().unwrap();
    let out = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        got > 1000,
        "the first client still gets telemetry ({got} bytes)"
    );
    // An accept loop that retried at once would take a whole core (112 % before the back-off).
    // Backing off, the daemon costs what it cost before the limit plus the clients it accepted
    // up to it (about 50, streaming telemetry until their buffers fill: 4–6 % of a core here).
    assert!(
        cpu < before + 0.25,
        "CPU {:.0} % of a core at the descriptor limit, {:.0} % before it",
        cpu * 100.0,
        before * 100.0
    );
    assert_eq!(
        log.matches("TCP accept failed").count(),
        1,
        "said once: {log}"
    );
}
