//! Where the clutch's slip heat goes, and what it does to the linings (docs/thermal.md).
//!
//! Two lumped nodes, the drum and the shoes with their linings, take the slip heat τ_c·|Δω|
//! split by a partition fraction, exchange heat through the lining while the shoes touch the
//! drum, and cool to ambient through conductances that grow with rim speed. The lining's
//! temperature may set the friction coefficient (fade) and speeds up wear above a reference.
//!
//! Temperatures are kelvin inside, like every other quantity here; scenes and displays use °C.
//! Nothing here steps time: the simulator integrates the temperatures as states.

use super::clutch::{Clutch, Friction};

/// 0 °C in kelvin.
pub const ZERO_CELSIUS_K: f64 = 273.15;

/// Converts °C to K.
pub fn c_to_k(c: f64) -> f64 {
    c + ZERO_CELSIUS_K
}

/// Converts K to °C.
pub fn k_to_c(k: f64) -> f64 {
    k - ZERO_CELSIUS_K
}

/// Thermal effusivity √(k·ρ·c) of a carbon steel drum (AISI 1010 at 20 °C), W·s^½/(m²·K):
/// k = 63.9 W/(m·K), ρ = 7832 kg/m³, c = 434 J/(kg·K).
pub const STEEL_EFFUSIVITY: f64 = 14_738.0;

/// Thermal effusivity of a moulded resin-bonded lining, W·s^½/(m²·K): k = 0.5 W/(m·K),
/// ρ = 2000 kg/m³, c = 1000 J/(kg·K).
pub const LINING_EFFUSIVITY: f64 = 1_000.0;

/// Thermal conductivity of the steel drum (AISI 1010 at 20 °C), W/(m·K).
pub const STEEL_CONDUCTIVITY: f64 = 63.9;

/// Density of the steel drum (AISI 1010), kg/m³.
pub const STEEL_DENSITY: f64 = 7832.0;

/// The Stefan–Boltzmann constant, W/(m²·K⁴).
pub const STEFAN_BOLTZMANN: f64 = 5.670_374_419e-8;

/// The peak of the periodic flash rise over a 50 %-duty contact, as a share of the
/// semi-infinite surface rise q·√t/e (docs/thermal.md §3).
pub const FLASH_PEAK: f64 = 0.85;

/// The rim speed at which the `_at_10_m_s` cooling conductances are given, m/s.
pub const COOLING_REFERENCE_SPEED: f64 = 10.0;

/// The exponent of forced convection from a rotating part: G − G_still ∝ v^0.8.
pub const COOLING_EXPONENT: f64 = 0.8;

/// Convective cooling of one node to ambient: G(v) = G_still + (G_10 − G_still)·(v/10 m/s)^0.8.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cooling {
    /// G at rest, W/K.
    pub still: f64,
    /// G at a rim speed of 10 m/s, W/K.
    pub at_10_m_s: f64,
}

impl Cooling {
    /// The conductance to ambient at rim speed `v` (m/s, its sign ignored), W/K.
    pub fn conductance(&self, v: f64) -> f64 {
        self.with_speed_factor(speed_factor(v))
    }

    /// The conductance for a precomputed (|v|/10 m/s)^0.8.
    fn with_speed_factor(&self, factor: f64) -> f64 {
        self.still + (self.at_10_m_s - self.still) * factor
    }
}

/// (|v|/10 m/s)^0.8, the forced-convection factor of rim speed `v`.
#[inline]
pub fn speed_factor(v: f64) -> f64 {
    const {
        assert!(
            COOLING_EXPONENT == 0.8,
            "four_fifths_power is the power 0.8"
        )
    };
    let v = v.abs();
    if v == 0.0 {
        0.0
    } else {
        four_fifths_power(v / COOLING_REFERENCE_SPEED)
    }
}

/// x^(4/5) for x ≥ 0: the cooling law's power ([`COOLING_EXPONENT`]), which every
/// right-hand side evaluates once or twice. With x = 2^e·m, m in [1, 2) split into 64 pieces
/// of centre c: x^(4/5) = 2^(4e/5) · c^(4/5) · (1 + δ)^(4/5), δ = (m − c)/c, |δ| ≤ 1/129,
/// where the binomial series to δ⁷ leaves 6e-20 out. The two factors are tabled once (by
/// `powf` and `exp2`); the series is eight multiply-adds. Against a 40-digit x^(4/5) over
/// 1e-12 to 1e4 it is at most 4.2 ulp off (the roundings of three factors and the series),
/// where exp(0.8·ln x) was 36 ulp off and `powf(0.8)` 11 (both take x to 0.8 rounded,
/// 0.8 + 4.4e-17, and ln x is large at the ends). Outside 2^±128 (never a rim speed) it is
/// `powf`.
#[inline]
pub fn four_fifths_power(x: f64) -> f64 {
    const PIECES: usize = 64;
    const EXPONENTS: i64 = 128;
    struct Table {
        centre: [f64; PIECES],
        inverse: [f64; PIECES],
        power: [f64; PIECES],
        scale: [f64; 2 * EXPONENTS as usize],
    }
    static TABLE: std::sync::LazyLock<Table> = std::sync::LazyLock::new(|| {
        let centre = std::array::from_fn(|j| 1.0 + (j as f64 + 0.5) / PIECES as f64);
        Table {
            centre,
            inverse: centre.map(|c| 1.0 / c),
            power: centre.map(|c| c.powf(0.8)),
            // 2^(4e/5) = 2^k·2^(r/5) with 4e = 5k + r, 0 ≤ r < 5: whole powers exact.
            scale: std::array::from_fn(|i| {
                let four_e = 4 * (i as i64 - EXPONENTS);
                let r = four_e.rem_euclid(5);
                2f64.powi(((four_e - r) / 5) as i32) * (r as f64 / 5.0).exp2()
            }),
        }
    });
    // (1 + δ)^(4/5) = Σ C(4/5, k)·δ^k, C(a, k+1) = C(a, k)·(a − k)/(k + 1).
    const SERIES: [f64; 8] = {
        let mut c = [1.0; 8];
        let mut k = 0;
        while k < 7 {
            c[k + 1] = c[k] * (0.8 - k as f64) / (k as f64 + 1.0);
            k += 1;
        }
        c
    };
    let bits = x.to_bits();
    let e = (bits >> 52) as i64 - 1023;
    if !(-EXPONENTS..EXPONENTS).contains(&e) {
        // Zero, subnormal, beyond 2^±128, infinite or NaN (the sign bit gives e > 1023).
        return x.powf(0.8);
    }
    let t = &*TABLE;
    let m = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
    let j = ((bits >> 46) & (PIECES as u64 - 1)) as usize;
    // m − c is exact (both in [1, 2)); the series in Estrin's form, for a short chain.
    let d = (m - t.centre[j]) * t.inverse[j];
    let s = &SERIES;
    let (d2, d4) = (d * d, d * d * d * d);
    let low = (s[0] + s[1] * d) + (s[2] + s[3] * d) * d2;
    let high = (s[4] + s[5] * d) + (s[6] + s[7] * d) * d2;
    t.scale[(e + EXPONENTS) as usize] * (t.power[j] * (low + high * d4))
}

