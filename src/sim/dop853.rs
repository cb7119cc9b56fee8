//! The Dormand–Prince 8(5,3) pair with its 7th-order dense output: Hairer, Nørsett & Wanner,
//! *Solving ODEs I* (2nd ed., 1993), §II.10, and the coefficients of their `dop853` code
//! (Université de Genève). Twelve stages a step, the last at the step's end (its derivative is
//! the next step's first stage); the error is the code's blend of the 5th- and 3rd-order
//! estimates, so it stays honest where the 5th-order one happens to vanish. The dense output
//! costs three more stages and is built only for the steps that need it ([`Dop853::dense`]).
//!
//! At the tight tolerances a drive cycle needs (rtol 5e-10), eight orders take steps several
//! times longer than the 5th-order pair's for fewer evaluations in all; `bench sim` measures it.

// The coefficients are written with the digits of the published tables (more than an f64
// holds); each literal rounds to the nearest f64, which is what the tables mean.
#![allow(clippy::excessive_precision)]

use super::integrator::{Control, MAX_TRIES, Step, StepTooSmall, Tolerances, axpy, first_try};

/// Nodes c_i of the stages 2 to 12 (stage 1 at 0, 12 at 1) and of the dense-output stages
/// 14 to 16.
const C: [f64; 17] = [
    0.0,
    0.0,
    0.526_001_519_587_677_3e-1,
    0.789_002_279_381_516e-1,
    0.118_350_341_907_227_4,
    0.281_649_658_092_772_6,
    1.0 / 3.0,
    0.25,
    0.307_692_307_692_307_7,
    0.651_282_051_282_051_3,
    0.6,
    0.857_142_857_142_857_1,
    1.0,
    1.0,
    0.1,
    0.2,
    0.777_777_777_777_777_8,
];

/// The coupling coefficients a_ij of stages 2 to 12, as (j, a_ij) with j 1-based; zero terms
/// left out.
const A: [&[(usize, f64)]; 13] = [
    &[],
    &[],
    &[(1, 5.260_015_195_876_773e-2)],
    &[(1, 1.972_505_698_453_79e-2), (2, 5.917_517_095_361_37e-2)],
    &[(1, 2.958_758_547_680_685e-2), (3, 8.876_275_643_042_055e-2)],
    &[
        (1, 2.413_651_341_592_667e-1),
        (3, -8.845_494_793_282_861e-1),
        (4, 9.248_340_032_617_92e-1),
    ],
    &[
        (1, 3.703_703_703_703_703_7e-2),
        (4, 1.708_286_087_294_738_7e-1),
        (5, 1.254_676_875_668_224_2e-1),
    ],
    &[
        (1, 3.710_937_5e-2),
        (4, 1.702_522_110_195_440_4e-1),
        (5, 6.021_653_898_045_596e-2),
        (6, -1.757_812_5e-2),
    ],
    &[
        (1, 3.709_200_011_850_479e-2),
        (4, 1.703_839_257_122_4e-1),
        (5, 1.072_620_304_463_732_8e-1),
        (6, -1.531_943_774_862_440_2e-2),
        (7, 8.273_789_163_814_023e-3),
    ],
    &[
        (1, 6.241_109_587_160_757e-1),
        (4, -3.360_892_629_446_941),
        (5, -8.682_193_468_417_26e-1),
        (6, 2.759_209_969_944_671e1),
        (7, 2.015_406_755_047_789_4e1),
        (8, -4.348_988_418_106_996e1),
    ],
    &[
        (1, 4.776_625_364_382_643_7e-1),
        (4, -2.488_114_619_971_667_6),
        (5, -5.902_908_268_368_43e-1),
        (6, 2.123_005_144_818_119_4e1),
        (7, 1.527_923_363_288_242_4e1),
        (8, -3.328_821_096_898_486e1),
        (9, -2.033_120_170_850_862_6e-2),
    ],
    &[
        (1, -9.371_424_300_859_873e-1),
        (4, 5.186_372_428_844_064),
        (5, 1.091_437_348_996_729_6),
        (6, -8.149_787_010_746_926),
        (7, -1.852_006_565_999_696e1),
        (8, 2.273_948_709_935_050_5e1),
        (9, 2.493_605_552_679_652_4),
        (10, -3.046_764_471_898_219_5),
    ],
    &[
        (1, 2.273_310_147_516_538),
        (4, -1.053_449_546_673_725e1),
        (5, -2.000_872_058_224_862_5),
        (6, -1.795_893_186_311_88e1),
        (7, 2.794_888_452_941_996e1),
        (8, -2.858_998_277_135_023_7),
        (9, -8.872_856_933_530_63),
        (10, 1.236_056_717_579_430_3e1),
        (11, 6.433_927_460_157_636e-1),
    ],
];

