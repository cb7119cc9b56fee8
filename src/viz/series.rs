//! The plotted time series of a run recording, one table: each entry is a series' plot and
//! leaf (its entity path), its legend, unit and colour, when a run has it, and how its value
//! is read off a frame. Adding a series is adding an entry; nothing else lists them.
//!
//! Rows are buffered and sent as columns ([`SeriesBuffer::flush`]): one call per series and
//! flush instead of one per row.

use rerun::{RecordingStream, Rgba32, Scalars, SeriesLines, TimeColumn};

use super::logger::prefixed;
use super::output::PlotRange;
use super::palette;
use super::paths as p;
use crate::physics::k_to_c;
use crate::sim::Frame;
use crate::units::{m_s_to_km_h, pa_to_mpa, rad_s_to_rpm, rad_to_deg, w_to_kw};

/// Which runs have a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum When {
    /// Every run.
    Always,
    /// Drive cycles (a rider follows a trace).
    Cycle,
    /// Runs with thermal nodes.
    Thermal,
    /// Runs with a vehicle (a scooter launch or a drive cycle).
    Vehicle,
}

/// What a series' value may depend on beyond the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesContext {
    /// n2, to refer the output load to shaft 2.
    pub second_ratio: f64,
    /// The lining's rated maximum, °C (a constant series drawn as a line).
    pub lining_max_c: f64,
    /// The vehicle's speed per rad/s of the driven shaft, m (NaN without a vehicle).
    pub speed_per_driven: f64,
}

/// One plotted series.
#[derive(Clone, Copy)]
pub struct SeriesDef {
    /// The plot it belongs to (a view's origin, [`super::paths`]).
    pub plot: &'static str,
    /// Its leaf under the plot.
    pub leaf: &'static str,
    /// The legend.
    pub name: &'static str,
    /// The unit of its values.
    pub unit: &'static str,
    /// Its colour in every view.
    pub color: Rgba32,
    /// Which runs have it.
    pub when: When,
    /// Its value at a frame, in `unit`.
    pub value: fn(&Frame, &SeriesContext) -> f64,
}

impl SeriesDef {
    /// The series' entity path without a run's prefix: `plots/speed_rpm/input`.
    pub fn path(&self) -> String {
        format!("{}/{}", self.plot, self.leaf)
    }
}

macro_rules! series {
    ($plot:expr, $leaf:literal, $name:literal, $unit:literal, $color:expr, $when:ident,
     |$f:ident, $c:ident| $value:expr) => {
        SeriesDef {
            plot: $plot,
            leaf: $leaf,
            name: $name,
            unit: $unit,
            color: $color,
            when: When::$when,
            value: {
                #[allow(unused_variables)]
                fn value($f: &Frame, $c: &SeriesContext) -> f64 {
                    $value
                }
                value
            },
        }
    };
}

