//! Hostile networks under load: one peer's flood, stall or rate request cannot take service
//! from another (per-link queues, per-peer budgets, per-link stream rates, send deadlines).
//! Each test prints its figures; the README's reliability section quotes them.

mod common;

use std::io::Write;
use std::net::{TcpStream, UdpSocket};
use std::time::{Duration, Instant};

use coaxsim::link::wire::codec::encode;
use coaxsim::link::wire::transport::TCP_SEND_DEADLINE;
use common::Daemon;
use mavlink::dialects::ardupilotmega::*;

/// These tests load the machine on purpose: one at a time, so that each measures its own.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn alone() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// `n` COMMAND_LONGs from `c`, one at a time; returns each one's ACK time (None if unanswered
/// within 1 s).
fn ack_times(c: &common::Client, n: usize) -> Vec<Option<Duration>> {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            c.command(
                MavCmd::MAV_CMD_REQUEST_MESSAGE,
                [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            )
            .map(|_| t.elapsed())
        })
        .collect()
}

/// Sends one REQUEST_MESSAGE the way a ground station does over UDP, resending after 1 s up to
/// three times (a datagram can be lost in the kernel's receive buffer during a flood): the time
/// to the ACK of the first attempt (`None` if that attempt went unanswered) and whether any
/// attempt was answered.
fn ack_with_retries(c: &common::Client) -> (Option<Duration>, bool) {
    let msg = common::command_long(
        1,
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    for attempt in 0..3 {
        let t = Instant::now();
        c.send(&msg);
        let got = c.wait(Duration::from_secs(1), |h, m| match m {
            MavMessage::COMMAND_ACK(a)
                if a.command == MavCmd::MAV_CMD_REQUEST_MESSAGE && h.system_id == 1 =>
            {
                Some(())
            }
            _ => None,
        });
        if got.is_some() {
            return ((attempt == 0).then(|| t.elapsed()), true);
        }
    }
    (None, false)
}

/// The largest of answered times, ms, and how many were answered.
fn worst(t: &[Option<Duration>]) -> (f64, usize) {
    let ok: Vec<f64> = t.iter().flatten().map(|d| d.as_secs_f64() * 1e3).collect();
    (ok.iter().cloned().fold(0.0, f64::max), ok.len())
}

#[test]
fn a_param_list_flood_leaves_another_clients_acks_answered() {
    let _alone = alone();
    let d = Daemon::start(1.0);
    let gcs = d.tcp_client();
    gcs.vehicle_heartbeat().expect("vehicle heard");
    // The flooder asks for the whole parameter list as fast as it can and never reads.
    let mut flood = TcpStream::connect(d.tcp).unwrap();
    let req = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    });
    let frame = encode(250, 190, 0, &req);
    let burst: Vec<u8> = frame
        .iter()
        .cycle()
        .take(frame.len() * 200)
        .cloned()
        .collect();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let flooder = std::thread::spawn(move || {
        let mut sent = 0u64;
        flood
            .set_write_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        while !stop2.load(std::sync::atomic::Ordering::Relaxed) {
            if flood.write_all(&burst).is_ok() {
                sent += 200;
            }
        }
        sent
    });
    std::thread::sleep(Duration::from_millis(300));
    let t0 = Instant::now();
    let times = ack_times(&gcs, 100);
    let secs = t0.elapsed().as_secs_f64();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let sent = flooder.join().unwrap();
    let r = d.stop();
    let (max_ms, answered) = worst(&times);
    let handled = r.rx_frames as f64 / (secs + 0.3);
    eprintln!(
        "PARAM_REQUEST_LIST flood: {handled:.0} requests/s taken in ({sent} written); other client: {answered}/100 ACKs, slowest {max_ms:.2} ms"
    );
    assert!(handled > 5000.0, "a flood: {handled:.0} requests/s");
    assert_eq!(answered, 100, "every ACK of the other client");
    assert!(max_ms < 50.0, "slowest ACK {max_ms:.1} ms");
    assert_eq!(r.overruns, 0);
}

