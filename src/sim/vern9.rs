//! Verner's 9(8) pair with its 9th-order interpolant: J. H. Verner, "Numerically optimal
//! Runge–Kutta pairs with interpolants", *Numerical Algorithms* 53 (2010) 383–396, the "most
//! efficient" 9(8) pair of his tables (16 stages) and its interpolant of ten more stages. The
//! digits are the exact tables' (rationals, and a + b·√6 for the early nodes), each rounded to
//! the nearest f64; they were checked against every rooted-tree order condition up to order 9
//! (and seen to fail at 10) before they were written here.
//!
//! The step propagates the 9th-order solution and reads its error from the 8th-order one, so
//! the error it controls is the error of the solution it takes, to one order; the 8(5,3) pair
//! controls a blend of 5th- and 3rd-order estimates, which at a drive cycle's tolerance
//! ([`super::integrator::Method`]) falls as the 6th power of the step, not the 9th.
//!
//! Sixteen evaluations an accepted step: stages 2 to 16 and the derivative at the step's end
//! (stage 17 of the interpolant, the next step's first). The interpolant costs nine more
//! (stages 18 to 26) and is built only for the steps that need it ([`Vern9::dense`]).

// The coefficients are written with the digits that round to the exact tables' values.
#![allow(clippy::excessive_precision, clippy::unreadable_literal)]

use super::integrator::{Control, MAX_TRIES, Step, StepTooSmall, Tolerances, axpy, first_try};

/// Nodes c_i of stages 1 to 26 (index = stage; 0 unused). Stages 15, 16 and 17 are at the
/// step's end; 17 is f(t + h, y1), the next step's first stage.
const C: [f64; 27] = [
    0.0,
    0.0,
    0.03462,
    0.09702435063878044,
    0.14553652595817068,
    0.561,
    0.229007911590485,
    0.544992088409515,
    0.645,
    0.48375,
    0.06757,
    0.25,
    0.6590650618730999,
    0.8206,
    0.9012,
    1.0,
    1.0,
    1.0,
    0.7404185470631561,
    0.888,
    0.696,
    0.487,
    0.025,
    0.15,
    0.32,
    0.78,
    0.96,
];

