//! The clutch drawn to scale, in millimetres, in the frame of the rotating shoe carrier.
//!
//! Pure geometry from the clutch's dimensions: shoe bodies, linings, pins, drum and the spring
//! anchors of the linkage (physics.md §1–2). Shoe i's pin A_i sits at angle 2πi/n; its lining spans
//! θ1…θ2 counter-clockwise from O→A_i, toward the next pin B = A_{i+1}; the shoe swings out by
//! turning clockwise about its pin. Nothing here knows about Rerun.

use crate::units::m_to_mm;
use std::f64::consts::PI;

use crate::physics::Clutch;

/// A 2D point in the carrier plane, mm.
pub type P2 = [f64; 2];

fn rot(p: P2, angle: f64) -> P2 {
    let (s, c) = angle.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

fn add(a: P2, b: P2) -> P2 {
    [a[0] + b[0], a[1] + b[1]]
}

fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn polar(r: f64, angle: f64) -> P2 {
    [r * angle.cos(), r * angle.sin()]
}

/// The fixed dimensions of the drawing, mm and rad.
#[derive(Debug, Clone, PartialEq)]
pub struct ClutchDrawing {
    /// Number of shoes.
    pub shoes: usize,
    /// Pin radius a.
    pub pin_radius: f64,
    /// Drum inner radius r.
    pub drum_radius: f64,
    /// Lining width b (the depth of the drawing along the shaft).
    pub width: f64,
    /// Lining heel and toe angles θ1, θ2.
    pub lining: (f64, f64),
    /// Radius of the shoe body's outer face at rest (r − x_max).
    pub body_outer: f64,
    /// Radius of the lining face at rest (r − g).
    pub lining_outer: f64,
    /// Angle of the shoe's centre of mass from O→A.
    pub cm_angle: f64,
    /// Radius of the shoe's centre of mass.
    pub cm_radius: f64,
    /// Swing angle at contact φ_c.
    pub contact_rotation: f64,
    /// Angle of maximum pressure θa.
    pub max_pressure_angle: f64,
    linkage: Option<(f64, f64, f64, f64, f64, f64)>,
}

impl ClutchDrawing {
    /// The drawing of a clutch, at its geometry scale.
    pub fn new(clutch: &Clutch) -> Self {
        let p = clutch.params();
        let g = p.geo_scale;
        let a = m_to_mm(clutch.pin_radius());
        let r = m_to_mm(clutch.drum_radius());
        let cm_radius = m_to_mm(p.shoe_cm_radius * g);
        let c = m_to_mm(p.centrifugal_arm * g);
        // The clutch's own linkage (its lengths scaled where the correction says, γ on its
        // branch), in mm.
        let linkage = clutch.linkage().map(|l| {
            let mm = m_to_mm;
            (mm(l.l_a), mm(l.l_b), mm(l.ab), l.alpha, l.beta, l.gamma)
        });
        ClutchDrawing {
            shoes: p.shoes as usize,
            pin_radius: a,
            drum_radius: r,
            width: m_to_mm(clutch.lining_width()),
            lining: (p.lining_start, p.lining_end),
            body_outer: m_to_mm((p.drum_radius - p.body_clearance) * g),
            lining_outer: m_to_mm((p.drum_radius - p.lining_gap) * g),
            // The centrifugal force acts along O→centre of mass, and its arm about the pin is
            // c = a·sin ψ (the clutch refuses c > a).
            cm_angle: (c / a).clamp(-1.0, 1.0).asin(),
            cm_radius,
            contact_rotation: clutch.contact_rotation(),
            max_pressure_angle: clutch.max_pressure_angle(),
            linkage,
        }
    }

    /// Size of the drawing's cosmetic details (shoe web, hub, pins, spring coils) relative to
    /// the source's clutch (a = 46 mm), so a smaller or larger clutch keeps its proportions.
    pub fn unit(&self) -> f64 {
        self.pin_radius / 46.0
    }

    /// Angle of pin i from the x axis.
    pub fn pin_angle(&self, i: usize) -> f64 {
        2.0 * PI * i as f64 / self.shoes as f64
    }

    /// Position of pin i.
    pub fn pin(&self, i: usize) -> P2 {
        polar(self.pin_radius, self.pin_angle(i))
    }

    /// Moves a point of shoe i's rest drawing to where it is when the shoe has swung by φ.
    pub fn swing(&self, i: usize, point: P2, phi: f64) -> P2 {
        let pin = self.pin(i);
        add(pin, rot(sub(point, pin), -phi))
    }

    /// Outline of shoe 0's body at rest, relative to its pin, as a closed polygon: outer face on
    /// r − x_max from the pin to the toe, tapering inward to the pin boss.
    pub fn body_outline(&self) -> Vec<P2> {
        let (_, t2) = self.lining;
        let steps = 24;
        let u = self.unit();
        let inner_start = self.pin_radius - 6.0 * u;
        let inner_end = self.body_outer - 7.0 * u;
        let mut outer = Vec::new();
        let mut inner = Vec::new();
        for k in 0..=steps {
            let th = -0.12 + (t2 + 0.12) * k as f64 / steps as f64;
            let f = k as f64 / steps as f64;
            outer.push(polar(
                self.body_outer.min(self.pin_radius + (8.0 + f * 200.0) * u),
                th,
            ));
            inner.push(polar(inner_start + (inner_end - inner_start) * f, th));
        }
        inner.reverse();
        outer.extend(inner);
        outer.iter().map(|&p| sub(p, self.pin(0))).collect()
    }

    /// The lining of shoe 0 at rest, relative to its pin, as an arc band: (inner, outer) points
    /// from heel to toe.
    pub fn lining_band(&self) -> (Vec<P2>, Vec<P2>) {
        let (t1, t2) = self.lining;
        let steps = 24;
        let pin = self.pin(0);
        let arc = |radius: f64| -> Vec<P2> {
            (0..=steps)
                .map(|k| sub(polar(radius, t1 + (t2 - t1) * k as f64 / steps as f64), pin))
                .collect()
        };
        (arc(self.body_outer), arc(self.lining_outer))
    }

    /// Points along shoe i's lining face (on the drum when in contact), heel to toe, with the
    /// pressure shape sin θ / sin θa of each.
    pub fn contact_arc(&self, i: usize, phi: f64, steps: usize) -> Vec<(P2, f64)> {
        let (t1, t2) = self.lining;
        (0..=steps)
            .map(|k| {
                let th = t1 + (t2 - t1) * k as f64 / steps as f64;
                let rest = polar(self.lining_outer, th + self.pin_angle(i));
                (
                    self.swing(i, rest, phi),
                    th.sin() / self.max_pressure_angle.sin(),
                )
            })
            .collect()
    }

    /// The middle of shoe i's lining face and the outward unit normal there.
    pub fn lining_mid(&self, i: usize, phi: f64) -> (P2, P2) {
        let th = 0.5 * (self.lining.0 + self.lining.1) + self.pin_angle(i);
        let p = self.swing(i, polar(self.lining_outer, th), phi);
        (p, [th.cos(), th.sin()])
    }

    /// Shoe i's centre of mass.
    pub fn centre_of_mass(&self, i: usize, phi: f64) -> P2 {
        self.swing(
            i,
            polar(self.cm_radius, self.cm_angle + self.pin_angle(i)),
            phi,
        )
    }

    /// The spring of shoe i: its own anchor S1 (on shoe i) and the neighbour's anchor S2 (on shoe
    /// i+1's heel), both swung by φ. For a clutch without a known linkage, a chord between the
    /// shoes.
    pub fn spring_anchors(&self, i: usize, phi: f64) -> (P2, P2) {
        let a = self.pin(i);
        let b = self.pin((i + 1) % self.shoes);
        let ab = sub(b, a);
        let len = ab[0].hypot(ab[1]);
        let x = [ab[0] / len, ab[1] / len];
        // Outward normal of AB, away from the centre.
        let n = [x[1], -x[0]];
        let n = if n[0] * (a[0] + b[0]) + n[1] * (a[1] + b[1]) < 0.0 {
            [-n[0], -n[1]]
        } else {
            n
        };
        let at = |origin: P2, dist: f64, ang: f64| {
            add(
                origin,
                [
                    dist * (ang.cos() * x[0] + ang.sin() * n[0]),
                    dist * (ang.cos() * x[1] + ang.sin() * n[1]),
                ],
            )
        };
        match self.linkage {
            Some((la, lb, _, alpha, beta, gamma)) => {
                // The linkage formula's sense: +φ turns S1 about A and S2 about B from AB toward
                // the outward normal, the same sense as the drawing's swing.
                let s1 = at(a, la, beta + gamma + phi);
                let s2 = at(b, lb, PI - alpha + phi);
                (s1, s2)
            }
            None => (
                at(a, 0.6 * len, 0.35 + phi),
                at(b, 0.15 * len, PI - 0.6 + phi),
            ),
        }
    }

    /// A zigzag spring between two anchors, for drawing.
    pub fn spring_coil(s1: P2, s2: P2, coils: usize, amplitude: f64) -> Vec<P2> {
        let d = sub(s2, s1);
        let len = d[0].hypot(d[1]).max(1e-9);
        let (x, n) = ([d[0] / len, d[1] / len], [-d[1] / len, d[0] / len]);
        let lead = 0.15;
        let mut pts = vec![s1];
        let segments = coils * 2;
        for k in 0..=segments {
            let f = lead + (1.0 - 2.0 * lead) * k as f64 / segments as f64;
            let off = if k == 0 || k == segments {
                0.0
            } else if k % 2 == 1 {
                amplitude
            } else {
                -amplitude
            };
            pts.push([
                s1[0] + x[0] * f * len + n[0] * off,
                s1[1] + x[1] * f * len + n[1] * off,
            ]);
        }
        pts.push(s2);
        pts
    }
}

/// A flat polygon band (inner and outer edges of equal length) extruded to a prism of depth
/// `depth` along z: (positions, triangles).
pub fn extrude_band(inner: &[P2], outer: &[P2], depth: f64) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let n = inner.len().min(outer.len());
    let z = [-(depth / 2.0) as f32, (depth / 2.0) as f32];
    let mut pos = Vec::with_capacity(4 * n);
    for &zz in &z {
        for k in 0..n {
            pos.push([inner[k][0] as f32, inner[k][1] as f32, zz]);
            pos.push([outer[k][0] as f32, outer[k][1] as f32, zz]);
        }
    }
    let idx = |layer: usize, k: usize, side: usize| (layer * 2 * n + 2 * k + side) as u32;
    let mut tri = Vec::new();
    for k in 0..n - 1 {
        for layer in 0..2 {
            tri.push([idx(layer, k, 0), idx(layer, k, 1), idx(layer, k + 1, 1)]);
            tri.push([idx(layer, k, 0), idx(layer, k + 1, 1), idx(layer, k + 1, 0)]);
        }
        for side in 0..2 {
            tri.push([idx(0, k, side), idx(1, k, side), idx(1, k + 1, side)]);
            tri.push([idx(0, k, side), idx(1, k + 1, side), idx(0, k + 1, side)]);
        }
    }
    for &k in &[0, n - 1] {
        tri.push([idx(0, k, 0), idx(0, k, 1), idx(1, k, 1)]);
        tri.push([idx(0, k, 0), idx(1, k, 1), idx(1, k, 0)]);
    }
    (pos, tri)
}

