//! The 3D clutch of a run recording: drum, hub, shoes and springs once, then each frame's
//! swing, drum rotation, force arrows, contact pressure and temperature colours.

use rerun::{
    Angle, Arrows3D, Color, LineStrips3D, Mesh3D, Points3D, RotationAxisAngle, TimeColumn,
    Transform3D,
};

use super::geometry::{self, ClutchDrawing, P2};
use super::logger::{Logger, RecordingPlan};
use super::palette::{self, heat_color, pressure_color};
use super::paths as p;
use crate::physics::{Configuration, k_to_c};
use crate::sim::Frame;
use crate::units::pa_to_mpa;

fn v3(p: P2, z: f64) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, z as f32]
}

impl Logger {
    pub(super) fn log_static_clutch(&self) -> anyhow::Result<()> {
        let rec = &self.rec;
        let d = &self.plan.drawing;
        let w = d.width;
        rec.log_static(
            self.at(p::CLUTCH),
            &rerun::ViewCoordinates::RIGHT_HAND_Y_UP(),
        )?;
        // Drum: its rim edges as lines, so the shoes inside stay visible.
        let rim: Vec<Vec<[f32; 3]>> = [
            (d.drum_radius, -w / 2.0 - 3.0),
            (d.drum_radius, w / 2.0 + 3.0),
            (d.drum_radius + 5.0, w / 2.0 + 3.0),
            (d.drum_radius + 5.0, -w / 2.0 - 3.0),
        ]
        .iter()
        .map(|&(r, z)| {
            geometry::circle(r, 120)
                .into_iter()
                .map(|q| v3(q, z))
                .collect()
        })
        .collect();
        // With thermal nodes the drum's and the linings' colours follow their temperatures,
        // logged on the timeline (a static colour would hide them).
        let heat = self.plan.thermal.is_some();
        let rim = LineStrips3D::new(rim).with_radii([0.35]);
        rec.log_static(
            self.at(p::DRUM),
            &if heat {
                rim
            } else {
                rim.with_colors([palette::DRUM])
            },
        )?;
        let ticks: Vec<Vec<[f32; 3]>> = (0..24)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 24.0;
                let (c, s) = (a.cos(), a.sin());
                let r0 = d.drum_radius + 5.0;
                let len = if k % 6 == 0 { 9.0 } else { 4.0 };
                vec![
                    v3([r0 * c, r0 * s], w / 2.0 + 3.0),
                    v3([(r0 + len) * c, (r0 + len) * s], w / 2.0 + 3.0),
                ]
            })
            .collect();
        rec.log_static(
            self.at(p::DRUM_TICKS),
            &LineStrips3D::new(ticks)
                .with_radii([0.6])
                .with_colors([Color::from_rgb(60, 60, 70)]),
        )?;
        // Hub with pins.
        let hub_inner = geometry::circle(12.0 * d.unit(), 48);
        let hub_outer = geometry::circle(d.pin_radius - 7.0 * d.unit(), 48);
        let (pos, tri) = geometry::extrude_band(&hub_inner, &hub_outer, w * 0.6);
        rec.log_static(
            self.at(p::HUB),
            &Mesh3D::new(pos)
                .with_triangle_indices(tri)
                .with_albedo_factor(palette::STEEL),
        )?;
        rec.log_static(
            format!("{}/pins", self.at(p::HUB)).as_str(),
            &Points3D::new((0..d.shoes).map(|i| v3(d.pin(i), w / 2.0 + 1.0)))
                .with_radii([3.0 * d.unit() as f32])
                .with_colors([Color::from_rgb(30, 30, 35)]),
        )?;
        // The styles of what moves: its rows carry only what changes (`ClutchRows`).
        rec.log_static(
            self.at(p::SPRINGS),
            &LineStrips3D::update_fields()
                .with_radii([0.5])
                .with_colors([Color::from_rgb(40, 110, 200)]),
        )?;
        for (path, color) in [
            (p::FORCE_CENTRIFUGAL, Color::from_rgb(31, 119, 180)),
            (p::FORCE_NORMAL, Color::from_rgb(120, 120, 120)),
            (p::FORCE_FRICTION, Color::from(palette::CLUTCH)),
        ] {
            rec.log_static(
                self.at(path),
                &Arrows3D::update_fields()
                    .with_radii([0.8])
                    .with_colors([color]),
            )?;
        }
        rec.log_static(
            self.at(p::CONTACT),
            &LineStrips3D::update_fields().with_radii([1.4]),
        )?;
        // Shoes: body and lining meshes in each shoe's own frame (origin at its pin).
        let (inner, outer) = geometry::outline_to_band(&d.body_outline());
        let (body_pos, body_tri) = geometry::extrude_band(&inner, &outer, w);
        let (l_in, l_out) = d.lining_band();
        let (lin_pos, lin_tri) = geometry::extrude_band(&l_in, &l_out, w);
        for i in 0..d.shoes {
            let base = format!("{}{}", self.at(p::SHOE_PREFIX), i);
            rec.log_static(
                format!("{base}/body").as_str(),
                &Mesh3D::new(body_pos.clone())
                    .with_triangle_indices(body_tri.clone())
                    .with_albedo_factor(palette::STEEL),
            )?;
            let lining = Mesh3D::new(lin_pos.clone()).with_triangle_indices(lin_tri.clone());
            rec.log_static(
                format!("{base}/lining").as_str(),
                &if heat {
                    lining
                } else {
                    lining.with_albedo_factor(palette::LINING)
                },
            )?;
        }
        Ok(())
    }

    /// Colours the drum and the linings by their temperatures, when they change.
    pub(super) fn log_heat_colors(&mut self, f: &Frame) -> anyhow::Result<()> {
        let (Some(th), Some((ambient, max))) = (f.thermal, self.plan.thermal) else {
            return Ok(());
        };
        let (td, tl) = (k_to_c(th.drum_temperature), k_to_c(th.lining_temperature));
        let drum = heat_color([150, 160, 175], td, ambient, max);
        let lining = heat_color([90, 60, 40], tl, ambient, max);
        let labels = (td.round() as i64, tl.round() as i64);
        if self.last_heat_labels != Some(labels) {
            self.last_heat_labels = Some(labels);
            // Labels below the drum, left and right, clear of the force labels (which sit on
            // the shoes, one force per shoe).
            let d = &self.plan.drawing;
            let z = d.width / 2.0 + 3.0;
            let (x, y) = (0.7 * d.drum_radius, -d.drum_radius - 16.0);
            self.rec.log(
                self.at(p::CLUTCH_LABEL),
                &Points3D::new([v3([-x, y], z), v3([x, y], z)])
                    .with_radii([0.5])
                    .with_colors([drum, lining])
                    .with_labels([
                        format!("drum {} °C", labels.0),
                        format!("shoes {} °C", labels.1),
                    ]),
            )?;
        }
        if self.last_heat_colors == Some((drum, lining)) {
            return Ok(());
        }
        self.last_heat_colors = Some((drum, lining));
        let rec = &self.rec;
        rec.log(
            self.at(p::DRUM),
            &LineStrips3D::update_fields().with_colors([drum]),
        )?;
        for i in 0..self.plan.drawing.shoes {
            rec.log(
                format!("{}{}/lining", self.at(p::SHOE_PREFIX), i).as_str(),
                &Mesh3D::update_fields().with_albedo_factor(lining.0),
            )?;
        }
        Ok(())
    }

    /// Buffers the frame's row of the 3D clutch. A frame that shows an event's state carries
    /// the `event` timeline too, so it goes to rows of its own.
    pub(super) fn push_clutch(&mut self, f: &Frame) {
        let phi = f.shoe.swing_angle * self.plan.swing_exaggeration;
        let rows = match f.event {
            Some(e) => {
                self.event_rows.events.push(e as i64);
                &mut self.event_rows
            }
            None => &mut self.clutch_rows,
        };
        rows.times.push(f.t);
        rows.steps.push(f.index as i64);
        rows.push_pose(&self.plan.drawing, f, phi);
        rows.push_forces(&self.plan, f, phi);
    }

    /// Sends the buffered rows of the 3D clutch as columns.
    pub(super) fn flush_clutch(&mut self) -> anyhow::Result<()> {
        for rows in [
            std::mem::take(&mut self.clutch_rows),
            std::mem::take(&mut self.event_rows),
        ] {
            self.send_clutch(rows)?;
        }
        Ok(())
    }

    /// Sends rows of the 3D clutch as columns, on the `event` timeline too when they have it.
    fn send_clutch(&self, rows: ClutchRows) -> anyhow::Result<()> {
        if rows.times.is_empty() {
            return Ok(());
        }
        let rec = &self.rec;
        let mut times = vec![
            TimeColumn::new_duration_secs(p::TIMELINE_TIME, rows.times.iter().copied()),
            TimeColumn::new_sequence(p::TIMELINE_STEP, rows.steps.iter().copied()),
        ];
        if !rows.events.is_empty() {
            debug_assert_eq!(rows.events.len(), rows.times.len());
            times.push(TimeColumn::new_sequence(p::TIMELINE_EVENT, rows.events));
        }
        let axis = |a: &f32| RotationAxisAngle::new([0.0, 0.0, 1.0], Angle::from_radians(*a));
        if !self.plan.carrier_frame {
            rec.send_columns(
                self.at(p::CLUTCH),
                times.clone(),
                Transform3D::update_fields()
                    .with_many_rotation_axis_angle(rows.carrier.iter().map(axis))
                    .columns_of_unit_batches()?,
            )?;
        }
        rec.send_columns(
            self.at(p::DRUM),
            times.clone(),
            Transform3D::update_fields()
                .with_many_rotation_axis_angle(rows.drum.iter().map(axis))
                .columns_of_unit_batches()?,
        )?;
        let d = &self.plan.drawing;
        for (i, shoe) in rows.shoes.iter().enumerate() {
            let pin = v3(d.pin(i), 0.0);
            rec.send_columns(
                format!("{}{}", self.at(p::SHOE_PREFIX), i).as_str(),
                times.clone(),
                Transform3D::update_fields()
                    .with_many_translation(shoe.iter().map(|_| pin))
                    .with_many_rotation_axis_angle(shoe.iter().map(axis))
                    .columns_of_unit_batches()?,
            )?;
        }
        let n = rows.times.len();
        rec.send_columns(
            self.at(p::SPRINGS),
            times.clone(),
            LineStrips3D::update_fields()
                .with_strips(rows.springs)
                .columns(std::iter::repeat_n(d.shoes, n))?,
        )?;
        let [centrifugal, normal, friction] = rows.arrows;
        for (path, a) in [
            (p::FORCE_CENTRIFUGAL, centrifugal),
            (p::FORCE_NORMAL, normal),
            (p::FORCE_FRICTION, friction),
        ] {
            rec.send_columns(
                self.at(path),
                times.clone(),
                Arrows3D::update_fields()
                    .with_vectors(a.vectors)
                    .with_origins(a.origins)
                    .with_labels(a.labels)
                    .columns(a.lengths)?,
            )?;
        }
        let c = rows.contact;
        rec.send_columns(
            self.at(p::CONTACT),
            times,
            LineStrips3D::update_fields()
                .with_strips(c.strips)
                .with_colors(c.colors)
                .with_labels(c.labels)
                .columns(c.lengths)?,
        )?;
        Ok(())
    }
}