// The coupling coefficients a_ij of stages 2 to 26, one row each as (j, a_ij), zero terms
// left out (stage 17 is the step's end, y1).
const A2: [(usize, f64); 1] = [(1, 0.03462)];
const A3: [(usize, f64); 2] = [(1, -0.038933543885728734), (2, 0.13595789452450918)];
const A4: [(usize, f64); 2] = [(1, 0.03638413148954267), (3, 0.109152394468628)];
const A5: [(usize, f64); 3] = [
    (1, 2.02576391439397),
    (3, -7.638023836496292),
    (4, 6.173259922102322),
];
const A6: [(usize, f64); 3] = [
    (1, 0.05112275589406061),
    (4, 0.17708237945550215),
    (5, 0.0008027762409222502),
];
const A7: [(usize, f64); 4] = [
    (1, 0.13160063579752163),
    (4, -0.29572762526696367),
    (5, 0.08781378035642952),
    (6, 0.6213052975225275),
];
const A8: [(usize, f64); 3] = [
    (1, 0.07166666666666667),
    (6, 0.33055335789153195),
    (7, 0.24277997544180138),
];
const A9: [(usize, f64); 4] = [
    (1, 0.071806640625),
    (6, 0.3294380283228177),
    (7, 0.11651900292718229),
    (8, -0.034013671875),
];
const A10: [(usize, f64); 5] = [
    (1, 0.04836757646340647),
    (6, 0.03928989925676164),
    (7, 0.10547409458903446),
    (8, -0.021438652846483126),
    (9, -0.10412291746271944),
];
const A11: [(usize, f64); 6] = [
    (1, -0.026645614872014785),
    (6, 0.03333333333333333),
    (7, -0.1631072244872467),
    (8, 0.033960816841277615),
    (9, 0.1572319413814626),
    (10, 0.21522674780318796),
];
const A12: [(usize, f64); 7] = [
    (1, 0.036890092487086225),
    (6, -0.1465181576725543),
    (7, 0.22425777681720244),
    (8, 0.022944057170660725),
    (9, -0.003585005290572876),
    (10, 0.08669223316444385),
    (11, 0.43838406519683376),
];
const A13: [(usize, f64); 8] = [
    (1, -0.48660122151133406),
    (6, -6.304602650282853),
    (7, -0.2812456182894726),
    (8, -2.6790192362198493),
    (9, 0.5188156639241576),
    (10, 1.3653531876033418),
    (11, 5.8850910885039465),
    (12, 2.8028087862720628),
];
const A14: [(usize, f64); 9] = [
    (1, 0.41853674577534716),
    (6, 6.724547581906459),
    (7, -0.4254442801646118),
    (8, 3.3432791530012658),
    (9, 0.6170816631175378),
    (10, -0.9299661239399328),
    (11, -6.099948804751011),
    (12, -3.002206187889399),
    (13, 0.2553202529443446),
];
const A15: [(usize, f64); 10] = [
    (1, -0.7793740861228846),
    (6, -13.937342538107776),
    (7, 1.2520488533793572),
    (8, -14.69150040801687),
    (9, -0.4947050585331417),
    (10, 2.2429749091462368),
    (11, 13.367893803828643),
    (12, 14.396650486650687),
    (13, -0.79758133317768),
    (14, 0.4409353709534278),
];
const A16: [(usize, f64); 9] = [
    (1, 2.0580513374668863),
    (6, 22.357937727968032),
    (7, 0.9094981099755634),
    (8, 35.89110098240264),
    (9, -3.4425150276244536),
    (10, -4.8654813580363685),
    (11, -18.909803813543427),
    (12, -34.26354448030452),
    (13, 1.2647565216956427),
];
const A18: [(usize, f64); 10] = [
    (1, 0.015499736681895594),
    (8, 0.3355153219059635),
    (9, 0.20036139441918607),
    (10, 0.12520606592835493),
    (11, 0.22986763931842066),
    (12, -0.20202506534761813),
    (13, 0.05917103230665457),
    (14, -0.026518347830476387),
    (15, -0.023840946021309713),
    (17, 0.027181715702085017),
];
const A19: [(usize, f64); 11] = [
    (1, 0.013024539431143383),
    (8, -0.7452850902413112),
    (9, 0.2643867896429301),
    (10, 0.1313961758372754),
    (11, 0.21672538151229273),
    (12, 0.8734117564076053),
    (13, 0.011859056439357767),
    (14, 0.05876002941689551),
    (15, 0.003266518630202088),
    (17, -0.00895930864841793),
    (18, 0.06941415157202692),
];
const A20: [(usize, f64); 12] = [
    (1, 0.013970899969259426),
    (8, -0.46657653359576745),
    (9, 0.24163727872162571),
    (10, 0.12903633413456747),
    (11, 0.22167006717351054),
    (12, 0.6257275123364645),
    (13, 0.04355312415679284),
    (14, 0.10119624916672908),
    (15, 0.01808582254679721),
    (17, -0.020798755876891697),
    (18, -0.09022232517086219),
    (19, -0.12127967356222542),
];
const A21: [(usize, f64); 13] = [
    (1, 0.016046388883181127),
    (8, 0.09517712399458336),
    (9, 0.13591872646553177),
    (10, 0.1237765280959854),
    (11, 0.2335656264102966),
    (12, -0.09051508172625873),
    (13, -0.02537574270006131),
    (14, -0.13596316968871622),
    (15, -0.04679214284145113),
    (17, 0.05177958859391748),
    (18, 0.09672595677476774),
    (19, 0.14773126903407427),
    (20, -0.11507507129585039),
];
const A22: [(usize, f64); 14] = [
    (1, 0.018029186238936207),
    (8, 0.06983601042028874),
    (9, -0.025412476607916634),
    (10, 0.008487827035463275),
    (11, -0.002427525516089802),
    (12, -0.10478397528938199),
    (13, -0.014731477952480419),
    (14, -0.03916338390816177),
    (15, -0.010056573432939595),
    (17, 0.011025103922048344),
    (18, 0.005092830749095398),
    (19, 0.04759715599420645),
    (20, 0.03386307003288383),
    (21, 0.02764422831404798),
];
const A23: [(usize, f64); 14] = [
    (1, 0.01677431640522778),
    (8, 0.6220437408820475),
    (9, -0.2060859809768842),
    (10, 0.11563949897660589),
    (11, 0.026641017933783588),
    (12, -0.937681079341877),
    (13, -0.13678064667021603),
    (14, -0.3678480995268297),
    (15, -0.09547871314402478),
    (17, 0.10134920184223697),
    (18, -0.08911323084568594),
    (19, 0.46641409889747604),
    (20, 0.450273629235458),
    (21, 0.18385224633268188),
];
const A24: [(usize, f64); 14] = [
    (1, 0.010711497314914442),
    (8, -0.07094336118221108),
    (9, 0.10021649003400916),
    (10, 0.13834539804680251),
    (11, 0.17963306335781634),
    (12, 0.09048246545576182),
    (13, -0.005460662294523339),
    (14, -0.030004579051196197),
    (15, -0.011451920269627991),
    (17, 0.010033946861093851),
    (18, -0.09506485282809046),
    (19, 0.04853358804093592),
    (20, 0.08013325919783924),
    (21, -0.1251643326835242),
];
const A25: [(usize, f64); 14] = [
    (1, 0.014101720888692213),
    (8, -0.3713379753704491),
    (9, 0.22312655481171803),
    (10, 0.12870053459181202),
    (11, 0.22246006596754947),
    (12, 0.5382853042550702),
    (13, 0.05417202616988763),
    (14, 0.1256968791308744),
    (15, 0.027844927890020542),
    (17, -0.0307740924620506),
    (18, 0.008569805293689777),
    (19, -0.15351746905870445),
    (20, -0.021799570305481963),
    (21, 0.014471288197371868),
];
const A26: [(usize, f64); 14] = [
    (1, 0.014246004117356466),
    (8, -0.3767107393295407),
    (9, 0.22523997807304214),
    (10, 0.128360307629253),
    (11, 0.22302387052616926),
    (12, 0.5463127827750747),
    (13, 0.0552619079137578),
    (14, 0.12856135087499826),
    (15, 0.028572506812964065),
    (17, -0.02398761886357109),
    (18, 0.055562244589105095),
    (19, -0.017406756507628386),
    (20, -0.03815462365996979),
    (21, 0.011118785048989178),
];