/// μ_s and μ_d over the lining's temperature: linear between the points, constant outside.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionTable {
    temperature: Vec<f64>,
    mu_static: Vec<f64>,
    mu_dynamic: Vec<f64>,
}

/// Why a friction table cannot be used. Indices count from 0, as in the scene's arrays.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The table has no points.
    #[error("the table needs at least one point")]
    Empty,
    /// `mu_static` or `mu_dynamic` has a different length from `temperature_c`.
    #[error("{key} has {len} values but temperature_c has {expected}: give one per temperature")]
    Length {
        /// The offending key.
        key: &'static str,
        /// Its length.
        len: usize,
        /// The temperatures' length.
        expected: usize,
    },
    /// Temperatures must rise strictly.
    #[error(
        "temperature_c must rise strictly: point {index} ({value_c} °C) does not exceed the one before"
    )]
    Unsorted {
        /// The first point out of order.
        index: usize,
        /// Its temperature, °C.
        value_c: f64,
    },
    /// A value is not finite or not positive.
    #[error("{key}[{index}] = {value} is out of range: allowed {allowed}")]
    Value {
        /// The offending key.
        key: &'static str,
        /// The point.
        index: usize,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
}

impl FrictionTable {
    /// A table from temperatures (K) and the two coefficients at each. μ must be positive,
    /// μ_d ≤ μ_s ≤ 2 at every point (the scalar keys' rule), temperatures strictly rising.
    pub fn new(
        temperature: Vec<f64>,
        mu_static: Vec<f64>,
        mu_dynamic: Vec<f64>,
    ) -> Result<Self, TableError> {
        if temperature.is_empty() {
            return Err(TableError::Empty);
        }
        for (key, v) in [("mu_static", &mu_static), ("mu_dynamic", &mu_dynamic)] {
            if v.len() != temperature.len() {
                return Err(TableError::Length {
                    key,
                    len: v.len(),
                    expected: temperature.len(),
                });
            }
        }
        for (i, &t) in temperature.iter().enumerate() {
            if !t.is_finite() || t <= 0.0 {
                return Err(TableError::Value {
                    key: "temperature_c",
                    index: i,
                    value: k_to_c(t),
                    allowed: "> -273.15".into(),
                });
            }
            if i > 0 && t <= temperature[i - 1] {
                return Err(TableError::Unsorted {
                    index: i,
                    value_c: k_to_c(t),
                });
            }
        }
        for (i, (&ms, &md)) in mu_static.iter().zip(&mu_dynamic).enumerate() {
            if !(md.is_finite() && md > 0.0 && md <= 2.0) {
                return Err(TableError::Value {
                    key: "mu_dynamic",
                    index: i,
                    value: md,
                    allowed: "0 < mu_dynamic <= 2".into(),
                });
            }
            if !(ms.is_finite() && ms >= md && ms <= 2.0) {
                return Err(TableError::Value {
                    key: "mu_static",
                    index: i,
                    value: ms,
                    allowed: format!("mu_dynamic[{i}] = {md} <= mu_static <= 2"),
                });
            }
        }
        Ok(FrictionTable {
            temperature,
            mu_static,
            mu_dynamic,
        })
    }

    /// The coefficients of one kind at the points.
    pub fn values(&self, friction: Friction) -> &[f64] {
        match friction {
            Friction::Static => &self.mu_static,
            Friction::Dynamic => &self.mu_dynamic,
        }
    }

    /// μ of one kind at lining temperature `t` (K).
    pub fn mu(&self, friction: Friction, t: f64) -> f64 {
        if t.is_nan() {
            // A state gone bad: let the run's non-finite check report it.
            return f64::NAN;
        }
        let mu = self.values(friction);
        let ts = &self.temperature;
        let last = ts.len() - 1;
        if t <= ts[0] {
            return mu[0];
        }
        if t >= ts[last] {
            return mu[last];
        }
        // The first point above t; t lies strictly inside the table here.
        let i = ts.partition_point(|&x| x <= t);
        let s = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
        mu[i - 1] + s * (mu[i] - mu[i - 1])
    }

    /// The smallest and largest coefficient of one kind (its extremes are at the points).
    pub fn range(&self, friction: Friction) -> (f64, f64) {
        let v = self.values(friction);
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        (lo, v.iter().copied().fold(lo, f64::max))
    }

    /// The largest coefficient anywhere in the table (its extremes are at the points).
    pub fn max_mu(&self) -> f64 {
        self.mu_static.iter().copied().fold(0.0, f64::max)
    }

    /// The first point at which an energizing shoe of `clutch` self-locks (μ ≥ μ* = a·I_N/I_F),
    /// as (index, kind, μ).
    pub fn self_locking_point(&self, clutch: &Clutch) -> Option<(usize, Friction, f64)> {
        let limit = clutch.self_lock_mu();
        (0..self.temperature.len()).find_map(|i| {
            [Friction::Static, Friction::Dynamic]
                .into_iter()
                .map(|f| (i, f, self.values(f)[i]))
                .find(|&(_, _, mu)| mu >= limit)
        })
    }
}

/// The two-node thermal model's parameters. SI units, temperatures in K.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalParams {
    /// Ambient air, K.
    pub ambient: f64,
    /// Mass of the drum (clutch bell), kg.
    pub drum_mass: f64,
    /// Specific heat of the drum, J/(kg·K).
    pub drum_specific_heat: f64,
    /// Specific heat of the shoes with their linings, J/(kg·K); the node's heat capacity is
    /// n·m·c with the clutch's shoe count and shoe mass.
    pub shoe_specific_heat: f64,
    /// The share of the slip heat that enters the drum; `None` takes the effusivity split.
    pub heat_to_drum_fraction: Option<f64>,
    /// Effusivity √(k·ρ·c) of the drum's material, W·s^½/(m²·K).
    pub drum_effusivity: f64,
    /// Effusivity of the lining's material, W·s^½/(m²·K).
    pub lining_effusivity: f64,
    /// Conductance between drum and shoes while the linings touch the drum, W/K.
    pub contact_conductance: f64,
    /// The drum's cooling to ambient.
    pub drum_cooling: Cooling,
    /// The shoes' cooling to ambient.
    pub shoe_cooling: Cooling,
    /// Above this interface temperature the lining is damaged, K.
    pub lining_max: f64,
    /// μ over the interface temperature; `None` keeps the clutch's constant μ_s and μ_d.
    pub friction: Option<FrictionTable>,
    /// The drum's wall under the linings, m: the depth its rubbing surface heats through.
    pub drum_wall: f64,
    /// Emissivity of the drum's outside.
    pub drum_emissivity: f64,
    /// The drum's radiating outside, m².
    pub drum_radiating_area: f64,
    /// The drum's and the shoes' temperatures at the start, K; `None` starts both at ambient.
    pub initial: Option<(f64, f64)>,
}