/// The 8th-order weights b_j (stages 1, 6 to 12).
const B: [(usize, f64); 8] = [
    (1, 5.429_373_411_656_876e-2),
    (6, 4.450_312_892_752_409),
    (7, 1.891_517_899_314_500_3),
    (8, -5.801_203_960_010_585),
    (9, 3.111_643_669_578_199e-1),
    (10, -1.521_609_496_625_160_8e-1),
    (11, 2.013_654_008_040_303_4e-1),
    (12, 4.471_061_572_777_259e-2),
];

/// The 3rd-order estimate's weights (stages 1, 9, 12), against the 8th-order solution.
const BHH: [(usize, f64); 3] = [
    (1, 0.244_094_488_188_976_38),
    (9, 0.733_846_688_281_611_9),
    (12, 0.220_588_235_294_117_66e-1),
];

/// The 5th-order error estimate's weights (stages 1, 6 to 12).
const ER: [(usize, f64); 8] = [
    (1, 0.131_200_449_941_948_8e-1),
    (6, -0.122_515_644_637_620_44e1),
    (7, -0.495_758_949_657_250_2),
    (8, 0.166_437_718_245_498_65e1),
    (9, -0.350_328_848_749_973_7),
    (10, 0.334_179_118_713_017_5),
    (11, 0.819_232_064_851_157_1e-1),
    (12, -0.223_553_078_638_862_95e-1),
];

/// The dense-output stages 14 to 16 (stage 13 is f at the step's end).
const A_DENSE: [&[(usize, f64)]; 3] = [
    &[
        (1, 5.616_750_228_304_795e-2),
        (7, 2.535_002_102_166_248e-1),
        (8, -2.462_390_374_708_025e-1),
        (9, -1.241_914_232_638_163_6e-1),
        (10, 1.532_917_982_787_657e-1),
        (11, 8.201_052_295_634_69e-3),
        (12, 7.567_897_660_545_7e-3),
        (13, -8.298e-3),
    ],
    &[
        (1, 3.183_464_816_350_214e-2),
        (6, 2.830_090_967_236_677_6e-2),
        (7, 5.354_198_830_743_857e-2),
        (8, -5.492_374_857_139_099e-2),
        (11, -1.083_473_286_972_493_2e-4),
        (12, 3.825_710_908_356_584e-4),
        (13, -3.404_650_086_874_045_6e-4),
        (14, 1.413_124_436_746_325e-1),
    ],
    &[
        (1, -4.288_963_015_837_919e-1),
        (6, -4.697_621_415_361_164),
        (7, 7.683_421_196_062_599),
        (8, 4.068_989_818_397_11),
        (9, 3.567_271_874_552_811e-1),
        (13, -1.399_024_165_159_014_7e-3),
        (14, 2.947_514_789_152_772_3),
        (15, -9.150_958_472_179_87),
    ],
];

/// The dense-output coefficients d_4j..d_7j over the stages (1, 6 to 16).
const D: [[(usize, f64); 12]; 4] = [
    [
        (1, -0.842_893_827_610_901_3e1),
        (6, 0.566_714_953_519_377_8),
        (7, -0.306_894_994_594_989_2e1),
        (8, 0.238_466_765_651_207e1),
        (9, 0.211_703_458_244_502_83e1),
        (10, -0.871_391_583_777_973),
        (11, 0.224_043_743_026_078_83e1),
        (12, 0.631_578_778_769_468_8),
        (13, -0.889_903_364_513_333_1e-1),
        (14, 0.181_485_055_208_547_27e2),
        (15, -0.919_463_239_247_835_5e1),
        (16, -0.443_603_638_759_489_4e1),
    ],
    [
        (1, 0.104_275_086_425_791_35e2),
        (6, 0.242_283_491_775_258_2e3),
        (7, 0.165_200_451_717_270_28e3),
        (8, -0.374_546_754_722_690_2e3),
        (9, -0.221_136_668_531_253_06e2),
        (10, 0.773_343_266_847_226_4e1),
        (11, -0.306_740_847_310_893_98e2),
        (12, -0.933_213_052_643_022_8e1),
        (13, 0.156_972_381_217_708_44e2),
        (14, -0.311_394_032_195_651_8e2),
        (15, -0.935_292_435_884_447_8e1),
        (16, 0.358_168_414_863_940_84e2),
    ],
    [
        (1, 0.199_850_532_420_024_34e2),
        (6, -0.387_037_308_749_351_8e3),
        (7, -0.189_178_138_195_167_57e3),
        (8, 0.527_808_159_205_423_6e3),
        (9, -0.115_739_025_399_596_3e2),
        (10, 0.688_123_269_469_63e1),
        (11, -0.100_060_509_669_108_38e1),
        (12, 0.777_713_779_805_344_3),
        (13, -0.277_820_575_235_350_84e1),
        (14, -0.601_966_952_312_641_2e2),
        (15, 0.843_204_055_066_771_6e2),
        (16, 0.119_922_911_361_827_9e2),
    ],
    [
        (1, -0.256_939_334_627_037_5e2),
        (6, -0.154_189_748_690_236_43e3),
        (7, -0.231_529_379_176_045_5e3),
        (8, 0.357_639_117_910_614_1e3),
        (9, 0.934_053_241_836_243_1e2),
        (10, -0.374_583_231_364_516_3e2),
        (11, 0.104_099_649_508_962_3e3),
        (12, 0.298_402_934_266_605_03e2),
        (13, -0.435_334_565_900_111_4e2),
        (14, 0.963_245_539_591_882_8e2),
        (15, -0.391_772_616_756_154_4e2),
        (16, -0.149_726_836_257_985_63e3),
    ],
];