/// The 9th-order weights b_j (stages 1, 8 to 15).
const B: [(usize, f64); 9] = [
    (1, 0.014611976858423152),
    (8, -0.3915211862331339),
    (9, 0.23109325002895065),
    (10, 0.12747667699928525),
    (11, 0.2246434176204158),
    (12, 0.5684352689748513),
    (13, 0.058258715572158275),
    (14, 0.13643174034822156),
    (15, 0.030570139830827976),
];

/// The error estimate's weights b_j − b̂_j (stages 1, 8 to 16), b̂ the 8th-order weights.
const E: [(usize, f64); 10] = [
    (1, -0.005357988290444578),
    (8, -2.583020491182464),
    (9, 0.14252253154686625),
    (10, 0.013420653512688676),
    (11, -0.028672962914094935),
    (12, 2.624999655215792),
    (13, -0.2825509643291537),
    (14, 0.13643174034822156),
    (15, 0.030570139830827976),
    (16, -0.048342313738239585),
];

/// The interpolant's weights b_j(s) = Σ_m r_jm·s^m, m = 1 to 9, as (j, [r_j1, …, r_j9]).
const R: [(usize, [f64; 9]); 19] = [
    (
        1,
        [
            1.0,
            -28.330488700617398,
            257.6535452078578,
            -1152.1544557434572,
            2909.390878345409,
            -4355.005172868188,
            3834.083497036262,
            -1835.419052683407,
            368.7958613829998,
        ],
    ),
    (
        8,
        [
            0.0,
            2.649656243770091,
            -96.30312807816006,
            869.3095462492796,
            -3395.688567551074,
            6796.933987158715,
            -7340.848417712072,
            4082.8488969923656,
            -919.2934944890586,
        ],
    ),
    (
        9,
        [
            0.0,
            -1.5639451819287329,
            56.8423973927286,
            -513.1052300304285,
            2004.2867021103232,
            -4011.8533059139295,
            4332.895839278586,
            -2409.8793479371448,
            542.6079835318221,
        ],
    ),
    (
        10,
        [
            0.0,
            -0.8627103334967224,
            31.355653751851733,
            -283.0413682227354,
            1105.613463426007,
            -2213.0362006784526,
            2390.1310977541207,
            -1329.3482661468738,
            299.31580712657853,
        ],
    ),
    (
        11,
        [
            0.0,
            -1.5202953379012147,
            55.25592121120227,
            -498.7844190970741,
            1948.346888525776,
            -3899.8821364075516,
            4211.964345158858,
            -2342.619408856117,
            527.4637482204279,
        ],
    ),
    (
        12,
        [
            0.0,
            -3.8469388441255234,
            139.81898409868404,
            -1262.1186876216004,
            4930.075848057311,
            -9868.21948606954,
            10657.908924348867,
            -5927.738759872814,
            1334.688551172191,
        ],
    ),
    (
        13,
        [
            0.0,
            -0.39427130612001415,
            14.329994760676497,
            -129.35406659945582,
            505.28160770025175,
            -1011.3900801394333,
            1092.3250517818917,
            -607.531701930281,
            136.79172444804232,
        ],
    ),
    (
        14,
        [
            0.0,
            -0.9233145622082102,
            33.55834582309799,
            -302.9246397549736,
            1183.2813069678675,
            -2368.4989867901113,
            2558.034559755808,
            -1422.7331755778803,
            320.3423358787482,
        ],
    ),
    (
        15,
        [
            0.0,
            -0.20688628029300538,
            7.519388975651663,
            -67.87605708082904,
            265.136799698415,
            -530.7074807559026,
            573.176549564149,
            -318.7905688834869,
            71.77882490212657,
        ],
    ),
    (
        17,
        [
            0.0,
            -0.44724419067440996,
            16.44684676010504,
            -154.40861059212955,
            641.8986298540249,
            -1391.9392256879823,
            1643.890568302952,
            -1004.0652972233179,
            248.6243327770223,
        ],
    ),
    (
        18,
        [
            0.0,
            -0.1507876007899798,
            5.527328824824632,
            -51.33833743084619,
            209.60220027032804,
            -442.7692650421826,
            505.0579312588053,
            -295.63364106156195,
            69.70457078142275,
        ],
    ),
    (
        19,
        [
            0.0,
            -0.6413652207435296,
            23.510132486246846,
            -218.36426832469724,
            891.5292818535365,
            -1883.290177206008,
            2148.2309544883997,
            -1257.4584015217124,
            296.4838434449778,
        ],
    ),
    (
        20,
        [
            0.0,
            1.8107293134448457,
            -66.37479657295337,
            616.4952025401107,
            -2517.0030307773227,
            5316.984175781034,
            -6064.976140789574,
            3550.1095388883914,
            -837.0456783831302,
        ],
    ),
    (
        21,
        [
            0.0,
            0.05176008760353718,
            -1.8973378625803488,
            17.622648207936294,
            -71.94907400242467,
            151.9871383765666,
            -173.36864987478606,
            101.4806461521468,
            -23.927131084462175,
        ],
    ),
    (
        22,
        [
            0.0,
            31.321782556688,
            -355.6570858339106,
            1752.6852824895159,
            -4708.092293138363,
            7370.900776193489,
            -6716.504964764566,
            3303.940398161186,
            -678.5938956640391,
        ],
    ),
    (
        23,
        [
            0.0,
            -2.7196073341859246,
            86.64045615858264,
            -454.1926030939031,
            1014.7492211005434,
            -1133.583456714544,
            610.4671827718666,
            -109.02334994495438,
            -12.337842943405471,
        ],
    ),
    (
        24,
        [
            0.0,
            3.1772148014329233,
            -113.8098697715143,
            978.0935981825675,
            -3575.1293776236703,
            6764.3615198384505,
            -6987.161043852012,
            3751.9057627895713,
            -821.4378043648254,
        ],
    ),
    (
        25,
        [
            0.0,
            0.877284308346553,
            -31.51810423988375,
            273.1229151353221,
            -993.2198643101782,
            1787.888078312664,
            -1677.394835799641,
            781.3579535062688,
            -141.11342691289855,
        ],
    ),
    (
        26,
        [
            0.0,
            1.7194275817987157,
            -62.89867309250732,
            580.333550787398,
            -2348.110620506761,
            4921.119298612906,
            -5597.912448707917,
            3288.5977751496216,
            -782.8483098245397,
        ],
    ),
];

