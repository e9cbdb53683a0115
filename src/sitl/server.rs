//! The SITL physics server: a thread that answers every servo datagram on the bound UDP socket to
//! its source address, by the lockstep rules, and publishes the true state for MAVLink observers.

use std::net::UdpSocket;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::Duration;

use tokio::sync::watch;

use super::lockstep::{Lockstep, LockstepStats};
use crate::sim::flight::Refusal;
use crate::sim::stepper::{Addressed, Fleet, Request, Status};
use crate::sim::{MissionState, Mode, Plant};

fn status_of(ls: &Lockstep) -> Status {
    let v = &ls.vehicle;
    Status {
        snap: Plant::snapshot_of(v),
        mode: Mode::Stabilize,
        armed: v.act.rpm.iter().any(|r| *r > 1.0),
        mission_seq: 0,
        mission_len: 0,
        mission_state: MissionState::NoMission,
        landing: false,
        realtime_factor: 0.0,
        steps: v.steps,
        overruns: 0,
        finite: v.is_finite(),
    }
}

/// The initial status to publish.
pub fn initial_status(ls: &Lockstep) -> Fleet {
    std::sync::Arc::new(vec![status_of(ls)])
}

/// Serves SITL until `stop` returns true. Requests from MAVLink are refused (ArduPilot flies the
/// vehicle) except parameter changes.
pub fn serve(
    sock: UdpSocket,
    mut ls: Lockstep,
    requests: Receiver<Addressed>,
    status: watch::Sender<Fleet>,
    stop: impl Fn() -> bool,
) -> LockstepStats {
    let _ = sock.set_read_timeout(Some(Duration::from_millis(100)));
    let mut buf = [0u8; 2048];
    while !stop() {
        loop {
            match requests.try_recv() {
                Ok((_, r)) => refuse(r, &mut ls),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => return ls.stats,
            }
        }
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        // Act on the newest datagram only (a backlog after a stall is stale).
        let mut newest = buf[..n].to_vec();
        let mut src = from;
        let _ = sock.set_nonblocking(true);
        while let Ok((n, f)) = sock.recv_from(&mut buf) {
            if super::packet::ServoPacket::parse(&buf[..n]).is_ok() {
                newest = buf[..n].to_vec();
                src = f;
            } else {
                ls.stats.malformed += 1;
            }
        }
        let _ = sock.set_nonblocking(false);
        if let Some(reply) = ls.handle(&newest) {
            let _ = sock.send_to(reply.as_bytes(), src);
        }
        let _ = status.send(std::sync::Arc::new(vec![status_of(&ls)]));
    }
    ls.stats
}

fn refuse(r: Request, ls: &mut Lockstep) {
    let no = Err(Refusal::Denied);
    match r {
        Request::Arm { reply, .. } => drop(reply.send(no)),
        Request::SetMode(_, reply)
        | Request::Takeoff(_, reply)
        | Request::Goto(_, _, reply)
        | Request::MissionStart(_, reply)
        | Request::SetCurrent(_, reply) => drop(reply.send(no)),
        Request::Params(p) => ls.vehicle.set_params(*p),
        Request::Mission(_) | Request::Manual(_) | Request::Guidance(..) => {}
    }
}