/// The most h·|λ| the next step may take, λ the Jacobian's dominant eigenvalue as
/// [`stiffness`] estimates it. The pair is stable to h·|λ| ≈ 6.1 on the negative real axis
/// (the bound of Hairer's DOP853 stiffness test); a controller left to itself rides that edge,
/// where a fifth of the attempts are rejected and the dense output inside a step is 100 times
/// further off than its ends. A rider of 24 times the default gain (7.2 per km/h) closes its
/// speed loop at about 160 /s: at the edge, an upshift whose guard crept to zero came 2.2 ms
/// after its 1e-12 reference; at 4, 2.6 µs, for 8 % more attempts (at 5, one of 358 random
/// rides was still 0.3 ms off; at 3 the default ride's events moved past 1e-6 s of their
/// reference).
pub(super) const STIFF_STEP: f64 = 4.0;

/// |λ| of the Jacobian's dominant eigenvalue, 1/s, estimated from two states at the step's end
/// and their derivatives, over the components the error estimate controls, each in units of
/// its error scale `scale(i)` (so that no unit, J or rad/s, outweighs the others):
/// ‖f(y1) − f(y12)‖ / ‖y1 − y12‖ (Hairer & Wanner, *Solving Ordinary Differential Equations
/// II*, §IV.2, and their DOP853's test, there unweighted). Zero where the two states are the
/// same.
pub(super) fn stiffness<const N: usize>(
    components: &[usize],
    scale: impl Fn(usize) -> f64,
    (f1, f12): (&[f64; N], &[f64; N]),
    (y1, y12): (&[f64; N], &[f64; N]),
) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for &i in components {
        let w = 1.0 / scale(i);
        num += ((f1[i] - f12[i]) * w).powi(2);
        den += ((y1[i] - y12[i]) * w).powi(2);
    }
    if den > 0.0 { (num / den).sqrt() } else { 0.0 }
}

/// The stepper's memory between steps ([`Control`], as the 5(4) pair's), and the stages of
/// the last accepted step, kept for its dense output.
#[derive(Debug, Clone)]
pub struct Dop853<const N: usize> {
    /// Tolerances, step size, counters.
    pub c: Control<N>,
    /// Stages 1 to 16 of the last accepted step (index = stage; 0 unused), its start and state.
    k: Box<[[f64; N]; 17]>,
    last: Option<(f64, f64, [f64; N])>,
    reject: bool,
}

impl<const N: usize> Dop853<N> {
    /// A stepper that starts with step `h0`, controlling every component.
    pub fn new(tol: Tolerances, h0: f64) -> Self {
        Dop853 {
            c: Control::new(tol, h0),
            k: Box::new([[0.0; N]; 17]),
            last: None,
            reject: false,
        }
    }