/// The stepper's memory between steps ([`Control`], as the other pairs'), and the stages of
/// the last accepted step, kept for its interpolant.
#[derive(Debug, Clone)]
pub struct Vern9<const N: usize> {
    /// Tolerances, step size, counters.
    pub c: Control<N>,
    /// Stages 1 to 26 of the last accepted step (index = stage; 0 unused).
    k: Box<[[f64; N]; 27]>,
    /// Start, length and start state of the last accepted step.
    last: Option<(f64, f64, [f64; N])>,
    reject: bool,
}

/// Stage `i` of a step of `h` from (t, y): f at t + c_i·h and y + h·Σ a_ij·k_j, the row's sum
/// spelled out over its fixed-size array so that it unrolls.
macro_rules! stage {
    ($f:ident, $k:ident, $t:ident, $y:expr, $h:ident, $i:literal, $row:ident) => {
        let arg = axpy($y, $h, $row.map(|(j, a)| (a, &$k[j])));
        $k[$i] = $f($t + C[$i] * $h, &arg);
    };
}

impl<const N: usize> Vern9<N> {
    /// A stepper that starts with step `h0`, controlling every component.
    pub fn new(tol: Tolerances, h0: f64) -> Self {
        Vern9 {
            c: Control::new(tol, h0),
            k: Box::new([[0.0; N]; 27]),
            last: None,
            reject: false,
        }
    }