/// Every time series of a run recording, in the order they are logged.
pub const SERIES: &[SeriesDef] = &[
    series!(
        p::PLOT_SPEED,
        "input",
        "input ω1 (rpm)",
        "rpm",
        palette::INPUT,
        Always,
        |f, c| rad_s_to_rpm(f.input.speed)
    ),
    series!(
        p::PLOT_SPEED,
        "driven",
        "driven ω2 (rpm)",
        "rpm",
        palette::DRIVEN,
        Always,
        |f, c| rad_s_to_rpm(f.driven.speed)
    ),
    series!(
        p::PLOT_SPEED,
        "output",
        "output ω2/n2 (rpm)",
        "rpm",
        palette::OUTPUT,
        Always,
        |f, c| rad_s_to_rpm(f.output_speed)
    ),
    series!(
        p::PLOT_ACCEL,
        "input",
        "input α1 (rad/s²)",
        "rad/s²",
        palette::INPUT,
        Always,
        |f, c| f.input.acceleration
    ),
    series!(
        p::PLOT_ACCEL,
        "driven",
        "driven α2 (rad/s²)",
        "rad/s²",
        palette::DRIVEN,
        Always,
        |f, c| f.driven.acceleration
    ),
    series!(
        p::PLOT_TORQUE,
        "input",
        "input T_in (N·m)",
        "N·m",
        palette::INPUT,
        Always,
        |f, c| f.input_torque
    ),
    series!(
        p::PLOT_TORQUE,
        "load",
        "load T_out/n2 (N·m)",
        "N·m",
        palette::LOAD,
        Always,
        |f, c| f.load_torque / c.second_ratio
    ),
    series!(
        p::PLOT_TORQUE,
        "clutch",
        "clutch τ_c (N·m)",
        "N·m",
        palette::CLUTCH,
        Always,
        |f, c| f.clutch_torque
    ),
    series!(
        p::PLOT_TORQUE,
        "static_capacity",
        "capacity T_s (N·m)",
        "N·m",
        palette::CAPACITY,
        Always,
        |f, c| f.static_capacity
    ),
    series!(
        p::PLOT_TORQUE,
        "one_way_clutch",
        "one-way λ (N·m)",
        "N·m",
        palette::OWC,
        Always,
        |f, c| f.owc_torque
    ),
    series!(
        p::PLOT_SLIP,
        "slip",
        "slip ω1 − ω2 (rpm)",
        "rpm",
        palette::GREY,
        Always,
        |f, c| rad_s_to_rpm(f.slip_speed)
    ),
    series!(
        p::PLOT_HEAT,
        "heat",
        "clutch heat τ_c·Δω (kW)",
        "kW",
        palette::CLUTCH,
        Always,
        |f, c| w_to_kw(f.clutch_heat_power)
    ),
    series!(
        p::PLOT_SHOE,
        "swing_deg",
        "shoe swing (deg)",
        "deg",
        palette::SWINGING,
        Always,
        |f, c| rad_to_deg(f.shoe.swing_angle)
    ),
    series!(
        p::PLOT_SHOE,
        "peak_pressure_mpa",
        "peak pressure p_a (MPa)",
        "MPa",
        palette::CLUTCH,
        Always,
        |f, c| pa_to_mpa(f.shoe.peak_pressure)
    ),
    series!(
        p::PLOT_VEHICLE,
        "trace",
        "trace (km/h)",
        "km/h",
        palette::GREY,
        Cycle,
        |f, c| f.rider.map_or(f64::NAN, |r| m_s_to_km_h(r.trace_speed))
    ),
    series!(
        p::PLOT_VEHICLE,
        "vehicle",
        "vehicle (km/h)",
        "km/h",
        palette::OUTPUT,
        Cycle,
        |f, c| f.rider.map_or(f64::NAN, |r| m_s_to_km_h(r.speed))
    ),
    series!(
        p::PLOT_RIDER,
        "throttle",
        "throttle (0–1)",
        "1",
        palette::INPUT,
        Cycle,
        |f, c| f.rider.map_or(f64::NAN, |r| r.throttle)
    ),
    series!(
        p::PLOT_RIDER,
        "brake",
        "brake (0–1)",
        "1",
        palette::CLUTCH,
        Cycle,
        |f, c| f.rider.map_or(f64::NAN, |r| r.brake)
    ),
    series!(
        p::PLOT_ERROR,
        "error",
        "v − v_trace (km/h)",
        "km/h",
        palette::OWC,
        Cycle,
        |f, c| f.rider.map_or(f64::NAN, |r| -m_s_to_km_h(r.error))
    ),
    series!(
        p::PLOT_TEMPERATURE,
        "drum",
        "drum (°C)",
        "°C",
        palette::DRUM_HOT,
        Thermal,
        |f, c| f.thermal.map_or(f64::NAN, |t| k_to_c(t.drum_temperature))
    ),
    series!(
        p::PLOT_TEMPERATURE,
        "shoe",
        "shoes (°C)",
        "°C",
        palette::LINING_HOT,
        Thermal,
        |f, c| f.thermal.map_or(f64::NAN, |t| k_to_c(t.lining_temperature))
    ),
    series!(
        p::PLOT_TEMPERATURE,
        "interface",
        "friction interface (°C)",
        "°C",
        palette::INTERFACE,
        Thermal,
        |f, c| f
            .thermal
            .map_or(f64::NAN, |t| k_to_c(t.interface_temperature))
    ),
    series!(
        p::PLOT_TEMPERATURE,
        "lining_max",
        "lining rated max (°C)",
        "°C",
        palette::LIMIT,
        Thermal,
        |f, c| c.lining_max_c
    ),
];

/// A run's time series as CSV: `t_s` and one column per series the run has, named after its
/// plot and leaf (`speed_rpm.input`, `temperature_c.drum`), in the series' display units
/// (empty where a run has no value);
/// one row per frame. `has` says which kinds of series the run has.
pub fn series_csv(frames: &[Frame], ctx: &SeriesContext, has: impl Fn(When) -> bool) -> String {
    let defs: Vec<&SeriesDef> = SERIES.iter().filter(|d| has(d.when)).collect();
    // Every plot or leaf name carries its unit (`speed_rpm`, `swing_deg`); the rider's
    // pedals are fractions of 1.
    let column = |d: &SeriesDef| {
        let plot = d.plot.rsplit('/').next().unwrap_or(d.plot);
        format!("{plot}.{}", d.leaf)
    };
    let mut out = String::from("t_s");
    for d in &defs {
        out += &format!(",{}", column(d));
    }
    out.push('\n');
    for f in frames {
        out += &f.t.to_string();
        for d in &defs {
            // −0 is written as 0.
            let v = (d.value)(f, ctx) + 0.0;
            out.push(',');
            if v.is_finite() {
                out += &v.to_string();
            }
        }
        out.push('\n');
    }
    out
}