    /// Takes one accepted step from (t, y) with derivative f0 = f(t, y), no longer than
    /// `h_limit`. The step's dense output is not built: [`Dop853::dense`] builds it.
    pub fn step(
        &mut self,
        f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
        t: f64,
        y: &[f64; N],
        f0: &[f64; N],
        h_limit: f64,
    ) -> Result<Step<N>, StepTooSmall> {
        let proposed = self.c.h.min(self.c.tol.max_step);
        let mut h = first_try(proposed, h_limit);
        let mut tries = 0;
        loop {
            tries += 1;
            if h <= 1e-14 * t.abs().max(1.0) || tries > MAX_TRIES {
                return Err(StepTooSmall { t, h });
            }
            let k = &mut *self.k;
            k[1] = *f0;
            // Each stage's sum spelled out over fixed-size arrays, so it unrolls like the
            // 5th-order pair's (a loop over the tables' slices cost more than the stages).
            k[2] = f(t + C[2] * h, &axpy(y, h, [(A[2][0].1, &k[1])]));
            k[3] = f(
                t + C[3] * h,
                &axpy(y, h, [(A[3][0].1, &k[1]), (A[3][1].1, &k[2])]),
            );
            k[4] = f(
                t + C[4] * h,
                &axpy(y, h, [(A[4][0].1, &k[1]), (A[4][1].1, &k[3])]),
            );
            k[5] = f(
                t + C[5] * h,
                &axpy(
                    y,
                    h,
                    [(A[5][0].1, &k[1]), (A[5][1].1, &k[3]), (A[5][2].1, &k[4])],
                ),
            );
            k[6] = f(
                t + C[6] * h,
                &axpy(
                    y,
                    h,
                    [(A[6][0].1, &k[1]), (A[6][1].1, &k[4]), (A[6][2].1, &k[5])],
                ),
            );
            k[7] = f(
                t + C[7] * h,
                &axpy(
                    y,
                    h,
                    [
                        (A[7][0].1, &k[1]),
                        (A[7][1].1, &k[4]),
                        (A[7][2].1, &k[5]),
                        (A[7][3].1, &k[6]),
                    ],
                ),
            );
            k[8] = f(
                t + C[8] * h,
                &axpy(
                    y,
                    h,
                    [
                        (A[8][0].1, &k[1]),
                        (A[8][1].1, &k[4]),
                        (A[8][2].1, &k[5]),
                        (A[8][3].1, &k[6]),
                        (A[8][4].1, &k[7]),
                    ],
                ),
            );
            k[9] = f(
                t + C[9] * h,
                &axpy(
                    y,
                    h,
                    [
                        (A[9][0].1, &k[1]),
                        (A[9][1].1, &k[4]),
                        (A[9][2].1, &k[5]),
                        (A[9][3].1, &k[6]),
                        (A[9][4].1, &k[7]),
                        (A[9][5].1, &k[8]),
                    ],
                ),
            );
            k[10] = f(
                t + C[10] * h,
                &axpy(
                    y,
                    h,
                    [
                        (A[10][0].1, &k[1]),
                        (A[10][1].1, &k[4]),
                        (A[10][2].1, &k[5]),
                        (A[10][3].1, &k[6]),
                        (A[10][4].1, &k[7]),
                        (A[10][5].1, &k[8]),
                        (A[10][6].1, &k[9]),
                    ],
                ),
            );
            k[11] = f(
                t + C[11] * h,
                &axpy(
                    y,
                    h,
                    [
                        (A[11][0].1, &k[1]),
                        (A[11][1].1, &k[4]),
                        (A[11][2].1, &k[5]),
                        (A[11][3].1, &k[6]),
                        (A[11][4].1, &k[7]),
                        (A[11][5].1, &k[8]),
                        (A[11][6].1, &k[9]),
                        (A[11][7].1, &k[10]),
                    ],
                ),
            );
            // Stage 12 sits at the step's end (c = 1), like y1: the two give the stiffness
            // estimate below.
            let y12 = axpy(
                y,
                h,
                [
                    (A[12][0].1, &k[1]),
                    (A[12][1].1, &k[4]),
                    (A[12][2].1, &k[5]),
                    (A[12][3].1, &k[6]),
                    (A[12][4].1, &k[7]),
                    (A[12][5].1, &k[8]),
                    (A[12][6].1, &k[9]),
                    (A[12][7].1, &k[10]),
                    (A[12][8].1, &k[11]),
                ],
            );
            k[12] = f(t + C[12] * h, &y12);
            let b8 = axpy(
                &[0.0; N],
                1.0,
                [
                    (B[0].1, &k[B[0].0]),
                    (B[1].1, &k[B[1].0]),
                    (B[2].1, &k[B[2].0]),
                    (B[3].1, &k[B[3].0]),
                    (B[4].1, &k[B[4].0]),
                    (B[5].1, &k[B[5].0]),
                    (B[6].1, &k[B[6].0]),
                    (B[7].1, &k[B[7].0]),
                ],
            );
            let y1: [f64; N] = std::array::from_fn(|i| y[i] + h * b8[i]);
            self.c.evaluations += 11;
            // The error: Hairer's blend of the 5th-order estimate and the 3rd-order one.
            let e5 = axpy(
                &[0.0; N],
                1.0,
                [
                    (ER[0].1, &k[ER[0].0]),
                    (ER[1].1, &k[ER[1].0]),
                    (ER[2].1, &k[ER[2].0]),
                    (ER[3].1, &k[ER[3].0]),
                    (ER[4].1, &k[ER[4].0]),
                    (ER[5].1, &k[ER[5].0]),
                    (ER[6].1, &k[ER[6].0]),
                    (ER[7].1, &k[ER[7].0]),
                ],
            );
            let bhh = axpy(
                &[0.0; N],
                1.0,
                [
                    (BHH[0].1, &k[BHH[0].0]),
                    (BHH[1].1, &k[BHH[1].0]),
                    (BHH[2].1, &k[BHH[2].0]),
                ],
            );
            let (mut err5, mut err3) = (0.0, 0.0);
            let controlled = self.c.components.controlled();
            for &i in controlled {
                let sc = self.c.scale(y[i], y1[i]);
                let e3 = b8[i] - bhh[i];
                err3 += (e3 / sc) * (e3 / sc);
                err5 += (e5[i] / sc) * (e5[i] / sc);
            }
            let deno = match err5 + 0.01 * err3 {
                d if d > 0.0 => d,
                _ => 1.0,
            };
            let err = h.abs() * err5 * (1.0 / (controlled.len().max(1) as f64 * deno)).sqrt();
            let accepted = err <= 1.0;
            self.c.log(h, err);
            if !err.is_finite() {
                self.c.rejected += 1;
                self.reject = true;
                h *= 0.1;
                continue;
            }
            if accepted {
                let scale = if err == 0.0 {
                    6.0
                } else {
                    (0.9 * err.powf(-0.125)).clamp(0.333, 6.0)
                };
                let scale = if self.reject { scale.min(1.0) } else { scale };
                // A step cut short by the caller's limit (a breakpoint) says nothing against
                // the longer step proposed before it, when its own error would allow more.
                let next = if h < proposed && scale >= 6.0 {
                    (h * scale).max(proposed)
                } else {
                    h * scale
                };
                self.reject = false;
                let f1 = f(t + h, &y1);
                self.c.evaluations += 1;
                self.c.h = next.min(self.c.tol.max_step);
                // Not from a step the caller cut short: its last stage can sit within rounding
                // of its end, and the estimate is noise there.
                if !(h == h_limit && h_limit < proposed) {
                    let c = &self.c;
                    let scale = |i: usize| c.scale(y[i], y1[i]);
                    let lambda =
                        stiffness(c.components.controlled(), scale, (&f1, &k[12]), (&y1, &y12));
                    // At most a sixth of this step off the next at once, whatever the estimate.
                    if lambda.is_finite() && lambda > 0.0 {
                        self.c.h = self.c.h.min((STIFF_STEP / lambda).max(h / 6.0));
                    }
                }
                self.k[13] = f1;
                self.last = Some((t, h, *y));
                return Ok(Step::without_dense(t, h, y1, f1));
            }
            self.c.rejected += 1;
            self.reject = true;
            h *= (0.9 * err.powf(-0.125)).max(0.333);
        }
    }

