//! Commands from the page, with `--web-control` only: arm, disarm, a mode change, a take-off.
//! They go to the physics as MAVLink commands do (the same requests and verdicts) and are
//! answered on the WebSocket with `{"command": …, "id": …, "result": "ACCEPTED" | "DENIED" |
//! …}`. Without `--web-control` every command is answered `"result": "READ_ONLY"` and logged;
//! off loopback, a page that has not given the token is answered `"UNAUTHORIZED"`.

use std::net::SocketAddr;

use mavlink::dialects::ardupilotmega::MavResult;

use super::Live;
use crate::sim::port::Request;
use crate::sim::Mode;

/// A command from the page, for the vehicle with system id `id`.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Command {
    /// `arm`, `disarm`, `mode` or `takeoff`.
    pub command: String,
    /// The vehicle's system id.
    pub id: u8,
    /// For `mode`: ArduCopter's name (GUIDED, LAND, RTL, LOITER, STABILIZE, AUTO).
    #[serde(default)]
    pub mode: Option<String>,
    /// For `takeoff`: altitude above home, m (0–500).
    #[serde(default)]
    pub alt: Option<f64>,
}

/// Carries out `c` (if the page may command) and returns the answer for the page.
pub async fn answer(live: &Live, c: &Command, peer: SocketAddr) -> String {
    let result = match &live.control {
        None => {
            tracing::warn!(
                "web view: {peer} sent `{}` but the view is read-only (start with --web-control)",
                c.command
            );
            "READ_ONLY".to_string()
        }
        Some(physics) => {
            let vehicle = live
                .sysids
                .iter()
                .position(|s| *s == c.id)
                .and_then(|i| physics.get(i));
            match (vehicle, request(c)) {
                (None, _) => "NO_SUCH_VEHICLE".to_string(),
                (_, None) => "DENIED".to_string(),
                (Some(p), Some(make)) => {
                    tracing::info!("web view: {peer} commands system {}: {}", c.id, c.command);
                    let r = p.ask(make).await;
                    name(r).to_string()
                }
            }
        }
    };
    refused(c, &result)
}

/// The answer to `c` with `result` (`UNAUTHORIZED` when the page has not given the token).
pub fn refused(c: &Command, result: &str) -> String {
    serde_json::json!({"command": c.command, "id": c.id, "result": result}).to_string()
}

type Make = Box<dyn FnOnce(crate::sim::port::Reply) -> Request + Send>;

/// The physics request for `c`, or `None` if it is not one (unknown command, mode or a bad
/// altitude).
fn request(c: &Command) -> Option<Make> {
    match c.command.as_str() {
        "arm" => Some(Box::new(|reply| Request::Arm {
            arm: true,
            force: false,
            reply,
        })),
        "disarm" => Some(Box::new(|reply| Request::Arm {
            arm: false,
            force: false,
            reply,
        })),
        "mode" => {
            let want = c.mode.as_deref()?;
            let m = Mode::ALL
                .iter()
                .copied()
                .find(|m| m.name().eq_ignore_ascii_case(want))?;
            Some(Box::new(move |reply| Request::SetMode(m, reply)))
        }
        "takeoff" => {
            let alt = c.alt.filter(|a| a.is_finite() && *a > 0.0 && *a <= 500.0)?;
            Some(Box::new(move |reply| Request::Takeoff(alt, reply)))
        }
        _ => None,
    }
}

fn name(r: MavResult) -> &'static str {
    match r {
        MavResult::MAV_RESULT_ACCEPTED => "ACCEPTED",
        MavResult::MAV_RESULT_DENIED => "DENIED",
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED => "TEMPORARILY_REJECTED",
        _ => "FAILED",
    }
}
