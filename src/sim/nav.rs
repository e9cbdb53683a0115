//! Missions as the flight logic flies them: the items (converted from MAVLink by the link
//! layer), their entries and progress, and the fence every position target must lie in.
//! Positions are NED from home, m.

/// A mission item the vehicle can fly (converted from MAVLink by the link layer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NavItem {
    /// Fly to a point (NED, m), hold `hold_s` s, accept within `radius_m`.
    Waypoint {
        /// Position, NED from home, m.
        pos_n: [f64; 3],
        /// Hold time, s.
        hold_s: f64,
        /// Acceptance radius, m.
        radius_m: f64,
    },
    /// Climb to an altitude above home, m.
    Takeoff {
        /// Altitude, m.
        alt_m: f64,
    },
    /// Fly to a point (NED) for `secs` s.
    LoiterTime {
        /// Position, NED, m.
        pos_n: [f64; 3],
        /// Time, s.
        secs: f64,
    },
    /// Land at the horizontal position given (NED, m; down ignored), or here if `None`.
    Land {
        /// Where.
        pos_n: Option<[f64; 2]>,
    },
    /// Return above home and land.
    ReturnToLaunch,
    /// Change the horizontal reference speed (MAV_CMD_DO_CHANGE_SPEED), m/s (`None`: no
    /// change).
    ChangeSpeed {
        /// New speed, m/s.
        speed_m_s: Option<f64>,
    },
    /// Jump to item `seq` (MAV_CMD_DO_JUMP) `repeat` more times (negative: for ever).
    Jump {
        /// Target sequence number.
        seq: u16,
        /// Times to jump.
        repeat: i32,
    },
    /// An item the vehicle does not fly (skipped, reported).
    Skip {
        /// MAVLink command number.
        command: u16,
    },
}

/// The default lowest altitude of a return to launch, m.
pub const RTL_ALT_M: f64 = 5.0;

/// Bounds on every position target (GUIDED targets, take-off, mission items): how far from
/// home and how high above it the vehicle may be sent, a limit against absurd targets (1e9 m,
/// 3.4e38 m); and, when enabled (`FENCE_ENABLE`), ArduCopter's circle-and-ceiling geofence,
/// whose breach acts (`FENCE_ACTION`) and which the pre-arm check requires the vehicle to be in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fence {
    /// Horizontal distance from home, m (`FENCE_RADIUS`).
    pub radius_m: f64,
    /// Altitude above home, m (`FENCE_ALT_MAX`).
    pub alt_max_m: f64,
    /// Which bounds apply (`FENCE_TYPE` bits: [`FENCE_ALT_MAX`], [`FENCE_CIRCLE`],
    /// [`FENCE_POLYGON`]; the floor bit 8 is accepted and not applied).
    pub types: u8,
    /// Breaching it acts (`FENCE_ENABLE`): off, targets are still bounded.
    pub enabled: bool,
    /// What a breach does (`FENCE_ACTION`).
    pub action: FenceAction,
}

/// `FENCE_TYPE` bit: the altitude ceiling.
pub const FENCE_ALT_MAX: u8 = 1;
/// `FENCE_TYPE` bit: the circle about home.
pub const FENCE_CIRCLE: u8 = 2;
/// `FENCE_TYPE` bit: the uploaded polygon and circle zones ([`super::geofence::Shapes`]).
pub const FENCE_POLYGON: u8 = 4;

/// What a fence breach does: ArduCopter's `FENCE_ACTION` numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FenceAction {
    /// 0: report only.
    Report,
    /// 1: RTL (or land if already returning); also 3 and 5 (SmartRTL: RTL here).
    Rtl,
    /// 2: land.
    Land,
    /// 4: brake (hold here, LOITER) or land.
    Brake,
}