impl Default for ThermalParams {
    /// A steel bell around the source's 72.5 mm drum, cooled in a scooter's clutch cover; the
    /// sources of each value are in docs/thermal.md.
    fn default() -> Self {
        ThermalParams {
            ambient: c_to_k(25.0),
            drum_mass: 0.7,
            drum_specific_heat: 434.0,
            shoe_specific_heat: 880.0,
            heat_to_drum_fraction: None,
            drum_effusivity: STEEL_EFFUSIVITY,
            lining_effusivity: LINING_EFFUSIVITY,
            contact_conductance: 0.9,
            drum_cooling: Cooling {
                still: 0.24,
                at_10_m_s: 1.2,
            },
            shoe_cooling: Cooling {
                still: 0.08,
                at_10_m_s: 0.4,
            },
            lining_max: c_to_k(250.0),
            friction: None,
            drum_wall: 3e-3,
            drum_emissivity: 0.7,
            drum_radiating_area: 0.03,
            initial: None,
        }
    }
}

/// The clutch's heat and wear: the thermal nodes and the lining.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Thermal {
    /// The two thermal nodes.
    pub heat: ThermalParams,
    /// The lining's wear.
    pub wear: WearParams,
}

/// The two nodes' coefficients for one clutch, ready to evaluate: SI units, K.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nodes {
    /// Ambient, K.
    pub ambient: f64,
    /// C_d, J/K.
    pub drum_capacity: f64,
    /// C_s = n·m·c_s, J/K.
    pub shoe_capacity: f64,
    /// f: the share of the slip heat entering the drum.
    pub drum_fraction: f64,
    /// G_c while the linings touch the drum, W/K.
    pub contact: f64,
    /// The drum's cooling.
    pub drum_cooling: Cooling,
    /// The shoes' cooling.
    pub shoe_cooling: Cooling,
    /// The lining's rated maximum, K.
    pub lining_max: f64,
    /// ε·σ·A of the drum's radiation to ambient, W/K⁴.
    pub radiation: f64,
    /// The interface's rise over the drum per watt of slip heat while slipping.
    pub interface: Interface,
    /// The drum's and the shoes' temperatures at the start, K.
    pub initial: (f64, f64),
}

/// The friction interface's rise above the drum's bulk temperature while the clutch slips
/// (docs/thermal.md §3): the quasi-steady gradient through the drum's wall, q̄·δ/(3k), and the
/// flash of each passage under a lining, FLASH_PEAK·q̄·√t_p/e, with q̄ = f·P/(2π·r·b) the mean
/// flux into the rubbing track and t_p the shorter of a passage, arc/|Δω|, and the wall's
/// diffusion time δ²/α.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interface {
    /// K per W: f·δ/(3k·2πrb).
    wall: f64,
    /// K per W·s^½: FLASH_PEAK·f/(e·2πrb).
    flash: f64,
    /// The lining's arc, rad (a passage lasts arc/|Δω|).
    arc: f64,
    /// δ²/α, s.
    diffusion_time: f64,
}

impl Interface {
    /// The interface's rise over the drum, K, for slip heat `p` (W) at slip speed `slip`
    /// (rad/s): zero without slip, and continuous as the slip closes (∝ τ·√|Δω|).
    pub fn rise(&self, p: f64, slip: f64) -> f64 {
        if p <= 0.0 {
            return 0.0;
        }
        let passage = self.arc / slip.abs().max(1e-300);
        p * (self.wall + self.flash * passage.min(self.diffusion_time).sqrt())
    }

    /// d/dt of [`Interface::rise`], K/s, for slip heat `p` changing at `p_rate` (W/s) and slip
    /// `slip` at `slip_rate` (rad/s²): with q = min(arc/|Δω|, δ²/α),
    /// d/dt [P·(wall + flash·√q)] = P'·(wall + flash·√q) + P·flash·q'/(2√q), and
    /// q' = −arc·|Δω|'/Δω² while the passage is the shorter (0 once the wall's time is).
    pub fn rise_rate(&self, p: f64, p_rate: f64, slip: f64, slip_rate: f64) -> f64 {
        // From no heat the rise grows only as the heat does (the right-hand rate).
        if p < 0.0 || (p == 0.0 && p_rate <= 0.0) {
            return 0.0;
        }
        let speed = slip.abs().max(1e-300);
        let passage = self.arc / speed;
        if passage >= self.diffusion_time {
            return p_rate * (self.wall + self.flash * self.diffusion_time.sqrt());
        }
        let root = passage.sqrt();
        let passage_rate = -self.arc * slip.signum() * slip_rate / (speed * speed);
        p_rate * (self.wall + self.flash * root) + p * self.flash * passage_rate / (2.0 * root)
    }
}

/// The nodes' rates at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeRates {
    /// dT_d/dt, K/s.
    pub drum: f64,
    /// dT_s/dt, K/s.
    pub shoe: f64,
    /// Heat flow to ambient from both nodes, W.
    pub cooling: f64,
}

impl Nodes {
    /// The nodes of `params` around `clutch` (its shoe count and mass set C_s).
    pub fn new(params: &ThermalParams, clutch: &Clutch) -> Self {
        Nodes {
            ambient: params.ambient,
            drum_capacity: params.drum_capacity(),
            shoe_capacity: params.shoe_capacity(clutch),
            drum_fraction: params.drum_fraction(),
            contact: params.contact_conductance,
            drum_cooling: params.drum_cooling,
            shoe_cooling: params.shoe_cooling,
            lining_max: params.lining_max,
            radiation: params.drum_emissivity * STEFAN_BOLTZMANN * params.drum_radiating_area,
            interface: params.interface(clutch),
            initial: params.initial.unwrap_or((params.ambient, params.ambient)),
        }
    }

    /// The friction interface's temperature for drum temperature `td` (K), slip heat `p` (W)
    /// and slip speed `slip` (rad/s): the drum's rubbing surface, T_d + [`Interface::rise`].
    pub fn interface_temperature(&self, td: f64, p: f64, slip: f64) -> f64 {
        td + self.interface.rise(p, slip)
    }

