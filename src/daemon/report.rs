//! What the daemon reports at shutdown: simulated and wall time, the physics' counters, every
//! transport's counters (and their sums), signing refusals, and telemetry lateness.

use crate::link::wire::transport::{LinkCounts, LinkStats};
use crate::sim::port::{Pacing, Status};
use crate::sitl::LockstepStats;

/// One transport's counters, for the report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DriverReport {
    /// What it is (`tcpin 127.0.0.1:5760`).
    pub endpoint: String,
    /// Its endpoint group.
    pub group: usize,
    /// Its counters.
    #[serde(flatten)]
    pub counts: LinkCounts,
}

/// What happened, reported at shutdown.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// sim / wall.
    pub realtime_factor: f64,
    /// Physics steps.
    pub steps: u64,
    /// Times the stepper fell over 0.5 s behind.
    pub overruns: u64,
    /// The share of wall time the physics thread was busy (stepping, answering requests,
    /// publishing) rather than waiting for its next tick, 0–1.
    pub physics_busy_share: f64,
    /// Frames decoded.
    pub rx_frames: u64,
    /// Bad frames skipped.
    pub bad_frames: u64,
    /// Frames with a valid CRC that the dialect could not represent (unknown enum values);
    /// those the protocol owes an answer were answered.
    pub unparsed_frames: u64,
    /// Inbound frames dropped (protocol busy).
    pub dropped_in: u64,
    /// Outbound frames a slow peer skipped.
    pub lagged_out: u64,
    /// Replies and per-link frames dropped because their own link's queue was full.
    pub link_queue_drops: u64,
    /// TCP clients disconnected for not reading.
    pub stalled_clients: u64,
    /// Commands acknowledged.
    pub commands_acked: u64,
    /// Frames refused by signing: unsigned.
    pub refused_unsigned: u64,
    /// Frames refused by signing: wrong signature.
    pub refused_bad_signature: u64,
    /// Frames refused by signing: replayed (old timestamp).
    pub refused_replayed: u64,
    /// Signed frames refused for a timestamp more than a minute ahead of our clock.
    pub refused_future: u64,
    /// Median lateness of the first vehicle's telemetry emissions against their schedule, ms.
    pub telemetry_lateness_p50_ms: f64,
    /// 99th-percentile lateness of the first vehicle's telemetry emissions, ms.
    pub telemetry_lateness_p99_ms: f64,
    /// SITL lockstep counters (SITL mode only).
    pub sitl: Option<LockstepStats>,
    /// Each transport's own counters (the totals above are their sums).
    pub drivers: Vec<DriverReport>,
}

/// What the report is made from.
pub struct Inputs<'a> {
    /// The first vehicle's last status.
    pub status: Status,
    /// Wall time since the start, s.
    pub wall_s: f64,
    /// Each transport's description, group and counters.
    pub drivers: &'a [(String, usize, std::sync::Arc<LinkStats>)],
    /// Signing refusals (counted by the daemon as frames arrive).
    pub refusals: &'a LinkStats,
    /// Frames dropped because their link's queue was full.
    pub link_queue_drops: u64,
    /// Commands the first vehicle acknowledged.
    pub commands_acked: u64,
    /// Its telemetry lateness (none recorded: `None`).
    pub lateness: Option<&'a crate::link::telemetry::lateness::Lateness>,
    /// Lock-step counters (SITL only).
    pub sitl: Option<LockstepStats>,
}

impl Report {
    /// The report from `i`.
    pub fn collect(i: Inputs) -> Report {
        let drivers: Vec<DriverReport> = i
            .drivers
            .iter()
            .map(|(endpoint, group, stats)| DriverReport {
                endpoint: endpoint.clone(),
                group: *group,
                counts: stats.counts(),
            })
            .collect();
        let mut total = LinkCounts::default();
        for d in &drivers {
            total += d.counts;
        }
        let ld = |a: &std::sync::atomic::AtomicU64| a.load(std::sync::atomic::Ordering::Relaxed);
        let s = i.status;
        Report {
            sim_time_s: s.snap.t,
            wall_time_s: i.wall_s,
            realtime_factor: if i.wall_s > 0.0 {
                s.snap.t / i.wall_s
            } else {
                0.0
            },
            steps: s.steps,
            overruns: s.overruns,
            physics_busy_share: s.physics_busy_share,
            rx_frames: total.rx_frames,
            bad_frames: total.bad_frames,
            unparsed_frames: total.unparsed_frames,
            dropped_in: total.dropped_in,
            lagged_out: total.lagged_out,
            link_queue_drops: i.link_queue_drops,
            stalled_clients: total.stalled_clients,
            commands_acked: i.commands_acked,
            refused_unsigned: ld(&i.refusals.refused_unsigned),
            refused_bad_signature: ld(&i.refusals.refused_bad_signature),
            refused_replayed: ld(&i.refusals.refused_replayed),
            refused_future: ld(&i.refusals.refused_future),
            telemetry_lateness_p50_ms: i.lateness.map_or(0, |l| l.quantile(0.5)) as f64 / 1000.0,
            telemetry_lateness_p99_ms: i.lateness.map_or(0, |l| l.quantile(0.99)) as f64 / 1000.0,
            sitl: i.sitl,
            drivers,
        }
    }
}

/// The `q`-quantile (0..1) of `v` (sorted in place), or 0 for no samples.
pub fn quantile(v: &mut [u32], q: f64) -> u32 {
    if v.is_empty() {
        return 0;
    }
    v.sort_unstable();
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The fraction of the requested pace achieved over a report window, when it is below 0.95
/// (a warning is due); `None` when on pace or when the pace is not real time (`fast`, SITL).
pub fn behind_real_time(pacing: &Pacing, sim_s: f64, wall_s: f64) -> Option<f64> {
    match pacing {
        Pacing::Speedup(speed) if wall_s > 0.0 && sim_s > 0.0 => {
            let achieved = sim_s / wall_s / speed;
            (achieved < 0.95).then_some(achieved)
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_below_95_percent_of_the_pace_is_reported() {
        let one = Pacing::Speedup(1.0);
        assert_eq!(behind_real_time(&one, 9.6, 10.0), None);
        let w = behind_real_time(&one, 7.2, 10.0).unwrap();
        assert!((w - 0.72).abs() < 1e-12);
        // At 5x, 40 simulated seconds in 10 s is 0.8 of the pace.
        assert!((behind_real_time(&Pacing::Speedup(5.0), 40.0, 10.0).unwrap() - 0.8).abs() < 1e-12);
        assert_eq!(behind_real_time(&Pacing::Fast, 1.0, 10.0), None);
    }
}