    /// Stages 2 to 11 of the last accepted step, those strictly inside it, with their
    /// nodes ([`super::integrator::Stepper::inside_stages`]).
    pub fn inside_stages(&self) -> (&'static [f64], &[[f64; N]]) {
        (&C[2..=11], &self.k[2..=11])
    }

    /// Builds the 7th-order dense output of `step`, the last step this stepper took (three
    /// more evaluations; nothing when it is built already).
    pub fn dense(&mut self, f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N], step: &mut Step<N>) {
        if step.has_dense() {
            return;
        }
        let Some((t, h, y0)) = self.last else {
            return;
        };
        debug_assert!(t == step.t0 && h == step.h, "dense output of another step");
        let k = &mut *self.k;
        k[14] = f(
            t + C[14] * h,
            &axpy(
                &y0,
                h,
                [
                    (A_DENSE[0][0].1, &k[1]),
                    (A_DENSE[0][1].1, &k[7]),
                    (A_DENSE[0][2].1, &k[8]),
                    (A_DENSE[0][3].1, &k[9]),
                    (A_DENSE[0][4].1, &k[10]),
                    (A_DENSE[0][5].1, &k[11]),
                    (A_DENSE[0][6].1, &k[12]),
                    (A_DENSE[0][7].1, &k[13]),
                ],
            ),
        );
        k[15] = f(
            t + C[15] * h,
            &axpy(
                &y0,
                h,
                [
                    (A_DENSE[1][0].1, &k[1]),
                    (A_DENSE[1][1].1, &k[6]),
                    (A_DENSE[1][2].1, &k[7]),
                    (A_DENSE[1][3].1, &k[8]),
                    (A_DENSE[1][4].1, &k[11]),
                    (A_DENSE[1][5].1, &k[12]),
                    (A_DENSE[1][6].1, &k[13]),
                    (A_DENSE[1][7].1, &k[14]),
                ],
            ),
        );
        k[16] = f(
            t + C[16] * h,
            &axpy(
                &y0,
                h,
                [
                    (A_DENSE[2][0].1, &k[1]),
                    (A_DENSE[2][1].1, &k[6]),
                    (A_DENSE[2][2].1, &k[7]),
                    (A_DENSE[2][3].1, &k[8]),
                    (A_DENSE[2][4].1, &k[9]),
                    (A_DENSE[2][5].1, &k[13]),
                    (A_DENSE[2][6].1, &k[14]),
                    (A_DENSE[2][7].1, &k[15]),
                ],
            ),
        );
        self.c.evaluations += 3;
        let mut r = [[0.0; N]; 8];
        for i in 0..N {
            let ydiff = step.y1[i] - y0[i];
            let bspl = h * k[1][i] - ydiff;
            r[0][i] = y0[i];
            r[1][i] = ydiff;
            r[2][i] = bspl;
            r[3][i] = ydiff - h * k[13][i] - bspl;
            for (row, d) in D.iter().enumerate() {
                let mut acc = 0.0;
                for &(j, c) in d {
                    acc += c * k[j][i];
                }
                r[4 + row][i] = h * acc;
            }
        }
        step.set_dense(r);
    }
}