    /// d/dt of [`Nodes::interface_temperature`], K/s, from the drum's heating rate and the
    /// rates of the slip heat and the slip (see [`Interface::rise_rate`]).
    pub fn interface_rate(
        &self,
        td_rate: f64,
        (p, p_rate): (f64, f64),
        (slip, slip_rate): (f64, f64),
    ) -> f64 {
        td_rate + self.interface.rise_rate(p, p_rate, slip, slip_rate)
    }

    /// The dynamic μ of `table` read at the friction interface while slipping at `slip`
    /// (rad/s) on a drum at `td` (K), where `torque(μ)` is the clutch's torque at μ: the
    /// interface's temperature depends on the heat τ(μ)·|Δω| and μ on that temperature, so μ
    /// solves μ = table(T_d + rise(τ(μ)·|Δω|)). h(μ) = μ − table(…) is ≤ 0 at the table's
    /// smallest μ and ≥ 0 at its largest, so a root lies between; regula falsi (Illinois)
    /// finds it to 1e-13. With a table that falls with temperature the root is unique.
    pub fn interface_mu(
        &self,
        table: &FrictionTable,
        td: f64,
        slip: f64,
        torque: impl Fn(f64) -> f64,
    ) -> f64 {
        let at = |mu: f64| {
            let p = torque(mu) * slip.abs();
            table.mu(Friction::Dynamic, self.interface_temperature(td, p, slip))
        };
        let (mut a, mut b) = table.range(Friction::Dynamic);
        let (mut ha, mut hb) = (a - at(a), b - at(b));
        // A one-value table (a = b) ends here too: h(a) = h(b) is ≥ 0 or ≤ 0.
        if ha >= 0.0 {
            return a;
        }
        if hb <= 0.0 {
            return b;
        }
        let mut side = 0;
        for _ in 0..100 {
            let c = (a * hb - b * ha) / (hb - ha);
            let hc = c - at(c);
            if !hc.is_finite() {
                return hc;
            }
            if hc == 0.0 || b - a <= 1e-13 * b {
                return c;
            }
            if hc < 0.0 {
                (a, ha) = (c, hc);
                if side == -1 {
                    hb *= 0.5;
                }
                side = -1;
            } else {
                (b, hb) = (c, hc);
                if side == 1 {
                    ha *= 0.5;
                }
                side = 1;
            }
            if hc.abs() <= 1e-15 {
                return c;
            }
        }
        0.5 * (a + b)
    }

    /// The rates at drum and shoe temperatures `td`, `ts` (K) with slip heat `p` (W), rim
    /// speeds `v_drum`, `v_shoe` (m/s), and the linings on the drum or not:
    ///
    /// C_d·Ṫ_d = f·P − G_c·(T_d − T_s) − G_d(v_d)·(T_d − T_a) − ε·σ·A·(T_d⁴ − T_a⁴)
    /// C_s·Ṫ_s = (1 − f)·P + G_c·(T_d − T_s) − G_s(v_s)·(T_s − T_a)
    pub fn rates(
        &self,
        td: f64,
        ts: f64,
        p: f64,
        v_drum: f64,
        v_shoe: f64,
        on_drum: bool,
    ) -> NodeRates {
        // One power for both nodes when they turn together (locked, or at rest).
        let drum_factor = speed_factor(v_drum);
        let shoe_factor = if v_shoe.abs() == v_drum.abs() {
            drum_factor
        } else {
            speed_factor(v_shoe)
        };
        self.rates_with_factors(td, ts, p, drum_factor, shoe_factor, on_drum)
    }

    /// [`Nodes::rates`] with the rim-speed factors (|v|/10 m/s)^0.8 of drum and shoes given
    /// (see [`speed_factor`]), for a caller that knows one from the other.
    pub fn rates_with_factors(
        &self,
        td: f64,
        ts: f64,
        p: f64,
        drum_factor: f64,
        shoe_factor: f64,
        on_drum: bool,
    ) -> NodeRates {
        if td == self.ambient && ts == self.ambient && p == 0.0 {
            // Nothing to heat or cool (a run before its first slip).
            return NodeRates {
                drum: 0.0,
                shoe: 0.0,
                cooling: 0.0,
            };
        }
        let g_c = if on_drum { self.contact } else { 0.0 };
        let conducted = g_c * (td - ts);
        let ta = self.ambient;
        let drum_cooling = self.drum_cooling.with_speed_factor(drum_factor) * (td - ta)
            + self.radiation * (td * td * td * td - ta * ta * ta * ta);
        let shoe_cooling = self.shoe_cooling.with_speed_factor(shoe_factor) * (ts - self.ambient);
        NodeRates {
            drum: (self.drum_fraction * p - conducted - drum_cooling) / self.drum_capacity,
            shoe: ((1.0 - self.drum_fraction) * p + conducted - shoe_cooling) / self.shoe_capacity,
            cooling: drum_cooling + shoe_cooling,
        }
    }

    /// Heat stored in both nodes since the start, J: above the start temperatures (ambient
    /// unless the scene starts warm), so the heat balance counts only this run's heat.
    pub fn stored(&self, td: f64, ts: f64) -> f64 {
        let (td0, ts0) = self.initial;
        self.drum_capacity * (td - td0) + self.shoe_capacity * (ts - ts0)
    }
}

/// The effusivity split of heat between two bodies in sliding contact: the share entering
/// body 1 is e1/(e1 + e2), with e = √(k·ρ·c) (Blok's partition for equal contact temperatures).
pub fn effusivity_split(e1: f64, e2: f64) -> f64 {
    e1 / (e1 + e2)
}

impl ThermalParams {
    /// The share of the slip heat that enters the drum.
    pub fn drum_fraction(&self) -> f64 {
        self.heat_to_drum_fraction
            .unwrap_or_else(|| effusivity_split(self.drum_effusivity, self.lining_effusivity))
    }

    /// The friction interface of these nodes around `clutch` ([`Interface`]).
    pub fn interface(&self, clutch: &Clutch) -> Interface {
        let p = clutch.params();
        let track = 2.0 * std::f64::consts::PI * clutch.drum_radius() * clutch.lining_width();
        let f = self.drum_fraction();
        let diffusivity = STEEL_CONDUCTIVITY / (STEEL_DENSITY * self.drum_specific_heat);
        Interface {
            wall: f * self.drum_wall / (3.0 * STEEL_CONDUCTIVITY * track),
            flash: FLASH_PEAK * f / (self.drum_effusivity * track),
            arc: p.lining_end - p.lining_start,
            diffusion_time: self.drum_wall * self.drum_wall / diffusivity,
        }
    }