/// The 3D clutch's rows not yet sent: per frame the carrier's and the drum's rotation, each
/// shoe's swing, the springs, the force arrows and the contact arcs. Sent as columns like the
/// plots, one call per entity and flush: logged row by row they took nine tenths of a WMTC
/// recording's time. Their radii and colours never change and are logged once, static.
#[derive(Debug, Default)]
pub(super) struct ClutchRows {
    times: Vec<f64>,
    steps: Vec<i64>,
    /// The event each row shows: empty, or one per row.
    events: Vec<i64>,
    carrier: Vec<f32>,
    drum: Vec<f32>,
    /// Per shoe, its rotation about its pin in each row, rad.
    shoes: Vec<Vec<f32>>,
    /// One strip per shoe and row.
    springs: Vec<Vec<[f32; 3]>>,
    /// Centrifugal, drum normal and drum friction forces.
    arrows: [ArrowRows; 3],
    contact: ArcRows,
}

impl ClutchRows {
    /// Where the parts are: the carrier (in the ground frame), the drum, the shoes about their
    /// pins, the springs between them.
    fn push_pose(&mut self, d: &ClutchDrawing, f: &Frame, phi: f64) {
        let z_top = d.width / 2.0;
        let turn = |a: f64| a.rem_euclid(std::f64::consts::TAU) as f32;
        // The drum turns at the slip angle relative to the carrier; in the ground frame the whole
        // carrier assembly turns as well.
        self.carrier.push(turn(f.carrier_angle));
        self.drum.push(turn(f.drum_angle - f.carrier_angle));
        self.shoes.resize_with(d.shoes, Vec::new);
        for (i, shoe) in self.shoes.iter_mut().enumerate() {
            shoe.push((d.pin_angle(i) - phi) as f32);
        }
        self.springs.extend((0..d.shoes).map(|i| {
            let (s1, s2) = d.spring_anchors(i, phi);
            ClutchDrawing::spring_coil(s1, s2, 7, 2.2 * d.unit())
                .into_iter()
                .map(|q| v3(q, z_top * 0.5))
                .collect::<Vec<_>>()
        }));
    }

