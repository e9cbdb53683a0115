//! A vehicle without sockets or a physics thread: the daemon's own event loop state ([`Hub`])
//! and protocols, over its fleet world ([`Crafts`]) stepped by the caller, each request applied
//! the moment it is made. Bytes go in as a transport receives them (the same decoder, the same
//! inbound message, the same signature check) and every frame the vehicle sends is kept, in
//! order. Nothing in it waits on a clock: the same bytes and steps give the same frames.
//!
//! For the fuzz targets under `fuzz/` and for tests that want a whole vehicle deterministic.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use tokio::sync::broadcast;
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver};

use super::fleet::{fleet_params, protocols_on};
use super::hub::Hub;
use super::{DaemonConfig, DaemonError};
use crate::link::vehicle::physics::Physics;
use crate::link::wire::broadcast::CHANNEL_BATCHES;
use crate::link::wire::codec::Decoder;
use crate::link::wire::routes::{LinkId, Routes};
use crate::link::wire::signing::{Signer, SigningKey};
use crate::link::wire::transport::incoming;
use crate::model::Params;
use crate::sim::flight::FlightEvent;
use crate::sim::journal::ScriptedPort;
use crate::sim::port::{Fleet, Pacing, Request, Status};
use crate::sim::stepper::Crafts;
use crate::sim::stepping::{Measured, World};

/// The fleet world, answering at once.
struct Now {
    world: Crafts,
    events: UnboundedReceiver<(usize, FlightEvent)>,
}

/// The physics of a sandbox: requests applied when made, statuses of the state now.
struct ImmediatePort {
    inner: Mutex<Now>,
}

impl ImmediatePort {
    fn lock(&self) -> MutexGuard<'_, Now> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl ScriptedPort for ImmediatePort {
    fn status(&self, index: usize) -> Status {
        // A sandbox has at least one vehicle: an index past the fleet reads the first.
        let f = self.fleet();
        f[index.min(f.len() - 1)]
    }

    fn fleet(&self) -> Fleet {
        self.lock().world.fleet(&Measured::default())
    }

    fn send(&self, index: usize, r: Request, _wait: bool) {
        self.lock().world.handle(index, r);
    }
}

/// The sender every sandbox frame comes from (a ground station on loopback).
pub const PEER: SocketAddr = SocketAddr::V4(std::net::SocketAddrV4::new(
    std::net::Ipv4Addr::LOCALHOST,
    14550,
));

/// A whole vehicle (or fleet) driven by hand.
pub struct Sandbox {
    hub: Hub,
    port: Arc<ImmediatePort>,
    rt: tokio::runtime::Runtime,
    signer: Option<Arc<Signer>>,
    decoders: Vec<(LinkId, Decoder)>,
    epoch: Instant,
    dt: f64,
    steps: u64,
}

impl Sandbox {
    /// `vehicles` vehicles of `params` from system id 1, as `coaxsim run` starts them; with
    /// `key`, signing is required of every frame (unsigned read-only requests answered when
    /// `allow_unsigned_read`).
    pub fn new(
        params: Params,
        vehicles: usize,
        key: Option<(&SigningKey, bool)>,
    ) -> Result<Sandbox, DaemonError> {
        let mut cfg = DaemonConfig::new(params, Pacing::Fast);
        cfg.vehicles = vehicles.max(1);
        let per = super::fleet::group_size(cfg.identity.sysid);
        let all: Vec<Params> = (0..cfg.vehicles)
            .map(|i| fleet_params(&cfg.params, i))
            .collect();
        let (tx, events) = unbounded_channel();
        let port = Arc::new(ImmediatePort {
            inner: Mutex::new(Now {
                world: Crafts::new(all.clone(), tx, None),
                events,
            }),
        });
        let signer = key.map(|(k, unsigned_read)| Arc::new(Signer::new(k, 0, unsigned_read)));
        let epoch = Instant::now();
        let p = port.clone();
        let port_of = move |i| Physics::scripted(i, p.clone());
        let protos = protocols_on(&cfg, &all, per, port_of, signer.as_ref(), epoch)?;
        let groups = cfg.vehicles.div_ceil(per);
        let outs = (0..groups)
            .map(|_| broadcast::channel(CHANNEL_BATCHES).0)
            .collect();
        let mut hub = Hub::new(
            protos,
            outs,
            Arc::new(Routes::default()),
            None,
            per,
            cfg.identity.sysid,
            signer.clone(),
            Pacing::Fast,
            epoch,
        );
        hub.capture = Some(Vec::new());
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .map_err(DaemonError::Thread)?;
        Ok(Sandbox {
            hub,
            port,
            rt,
            signer,
            decoders: Vec::new(),
            epoch,
            dt: cfg.params.simulation.dt,
            steps: 0,
        })
    }

    /// The signer checking and signing frames, when signing is on.
    pub fn signer(&self) -> Option<&Signer> {
        self.signer.as_deref()
    }

    /// The simulated instant now.
    pub fn now(&self) -> Instant {
        let ns = (self.steps as f64 * self.dt * 1e9) as u64;
        self.epoch + Duration::from_nanos(ns)
    }

    /// Bytes received on `link` (a TCP stream: a frame may span calls), handled as the daemon
    /// handles them. Returns the frames decoded.
    pub fn receive(&mut self, link: LinkId, bytes: &[u8]) -> usize {
        let k = match self.decoders.iter().position(|d| d.0 == link) {
            Some(k) => k,
            None => {
                self.decoders.push((link, Decoder::new()));
                self.decoders.len() - 1
            }
        };
        self.decoders[k].1.push(bytes);
        let mut n = 0;
        let now = self.now();
        while let Some((frame, raw)) = self.decoders[k].1.next_any() {
            n += 1;
            let Some((inc, _)) = incoming(frame, raw, PEER, link, 0, self.signer.as_deref()) else {
                continue;
            };
            self.rt.block_on(self.hub.on_incoming(inc, now));
            self.hub.send_frames();
        }
        n
    }

    /// A UDP datagram on `link`: what it holds, and no partial frame kept past it.
    pub fn datagram(&mut self, link: LinkId, bytes: &[u8]) -> usize {
        let n = self.receive(link, bytes);
        if let Some(d) = self.decoders.iter_mut().find(|d| d.0 == link) {
            d.1.clear();
        }
        n
    }

    /// Runs `seconds` of simulated time: the physics step by step, each flight event handed to
    /// its protocol, the telemetry ticks as they fall due.
    pub fn run(&mut self, seconds: f64) {
        let steps = (seconds / self.dt).round().max(0.0) as u64;
        for _ in 0..steps {
            let events: Vec<(usize, FlightEvent)> = {
                let mut g = self.port.lock();
                g.world.step();
                std::iter::from_fn(|| g.events.try_recv().ok()).collect()
            };
            self.steps += 1;
            for (i, e) in events {
                self.hub.on_event(i, e);
            }
            let now = self.now();
            if self.hub.next_due() <= now {
                self.hub.on_tick(now);
            }
            self.hub.send_frames();
        }
    }

    /// Every frame sent since the last call, in order (telemetry and replies alike).
    pub fn take_frames(&mut self) -> Vec<Vec<u8>> {
        self.hub
            .capture
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    /// Vehicle `i`, as the view's control reaches it (requests applied at once).
    pub fn physics(&self, i: usize) -> Physics {
        Physics::scripted(i, self.port.clone())
    }

    /// Every vehicle's status now.
    pub fn fleet(&self) -> Fleet {
        self.port.fleet()
    }

    /// Vehicle `i`'s status now.
    pub fn status(&self, i: usize) -> Status {
        self.port.status(i)
    }
}