    /// Heat capacity of the drum, J/K.
    pub fn drum_capacity(&self) -> f64 {
        self.drum_mass * self.drum_specific_heat
    }

    /// Heat capacity of the shoe node of `clutch`: n·m·c, J/K.
    pub fn shoe_capacity(&self, clutch: &Clutch) -> f64 {
        f64::from(clutch.shoes()) * clutch.params().shoe_mass * self.shoe_specific_heat
    }
}

/// Lining wear: volume ∝ friction energy, faster above a reference temperature, distributed
/// along each lining like the long-shoe pressure. SI units (m³/J, K, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearParams {
    /// Wear volume per joule of friction work at or below `reference`, m³/J.
    pub specific_wear: f64,
    /// The lining temperature above which wear speeds up, K.
    pub reference: f64,
    /// The wear rate doubles every this many kelvin above `reference`.
    pub doubling: f64,
    /// New lining thickness, m.
    pub lining_thickness: f64,
    /// Wear depth at which the lining is worn out, m.
    pub wear_limit: f64,
    /// Whether a wear study feeds the worn lining back into the gap, run after run (the
    /// study's point; `false` runs it as a control with the new gap every time).
    pub feedback: bool,
}

impl Default for WearParams {
    /// A resin-bonded lining, 3 mm thick, worn out at 2 mm of wear (docs/thermal.md).
    fn default() -> Self {
        WearParams {
            specific_wear: 2.0e-5 * 1e-9,
            reference: c_to_k(230.0),
            doubling: 30.0,
            lining_thickness: 3.0e-3,
            wear_limit: 2.0e-3,
            feedback: true,
        }
    }
}

impl WearParams {
    /// The temperature factor of the wear rate at lining temperature `t` (K): 1 up to the
    /// reference, doubling every [`WearParams::doubling`] kelvin above it.
    pub fn temperature_factor(&self, t: f64) -> f64 {
        if t <= self.reference {
            1.0
        } else {
            ((t - self.reference) / self.doubling).exp2()
        }
    }

    /// The wear volume rate for friction power `p` (W) at lining temperature `t` (K), m³/s.
    pub fn volume_rate(&self, p: f64, t: f64) -> f64 {
        self.specific_wear * p * self.temperature_factor(t)
    }
}

/// The wear depth along one lining, from its heel θ1 to its toe θ2.
#[derive(Debug, Clone, PartialEq)]
pub struct WearProfile {
    /// Angles at the drum centre from the line O→pin, rad, θ1 to θ2.
    pub angle: Vec<f64>,
    /// Wear depth at each angle, m.
    pub depth: Vec<f64>,
}

impl WearProfile {
    /// The profile of one of `clutch`'s shoes when all n together have lost `volume` (m³):
    /// h(θ) = V/n · sin θ / (b·r·(cos θ1 − cos θ2)), Archard's depth ∝ p(θ)·sliding, with the
    /// long-shoe pressure p(θ) = p_a·sin θ/sin θa. Every shoe acts alike at each instant, so
    /// the n profiles are the same; its integral b·r·∫h dθ is V/n.
    pub fn of(clutch: &Clutch, volume: f64, points: usize) -> Self {
        let p = clutch.params();
        let (t1, t2) = (p.lining_start, p.lining_end);
        let points = points.max(2);
        let angle: Vec<f64> = (0..points)
            .map(|i| t1 + (t2 - t1) * i as f64 / (points - 1) as f64)
            .collect();
        let depth = angle
            .iter()
            .map(|&a| wear_depth(clutch, volume, a))
            .collect();
        WearProfile { angle, depth }
    }

    /// The deepest wear and its angle (m, rad).
    pub fn max(&self) -> (f64, f64) {
        self.depth
            .iter()
            .zip(&self.angle)
            .fold(
                (0.0, self.angle[0]),
                |(d, a), (&dd, &aa)| {
                    if dd > d { (dd, aa) } else { (d, a) }
                },
            )
    }

    /// The wear at the toe θ2, which widens the gap the shoe must swing through, m.
    pub fn toe(&self) -> f64 {
        *self.depth.last().unwrap_or(&0.0)
    }
}

/// The wear depth at angle θ of each lining when all n together have lost `volume` (m³):
/// h(θ) = V/n · sin θ / (b·r·(cos θ1 − cos θ2)), m (see [`WearProfile::of`]).
pub fn wear_depth(clutch: &Clutch, volume: f64, theta: f64) -> f64 {
    volume * theta.sin()
        / (f64::from(clutch.shoes())
            * clutch.lining_width()
            * clutch.drum_radius()
            * clutch.torque_integral())
}