    /// The forces on the shoes and the drum pressure along the contact arcs.
    fn push_forces(&mut self, plan: &RecordingPlan, f: &Frame, phi: f64) {
        let d = &plan.drawing;
        let [centrifugal, normal, friction] = &mut self.arrows;
        let z_top = d.width / 2.0;
        // Forces: arrow lengths saturate at 40 mm, the label carries the value.
        let reference = plan.force_reference.max(1e-9);
        let arrow_len = |force: f64| 40.0 * force / (force + reference);
        // No arrow (and no "centrifugal 0 N" over the springs) while the carrier stands.
        let arrows = if f.shoe.centrifugal_force >= 0.5 {
            d.shoes
        } else {
            0
        };
        for i in 0..arrows {
            let cm = d.centre_of_mass(i, phi);
            let rn = cm[0].hypot(cm[1]).max(1e-9);
            let l = arrow_len(f.shoe.centrifugal_force);
            centrifugal.origins.push(v3(cm, z_top + 2.0));
            centrifugal
                .vectors
                .push([(cm[0] / rn * l) as f32, (cm[1] / rn * l) as f32, 0.0]);
        }
        centrifugal.end_row(0, format!("centrifugal {:.0} N", f.shoe.centrifugal_force));
        // Friction on a shoe follows the torque on the carrier: −τ_c (A) or +τ_c (B).
        let carrier_torque = match plan.config {
            Configuration::A => -f.clutch_torque,
            Configuration::B => f.clutch_torque,
        };
        let contact = &mut self.contact;
        let arcs_before = contact.strips.len();
        if f.shoe.on_drum {
            for i in 0..d.shoes {
                let (mid, n) = d.lining_mid(i, phi);
                let ln = arrow_len(f.shoe.normal_force);
                normal
                    .origins
                    .push(v3([mid[0] + n[0] * ln, mid[1] + n[1] * ln], z_top + 2.0));
                normal
                    .vectors
                    .push([(-n[0] * ln) as f32, (-n[1] * ln) as f32, 0.0]);
                let lf = arrow_len(f.shoe.friction_force) * carrier_torque.signum();
                let tangent = [-n[1], n[0]];
                friction.origins.push(v3(mid, z_top + 2.0));
                friction
                    .vectors
                    .push([(tangent[0] * lf) as f32, (tangent[1] * lf) as f32, 0.0]);
                let arc = d.contact_arc(i, phi, 16);
                for w in arc.windows(2) {
                    contact
                        .strips
                        .push(vec![v3(w[0].0, z_top + 0.5), v3(w[1].0, z_top + 0.5)]);
                    let p_local = f.shoe.peak_pressure * 0.5 * (w[0].1 + w[1].1);
                    contact
                        .colors
                        .push(pressure_color(p_local / plan.pressure_reference.max(1.0)));
                }
            }
        }
        normal.end_row(1, format!("normal {:.0} N", f.shoe.normal_force));
        friction.end_row(2, format!("friction {:.0} N", f.shoe.friction_force));
        let n_arcs = contact.strips.len() - arcs_before;
        // On the middle of shoe 0's arc (its 17 points make 16 segments).
        contact.labels.extend(if f.shoe.on_drum {
            label_on(
                n_arcs,
                7,
                format!("p_a = {:.2} MPa", pa_to_mpa(f.shoe.peak_pressure)),
            )
        } else {
            Vec::new()
        });
        contact.lengths.push(n_arcs);
    }
}

