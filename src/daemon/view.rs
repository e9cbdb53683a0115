//! The view in the browser, started for the daemon's fleet: the page's state from the
//! physics' snapshots, the mission waypoints from the hub, and (with `--web-control`) a handle on
//! each vehicle's physics.

use std::sync::Arc;

use tokio::sync::watch;

use super::WebSetup;
use crate::link::vehicle::physics::Physics;
use crate::model::Params;

/// Starts the view in the browser on `web`'s socket for the fleet of `params` (homes placed
/// relative to the first vehicle's) until shutdown; returns its task and the channel the hub
/// publishes mission waypoints on.
pub fn spawn(
    web: WebSetup,
    params: &[Params],
    protos: &[crate::link::protocol::Protocol],
    requests: &std::sync::mpsc::Sender<crate::sim::port::Addressed>,
    status: &watch::Receiver<crate::sim::port::Fleet>,
    mut shutdown: watch::Receiver<bool>,
    journal: Option<&Arc<dyn crate::sim::journal::PortJournal>>,
) -> (tokio::task::JoinHandle<()>, super::waypoints::Waypoints) {
    let origin = crate::sim::geo::Home::of(&params[0]);
    let offsets = params
        .iter()
        .map(|p| {
            let h = crate::sim::geo::Home::of(p);
            origin.to_ned(h.lat_deg, h.lon_deg, origin.alt_m)
        })
        .collect();
    let (tx, rx) = watch::channel(Arc::new(Vec::new()));
    let live = crate::web::Live {
        status: status.clone(),
        sysids: protos.iter().map(|p| p.id.sysid).collect(),
        offsets,
        waypoints: rx,
        control: web.control.then(|| {
            // The page's requests are journaled whole: no recorded frame makes them again.
            let each = (0..params.len()).map(|i| {
                let p = Physics::new(i, requests.clone(), status.clone());
                match journal {
                    Some(j) => p.journaled(j.clone(), true),
                    None => p,
                }
            });
            Arc::new(each.collect())
        }),
    };
    let (listener, access) = (web.listener, web.access);
    let stop = async move {
        let _ = shutdown.wait_for(|s| *s).await;
    };
    let task = tokio::spawn(async move {
        if let Err(e) =
            crate::web::serve(listener, crate::web::Source::Live(live), access, stop).await
        {
            tracing::error!("web view: {e}");
        }
    });
    (task, super::waypoints::Waypoints::new(tx))
}