/// The deepest wear and its angle (m, rad) in closed form: sin θ peaks over [θ1, θ2] at 90°
/// inside the lining, else at its end nearer 90°.
pub fn max_wear_depth(clutch: &Clutch, volume: f64) -> (f64, f64) {
    let p = clutch.params();
    let at = std::f64::consts::FRAC_PI_2.clamp(p.lining_start, p.lining_end);
    (wear_depth(clutch, volume, at), at)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::ClutchParams;

    fn clutch() -> Clutch {
        Clutch::new(ClutchParams::paper()).expect("valid")
    }

    /// x^(4/5) where it is known exactly: (a⁵)^(4/5) = a⁴ for whole a up to 1000 (a⁵ and a⁴
    /// exact in f64) and 2^(5k) gives 2^(4k) over the whole tabled range, k from −25 to 25,
    /// each within the 4.2 ulp measured against a 40-digit reference (7⁵ gives 2401 + 2 ulp).
    /// Zero is zero, and outside 2^±128 the value is `powf`'s.
    #[test]
    fn four_fifths_power_is_exact_where_the_answer_is_known() {
        let ulps = |got: f64, want: f64| ((got - want) / (want * f64::EPSILON)).abs();
        for a in (1..=1000).map(f64::from) {
            let got = four_fifths_power(a.powi(5));
            assert!(
                ulps(got, a.powi(4)) <= 4.2,
                "({a}⁵)^(4/5) = {got}, not {}",
                a.powi(4)
            );
        }
        for k in -25..=25 {
            let (x, want) = (2f64.powi(5 * k), 2f64.powi(4 * k));
            assert!(ulps(four_fifths_power(x), want) <= 4.2, "2^{}", 5 * k);
        }
        assert_eq!(four_fifths_power(0.0), 0.0);
        for x in [1e-300, 1e300, f64::INFINITY] {
            assert_eq!(four_fifths_power(x), x.powf(0.8), "{x}");
        }
        assert!(four_fifths_power(f64::NAN).is_nan());
    }

    /// Against `powf` over 1e-12 to 1e4 (200 000 points, log-spaced and jittered): `powf`
    /// takes x to the rounded exponent 0.8 + 4.4e-17, which is x^(4/5)·(1 + 4.4e-17·ln x), so
    /// the two may differ by that and by their own roundings (4.2 ulp here, 0.5 there).
    #[test]
    fn four_fifths_power_agrees_with_powf_to_its_rounded_exponent() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let u = f64::from(i) / 200_000.0;
            let x = 10f64.powf(-12.0 + 16.0 * u) * (1.0 + 0.3 * (f64::from(i) * 0.618).fract());
            let (got, want) = (four_fifths_power(x), x.powf(0.8));
            let rel = ((got - want) / want).abs();
            let bound = 5.0 * f64::EPSILON + 4.5e-17 * x.ln().abs();
            assert!(
                rel <= bound,
                "x = {x}: {got} against powf {want} ({rel:e} > {bound:e})"
            );
            worst = worst.max(rel / f64::EPSILON);
        }
        assert!(worst > 0.0, "the two are not the same computation");
    }

    /// On the mantissa's own range [1, 2) the exponent's scale is exactly 1, so what is left
    /// is the table's centre power and the series about the centre: within 3 ulp of `powf`
    /// (whose rounded exponent costs at most 0.15 ulp there) at 2^20 points; the worst is 2.5.
    /// Centres a piece off (|δ| up to 1/43 instead of 1/129) leave the series' δ⁸ term, up to
    /// 1.9 ulp more: 3.9.
    #[test]
    fn four_fifths_power_on_the_mantissa_range_is_the_series_about_each_centre() {
        let n = 1u32 << 20;
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let m = 1.0 + (f64::from(i) + 0.37) / f64::from(n);
            let (got, want) = (four_fifths_power(m), m.powf(0.8));
            worst = worst.max(((got - want) / (want * f64::EPSILON)).abs());
        }
        assert!(worst <= 3.0, "{worst} ulp from powf");
        assert!(worst > 0.0, "the two are not the same computation");
    }

    #[test]
    fn cooling_follows_the_rim_speed_law() {
        let c = Cooling {
            still: 0.3,
            at_10_m_s: 1.6,
        };
        assert_eq!(c.conductance(0.0), 0.3);
        assert!((c.conductance(10.0) - 1.6).abs() < 1e-15);
        assert!((c.conductance(-10.0) - 1.6).abs() < 1e-15);
        // (20/10)^0.8 = 1.741101...
        let want = 0.3 + 1.3 * 2f64.powf(0.8);
        assert!((c.conductance(20.0) - want).abs() < 1e-14);
        assert!((2f64.powf(0.8) - 1.741_101_126_592_248).abs() < 1e-15);
    }

    #[test]
    fn effusivity_split_matches_its_formula() {
        // Steel against a resin lining: 14738/(14738 + 1000) = 0.936459...
        let f = effusivity_split(STEEL_EFFUSIVITY, LINING_EFFUSIVITY);
        assert!((f - 14738.0 / 15738.0).abs() < 1e-15);
        assert!((f - 0.936_460).abs() < 1e-6);
        // The material constants are √(k·ρ·c) of the values they document.
        assert!(((63.9f64 * 7832.0 * 434.0).sqrt() - STEEL_EFFUSIVITY).abs() < 1.0);
        assert!(((0.5f64 * 2000.0 * 1000.0).sqrt() - LINING_EFFUSIVITY).abs() < 1.0);
        // Equal materials share equally; the override wins.
        assert_eq!(effusivity_split(2.0, 2.0), 0.5);
        let p = ThermalParams {
            heat_to_drum_fraction: Some(0.25),
            ..ThermalParams::default()
        };
        assert_eq!(p.drum_fraction(), 0.25);
        assert_eq!(ThermalParams::default().drum_fraction(), f);
    }

    #[test]
    fn friction_table_interpolates_and_holds_its_ends() {
        let t = FrictionTable::new(
            vec![c_to_k(100.0), c_to_k(200.0)],
            vec![0.4, 0.2],
            vec![0.3, 0.1],
        )
        .expect("valid table");
        assert_eq!(t.mu(Friction::Static, c_to_k(20.0)), 0.4);
        assert_eq!(t.mu(Friction::Dynamic, c_to_k(400.0)), 0.1);
        assert!((t.mu(Friction::Static, c_to_k(150.0)) - 0.3).abs() < 1e-12);
        assert!((t.mu(Friction::Dynamic, c_to_k(125.0)) - 0.25).abs() < 1e-12);
        assert_eq!(t.max_mu(), 0.4);
    }

    #[test]
    fn bad_tables_are_refused() {
        let k = |v: &[f64]| v.iter().map(|&c| c_to_k(c)).collect::<Vec<_>>();
        assert!(matches!(
            FrictionTable::new(k(&[100.0, 50.0]), vec![0.2; 2], vec![0.1; 2]),
            Err(TableError::Unsorted { index: 1, .. })
        ));
        assert!(matches!(
            FrictionTable::new(k(&[50.0, 100.0]), vec![0.2; 3], vec![0.1; 2]),
            Err(TableError::Length {
                key: "mu_static",
                len: 3,
                ..
            })
        ));
        assert!(matches!(
            FrictionTable::new(k(&[50.0]), vec![0.2], vec![0.0]),
            Err(TableError::Value {
                key: "mu_dynamic",
                ..
            })
        ));
        assert!(matches!(
            FrictionTable::new(k(&[50.0]), vec![0.05], vec![0.1]),
            Err(TableError::Value {
                key: "mu_static",
                ..
            })
        ));
        assert_eq!(
            FrictionTable::new(vec![], vec![], vec![]),
            Err(TableError::Empty)
        );
        // μ* = 0.738 for the source's clutch: 0.8 at a point self-locks an energizing shoe.
        let c = clutch();
        let t = FrictionTable::new(k(&[20.0, 300.0]), vec![0.3, 0.8], vec![0.2, 0.7])
            .expect("valid table");
        assert_eq!(t.self_locking_point(&c), Some((1, Friction::Static, 0.8)));
        let ok = FrictionTable::new(k(&[20.0]), vec![0.3], vec![0.2]).expect("valid table");
        assert_eq!(ok.self_locking_point(&c), None);
    }

    #[test]
    fn wear_doubles_every_doubling_interval_above_the_reference() {
        let w = WearParams::default();
        assert_eq!(w.temperature_factor(w.reference - 50.0), 1.0);
        assert_eq!(w.temperature_factor(w.reference), 1.0);
        assert!((w.temperature_factor(w.reference + w.doubling) - 2.0).abs() < 1e-12);
        assert!((w.temperature_factor(w.reference + 3.0 * w.doubling) - 8.0).abs() < 1e-12);
        assert!((w.volume_rate(1000.0, w.reference) - 1000.0 * w.specific_wear).abs() < 1e-24);
    }

    #[test]
    fn wear_profile_integrates_to_the_volume_and_peaks_at_theta_a() {
        let c = clutch();
        let v = 6.0e-9; // 6 mm³ over all three shoes
        let prof = WearProfile::of(&c, v, 2001);
        // Trapezoidal b·r·∫h dθ over one lining, times n shoes.
        let mut integral = 0.0;
        for i in 1..prof.angle.len() {
            let da = prof.angle[i] - prof.angle[i - 1];
            integral += 0.5 * (prof.depth[i] + prof.depth[i - 1]) * da;
        }
        let total = integral * c.lining_width() * c.drum_radius() * f64::from(c.shoes());
        assert!((total - v).abs() < 1e-6 * v, "{total} vs {v}");
        // The deepest point is at 90°: the toe half of the lining (33° to 93°), the end the
        // drum reaches first on an energizing (leading) shoe.
        let (depth, at) = prof.max();
        let (closed, at_closed) = max_wear_depth(&c, v);
        assert!((at.to_degrees() - 90.0).abs() < 0.05);
        assert!((at_closed.to_degrees() - 90.0).abs() < 1e-12);
        assert!((depth - closed).abs() < 1e-6 * closed);
        let mid = 0.5 * (c.params().lining_start + c.params().lining_end);
        assert!(at > mid);
        // Hand value: 6 mm³/(3·23 mm·72.5 mm·0.891007) = 1.3461e-3 mm at sin 90° = 1.
        assert!((closed * 1e3 - 6.0 / (3.0 * 23.0 * 72.5 * 0.891_007)).abs() < 1e-8);
    }

    /// Of equal depths the first counts: a lining that has not worn is deepest (0 m) at its
    /// heel, the first point, not at its toe.
    #[test]
    fn an_unworn_profile_is_deepest_at_its_heel() {
        let c = clutch();
        let prof = WearProfile::of(&c, 0.0, 11);
        assert_eq!(prof.max(), (0.0, c.params().lining_start));
    }

    #[test]
    fn the_interface_rise_is_the_wall_gradient_plus_the_flash() {
        // Hand values for the source's drum (r 72.5 mm, b 23 mm, 60° linings, 3 mm steel wall)
        // at 5 kW and a sliding speed of 5 m/s (Δω = 5/0.0725 rad/s): q̄ = 0.9365·5000/
        // (2π·0.0725·0.023) = 0.4469 MW/m²; wall q̄·δ/(3k) = 6.99 K; a passage lasts
        // (π/3)/Δω = 15.18 ms, flash 0.85·q̄·√t/e = 3.18 K.
        let c = clutch();
        let nodes = Nodes::new(&ThermalParams::default(), &c);
        let slip = 5.0 / 0.0725;
        let rise = nodes.interface.rise(5000.0, slip);
        assert!((rise - (6.99 + 3.18)).abs() < 0.02, "{rise}");
        // No heat, no rise; the sign of the slip does not matter.
        assert_eq!(nodes.interface.rise(0.0, slip), 0.0);
        assert_eq!(nodes.interface.rise(5000.0, -slip), rise);
        // Slow slip: a passage longer than the wall's diffusion time δ²/α = 0.48 s heats
        // through the wall, and the flash stops growing with the passage.
        let slow = |w: f64| nodes.interface.rise(100.0, w);
        let alpha = STEEL_CONDUCTIVITY / (STEEL_DENSITY * 434.0);
        assert!((3e-3 * 3e-3 / alpha - 0.48).abs() < 0.01);
        assert_eq!(slow(0.1), slow(1e-3));
        assert!(slow(10.0) < slow(1.0));
        assert_eq!(
            nodes.interface_temperature(400.0, 5000.0, slip),
            400.0 + rise
        );
    }

    /// The rise's rate against a central difference of the rise along straight-line p(t) and
    /// Δω(t), on both sides of the wall's diffusion time (a passage of (π/3)/Δω is 0.48 s at
    /// Δω = 2.18 rad/s) and with the slip negative; from no heat, the heat's own rate.
    #[test]
    fn the_interface_rise_rate_is_the_rise_differentiated() {
        let c = clutch();
        let nodes = Nodes::new(&ThermalParams::default(), &c);
        let i = &nodes.interface;
        for (p, dp, w, dw) in [
            (5000.0, -2.0e4, 69.0, -40.0),
            (800.0, 3.0e3, 12.0, 25.0),
            (300.0, -50.0, -20.0, 8.0),
            (100.0, 40.0, 1.0, 0.3),
        ] {
            let at = |t: f64| i.rise(p + dp * t, w + dw * t);
            let h = 1e-6;
            let numeric = (at(h) - at(-h)) / (2.0 * h);
            let rate = i.rise_rate(p, dp, w, dw);
            assert!(
                (rate - numeric).abs() <= 1e-6 * numeric.abs().max(1.0),
                "p {p} W, Δω {w} rad/s: {rate} K/s, numerically {numeric}"
            );
        }
        // From no heat: the rise grows with the heat (the rise is linear in it), or not at all.
        assert_eq!(i.rise_rate(0.0, -1e3, 50.0, 10.0), 0.0);
        let from_zero = nodes.interface_rate(2.5, (0.0, 1e3), (50.0, 1.0));
        assert!(
            (from_zero - (2.5 + i.rise(1e3, 50.0))).abs() < 1e-12,
            "{from_zero}"
        );
    }

    /// The default nodes, and a lining whose μ falls linearly from 0.45/0.4 (static/dynamic)
    /// at `cold` to 0.25/0.2 at `hot` (K).
    fn nodes_and_falling_table(cold: f64, hot: f64) -> (Nodes, FrictionTable) {
        let nodes = Nodes::new(&ThermalParams::default(), &clutch());
        let table =
            FrictionTable::new(vec![cold, hot], vec![0.45, 0.25], vec![0.4, 0.2]).expect("valid");
        (nodes, table)
    }

    #[test]
    fn the_interface_mu_solves_the_fixed_point_by_hand() {
        // μ_d falls linearly from 0.4 at 100 °C to 0.2 at 300 °C; the torque is 100 N·m per
        // unit μ at a slip of 100 rad/s on a drum at 150 °C. With c the rise per watt at this
        // slip, T_i = 150 °C + 1e4·c·μ and μ = 0.4 − 0.001·(T_i − 100 °C), so
        // μ = 0.35/(1 + 10·c).
        let (nodes, table) = nodes_and_falling_table(c_to_k(100.0), c_to_k(300.0));
        let per_watt = nodes.interface.rise(1.0, 100.0);
        let want = 0.35 / (1.0 + 10.0 * per_watt);
        let mu = nodes.interface_mu(&table, c_to_k(150.0), 100.0, |mu| 100.0 * mu);
        assert!((mu - want).abs() < 1e-12, "{mu} vs {want}");
        // The rise is real: without it μ would be the table's 0.35 at the drum.
        assert!(0.35 - mu > 1e-3, "{mu}");
        // A constant table gives its constant, whatever the heat.
        let flat = FrictionTable::new(vec![300.0], vec![0.2], vec![0.1]).expect("valid");
        assert_eq!(nodes.interface_mu(&flat, 500.0, 300.0, |mu| 1e3 * mu), 0.1);
        // Far past the table's end the last μ holds.
        let hot = nodes.interface_mu(&table, c_to_k(900.0), 100.0, |mu| 100.0 * mu);
        assert_eq!(hot, 0.2);
    }

    /// A torque that grows faster than μ, 100·μ + 400·μ² N·m, makes the fixed point a
    /// quadratic: with c the rise per watt, μ = 0.35 − 0.001·c·1e2·(100·μ + 400·μ²)·100, i.e.
    /// 40c·μ² + (1 + 10c)·μ − 0.35 = 0, whose positive root is the answer. Illinois' regula
    /// falsi reaches it in a handful of evaluations; plain regula falsi (no halving), or a
    /// search that stops only on an exact zero, takes more.
    #[test]
    fn the_interface_mu_converges_on_a_curved_fixed_point_in_few_evaluations() {
        const CALLS_BOUND: usize = 7;
        let (nodes, table) = nodes_and_falling_table(c_to_k(100.0), c_to_k(300.0));
        let k = nodes.interface.rise(1.0, 100.0);
        let (qa, qb, qc) = (40.0 * k, 1.0 + 10.0 * k, -0.35);
        let want = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let calls = std::cell::Cell::new(0);
        let mu = nodes.interface_mu(&table, c_to_k(150.0), 100.0, |mu| {
            calls.set(calls.get() + 1);
            100.0 * mu + 400.0 * mu * mu
        });
        assert!((mu - want).abs() < 1e-12, "{mu} vs {want}");
        assert!(calls.get() <= CALLS_BOUND, "{} evaluations", calls.get());
    }

    /// The mirror case: a torque that grows slower than μ, 100·μ − 100·μ² N·m, bends h(μ) the
    /// other way, so regula falsi keeps the other end of its bracket and Illinois halves that
    /// end's value instead. The fixed point μ = 0.35 − 0.001·c·(100·μ − 100·μ²)·100 is
    /// −10c·μ² + (1 + 10c)·μ − 0.35 = 0, whose smaller root is the answer.
    #[test]
    fn the_interface_mu_converges_on_a_fixed_point_curved_the_other_way() {
        const CALLS_BOUND: usize = 7;
        let (nodes, table) = nodes_and_falling_table(c_to_k(100.0), c_to_k(300.0));
        let k = nodes.interface.rise(1.0, 100.0);
        let (qa, qb, qc) = (-10.0 * k, 1.0 + 10.0 * k, -0.35);
        let want = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let calls = std::cell::Cell::new(0);
        let mu = nodes.interface_mu(&table, c_to_k(150.0), 100.0, |mu| {
            calls.set(calls.get() + 1);
            100.0 * mu - 100.0 * mu * mu
        });
        assert!((mu - want).abs() < 1e-12, "{mu} vs {want}");
        assert!(calls.get() <= CALLS_BOUND, "{} evaluations", calls.get());
    }

    /// A lining whose μ drops from 0.4 to 0.2 within 1 mK of 200 °C makes h(μ) so steep
    /// (about 2e6 per unit μ) that rounding keeps |h| far above 1e-15 near the root: the
    /// search must end on its bracket's width. With s the interface rise per unit μ (K),
    /// μ = 0.4 − 0.2·(150 + s·μ − 200)/1e-3, so μ = (0.4 + 1e4)/(1 + 200·s); s is chosen so
    /// that the root sits near 0.3.
    #[test]
    fn the_interface_mu_of_a_steep_table_ends_on_its_bracket() {
        const CALLS_BOUND: usize = 14;
        let (nodes, table) = nodes_and_falling_table(c_to_k(200.0), c_to_k(200.0) + 1e-3);
        let slip = 100.0;
        let per_watt = nodes.interface.rise(1.0, slip);
        let torque_per_mu = 50.0 / (0.3 * per_watt * slip);
        let s = per_watt * slip * torque_per_mu;
        let want = (0.4 + 1e4) / (1.0 + 200.0 * s);
        let calls = std::cell::Cell::new(0);
        let mu = nodes.interface_mu(&table, c_to_k(150.0), slip, |mu| {
            calls.set(calls.get() + 1);
            torque_per_mu * mu
        });
        assert!((mu - want).abs() < 1e-9, "{mu} vs {want}");
        assert!(calls.get() <= CALLS_BOUND, "{} evaluations", calls.get());
    }

    #[test]
    fn the_drum_radiates_by_stefan_boltzmann() {
        // ε·σ·A·(T⁴ − T_a⁴) with ε 0.7, A 0.03 m²: at 300 °C 119 W, 1.8 times the still-air
        // 0.24 W/K·275 K = 66 W; at 150 °C 28.7 W against 30 W.
        let c = clutch();
        let no_cooling = Cooling {
            still: 0.0,
            at_10_m_s: 0.0,
        };
        let params = ThermalParams {
            drum_cooling: no_cooling,
            shoe_cooling: no_cooling,
            contact_conductance: 0.0,
            ..Default::default()
        };
        let nodes = Nodes::new(&params, &c);
        let radiated = |t_c: f64| nodes.rates(c_to_k(t_c), nodes.ambient, 0.0, 0.0, 0.0, false);
        let at_300 = -radiated(300.0).drum * nodes.drum_capacity;
        assert!((at_300 - 119.0).abs() < 0.5, "{at_300}");
        assert!((at_300 / (0.24 * 275.0) - 1.8).abs() < 0.01);
        let at_150 = -radiated(150.0).drum * nodes.drum_capacity;
        assert!((at_150 - 28.7).abs() < 0.2, "{at_150}");
        assert_eq!(radiated(25.0).drum, 0.0);
        // The cooling power the energy balance counts includes it.
        assert!((radiated(300.0).cooling - at_300).abs() < 1e-9 * at_300);
    }
}