#[cfg(test)]
mod tests {
    use super::super::integrator::Method;
    use super::super::integrator::tests::{fixed_steps, fixed_t};
    use super::*;

    /// y' = −y and the oscillator y'' = −y: exact solutions known.
    fn rhs(_t: f64, y: &[f64; 3]) -> [f64; 3] {
        [-y[0], y[2], -y[1]]
    }

    /// Fixed steps of size h to t = 5 (max_step h, tolerances so loose nothing is rejected).
    fn fixed(h: f64) -> [f64; 3] {
        fixed_steps(Method::Dop853, rhs, [1.0, 0.0, 1.0], 5.0, h)
    }

    fn error(y: &[f64; 3]) -> f64 {
        let exact = [(-5.0f64).exp(), 5.0f64.sin(), 5.0f64.cos()];
        (0..3).map(|i| (y[i] - exact[i]).abs()).fold(0.0, f64::max)
    }

    /// Halving the step divides the global error by 2⁸ = 256 for an 8th-order method (by 32
    /// for a 5th-order one): a wrong coefficient drops the order and fails this.
    #[test]
    fn the_global_error_falls_as_the_eighth_power_of_the_step() {
        let (e1, e2) = (error(&fixed(0.5)), error(&fixed(0.25)));
        let order = (e1 / e2).log2();
        assert!(
            order > 7.5 && order < 8.8,
            "observed order {order}: {e1:e} → {e2:e}"
        );
        assert!(error(&fixed(0.125)) < 1e-11);
    }

    /// The published tableau's own identities, checked on the transcribed digits: each stage
    /// reads the time its coefficients imply (c_i = Σ_j a_ij, which no autonomous test and
    /// barely any non-autonomous one can see for the stages whose weight is 0), the 8th-order
    /// weights integrate t^(k−1) exactly for k = 1..8 (Σ b_j c_j^(k−1) = 1/k), the 3rd-order
    /// weights sum to 1 and the 5th-order error weights to 0.
    #[test]
    fn the_tableau_satisfies_its_row_sums_and_quadrature_conditions() {
        for (i, row) in A.iter().enumerate().skip(2) {
            let sum: f64 = row.iter().map(|&(_, a)| a).sum();
            assert!(
                (sum - C[i]).abs() < 1e-14,
                "stage {i}: Σa = {sum}, c = {}",
                C[i]
            );
        }
        for k in 1..=8 {
            let q: f64 = B.iter().map(|&(j, b)| b * C[j].powi(k - 1)).sum();
            assert!((q - 1.0 / f64::from(k)).abs() < 1e-13, "k = {k}: {q}");
        }
        let bhh: f64 = BHH.iter().map(|&(_, b)| b).sum();
        assert!((bhh - 1.0).abs() < 1e-15, "{bhh}");
        let er: f64 = ER.iter().map(|&(_, e)| e).sum();
        assert!(er.abs() < 1e-14, "{er}");
    }

    /// Eighth order where the right-hand side depends on time too (y0' = cos t, y1' = −2t·y1:
    /// the stages' nodes matter only where f reads t; the oscillator above passes with any).
    #[test]
    fn eighth_order_where_the_right_hand_side_depends_on_time() {
        // (From h = 0.5 the error is not yet asymptotic: 6.6.)
        let (e1, e2) = (
            fixed_t(Method::Dop853, 0.25),
            fixed_t(Method::Dop853, 0.125),
        );
        let order = (e1 / e2).log2();
        assert!(order > 7.5 && order < 9.0, "order {order}: {e1:e} → {e2:e}");
    }

