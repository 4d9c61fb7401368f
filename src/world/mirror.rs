//! Mirror images of worlds, for generalisation tests: a controller evolved to follow the
//! right-hand wall of a world meets, in the world's mirror image, the layout a left-hand
//! wall follower would have seen. Whether it still explores tells a strategy that uses the
//! walls from one that learnt the layout.

use super::{KsimObject, Origin, Point, World};

/// What [`World::mirrored`] appends to a world's name (and takes off again).
pub const MIRRORED_SUFFIX: &str = " (mirrored)";

impl World {
    /// The mirror image of the world in the vertical line through the arena's centre:
    /// `x -> width_mm - x` for every obstacle, light, start and zone (and the object list of a
    /// KSim world); y, sizes and the arena stay.
    ///
    /// Headings turn from θ to 180° − θ, written in `[0, 360)` degrees (east and west swap,
    /// north and south stay); box and KSim object rotations change sign. The name gets
    /// [`MIRRORED_SUFFIX`], or loses it if it has it, so mirroring twice gives back the world:
    /// to the last bit for coordinates that `width_mm - x` does not round (whole millimetres,
    /// halves, ...), else to within a rounding of `width_mm - x` (about 1e-13 mm for a
    /// metre-wide arena); headings outside `[0, 360)` come back normalised into it.
    pub fn mirrored(&self) -> World {
        let width_mm = self.arena.width_mm;
        let flip = |p: Point| Point::new(width_mm - p.x_mm, p.y_mm);
        let mut w = self.clone();
        w.name = self.name.as_ref().map(|n| match n.strip_suffix(MIRRORED_SUFFIX) {
            Some(original) => original.to_string(),
            None => format!("{n}{MIRRORED_SUFFIX}"),
        });
        for wall in &mut w.walls {
            (wall.a, wall.b) = (flip(wall.a), flip(wall.b));
        }
        for b in &mut w.boxes {
            b.center = flip(b.center);
            b.angle_deg = negated_deg(b.angle_deg);
        }
        for c in &mut w.cylinders {
            c.center = flip(c.center);
        }
        for l in &mut w.lights {
            l.position = flip(l.position);
        }
        for s in &mut w.starts {
            s.position = flip(s.position);
            s.heading_deg = mirrored_heading_deg(s.heading_deg);
        }
        for z in &mut w.zones {
            z.center = flip(z.center);
        }
        if let Origin::Ksim { objects } = &mut w.origin {
            for KsimObject { center, angle_deg, .. } in objects {
                *center = flip(*center);
                *angle_deg = negated_deg(*angle_deg);
            }
        }
        w
    }
}

/// A rotation's mirror image, −θ, without a negative zero (which would be written `-0`).
fn negated_deg(angle_deg: f64) -> f64 {
    0.0 - angle_deg
}

/// A heading's mirror image in a vertical line, 180° − θ, in `[0, 360)` degrees.
fn mirrored_heading_deg(heading_deg: f64) -> f64 {
    let h = (180.0 - heading_deg).rem_euclid(360.0);
    // rem_euclid rounds a tiny negative angle up to 360 itself; and no negative zero.
    if h >= 360.0 { 0.0 } else { h + 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{BoxObstacle, Cylinder, KsimObjectKind, Light, Start, Wall, Zone};

    fn sample() -> World {
        let mut w = World::empty(1000.0, 600.0);
        w.name = Some("Sample".into());
        w.walls.push(Wall { a: Point::new(0.0, 300.0), b: Point::new(400.0, 300.0), thickness_mm: 12.0 });
        w.boxes.push(BoxObstacle {
            center: Point::new(700.0, 100.0),
            width_mm: 80.0,
            height_mm: 40.0,
            angle_deg: 30.0,
        });
        w.cylinders.push(Cylinder { center: Point::new(100.0, 500.0), radius_mm: 25.0 });
        w.lights.push(Light { position: Point::new(250.5, 10.0), intensity: 2.0 });
        for (x, heading_deg) in [(100.0, 0.0), (200.0, 90.0), (300.0, 180.0), (400.0, 270.0), (500.0, 45.0)] {
            w.starts.push(Start { position: Point::new(x, 200.0), heading_deg });
        }
        w.zones.push(Zone { center: Point::new(900.0, 550.0), radius_mm: 55.0 });
        w
    }

    #[test]
    fn everything_moves_to_its_mirror_place() {
        let m = sample().mirrored();
        assert_eq!(m.name.as_deref(), Some("Sample (mirrored)"));
        assert_eq!(m.arena, sample().arena);
        assert_eq!((m.walls[0].a, m.walls[0].b), (Point::new(1000.0, 300.0), Point::new(600.0, 300.0)));
        assert_eq!(m.walls[0].thickness_mm, 12.0);
        assert_eq!((m.boxes[0].center, m.boxes[0].angle_deg), (Point::new(300.0, 100.0), -30.0));
        assert_eq!(m.cylinders[0].center, Point::new(900.0, 500.0));
        assert_eq!((m.lights[0].position, m.lights[0].intensity), (Point::new(749.5, 10.0), 2.0));
        assert_eq!(m.zones[0].center, Point::new(100.0, 550.0));
        let starts: Vec<(f64, f64)> = m.starts.iter().map(|s| (s.position.x_mm, s.heading_deg)).collect();
        assert_eq!(starts, [(900.0, 180.0), (800.0, 90.0), (700.0, 0.0), (600.0, 270.0), (500.0, 135.0)]);
    }

    #[test]
    fn mirroring_twice_is_the_identity() {
        assert_eq!(sample().mirrored().mirrored(), sample());
        let mut unnamed = sample();
        unnamed.name = None;
        assert_eq!(unnamed.mirrored().name, None);
        assert_eq!(unnamed.mirrored().mirrored(), unnamed);
        let mut ksim = sample();
        ksim.origin = Origin::Ksim {
            objects: vec![KsimObject { kind: KsimObjectKind::Brick, center: Point::new(10.0, 20.0), angle_deg: 15.0 }],
        };
        let Origin::Ksim { objects } = ksim.mirrored().origin else { panic!("still a KSim world") };
        assert_eq!((objects[0].center, objects[0].angle_deg), (Point::new(990.0, 20.0), -15.0));
        assert_eq!(ksim.mirrored().mirrored(), ksim);
        // A coordinate that width - x rounds comes back to within that rounding.
        let mut decimal = sample();
        decimal.starts[0].position.x_mm = 0.1;
        let back = decimal.mirrored().mirrored().starts[0].position.x_mm;
        assert!((back - 0.1).abs() < 1e-12, "{back}");
    }

    #[test]
    fn headings_stay_in_range_without_negative_zero() {
        for (h, m) in [(0.0, 180.0), (180.0, 0.0), (-90.0, 270.0), (450.0, 90.0), (360.0, 180.0), (1e-20, 180.0)] {
            let got = mirrored_heading_deg(h);
            assert_eq!(got, m, "{h}");
            assert!(got.is_sign_positive(), "{h}");
        }
        // Just above 180: 180 - h is a tiny negative, which rem_euclid alone rounds up to 360.
        let above = f64::from_bits(180f64.to_bits() + 1);
        assert!((0.0..360.0).contains(&mirrored_heading_deg(above)), "{}", mirrored_heading_deg(above));
        assert!(negated_deg(0.0).is_sign_positive());
    }
}
