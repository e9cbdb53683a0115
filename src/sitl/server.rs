//! The SITL physics server: the stepping loop paced by an external clock. Every servo datagram
//! on the bound UDP socket is answered to its source address by the lockstep rules, and the true
//! state is published for MAVLink observers.

use std::cell::Cell;
use std::net::{SocketAddr, UdpSocket};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use tokio::sync::watch;

use super::lockstep::{Lockstep, LockstepStats};
#[cfg(test)]
use super::receive::next_datagram_within;
use super::receive::{next_datagram, try_recv_from};
use crate::sim::flight::Refusal;
use crate::sim::port::{Addressed, Fleet, Request, Status};
use crate::sim::stepping::{self, Measured, Pacer, Publish, Rate, Tick, World};
use crate::sim::{MissionState, Mode, Plant};

fn status_of(ls: &Lockstep, realtime_factor: f64) -> Status {
    let v = &ls.vehicle;
    let snap = Plant::snapshot_of(v);
    Status {
        snap,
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
        physics_busy_share: 0.0,
        finite: v.is_finite(),
        external: true,
        requests: 0,
        world_steps: 0,
        target_n: snap.pos_n,
        sensed: crate::sim::sensors::truth(v),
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
    /// blocking receive costs more than that). Zero: one poll, then block.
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

/// [`serve`], waiting as `waiting` says: the stepping loop over the paired vehicle, paced by
/// the autopilot's packets.
pub fn serve_with(
    sock: UdpSocket,
    ls: Lockstep,
    requests: Receiver<Addressed>,
    status: watch::Sender<Fleet>,
    stop: impl Fn() -> bool,
    waiting: Waiting,
) -> LockstepStats {
    let _ = sock.set_read_timeout(Some(Duration::from_millis(100)));
    let reply_to = match sock.try_clone() {
        Ok(s) => s,
        Err(e) => {
            tracing::error!("SITL: cannot share the physics socket: {e}");
            return ls.stats;
        }
    };
    let mut world = Paired {
        ls,
        sock: reply_to,
        told: Instant::now(),
        rtf: Cell::new(0.0),
    };
    let mut pacer = Packets {
        sock,
        waiting,
        busy: Duration::ZERO, // block until the first packet
        buf: [0u8; 2048],
    };
    let publish = Publish {
        every_steps: 0,
        min_interval: PUBLISH_EVERY,
    };
    // The autopilot needs its answers whether or not anyone watches the true state: the loop
    // must not end when the last status reader goes.
    let _watching = status.subscribe();
    stepping::run(
        &mut world,
        &mut pacer,
        &requests,
        Some(&status),
        publish,
        Rate::SinceStart,
        stop,
    );
    world.ls.stats
}

/// One servo datagram, the newest of those waiting, and where to answer it (held in place: no
/// allocation per packet).
pub struct Datagram {
    data: [u8; 2048],
    len: usize,
    from: SocketAddr,
    /// Older datagrams skipped that did not parse.
    malformed: u64,
}

/// The external clock: the autopilot's servo packets.
struct Packets {
    sock: UdpSocket,
    waiting: Waiting,
    busy: Duration,
    buf: [u8; 2048],
}

impl Pacer<Datagram> for Packets {
    fn tick(&mut self, _: u64, _: f64, _: &Receiver<Addressed>) -> Tick<Datagram> {
        let Some(r) = next_datagram(&self.sock, &mut self.buf, self.busy) else {
            self.busy = Duration::ZERO; // idle: block
            return Tick::Idle;
        };
        self.busy = self.waiting.busy_poll;
        let mut d = Datagram {
            data: self.buf,
            len: r.len,
            from: r.from,
            malformed: 0,
        };
        if r.fresh {
            return Tick::External(d); // it came to an empty socket: no stale backlog to skip
        }
        // Act on the newest datagram only (a backlog after a stall is stale).
        while let Ok(Some((n, f))) = try_recv_from(&self.sock, &mut self.buf) {
            if super::packet::ServoPacket::parse(&self.buf[..n]).is_ok() {
                d.data[..n].copy_from_slice(&self.buf[..n]);
                (d.len, d.from) = (n, f);
            } else {
                d.malformed += 1;
            }
        }
        Tick::External(d)
    }
}

/// The vehicle ArduPilot flies, as the stepping loop sees it.
struct Paired {
    ls: Lockstep,
    sock: UdpSocket,
    told: Instant,
    rtf: Cell<f64>,
}

impl World for Paired {
    type Input = Datagram;

    fn handle(&mut self, _: usize, r: Request) {
        refuse(r, &mut self.ls);
    }

    /// Steps come only with the autopilot's packets ([`World::external`]).
    fn step(&mut self) {}

    fn external(&mut self, d: Datagram) {
        self.ls.stats.malformed += d.malformed;
        if let Some(reply) = self.ls.handle(&d.data[..d.len]) {
            let _ = self.sock.send_to(reply.as_bytes(), d.from);
        }
        if self.told.elapsed() >= REPORT_EVERY {
            self.told = Instant::now();
            let c = &self.ls.stats;
            tracing::info!(
                "lock-step: {} packets, {} steps, {} repeated, {} restarts, {} frames skipped by SITL, {} malformed; {:.1}x real time",
                c.packets, c.steps, c.duplicates, c.resets, c.missed, c.malformed, self.rtf.get()
            );
        }
    }

    fn steps(&self) -> u64 {
        self.ls.vehicle.steps
    }

    fn sim_time(&self) -> f64 {
        self.ls.vehicle.time_s
    }

    fn dt(&self) -> f64 {
        self.ls.vehicle.dt()
    }

    fn fleet(&self, m: &Measured) -> Fleet {
        self.rtf.set(m.realtime_factor);
        std::sync::Arc::new(vec![status_of(&self.ls, m.realtime_factor)])
    }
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
        Request::Mission(_) | Request::Manual(_) | Request::Guidance(..) | Request::Plan(..) => {}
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

    fn packet(k: u32) -> Vec<u8> {
        ServoPacket {
            frame_rate: 1000,
            frame_count: k,
            pwm: [0; 32],
            channels: 16,
        }
        .encode()
    }

    fn frame_of(d: &Datagram) -> u32 {
        ServoPacket::parse(&d.data[..d.len]).unwrap().frame_count
    }

    fn pacer(sock: UdpSocket, busy: Duration) -> Packets {
        sock.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
        Packets {
            sock,
            waiting: Waiting { busy_poll: busy },
            busy,
            buf: [0u8; 2048],
        }
    }

    #[test]
    fn a_backlog_is_answered_once_for_its_newest_packet() {
        let (_tx, rx) = std::sync::mpsc::channel();
        for busy in [Duration::ZERO, Duration::from_millis(5)] {
            let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
            let addr = sock.local_addr().unwrap();
            let c = UdpSocket::bind("127.0.0.1:0").unwrap();
            for k in 1..=5 {
                c.send_to(&packet(k), addr).unwrap();
            }
            c.send_to(b"garbage", addr).unwrap();
            std::thread::sleep(Duration::from_millis(20)); // all queued before the first read
            let mut p = pacer(sock, busy);
            match p.tick(0, 0.0, &rx) {
                Tick::External(d) => {
                    assert_eq!((frame_of(&d), d.malformed), (5, 1), "busy {busy:?}")
                }
                _ => panic!("no datagram"),
            }
        }
    }

    #[test]
    fn a_packet_to_an_empty_socket_is_fresh_and_taken_alone() {
        let (_tx, rx) = std::sync::mpsc::channel();
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let addr = sock.local_addr().unwrap();
        let mut p = pacer(sock, Duration::from_millis(500));
        // Whether this thread is descheduled for more than FRESH (200 µs) between its last poll
        // and the read is the host's doing: the window is widened, the logic is the same.
        let sender = std::thread::spawn(move || {
            let c = UdpSocket::bind("127.0.0.1:0").unwrap();
            std::thread::sleep(Duration::from_millis(10));
            c.send_to(&packet(1), addr).unwrap();
        });
        let mut buf = [0u8; 2048];
        let wide = crate::sitl::receive::tests::WIDE;
        let r = next_datagram_within(&p.sock, &mut buf, Duration::from_millis(500), wide);
        sender.join().unwrap();
        assert!(
            r.is_some_and(|r| r.fresh && r.len == packet(1).len()),
            "a packet sent while polling is fresh"
        );
        // Through the pacer: the lone packet, with nothing drained after it.
        let addr = p.sock.local_addr().unwrap();
        let sender = std::thread::spawn(move || {
            let c = UdpSocket::bind("127.0.0.1:0").unwrap();
            std::thread::sleep(Duration::from_millis(10));
            c.send_to(&packet(8), addr).unwrap();
        });
        match p.tick(0, 0.0, &rx) {
            Tick::External(d) => assert_eq!((frame_of(&d), d.malformed), (8, 0)),
            _ => panic!("no datagram"),
        }
        sender.join().unwrap();
    }
}