    /// The dense output is of 7th order inside a step: one step of 0.5 on the oscillator
    /// matches sin t to 1e-9 everywhere, and halving the step gains about 2⁸.
    #[test]
    fn the_dense_output_is_accurate_inside_a_step() {
        let worst = |h: f64| {
            let tol = Tolerances {
                rtol: 1.0,
                atol: 1.0,
                max_step: h,
            };
            let mut st = Dop853::new(tol, h);
            let y = [0.0, 0.0, 1.0];
            let f0 = rhs(0.0, &y);
            let mut s = st.step(&mut rhs, 0.0, &y, &f0, h).expect("step");
            assert!(!s.has_dense());
            st.dense(&mut rhs, &mut s);
            (1..20)
                .map(|k| {
                    let t = h * k as f64 / 20.0;
                    (s.at(t)[1] - t.sin()).abs()
                })
                .fold(0.0, f64::max)
        };
        let (w1, w2) = (worst(0.5), worst(0.25));
        assert!(w1 < 1e-9, "{w1:e}");
        let order = (w1 / w2).log2();
        assert!(order > 6.5, "dense order {order}: {w1:e} → {w2:e}");
    }

    /// The Prothero–Robinson problem y' = −λ(y − sin t) + cos t, y(0) = 0, whose solution is
    /// sin t: with λ = 1000 its steps are bound by stability, not by accuracy (sin t alone
    /// would take steps of about 0.3 at 1e-6). The stiffness estimate is λ itself (the problem
    /// is linear in y), so no step but the first is longer than STIFF_STEP/λ, the steps sit
    /// at that bound, and the solution, at the steps' ends and inside them, meets the
    /// tolerance.
    #[test]
    fn a_stiff_problem_steps_at_the_stiffness_bound_and_stays_accurate() {
        const LAMBDA: f64 = 1000.0;
        let mut f = |t: f64, y: &[f64; 1]| [-LAMBDA * (y[0] - t.sin()) + t.cos()];
        // By hand: Δf = (2, 6), Δy = (2, 2) in units of scales 1 and 2: (2, 3)/(2, 1), √13/√5.
        let lambda = stiffness(
            &[0, 1],
            |i| [1.0, 2.0][i],
            (&[3.0, 7.0], &[1.0, 1.0]),
            (&[2.0, 2.0], &[0.0, 0.0]),
        );
        assert!((lambda - (13.0_f64 / 5.0).sqrt()).abs() < 1e-15, "{lambda}");
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-6,
            max_step: 1.0,
        };
        let mut st = Dop853::new(tol, 1e-4);
        let (mut t, mut y) = (0.0, [0.0]);
        let mut f0 = f(t, &y);
        let (mut bounds, mut worst) = (Vec::new(), 0.0_f64);
        while t < 2.0 {
            let mut s = st.step(&mut f, t, &y, &f0, 2.0 - t).expect("step");
            st.dense(&mut f, &mut s);
            for k in 0..=4 {
                let tk = t + s.h * f64::from(k) / 4.0;
                worst = worst.max((s.at(tk)[0] - tk.sin()).abs());
            }
            if t > 0.0 && s.t1() < 2.0 {
                bounds.push(s.h * LAMBDA);
            }
            (t, y, f0) = (s.t1(), s.y1, s.f1);
        }
        let most = bounds.iter().copied().fold(0.0, f64::max);
        // The first steps grow from 0.1/λ by the controller's factor of 6 at most.
        let least = bounds[2..].iter().copied().fold(f64::INFINITY, f64::min);
        assert!(most <= STIFF_STEP * (1.0 + 1e-9), "h·λ up to {most}");
        assert!(
            bounds.len() > 300 && least > 0.9 * STIFF_STEP,
            "{least}, {}",
            bounds.len()
        );
        assert!(worst < 1e-6, "{worst:e}");
    }

    /// A step the caller cut short says nothing of stiffness (its last stage can sit within
    /// rounding of its end): on the Prothero–Robinson problem (λ = 1000) a step cut to 1e-3
    /// (its estimate is λ, and would hold the next step to 0.004) leaves the proposal of 0.1 as
    /// it was, where a step rejected below the caller's limit holds the next to h·λ ≤
    /// STIFF_STEP.
    #[test]
    fn a_step_cut_short_leaves_the_stiffness_bound_alone() {
        const LAMBDA: f64 = 1000.0;
        let mut f = |t: f64, y: &[f64; 1]| [-LAMBDA * (y[0] - t.sin()) + t.cos()];
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-6,
            max_step: 1.0,
        };
        let (y, f0) = ([0.0], f(0.0, &[0.0]));
        let mut cut = Dop853::new(tol, 0.1);
        let s = cut.step(&mut f, 0.0, &y, &f0, 1e-3).expect("step");
        assert_eq!((s.h, cut.c.h), (1e-3, 0.1));
        let mut retried = Dop853::new(tol, 0.1);
        let s = retried.step(&mut f, 0.0, &y, &f0, 0.09).expect("step");
        assert!(s.h < 0.09 && retried.c.rejected > 0, "{}", s.h);
        assert!(
            retried.c.h * LAMBDA <= STIFF_STEP * (1.0 + 1e-9),
            "{}",
            retried.c.h
        );
    }

    /// Adaptive: the tolerance is met, and 10⁴ tighter costs about 10^(4/8) ≈ 3× the steps.
    #[test]
    fn adaptive_steps_meet_the_tolerance() {
        const PINNED_N6: usize = 9;
        const PINNED_N10: usize = 18;
        let run = |rtol: f64| {
            let tol = Tolerances {
                rtol,
                atol: rtol,
                max_step: 1.0,
            };
            let mut st = Dop853::new(tol, 1e-3);
            let (mut t, mut y) = (0.0, [1.0, 0.0, 1.0]);
            let mut f0 = rhs(t, &y);
            let mut n = 0;
            while t < 5.0 {
                let s = st.step(&mut rhs, t, &y, &f0, 5.0 - t).expect("step");
                (t, y, f0) = (s.t1(), s.y1, s.f1);
                n += 1;
                // A broken error estimate shrinks the steps without end: fail, not hang.
                assert!(n < 10_000, "runaway: {n} steps by t = {t}");
            }
            (error(&y), n)
        };
        let ((e6, n6), (e10, n10)) = (run(1e-6), run(1e-10));
        assert!(e6 < 1e-5 && e10 < 1e-9, "{e6:e} {e10:e}");
        let ratio = n10 as f64 / n6 as f64;
        assert!(ratio > 1.5 && ratio < 5.0, "{n6} → {n10} steps");
        // Pinned: the counts follow from Hairer's error norm and step controller alone, so a
        // changed constant or operator in either moves them (floating point is deterministic
        // here: no timing, no threads).
        assert_eq!(
            (n6, n10),
            (PINNED_N6, PINNED_N10),
            "steps at 1e-6 and 1e-10"
        );
    }

    /// A step cut short by the caller's limit (a breakpoint just ahead) says nothing against
    /// the longer step proposed before it: when the short step's error allows its largest
    /// growth (×6), the proposal comes back, not 6 × the short step.
    #[test]
    fn a_step_cut_short_by_a_breakpoint_keeps_the_proposal_before_it() {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-8,
            max_step: 1.0,
        };
        let mut st = Dop853::new(tol, 0.2);
        let (t, y) = (0.0, [1.0, 0.0, 1.0]);
        let f0 = rhs(t, &y);
        let s = st.step(&mut rhs, t, &y, &f0, 1e-4).expect("step");
        assert_eq!(s.h, 1e-4, "cut at the limit");
        assert_eq!(st.c.h, 0.2, "the proposal before the cut");
        // A step that is not cut grows by the controller's factor, at most 6.
        let mut st = Dop853::new(tol, 1e-4);
        let s = st.step(&mut rhs, t, &y, &f0, 1.0).expect("step");
        assert_eq!(s.h, 1e-4);
        assert_eq!(st.c.h, 1e-4 * 6.0);
        // A cut step that grows past the proposal grows: 0.1 s cut from a 0.2 s proposal, at
        // an error far below the tolerance (about h⁹/9! = 3e-15 against 1e-6), may take
        // 6 × 0.1 = 0.6 s next, more than the 0.2 s before it.
        let loose = Tolerances {
            rtol: 1e-6,
            atol: 1e-6,
            ..tol
        };
        let mut st = Dop853::new(loose, 0.2);
        let s = st.step(&mut rhs, t, &y, &f0, 0.1).expect("step");
        assert_eq!(s.h, 0.1, "cut at the limit");
        assert!((st.c.h - 0.6).abs() < 1e-15, "next {}", st.c.h);
    }

    /// After a rejection the next proposal does not grow (Hairer's rule), cut step or not:
    /// from a proposal of 1 s limited to 0.9 s at 1e-8 the step is rejected and retried
    /// smaller, and the proposal after it is no larger than the step taken (not the 1 s
    /// proposed before the rejection).
    #[test]
    fn no_growth_after_a_rejection() {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-8,
            max_step: 1.0,
        };
        let mut st = Dop853::new(tol, 1.0);
        let y = [1.0, 0.0, 1.0];
        let f0 = rhs(0.0, &y);
        let s = st.step(&mut rhs, 0.0, &y, &f0, 0.9).expect("step");
        assert!(
            st.c.rejected >= 1 && s.h < 0.9,
            "{} rejected, h = {}",
            st.c.rejected,
            s.h
        );
        assert!(st.c.h <= s.h, "proposal {} after a step of {}", st.c.h, s.h);
    }
}