/// One overlay series of a run in a comparison: under its plot, per run
/// (`compare/<plot>/<label>` or `.../<label>/<leaf>`), in the run's colour or a pale one.
#[derive(Clone, Copy)]
pub struct CompareDef {
    /// The overlay plot.
    pub plot: &'static str,
    /// The leaf under the run's label, if the run has several series in the plot.
    pub leaf: Option<&'static str>,
    /// What follows the run's label in the legend.
    pub name_suffix: &'static str,
    /// A pale version of the run's colour (a secondary series).
    pub pale: bool,
    /// Which runs have it.
    pub when: When,
    /// Its value at a frame.
    pub value: fn(&Frame, &SeriesContext) -> f64,
}

/// The overlays of a comparison, one entry per series and run.
pub const COMPARE: &[CompareDef] = &[
    CompareDef {
        plot: p::COMPARE_INPUT,
        leaf: None,
        name_suffix: "",
        pale: false,
        when: When::Always,
        value: |f, _| rad_s_to_rpm(f.input.speed),
    },
    CompareDef {
        plot: p::COMPARE_DRIVEN,
        leaf: None,
        name_suffix: "",
        pale: false,
        when: When::Always,
        value: |f, _| rad_s_to_rpm(f.driven.speed),
    },
    CompareDef {
        plot: p::COMPARE_TORQUE,
        leaf: Some("torque"),
        name_suffix: " τ_c",
        pale: false,
        when: When::Always,
        value: |f, _| f.clutch_torque,
    },
    CompareDef {
        plot: p::COMPARE_TORQUE,
        leaf: Some("capacity"),
        name_suffix: " T_s",
        pale: true,
        when: When::Always,
        value: |f, _| f.static_capacity,
    },
    CompareDef {
        plot: p::COMPARE_SLIP,
        leaf: None,
        name_suffix: "",
        pale: false,
        when: When::Always,
        value: |f, _| rad_s_to_rpm(f.slip_speed),
    },
    CompareDef {
        plot: p::COMPARE_VEHICLE,
        leaf: None,
        name_suffix: "",
        pale: false,
        when: When::Vehicle,
        value: |f, c| m_s_to_km_h(f.driven.speed * c.speed_per_driven),
    },
    CompareDef {
        plot: p::COMPARE_HEAT,
        leaf: None,
        name_suffix: "",
        pale: false,
        when: When::Always,
        value: |f, _| crate::units::j_to_kj(f.energy.clutch_heat),
    },
    CompareDef {
        plot: p::COMPARE_TEMPERATURE,
        leaf: Some("interface"),
        name_suffix: " interface",
        pale: false,
        when: When::Thermal,
        value: |f, _| {
            f.thermal
                .map_or(f64::NAN, |t| k_to_c(t.interface_temperature))
        },
    },
    CompareDef {
        plot: p::COMPARE_TEMPERATURE,
        leaf: Some("drum"),
        name_suffix: " drum",
        pale: true,
        when: When::Thermal,
        value: |f, _| f.thermal.map_or(f64::NAN, |t| k_to_c(t.drum_temperature)),
    },
];

/// A colour halfway to white.
pub fn pale(color: Rgba32) -> Rgba32 {
    let [r, g, b, _] = color.to_array();
    let light = |c: u8| c + (255 - c) / 2;
    Rgba32::from_rgb(light(r), light(g), light(b))
}

/// A series being logged: its entity path and the values waiting to be sent.
struct Column {
    path: String,
    /// Index of its plot in [`SeriesBuffer::ranges`].
    plot: usize,
    value: fn(&Frame, &SeriesContext) -> f64,
    values: Vec<f64>,
}

/// The time series of one run being logged: the table's entries this run has, their styles
/// logged once, their rows buffered and sent as columns.
pub struct SeriesBuffer {
    context: SeriesContext,
    times: Vec<f64>,
    steps: Vec<i64>,
    columns: Vec<Column>,
    /// Each plot's data range so far, for the layout's value axes.
    ranges: Vec<PlotRange>,
}

