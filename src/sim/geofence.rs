//! The geofence's shapes and the rally points, as ArduPilot stores them from the mission
//! protocol's fence and rally types: inclusion and exclusion polygons and circles (the vehicle
//! must be inside every inclusion zone and outside every exclusion zone), and the points a
//! return to launch may go to instead of home (the nearest).
//!
//! Positions are north and east of home, m.

/// The polygons and circles of an uploaded fence.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Shapes {
    /// Polygons to stay inside, each its vertices in order.
    pub inclusion_polygons: Vec<Vec<[f64; 2]>>,
    /// Polygons to stay out of.
    pub exclusion_polygons: Vec<Vec<[f64; 2]>>,
    /// Circles to stay inside: centre and radius, m.
    pub inclusion_circles: Vec<([f64; 2], f64)>,
    /// Circles to stay out of.
    pub exclusion_circles: Vec<([f64; 2], f64)>,
}

/// Whether `p` lies inside the polygon `poly` (even-odd rule; on an edge counts as inside).
pub fn in_polygon(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0];
            if p[0] <= x {
                inside = !inside;
            }
        }
    }
    inside
}

fn in_circle(c: &([f64; 2], f64), p: [f64; 2]) -> bool {
    let (d0, d1) = (p[0] - c.0[0], p[1] - c.0[1]);
    d0 * d0 + d1 * d1 <= c.1 * c.1
}

impl Shapes {
    /// Whether there is no shape at all.
    pub fn is_empty(&self) -> bool {
        self.inclusion_polygons.is_empty()
            && self.exclusion_polygons.is_empty()
            && self.inclusion_circles.is_empty()
            && self.exclusion_circles.is_empty()
    }

    /// Whether the point north/east of home `p` is allowed: inside every inclusion zone, outside
    /// every exclusion zone.
    pub fn admits(&self, p: [f64; 2]) -> bool {
        self.inclusion_polygons.iter().all(|q| in_polygon(q, p))
            && self.inclusion_circles.iter().all(|c| in_circle(c, p))
            && !self.exclusion_polygons.iter().any(|q| in_polygon(q, p))
            && !self.exclusion_circles.iter().any(|c| in_circle(c, p))
    }
}

/// Where a return to launch from `from` (north, east of home, m) goes: the nearest of home and
/// the rally points (north, east, altitude above home), with the altitude it should come in at
/// (the rally point's, or `None` for home).
pub fn return_point(rally: &[[f64; 3]], from: [f64; 2]) -> ([f64; 2], Option<f64>) {
    let d2 = |q: [f64; 2]| (q[0] - from[0]).powi(2) + (q[1] - from[1]).powi(2);
    let mut best = ([0.0, 0.0], None, d2([0.0, 0.0]));
    for r in rally {
        let q = [r[0], r[1]];
        let d = d2(q);
        if d < best.2 {
            best = (q, Some(r[2]), d);
        }
    }
    (best.0, best.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_circles_and_the_nearest_rally_point() {
        let square = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        assert!(in_polygon(&square, [5.0, 5.0]));
        assert!(!in_polygon(&square, [15.0, 5.0]));
        let s = Shapes {
            inclusion_polygons: vec![square.clone()],
            exclusion_circles: vec![([5.0, 5.0], 1.0)],
            ..Shapes::default()
        };
        assert!(s.admits([2.0, 2.0]));
        assert!(!s.admits([5.0, 5.5]), "inside the exclusion circle");
        assert!(!s.admits([-1.0, 2.0]), "outside the inclusion polygon");
        assert!(Shapes::default().admits([1e6, 1e6]) && Shapes::default().is_empty());
        let rally = [[50.0, 0.0, 15.0], [-80.0, 0.0, 20.0]];
        assert_eq!(return_point(&rally, [45.0, 3.0]), ([50.0, 0.0], Some(15.0)));
        assert_eq!(
            return_point(&rally, [5.0, 0.0]),
            ([0.0, 0.0], None),
            "home is nearer"
        );
        assert_eq!(return_point(&[], [500.0, 0.0]), ([0.0, 0.0], None));
    }
}
