//! The SITL physics server: a thread that answers every servo datagram on the bound UDP socket to
//! its source address, by the lockstep rules, and publishes the true state for MAVLink observers.

use std::net::UdpSocket;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use tokio::sync::watch;

use super::lockstep::{Lockstep, LockstepStats};
use crate::sim::flight::Refusal;
use crate::sim::port::{Addressed, Fleet, Request, Status};
use crate::sim::{MissionState, Mode, Plant};

fn status_of(ls: &Lockstep, realtime_factor: f64) -> Status {
    let v = &ls.vehicle;
    Status {
        snap: Plant::snapshot_of(v),
        // ArduPilot flies the vehicle: no mode of ours is in force (`external`).
        mode: Mode::Stabilize,
        armed: v.act.rpm.iter().any(|r| *r > 1.0),
        mission_seq: 0,
        mission_len: 0,
        mission_state: MissionState::NoMission,
        landing: false,
        realtime_factor,
        steps: v.steps,
        overruns: 0,
        finite: v.is_finite(),
        external: true,
    }
}

/// The initial status to publish.
pub fn initial_status(ls: &Lockstep) -> Fleet {
    std::sync::Arc::new(vec![status_of(ls, 0.0)])
}

/// How the server waits for the next servo packet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waiting {
    /// Poll the socket without blocking for up to this long after each reply before blocking
    /// (the autopilot's next packet usually comes within a few hundred µs: a wake-up from a
    /// blocking receive costs more than that). Zero: always block.
    pub busy_poll: Duration,
}

impl Default for Waiting {
    fn default() -> Waiting {
        Waiting {
            busy_poll: BUSY_POLL,
        }
    }
}

/// The default busy-poll window.
pub const BUSY_POLL: Duration = Duration::from_micros(2000);

/// Status is published at most this often (telemetry needs no more; not on every reply path).
const PUBLISH_EVERY: Duration = Duration::from_millis(2);

/// Serves SITL until `stop` returns true. Requests from MAVLink are refused (ArduPilot flies the
/// vehicle) except parameter changes.
pub fn serve(
    sock: UdpSocket,
    ls: Lockstep,
    requests: Receiver<Addressed>,
    status: watch::Sender<Fleet>,
    stop: impl Fn() -> bool,
) -> LockstepStats {
    serve_with(sock, ls, requests, status, stop, Waiting::default())
}

/// Receives the next datagram: polled for `busy` after the last reply, then blocking with a
/// 100 ms timeout (so that `stop` and requests are looked at). `blocking` tracks the socket's
/// mode, so a mode change costs a system call only when the poll window runs out.
fn next_datagram(
    sock: &UdpSocket,
    buf: &mut [u8],
    busy: Duration,
    blocking: &mut bool,
) -> Option<(usize, std::net::SocketAddr)> {
    if !busy.is_zero() {
        if *blocking {
            let _ = sock.set_nonblocking(true);
            *blocking = false;
        }
        let until = Instant::now() + busy;
        loop {
            match sock.recv_from(buf) {
                Ok(r) => return Some(r),
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    if Instant::now() >= until {
                        break;
                    }
                    // Let a peer on the same core run (a no-op when the core is ours).
                    std::thread::yield_now();
                }
                Err(_) => return None,
            }
        }
    }
    if !*blocking {
        let _ = sock.set_nonblocking(false);
        *blocking = true;
    }
    sock.recv_from(buf).ok()
}