/// Rows of one batch of force arrows: every row's arrows, and how many each row has.
#[derive(Debug, Default)]
struct ArrowRows {
    origins: Vec<[f32; 3]>,
    vectors: Vec<[f32; 3]>,
    labels: Vec<String>,
    lengths: Vec<usize>,
}

impl ArrowRows {
    /// Closes a row whose arrows were pushed, labelled on shoe `k` only: each force on its own
    /// shoe, so the three labels never fall on each other.
    fn end_row(&mut self, k: usize, label: String) {
        let n = self.vectors.len() - self.lengths.iter().sum::<usize>();
        self.labels.extend(label_on(n, k, label));
        self.lengths.push(n);
    }
}

/// Rows of the contact arcs: segments coloured by the local pressure, labelled once.
#[derive(Debug, Default)]
struct ArcRows {
    strips: Vec<Vec<[f32; 3]>>,
    colors: Vec<Color>,
    labels: Vec<String>,
    lengths: Vec<usize>,
}

/// A label on instance `k` of `n` only (the last when there are fewer), so a batch of arrows
/// carries one label.
fn label_on(n: usize, k: usize, label: String) -> Vec<String> {
    let mut v = vec![String::new(); n];
    if let Some(one) = v.get_mut(k.min(n.saturating_sub(1))) {
        *one = label;
    }
    v
}
