//! The fence and rally mission types' items, read into what the vehicle enforces: polygon and
//! circle zones (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION / _EXCLUSION, param1 the vertex
//! count; MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION / _EXCLUSION, param1 the radius, m; a
//! MAV_CMD_NAV_FENCE_RETURN_POINT is kept, as ArduCopter keeps it, and not used) and rally
//! points (MAV_CMD_NAV_RALLY_POINT, the altitude above home). Latitude and longitude in x, y
//! (·1e7), as QGroundControl's plan view uploads them.

use mavlink::dialects::ardupilotmega::*;

use crate::sim::geo::Home;
use crate::sim::geofence::Shapes;

/// Why an uploaded fence or rally list cannot be used: the item and the reason.
pub type ItemFault = (u16, String);

fn north_east(it: &MISSION_ITEM_INT_DATA, home: &Home) -> Result<[f64; 2], ItemFault> {
    let (lat, lon) = (f64::from(it.x) * 1e-7, f64::from(it.y) * 1e-7);
    if lat.abs() > 90.0 || lon.abs() > 180.0 || (it.x == 0 && it.y == 0) {
        return Err((
            it.seq,
            format!("latitude {lat}, longitude {lon} is no position"),
        ));
    }
    let ned = home.to_ned(lat, lon, home.alt_m);
    Ok([ned[0], ned[1]])
}

/// The zones of a fence upload (items in seq order).
pub fn shapes(items: &[MISSION_ITEM_INT_DATA], home: &Home) -> Result<Shapes, ItemFault> {
    use MavCmd::*;
    let mut s = Shapes::default();
    let mut i = 0;
    while i < items.len() {
        let it = &items[i];
        match it.command {
            MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
            | MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION => {
                let n = it.param1;
                if !(n.is_finite() && n >= 3.0 && n.fract() == 0.0) || i + n as usize > items.len()
                {
                    return Err((
                        it.seq,
                        format!("a polygon needs 3 or more vertices, param1 is {n}"),
                    ));
                }
                let n = n as usize;
                let mut poly = Vec::with_capacity(n);
                for v in &items[i..i + n] {
                    if v.command != it.command || v.param1 != it.param1 {
                        return Err((v.seq, "a polygon's vertices must follow each other".into()));
                    }
                    poly.push(north_east(v, home)?);
                }
                if it.command == MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION {
                    s.inclusion_polygons.push(poly);
                } else {
                    s.exclusion_polygons.push(poly);
                }
                i += n;
                continue;
            }
            MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION | MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION => {
                let r = f64::from(it.param1);
                if !(r.is_finite() && r > 0.0 && r <= 100_000.0) {
                    return Err((
                        it.seq,
                        format!("a circle's radius must be 0–100000 m, not {r}"),
                    ));
                }
                let c = (north_east(it, home)?, r);
                if it.command == MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION {
                    s.inclusion_circles.push(c);
                } else {
                    s.exclusion_circles.push(c);
                }
            }
            MAV_CMD_NAV_FENCE_RETURN_POINT => {
                north_east(it, home)?;
            }
            other => return Err((it.seq, format!("{other:?} is not a fence item"))),
        }
        i += 1;
    }
    Ok(s)
}

/// The rally points of a rally upload: north, east, altitude above home (m).
#[allow(deprecated)] // MAV_FRAME_GLOBAL_INT: still what older ground stations send
pub fn rally(items: &[MISSION_ITEM_INT_DATA], home: &Home) -> Result<Vec<[f64; 3]>, ItemFault> {
    items
        .iter()
        .map(|it| {
            if it.command != MavCmd::MAV_CMD_NAV_RALLY_POINT {
                return Err((it.seq, format!("{:?} is not a rally point", it.command)));
            }
            let alt = match it.frame {
                MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => {
                    f64::from(it.z) - home.alt_m
                }
                _ => f64::from(it.z),
            };
            if !(alt.is_finite() && (0.0..=1000.0).contains(&alt)) {
                return Err((
                    it.seq,
                    format!("altitude {alt} m above home is out of 0–1000"),
                ));
            }
            let [n, e] = north_east(it, home)?;
            Ok([n, e, alt])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Params;

    fn item(
        seq: u16,
        command: MavCmd,
        p1: f32,
        n: f64,
        e: f64,
        home: &Home,
    ) -> MISSION_ITEM_INT_DATA {
        let (lat, lon, _) = home.to_global([n, e, 0.0]);
        MISSION_ITEM_INT_DATA {
            seq,
            command,
            param1: p1,
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            z: 12.0,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
            ..Default::default()
        }
    }

    #[test]
    fn zones_and_rally_points_from_items() {
        use MavCmd::*;
        let home = Home::of(&Params::default());
        let v = MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
        let items = vec![
            item(0, v, 4.0, -50.0, -50.0, &home),
            item(1, v, 4.0, 50.0, -50.0, &home),
            item(2, v, 4.0, 50.0, 50.0, &home),
            item(3, v, 4.0, -50.0, 50.0, &home),
            item(4, MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 5.0, 20.0, 0.0, &home),
        ];
        let s = shapes(&items, &home).unwrap();
        assert_eq!(
            (s.inclusion_polygons.len(), s.exclusion_circles.len()),
            (1, 1)
        );
        assert!(s.admits([0.0, 0.0]) && !s.admits([60.0, 0.0]) && !s.admits([20.0, 1.0]));
        let e = shapes(&items[..2], &home).unwrap_err();
        assert_eq!(e.0, 0, "{e:?}");
        let r = rally(
            &[item(0, MAV_CMD_NAV_RALLY_POINT, 0.0, 30.0, 0.0, &home)],
            &home,
        )
        .unwrap();
        assert!((r[0][0] - 30.0).abs() < 0.01 && r[0][2] == 12.0, "{r:?}");
        assert!(rally(&[item(0, v, 4.0, 0.0, 0.0, &home)], &home).is_err());
    }
}