impl FenceAction {
    /// From ArduCopter's number (0–5).
    pub fn from_number(x: f64) -> FenceAction {
        match x.round() as i64 {
            1 | 3 | 5 => FenceAction::Rtl,
            2 => FenceAction::Land,
            4 => FenceAction::Brake,
            _ => FenceAction::Report,
        }
    }

    /// ArduCopter's number.
    pub fn number(self) -> f64 {
        match self {
            FenceAction::Report => 0.0,
            FenceAction::Rtl => 1.0,
            FenceAction::Land => 2.0,
            FenceAction::Brake => 4.0,
        }
    }
}

impl Default for Fence {
    /// 1000 m from home, 500 m above it, every bound on (ArduCopter's `FENCE_TYPE` 7), breach
    /// actions off (`FENCE_ENABLE` 0) with RTL when enabled.
    fn default() -> Self {
        Fence {
            radius_m: 1000.0,
            alt_max_m: 500.0,
            types: FENCE_ALT_MAX | FENCE_CIRCLE | FENCE_POLYGON,
            enabled: false,
            action: FenceAction::Rtl,
        }
    }
}

impl Fence {
    /// Whether a mission item's position (if it has one) lies inside.
    pub fn admits(&self, item: &NavItem) -> bool {
        match *item {
            NavItem::Waypoint { pos_n, .. } | NavItem::LoiterTime { pos_n, .. } => {
                self.contains(&pos_n)
            }
            NavItem::Takeoff { alt_m } => self.contains(&[0.0, 0.0, -alt_m]),
            NavItem::Land { pos_n: Some(p) } => self.contains(&[p[0], p[1], 0.0]),
            _ => true,
        }
    }

    /// Whether the NED point (m from home) lies inside the bounds `FENCE_TYPE` selects: a
    /// target (finite, within radius and altitude).
    pub fn contains(&self, p: &[f64; 3]) -> bool {
        p.iter().all(|v| v.is_finite()) && self.inside(p)
    }

    /// Whether the vehicle at `p` (NED from home, m) is within the selected bounds.
    pub fn inside(&self, p: &[f64; 3]) -> bool {
        let circle = self.types & FENCE_CIRCLE == 0
            || p[0] * p[0] + p[1] * p[1] <= self.radius_m * self.radius_m;
        let alt = self.types & FENCE_ALT_MAX == 0 || -p[2] <= self.alt_max_m;
        circle && alt
    }
}

/// One mission entry: its MAVLink sequence number and what to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionEntry {
    /// Sequence number (1.. ; 0 is home).
    pub seq: u16,
    /// The item.
    pub item: NavItem,
}

/// Mission progress, as MISSION_CURRENT reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MissionState {
    /// No mission.
    #[default]
    NoMission,
    /// Loaded, not started.
    NotStarted,
    /// Running.
    Active,
    /// Paused (not in AUTO).
    Paused,
    /// Finished.
    Complete,
}

/// Every DO_JUMP entry's repeat count (0 for other entries), as a mission starts.
pub fn jump_counts(mission: &[MissionEntry]) -> Vec<i32> {
    mission
        .iter()
        .map(|e| match e.item {
            NavItem::Jump { repeat, .. } => repeat,
            _ => 0,
        })
        .collect()
}

/// The entry after entry `current` was reached: a DO_JUMP with repeats left (`jumps_left`,
/// counted down; negative: for ever) goes to its target, anything else to the next entry;
/// `None` after the last.
pub fn next_entry(
    mission: &[MissionEntry],
    current: usize,
    jumps_left: &mut [i32],
) -> Option<usize> {
    if let Some(NavItem::Jump { seq, .. }) = mission.get(current).map(|e| e.item) {
        let left = jumps_left.get(current).copied().unwrap_or(0);
        let target = mission.iter().position(|e| e.seq == seq);
        if let (true, Some(t)) = (left != 0, target) {
            if left > 0 {
                jumps_left[current] = left - 1;
            }
            return Some(t);
        }
    }
    (current + 1 < mission.len()).then_some(current + 1)
}