/// [`serve`], waiting as `waiting` says.
pub fn serve_with(
    sock: UdpSocket,
    mut ls: Lockstep,
    requests: Receiver<Addressed>,
    status: watch::Sender<Fleet>,
    stop: impl Fn() -> bool,
    waiting: Waiting,
) -> LockstepStats {
    let _ = sock.set_read_timeout(Some(Duration::from_millis(100)));
    let mut blocking = true;
    let mut buf = [0u8; 2048];
    let (mut first, mut published) = (None::<(Instant, f64)>, Instant::now());
    let mut told = Instant::now();
    let mut busy = Duration::ZERO; // block until the first packet
    while !stop() {
        loop {
            match requests.try_recv() {
                Ok((_, r)) => refuse(r, &mut ls),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return ls.stats,
            }
        }
        let Some((n, from)) = next_datagram(&sock, &mut buf, busy, &mut blocking) else {
            busy = Duration::ZERO; // idle: block
            continue;
        };
        busy = waiting.busy_poll;
        // Act on the newest datagram only (a backlog after a stall is stale).
        let (mut len, mut src) = (n, from);
        let mut newest = [0u8; 2048];
        newest[..n].copy_from_slice(&buf[..n]);
        if blocking {
            let _ = sock.set_nonblocking(true);
            blocking = false;
        }
        while let Ok((n, f)) = sock.recv_from(&mut buf) {
            if super::packet::ServoPacket::parse(&buf[..n]).is_ok() {
                newest[..n].copy_from_slice(&buf[..n]);
                (len, src) = (n, f);
            } else {
                ls.stats.malformed += 1;
            }
        }
        if let Some(reply) = ls.handle(&newest[..len]) {
            let _ = sock.send_to(reply.as_bytes(), src);
        }
        let now = Instant::now();
        let t = ls.vehicle.time_s;
        let (t0, sim0) = *first.get_or_insert((now, t));
        if now.duration_since(published) >= PUBLISH_EVERY {
            published = now;
            let wall = now.duration_since(t0).as_secs_f64();
            let rtf = if wall > 0.0 { (t - sim0) / wall } else { 0.0 };
            let _ = status.send(std::sync::Arc::new(vec![status_of(&ls, rtf)]));
            if now.duration_since(told) >= REPORT_EVERY {
                told = now;
                let c = &ls.stats;
                tracing::info!(
                    "lock-step: {} packets, {} steps, {} repeated, {} restarts, {} frames skipped by SITL, {} malformed; {rtf:.1}x real time",
                    c.packets, c.steps, c.duplicates, c.resets, c.missed, c.malformed
                );
            }
        }
    }
    ls.stats
}

/// How often the lock-step counters are logged.
const REPORT_EVERY: Duration = Duration::from_secs(10);

fn refuse(r: Request, ls: &mut Lockstep) {
    let no = Err(Refusal::Denied);
    match r {
        Request::Arm { reply, .. } => reply.send(no),
        Request::SetMode(_, reply)
        | Request::Takeoff(_, reply)
        | Request::Goto(_, _, reply)
        | Request::MissionStart(_, reply)
        | Request::SetCurrent(_, reply) => reply.send(no),
        Request::Params(p) => ls.vehicle.set_params(*p),
        Request::Mission(_) | Request::Manual(_) | Request::Guidance(..) => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Params, Vehicle};
    use crate::sitl::lockstep::StepSize;
    use crate::sitl::mapping::ChannelMap;
    use crate::sitl::packet::ServoPacket;

    #[test]
    fn the_published_status_reports_the_achieved_speed() {
        let p = Params::default();
        let ls = Lockstep::new(
            Vehicle::new(p.clone()),
            ChannelMap::coax(&p),
            StepSize::FrameRate,
            true,
        );
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let addr = sock.local_addr().unwrap();
        let (tx, rx) = watch::channel(initial_status(&ls));
        let (_req, req_rx) = std::sync::mpsc::channel();
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let stop2 = stop.clone();
        let h = std::thread::spawn(move || {
            serve(sock, ls, req_rx, tx, move || {
                stop2.load(std::sync::atomic::Ordering::Relaxed)
            })
        });
        let c = UdpSocket::bind("127.0.0.1:0").unwrap();
        c.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
        let mut buf = [0u8; 4096];
        let t0 = Instant::now();
        for k in 1..=2000u32 {
            let pkt = ServoPacket {
                frame_rate: 1000,
                frame_count: k,
                pwm: [0; 32],
                channels: 16,
            };
            c.send_to(&pkt.encode(), addr).unwrap();
            c.recv(&mut buf).unwrap();
        }
        let wall = t0.elapsed().as_secs_f64();
        std::thread::sleep(PUBLISH_EVERY * 2);
        let rtf = rx.borrow()[0].realtime_factor;
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        let stats = h.join().unwrap();
        assert_eq!(stats.packets, 2000);
        // 2 s simulated in `wall` s: the speed published is about that (the first packet's
        // wait and the publishing period aside).
        let achieved = 2.0 / wall;
        assert!(
            rtf > 0.5 * achieved && rtf < 2.0 * achieved,
            "published {rtf}, achieved {achieved}"
        );
    }
}