/// A closed outline split into a band for [`extrude_band`]: first half forward, second half
/// reversed.
pub fn outline_to_band(outline: &[P2]) -> (Vec<P2>, Vec<P2>) {
    let half = outline.len() / 2;
    let outer = outline[..half].to_vec();
    let mut inner = outline[half..].to_vec();
    inner.reverse();
    (inner, outer)
}

/// Points of a circle of radius r around the origin.
pub fn circle(r: f64, steps: usize) -> Vec<P2> {
    (0..=steps)
        .map(|k| polar(r, 2.0 * PI * k as f64 / steps as f64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::ClutchParams;
    use crate::physics::clutch::{Linkage, SpringExtension};

    /// The paper's clutch; its linkage scaled with a 1.5 geometry scale (the drawing once
    /// used the unscaled lengths); a linkage whose angle at the pin is obtuse (L_B = 95,
    /// |A S2| = 30, L0 = 25 mm); a toe at 40°, where the toe's angle at the pin is obtuse.
    fn clutches() -> Vec<(&'static str, Clutch)> {
        let mut scaled = ClutchParams::paper();
        scaled.geo_scale = 1.5;
        scaled.corrections.scaled_linkage = true;
        let obtuse = ClutchParams {
            spring_extension: SpringExtension::Linkage(Linkage {
                neighbour_anchor: 95e-3,
                pin_to_neighbour_anchor: 30e-3,
                rest_length: 25e-3,
                ..Linkage::paper()
            }),
            ..ClutchParams::paper()
        };
        let toe_40 = ClutchParams {
            lining_start: 10f64.to_radians(),
            lining_end: 40f64.to_radians(),
            ..ClutchParams::paper()
        };
        [
            ("paper", ClutchParams::paper()),
            ("scaled linkage", scaled),
            ("obtuse linkage", obtuse),
            ("40° toe", toe_40),
        ]
        .into_iter()
        .map(|(name, p)| {
            (
                name,
                Clutch::new(p).unwrap_or_else(|e| panic!("{name}: {e}")),
            )
        })
        .collect()
    }

    #[test]
    fn spring_drawing_matches_the_linkage_formula() {
        for (name, clutch) in clutches() {
            let d = ClutchDrawing::new(&clutch);
            for phi in [0.0, clutch.contact_rotation()] {
                let (s1, s2) = d.spring_anchors(0, phi);
                let len = (s2[0] - s1[0]).hypot(s2[1] - s1[1]);
                let want = m_to_mm(clutch.spring_length(phi));
                assert!(
                    (len - want).abs() < 1e-9,
                    "{name}, φ = {phi}: {len} mm, not {want}"
                );
            }
        }
    }

    /// The drawn centre of mass sits where the centrifugal force's line, from O through it,
    /// passes the pin at the arm c: 39.516 mm for the source's shoe (it was drawn at 38.9 mm).
    #[test]
    fn the_centre_of_mass_is_drawn_at_the_centrifugal_arm_from_the_pin() {
        for (name, clutch) in clutches() {
            let d = ClutchDrawing::new(&clutch);
            let cm = d.centre_of_mass(0, 0.0);
            let pin = polar(d.pin_radius, d.pin_angle(0));
            // |pin × cm|/|cm|: the distance from the pin to the line O→cm.
            let arm = (pin[0] * cm[1] - pin[1] * cm[0]).abs() / cm[0].hypot(cm[1]);
            let c = 39.516 * clutch.params().geo_scale;
            assert!((arm - c).abs() < 1e-9, "{name}: {arm} mm, not {c}");
            assert!((cm[0].hypot(cm[1]) - d.cm_radius).abs() < 1e-9, "{name}");
        }
    }

    #[test]
    fn swinging_moves_the_toe_onto_the_drum() {
        for (name, clutch) in clutches() {
            let d = ClutchDrawing::new(&clutch);
            let toe = polar(d.body_outer, d.lining.1);
            let moved = d.swing(0, toe, clutch.contact_rotation());
            let r = moved[0].hypot(moved[1]);
            // The toe point rises by the lining gap g = 0.5 mm (scaled) at contact.
            let gap = 0.5 * clutch.params().geo_scale;
            assert!((r - (d.body_outer + gap)).abs() < 1e-6, "{name}: {r}");
        }
    }
}