impl SeriesBuffer {
    /// Logs the styles of the series a run has (under `prefix`; with `compare`, its overlays
    /// under its label and colour too) and returns the buffer that logs their rows.
    pub fn new(
        rec: &RecordingStream,
        prefix: &str,
        has: impl Fn(When) -> bool,
        compare: Option<(&str, Rgba32, usize)>,
        context: SeriesContext,
    ) -> anyhow::Result<Self> {
        let mut columns = Vec::new();
        let mut ranges: Vec<PlotRange> = Vec::new();
        let mut add = |plot: String,
                       path: String,
                       name: String,
                       color: Rgba32,
                       width: f32,
                       value|
         -> anyhow::Result<()> {
            rec.log_static(
                path.as_str(),
                &SeriesLines::new()
                    .with_names([name])
                    .with_colors([color])
                    .with_widths([width]),
            )?;
            let plot = match ranges.iter().position(|r| r.origin == plot) {
                Some(i) => {
                    ranges[i].series += 1;
                    i
                }
                None => {
                    ranges.push(PlotRange {
                        origin: plot,
                        min: f64::INFINITY,
                        max: f64::NEG_INFINITY,
                        series: 1,
                    });
                    ranges.len() - 1
                }
            };
            columns.push(Column {
                path,
                plot,
                value,
                values: Vec::new(),
            });
            Ok(())
        };
        for s in SERIES.iter().filter(|s| has(s.when)) {
            // The drum's line is drawn wide under the interface's, which runs a few kelvin
            // above it, and the trace's under the vehicle's, which follows it within a km/h,
            // so both of each pair stay visible.
            let path = s.path();
            let width = if path == format!("{}/drum", p::PLOT_TEMPERATURE)
                || path == format!("{}/trace", p::PLOT_VEHICLE)
            {
                4.0
            } else {
                1.5
            };
            add(
                prefixed(prefix, s.plot),
                prefixed(prefix, &s.path()),
                s.name.into(),
                s.color,
                width,
                s.value,
            )?;
        }
        if let Some((label, color, index)) = compare {
            let part = super::path_label(label);
            // Earlier runs are drawn wider, so a later run that agrees with them leaves them
            // visible around it.
            let width = (6.0 - 1.75 * index as f32).max(1.25);
            for c in COMPARE.iter().filter(|c| has(c.when)) {
                let path = match c.leaf {
                    Some(leaf) => format!("{}/{part}/{leaf}", c.plot),
                    None => format!("{}/{part}", c.plot),
                };
                let color = if c.pale { pale(color) } else { color };
                let width = if c.pale { width * 0.6 } else { width };
                add(
                    c.plot.to_string(),
                    path,
                    format!("{label}{}", c.name_suffix),
                    color,
                    width,
                    c.value,
                )?;
            }
        }
        Ok(SeriesBuffer {
            context,
            times: Vec::new(),
            steps: Vec::new(),
            columns,
            ranges,
        })
    }

    /// Buffers one frame's row of every series (the logger sends them, [`SeriesBuffer::flush`]).
    pub fn push(&mut self, f: &Frame) {
        self.times.push(f.t);
        self.steps.push(f.index as i64);
        for c in &mut self.columns {
            let v = (c.value)(f, &self.context);
            if v.is_finite() {
                let r = &mut self.ranges[c.plot];
                r.min = r.min.min(v);
                r.max = r.max.max(v);
            }
            c.values.push(v);
        }
    }

    /// Rows waiting to be sent.
    pub fn pending(&self) -> usize {
        self.times.len()
    }

    /// Each plot's data range so far (plots without a finite value left out).
    pub fn ranges(&self) -> Vec<PlotRange> {
        self.ranges
            .iter()
            .filter(|r| r.min <= r.max)
            .cloned()
            .collect()
    }

    /// Sends the buffered rows as columns: one call per series instead of one per row.
    pub fn flush(&mut self, rec: &RecordingStream) -> anyhow::Result<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = TimeColumn::new_duration_secs(p::TIMELINE_TIME, self.times.iter().copied());
        let step = TimeColumn::new_sequence(p::TIMELINE_STEP, self.steps.iter().copied());
        for c in &mut self.columns {
            let values = std::mem::take(&mut c.values);
            rec.send_columns(
                c.path.as_str(),
                [time.clone(), step.clone()],
                Scalars::new(values).columns_of_unit_batches()?,
            )?;
        }
        self.times.clear();
        self.steps.clear();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_series_has_its_own_path() {
        let mut paths: Vec<String> = SERIES.iter().map(SeriesDef::path).collect();
        paths.sort();
        let n = paths.len();
        paths.dedup();
        assert_eq!(paths.len(), n, "two series share a path");
        assert!(SERIES.iter().all(|s| s.path().starts_with("plots/")));
    }
}
