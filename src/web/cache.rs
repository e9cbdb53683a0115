//! The state frame, serialised once per tick and shared by every page: a page that needs a frame
//! takes the one already made in the current tick (1/60 s), or makes it for all. With 30 pages
//! at 30 Hz the fleet is serialised at most 60 times a second, not 900.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::{frame, Live};

/// Length of one tick: the highest frame rate a page may ask for.
pub const TICK: Duration = Duration::from_nanos(1_000_000_000 / 60);

/// The frame of the current tick.
pub struct FrameCache {
    start: Instant,
    made: tokio::sync::Mutex<Option<(u64, Arc<str>)>>,
    renders: AtomicU64,
}

impl Default for FrameCache {
    fn default() -> Self {
        FrameCache {
            start: Instant::now(),
            made: tokio::sync::Mutex::new(None),
            renders: AtomicU64::new(0),
        }
    }
}

impl FrameCache {
    /// The frame of the tick that `now` falls in: made from `live` if no page made it yet.
    pub async fn frame_at(&self, live: &Live, now: Instant) -> Arc<str> {
        let tick = (now.saturating_duration_since(self.start).as_nanos() / TICK.as_nanos()) as u64;
        let mut made = self.made.lock().await;
        if let Some((t, f)) = made.as_ref() {
            if *t == tick {
                return f.clone();
            }
        }
        let f: Arc<str> = render(live).into();
        self.renders.fetch_add(1, Ordering::Relaxed);
        *made = Some((tick, f.clone()));
        f
    }

    /// The frame for now.
    pub async fn frame(&self, live: &Live) -> Arc<str> {
        self.frame_at(live, Instant::now()).await
    }

    /// How many frames were serialised so far.
    pub fn renders(&self) -> u64 {
        self.renders.load(Ordering::Relaxed)
    }
}

/// One frame of every vehicle, as JSON: `{"vehicles": [...]}`.
pub fn render(live: &Live) -> String {
    let fleet = live.status.borrow().clone();
    let vehicles: Vec<frame::VehicleFrame> = fleet
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let off = live.offsets.get(i).copied().unwrap_or([0.0; 3]);
            let id = live.sysids.get(i).copied().unwrap_or(0);
            frame::vehicle(id, s, off)
        })
        .collect();
    serde_json::to_string(&frame::Frame {
        vehicles: &vehicles,
    })
    .unwrap_or_else(|_| "{\"vehicles\":[]}".to_string())
}

/// Every vehicle's mission waypoints, NED from the scene's origin, m, as JSON:
/// `{"waypoints": [{"id": 1, "points": [[n, e, d], …]}, …]}` (sent first and when they change).
pub fn render_waypoints(live: &Live) -> String {
    let wps = live.waypoints.borrow().clone();
    let each: Vec<serde_json::Value> = live
        .sysids
        .iter()
        .enumerate()
        .map(|(i, id)| {
            let off = live.offsets.get(i).copied().unwrap_or([0.0; 3]);
            let points: Vec<[f64; 3]> = wps.get(i).map_or_else(Vec::new, |w| {
                w.iter()
                    .map(|p| [p[0] + off[0], p[1] + off[1], p[2] + off[2]])
                    .filter(|p| p.iter().all(|x| x.is_finite()))
                    .collect()
            });
            serde_json::json!({"id": id, "points": points})
        })
        .collect();
    serde_json::json!({ "waypoints": each }).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::sync::watch;

    fn live(n: usize) -> Live {
        let c = crate::sim::craft::Craft::new(crate::model::Params::default());
        let s = crate::sim::stepper::status_of(&c, 1.0, 0);
        let (_tx, status) = watch::channel(Arc::new(vec![s; n]));
        let (_wtx, waypoints) = watch::channel(Arc::new(vec![vec![[1.0, 2.0, -3.0]]]));
        Live {
            status,
            sysids: (1..=n as u8).collect(),
            offsets: vec![[0.0, 3.0, 0.0]; n],
            waypoints,
            control: None,
        }
    }

    #[tokio::test]
    async fn pages_of_one_tick_share_one_frame() {
        let (cache, l) = (FrameCache::default(), live(3));
        let t0 = cache.start;
        let a = cache.frame_at(&l, t0).await;
        for k in 0..20 {
            let b = cache.frame_at(&l, t0 + TICK / 40 * k).await;
            assert!(Arc::ptr_eq(&a, &b));
        }
        assert_eq!(cache.renders(), 1);
        cache.frame_at(&l, t0 + TICK).await;
        assert_eq!(cache.renders(), 2, "the next tick makes a new one");
        let v: serde_json::Value = serde_json::from_str(&a).unwrap();
        assert_eq!(v["vehicles"].as_array().unwrap().len(), 3);
        let w: serde_json::Value = serde_json::from_str(&render_waypoints(&l)).unwrap();
        assert_eq!(
            w["waypoints"][0]["points"][0],
            serde_json::json!([1.0, 5.0, -3.0])
        );
        assert_eq!(w["waypoints"][1]["points"], serde_json::json!([]));
    }
}