    /// Takes one accepted step from (t, y) with derivative f0 = f(t, y), no longer than
    /// `h_limit`. The step's interpolant is not built: [`Vern9::dense`] builds it.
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
            stage!(f, k, t, y, h, 2, A2);
            stage!(f, k, t, y, h, 3, A3);
            stage!(f, k, t, y, h, 4, A4);
            stage!(f, k, t, y, h, 5, A5);
            stage!(f, k, t, y, h, 6, A6);
            stage!(f, k, t, y, h, 7, A7);
            stage!(f, k, t, y, h, 8, A8);
            stage!(f, k, t, y, h, 9, A9);
            stage!(f, k, t, y, h, 10, A10);
            stage!(f, k, t, y, h, 11, A11);
            stage!(f, k, t, y, h, 12, A12);
            stage!(f, k, t, y, h, 13, A13);
            stage!(f, k, t, y, h, 14, A14);
            stage!(f, k, t, y, h, 15, A15);
            stage!(f, k, t, y, h, 16, A16);
            self.c.evaluations += 15;
            let y1 = axpy(y, h, B.map(|(j, b)| (b, &k[j])));
            let e = axpy(&[0.0; N], h, E.map(|(j, e)| (e, &k[j])));
            let controlled = self.c.components.controlled();
            let mut err2 = 0.0;
            for &i in controlled {
                let sc = self.c.scale(y[i], y1[i]);
                err2 += (e[i] / sc) * (e[i] / sc);
            }
            let err = (err2 / controlled.len().max(1) as f64).sqrt();
            self.c.log(h, err);
            if !err.is_finite() {
                self.c.rejected += 1;
                self.reject = true;
                h *= 0.1;
                continue;
            }
            // The estimate is of the 8th-order solution's local error, h⁹.
            let scale = if err == 0.0 {
                6.0
            } else {
                (0.9 * err.powf(-1.0 / 9.0)).clamp(0.333, 6.0)
            };
            if err <= 1.0 {
                let scale = if self.reject { scale.min(1.0) } else { scale };
                // A step cut short by the caller's limit (a breakpoint) says nothing against
                // the longer step proposed before it, when its own error would allow more.
                let next = if h < proposed && scale >= 6.0 {
                    (h * scale).max(proposed)
                } else {
                    h * scale
                };
                self.reject = false;
                self.c.h = next.min(self.c.tol.max_step);
                let f1 = f(t + h, &y1);
                self.c.evaluations += 1;
                self.k[17] = f1;
                self.last = Some((t, h, *y));
                return Ok(Step::without_dense(t, h, y1, f1));
            }
            self.c.rejected += 1;
            self.reject = true;
            h *= scale.min(1.0);
        }
    }

    /// Stages 2 to 14 of the last accepted step, those strictly inside it, with their
    /// nodes ([`super::integrator::Stepper::inside_stages`]).
    pub fn inside_stages(&self) -> (&'static [f64], &[[f64; N]]) {
        (&C[2..=14], &self.k[2..=14])
    }

    /// Builds the 9th-order interpolant of `step`, the last step this stepper took (nine more
    /// evaluations; nothing when it is built already).
    pub fn dense(&mut self, f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N], step: &mut Step<N>) {
        if step.has_dense() {
            return;
        }
        let Some((t, h, y0)) = self.last else {
            return;
        };
        debug_assert!(t == step.t0 && h == step.h, "dense output of another step");
        let k = &mut *self.k;
        stage!(f, k, t, &y0, h, 18, A18);
        stage!(f, k, t, &y0, h, 19, A19);
        stage!(f, k, t, &y0, h, 20, A20);
        stage!(f, k, t, &y0, h, 21, A21);
        stage!(f, k, t, &y0, h, 22, A22);
        stage!(f, k, t, &y0, h, 23, A23);
        stage!(f, k, t, &y0, h, 24, A24);
        stage!(f, k, t, &y0, h, 25, A25);
        stage!(f, k, t, &y0, h, 26, A26);
        self.c.evaluations += 9;
        let mut p = [[0.0; N]; 10];
        p[0] = y0;
        for (m, pm) in p.iter_mut().enumerate().skip(1) {
            *pm = axpy(&[0.0; N], h, R.map(|(j, r)| (r[m - 1], &k[j])));
        }
        step.set_dense_powers(p);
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
        fixed_steps(Method::Vern9, rhs, [1.0, 0.0, 1.0], 5.0, h)
    }

    fn error(y: &[f64; 3]) -> f64 {
        let exact = [(-5.0f64).exp(), 5.0f64.sin(), 5.0f64.cos()];
        (0..3).map(|i| (y[i] - exact[i]).abs()).fold(0.0, f64::max)
    }

    /// Halving the step divides the global error by 2⁹ = 512 for a 9th-order method: a wrong
    /// coefficient drops the order and fails this.
    #[test]
    fn the_global_error_falls_as_the_ninth_power_of_the_step() {
        // (From h = 1 the error is not yet asymptotic: 10.0; from 0.25 it meets round-off.)
        let (e1, e2) = (error(&fixed(0.5)), error(&fixed(0.25)));
        let order = (e1 / e2).log2();
        assert!(
            order > 8.5 && order < 9.8,
            "observed order {order}: {e1:e} → {e2:e}"
        );
        assert!(e2 < 1e-12, "{e2:e}");
    }

    /// The tables' own identities, on the digits written here: each stage reads the time its
    /// coefficients imply (c_i = Σ_j a_ij), the 9th-order weights integrate t^(k−1) exactly
    /// for k = 1..9 (Σ b_j c_j^(k−1) = 1/k) and the 8th-order ones for k = 1..8 (so the error
    /// weights b − b̂ give 0 there), and the interpolant's weights end at the step's weights
    /// (b_j(1) = b_j, 0 for the interpolant's own stages) and sum to s (Σ_j b_j(s) = s).
    #[test]
    fn the_tables_satisfy_their_row_sums_and_quadrature_conditions() {
        let rows: [&[(usize, f64)]; 24] = [
            &A2, &A3, &A4, &A5, &A6, &A7, &A8, &A9, &A10, &A11, &A12, &A13, &A14, &A15, &A16, &A18,
            &A19, &A20, &A21, &A22, &A23, &A24, &A25, &A26,
        ];
        let stages = (2..=16).chain(18..=26);
        for (i, row) in stages.zip(rows) {
            let sum: f64 = row.iter().map(|&(_, a)| a).sum();
            assert!(
                (sum - C[i]).abs() < 1e-13,
                "stage {i}: Σa = {sum}, c = {}",
                C[i]
            );
        }
        for k in 1..=9 {
            let q: f64 = B.iter().map(|&(j, b)| b * C[j].powi(k - 1)).sum();
            assert!((q - 1.0 / f64::from(k)).abs() < 1e-13, "b, k = {k}: {q}");
        }
        for k in 1..=8 {
            let q: f64 = E.iter().map(|&(j, e)| e * C[j].powi(k - 1)).sum();
            assert!(q.abs() < 1e-13, "b − b̂, k = {k}: {q}");
        }
        // The 8th-order weights do not integrate t⁸: the estimate is of an 8th-order error.
        let q9: f64 = E.iter().map(|&(j, e)| e * C[j].powi(8)).sum();
        assert!(q9.abs() > 1e-6, "b − b̂ at k = 9: {q9}");
        for &(j, r) in &R {
            let at_one: f64 = r.iter().sum();
            let b = B.iter().find(|&&(i, _)| i == j).map_or(0.0, |&(_, b)| b);
            assert!(
                (at_one - b).abs() < 1e-11,
                "b_{j}(1) = {at_one}, b_{j} = {b}"
            );
        }
        for m in 0..9 {
            let sum: f64 = R.iter().map(|(_, r)| r[m]).sum();
            let want = if m == 0 { 1.0 } else { 0.0 };
            assert!((sum - want).abs() < 1e-9, "Σ_j r_j{}: {sum}", m + 1);
        }
    }

    /// Ninth order where the right-hand side depends on time too (y0' = cos t, y1' = −2t·y1:
    /// the stages' nodes matter only where f reads t; the oscillator above passes with any).
    #[test]
    fn ninth_order_where_the_right_hand_side_depends_on_time() {
        // (From h = 0.5 the error is not yet asymptotic: 12.4.)
        let (e1, e2) = (fixed_t(Method::Vern9, 0.25), fixed_t(Method::Vern9, 0.125));
        let order = (e1 / e2).log2();
        assert!(
            order > 8.3 && order < 10.0,
            "order {order}: {e1:e} → {e2:e}"
        );
    }

    /// The interpolant is of 9th order inside a step: one step of 0.5 on the oscillator matches
    /// sin t to 1e-10 everywhere, and halving the step from 1 gains about 2¹⁰ (its local
    /// error). It reads the time too: y' = cos t from 0 matches sin t inside the step.
    #[test]
    fn the_interpolant_is_accurate_inside_a_step() {
        let worst = |h: f64| {
            let tol = Tolerances {
                rtol: 1.0,
                atol: 1.0,
                max_step: h,
            };
            let mut st = Vern9::new(tol, h);
            let y = [0.0, 0.0, 1.0];
            let mut f = |t: f64, y: &[f64; 3]| [t.cos(), y[2], -y[1]];
            let f0 = f(0.0, &y);
            let mut s = st.step(&mut f, 0.0, &y, &f0, h).expect("step");
            assert!(!s.has_dense());
            st.dense(&mut f, &mut s);
            assert!(s.has_dense());
            (1..20)
                .map(|k| {
                    let t = h * k as f64 / 20.0;
                    let y = s.at(t);
                    (y[1] - t.sin()).abs().max((y[0] - t.sin()).abs())
                })
                .fold(0.0, f64::max)
        };
        // (Below h = 0.5 the error meets the interpolant's round-off: its weights' powers of s
        // reach 4000 and cancel, about 1e-12 of h·|f|.)
        let (w1, w2) = (worst(1.0), worst(0.5));
        assert!(w2 < 1e-10, "{w2:e}");
        let order = (w1 / w2).log2();
        assert!(order > 8.5, "interpolant order {order}: {w1:e} → {w2:e}");
    }

    /// Adaptive: the tolerance is met, and 10⁴ tighter costs about 10^(4/9) ≈ 2.8× the
    /// steps.
    #[test]
    fn adaptive_steps_meet_the_tolerance() {
        const PINNED_N6: usize = 9;
        const PINNED_N10: usize = 16;
        let run = |rtol: f64| {
            let tol = Tolerances {
                rtol,
                atol: rtol,
                max_step: 1.0,
            };
            let mut st = Vern9::new(tol, 1e-3);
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
        // Pinned: the counts follow from the error norm and the step controller alone, so a
        // changed constant or operator in either moves them.
        assert_eq!(
            (n6, n10),
            (PINNED_N6, PINNED_N10),
            "steps at 1e-6 and 1e-10"
        );
    }

    /// The next proposal follows the error of the 8th-order solution, h⁹: an accepted step of
    /// h with error norm e proposes 0.9·h·e^(−1/9), and a rejected one retries at that.
    #[test]
    fn the_controller_reads_the_error_as_the_ninth_power_of_the_step() {
        let tol = Tolerances {
            rtol: 1e-12,
            atol: 1e-12,
            max_step: 1.0,
        };
        let mut st = Vern9::new(tol, 0.5);
        st.c.attempts = Some(Vec::new());
        let y = [1.0, 0.0, 1.0];
        let f0 = rhs(0.0, &y);
        let s = st.step(&mut rhs, 0.0, &y, &f0, 1.0).expect("step");
        let log = st.c.attempts.take().expect("log");
        let [first, .., last] = log.as_slice() else {
            panic!("one attempt only: {log:?}")
        };
        // 0.5 s at 1e-12 is too long: rejected once, retried at 0.9·0.5·e^(−1/9).
        assert!(!first.accepted && last.accepted, "{log:?}");
        assert_eq!(log.len(), 2, "{log:?}");
        let retry = 0.5 * 0.9 * first.error_norm.powf(-1.0 / 9.0);
        assert!((last.h - retry).abs() < 1e-15, "{} vs {retry}", last.h);
        assert_eq!(s.h, last.h);
        // After a rejection the proposal does not grow past the accepted step.
        let next = (last.h * 0.9 * last.error_norm.powf(-1.0 / 9.0)).min(last.h);
        assert!((st.c.h - next).abs() < 1e-15, "{} vs {next}", st.c.h);
    }

    /// A step cut short by the caller's limit (a breakpoint just ahead) keeps the proposal
    /// before it, or grows past it where its error allows; a step that is not cut grows by
    /// at most 6.
    #[test]
    fn a_step_cut_short_by_a_breakpoint_keeps_the_proposal_before_it() {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-8,
            max_step: 1.0,
        };
        let mut st = Vern9::new(tol, 0.2);
        let (t, y) = (0.0, [1.0, 0.0, 1.0]);
        let f0 = rhs(t, &y);
        let s = st.step(&mut rhs, t, &y, &f0, 1e-4).expect("step");
        assert_eq!(s.h, 1e-4, "cut at the limit");
        assert_eq!(st.c.h, 0.2, "the proposal before the cut");
        let mut st = Vern9::new(tol, 1e-4);
        let s = st.step(&mut rhs, t, &y, &f0, 1.0).expect("step");
        assert_eq!(s.h, 1e-4);
        assert_eq!(st.c.h, 1e-4 * 6.0);
        // Sixteen evaluations an accepted step: fifteen stages and the end's derivative.
        assert_eq!(st.c.evaluations, 16);
        // A cut step that grows past the proposal grows: 0.1 s cut from a 0.2 s proposal, at
        // an error far below the tolerance (about h¹⁰/10! = 3e-17 against 1e-6), may take
        // 6 × 0.1 = 0.6 s next, more than the 0.2 s before it.
        let loose = Tolerances {
            rtol: 1e-6,
            atol: 1e-6,
            ..tol
        };
        let mut st = Vern9::new(loose, 0.2);
        let s = st.step(&mut rhs, t, &y, &f0, 0.1).expect("step");
        assert_eq!(s.h, 0.1, "cut at the limit");
        assert!((st.c.h - 0.6).abs() < 1e-15, "next {}", st.c.h);
    }

    /// After a rejection the next proposal does not grow (Hairer's rule): from a proposal of
    /// 1 s at 1e-12 the step is rejected and retried smaller, and the proposal after it is
    /// no larger than the step taken.
    #[test]
    fn no_growth_after_a_rejection() {
        let tol = Tolerances {
            rtol: 1e-12,
            atol: 1e-12,
            max_step: 1.0,
        };
        let mut st = Vern9::new(tol, 1.0);
        let y = [1.0, 0.0, 1.0];
        let f0 = rhs(0.0, &y);
        let s = st.step(&mut rhs, 0.0, &y, &f0, 1.0).expect("step");
        assert!(
            st.c.rejected >= 1 && s.h < 1.0,
            "{} rejected, h = {}",
            st.c.rejected,
            s.h
        );
        assert!(st.c.h <= s.h, "proposal {} after a step of {}", st.c.h, s.h);
    }
}