#[test]
fn a_client_that_never_reads_is_dropped_and_another_keeps_its_rate() {
    let _alone = alone();
    let d = Daemon::start(1.0);
    // The stalled client: a tiny receive buffer, every stream asked at 500 Hz (for itself
    // only), and it never reads.
    let sock = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    sock.set_recv_buffer_size(4096).unwrap();
    sock.connect(&d.tcp.into()).unwrap();
    let mut stalled: TcpStream = sock.into();
    for id in [
        0u32, 1, 2, 24, 30, 31, 32, 33, 36, 42, 74, 105, 141, 147, 226, 245, 436, 11030,
    ] {
        let m = common::command_long(
            1,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [id as f32, 2000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        stalled.write_all(&encode(250, 190, 0, &m)).unwrap();
    }
    let t0 = Instant::now();
    // Meanwhile a reading client counts its ATTITUDE: the default 10 Hz, whatever the other
    // link asked for.
    let gcs = d.tcp_client();
    let mut att = 0;
    let start = Instant::now();
    gcs.wait(Duration::from_secs(10), |h, m| {
        if h.system_id == 1 && matches!(m, MavMessage::ATTITUDE(_)) {
            att += 1;
        }
        None::<()>
    });
    let rate = att as f64 / start.elapsed().as_secs_f64();
    // By now the stalled client has been cut off: the daemon has closed its socket, so what the
    // client writes is answered with a reset (its receive window, shut for seconds, need not
    // have drained yet).
    let hb = encode(250, 190, 0, &common::gcs_heartbeat());
    let mut closed = false;
    let until = Instant::now() + Duration::from_secs(10);
    while Instant::now() < until {
        if stalled.write_all(&hb).is_err() {
            closed = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let r = d.stop();
    eprintln!(
        "stalled TCP client: disconnected = {closed} after {:.1} s ({} stalled in the report, deadline {} s); other client ATTITUDE {rate:.2}/s",
        t0.elapsed().as_secs_f64(),
        r.stalled_clients,
        TCP_SEND_DEADLINE.as_secs()
    );
    assert!(
        closed,
        "the stalled client was disconnected within {:?}",
        t0.elapsed()
    );
    assert_eq!(r.stalled_clients, 1);
    assert!(
        (9.0..=11.0).contains(&rate),
        "the other client's ATTITUDE {rate}/s"
    );
}

#[test]
fn twenty_thousand_junk_sources_leave_a_udp_ground_station_served() {
    let _alone = alone();
    let d = Daemon::start(1.0);
    let gcs = d.udp_client(255);
    gcs.vehicle_heartbeat().expect("vehicle heard");
    let target = d.udp;
    let junk = std::thread::spawn(move || {
        // 20,000 fresh source addresses over ~5 s, each sending a valid heartbeat (the most a
        // stranger can do without a key).
        let hb = encode(251, 190, 0, &common::gcs_heartbeat());
        let t = Instant::now();
        for k in 0..20_000u32 {
            let s = UdpSocket::bind("127.0.0.1:0").unwrap();
            let _ = s.send_to(&hb, target);
            if k % 1000 == 999 {
                std::thread::sleep(Duration::from_millis(250));
            }
        }
        t.elapsed()
    });
    // The ground station's view meanwhile: heartbeat gaps and ACK times.
    let (mut last_hb, mut gap) = (Instant::now(), Duration::ZERO);
    let (mut acks, mut unanswered) = (Vec::new(), 0);
    let end = Instant::now() + Duration::from_secs(6);
    while Instant::now() < end {
        gcs.wait(Duration::from_millis(100), |h, m| {
            if h.system_id == 1 && matches!(m, MavMessage::HEARTBEAT(_)) {
                gap = gap.max(last_hb.elapsed());
                last_hb = Instant::now();
            }
            None::<()>
        });
        let (first, answered) = ack_with_retries(&gcs);
        acks.push(first);
        unanswered += usize::from(!answered);
    }
    let junk_s = junk.join().unwrap();
    let r = d.stop();
    let (max_ms, answered) = worst(&acks);
    eprintln!(
        "20,000 junk sources in {:.1} s: GCS heartbeat gap {:.3} s, {answered}/{} commands answered at the first attempt (slowest {max_ms:.2} ms), {unanswered} after three, link queue drops {}, dropped_in {}",
        junk_s.as_secs_f64(),
        gap.as_secs_f64(),
        acks.len(),
        r.link_queue_drops,
        r.dropped_in
    );
    // Served as a ground station judges it: MAVSDK drops a vehicle after 3 s without a
    // heartbeat, QGroundControl after 3.5 s. Idle, the gap stays near 1 s; with both cores
    // kept busy by other processes one heartbeat in a run has come 2 s after the last.
    assert!(gap < Duration::from_millis(2500), "heartbeat gap {gap:?}");
    assert_eq!(unanswered, 0, "every command answered");
    assert!(
        answered + 1 >= acks.len(),
        "at most one resend: {answered}/{}",
        acks.len()
    );
    assert!(max_ms < 50.0, "slowest ACK {max_ms:.1} ms");
    assert_eq!(r.link_queue_drops, 0);
    assert_eq!(r.overruns, 0);
}
