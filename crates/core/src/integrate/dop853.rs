//! Dormand-Prince 8(5,3) stepper (Hairer's `DOP853`); the method is described in the
//! [module docs](super#dop853).

// The coefficients are quoted with all the digits Hairer's code gives (more than f64 holds), so
// that they can be checked against the source character by character.
#![allow(clippy::excessive_precision)]

use std::convert::Infallible;

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

use super::controller::PiConstants;
use super::driver::{check_finite, comb, piecewise, scaled, Scheme};
use super::{Control, DenseStep, IntegrateError, Options, RawStep, Solution};

// ---------------------------------------------------------------------------------------
// Coefficients (Hairer's dop853.f)
// ---------------------------------------------------------------------------------------

const C2: f64 = 0.526001519587677318785587544488e-01;
const C3: f64 = 0.789002279381515978178381316732e-01;
const C4: f64 = 0.118350341907227396726757197510e+00;
const C5: f64 = 0.281649658092772603273242802490e+00;
const C6: f64 = 0.333333333333333333333333333333e+00;
const C7: f64 = 0.25e+00;
const C8: f64 = 0.307692307692307692307692307692e+00;
const C9: f64 = 0.651282051282051282051282051282e+00;
const C10: f64 = 0.6e+00;
const C11: f64 = 0.857142857142857142857142857142e+00;
const C14: f64 = 0.1e+00;
const C15: f64 = 0.2e+00;
const C16: f64 = 0.777777777777777777777777777778e+00;

const A21: f64 = 5.26001519587677318785587544488e-2;
const A31: f64 = 1.97250569845378994544595329183e-2;
const A32: f64 = 5.91751709536136983633785987549e-2;
const A41: f64 = 2.95875854768068491816892993775e-2;
const A43: f64 = 8.87627564304205475450678981324e-2;
const A51: f64 = 2.41365134159266685502369798665e-1;
const A53: f64 = -8.84549479328286085344864962717e-1;
const A54: f64 = 9.24834003261792003115737966543e-1;
const A61: f64 = 3.7037037037037037037037037037e-2;
const A64: f64 = 1.70828608729473871279604482173e-1;
const A65: f64 = 1.25467687566822425016691814123e-1;
const A71: f64 = 3.7109375e-2;
const A74: f64 = 1.70252211019544039314978060272e-1;
const A75: f64 = 6.02165389804559606850219397283e-2;
const A76: f64 = -1.7578125e-2;
const A81: f64 = 3.70920001185047927108779319836e-2;
const A84: f64 = 1.70383925712239993810214054705e-1;
const A85: f64 = 1.07262030446373284651809199168e-1;
const A86: f64 = -1.53194377486244017527936158236e-2;
const A87: f64 = 8.27378916381402288758473766002e-3;
const A91: f64 = 6.24110958716075717114429577812e-1;
const A94: f64 = -3.36089262944694129406857109825e0;
const A95: f64 = -8.68219346841726006818189891453e-1;
const A96: f64 = 2.75920996994467083049415600797e1;
const A97: f64 = 2.01540675504778934086186788979e1;
const A98: f64 = -4.34898841810699588477366255144e1;
const A101: f64 = 4.77662536438264365890433908527e-1;
const A104: f64 = -2.48811461997166764192642586468e0;
const A105: f64 = -5.90290826836842996371446475743e-1;
const A106: f64 = 2.12300514481811942347288949897e1;
const A107: f64 = 1.52792336328824235832596922938e1;
const A108: f64 = -3.32882109689848629194453265587e1;
const A109: f64 = -2.03312017085086261358222928593e-2;
const A111: f64 = -9.3714243008598732571704021658e-1;
const A114: f64 = 5.18637242884406370830023853209e0;
const A115: f64 = 1.09143734899672957818500254654e0;
const A116: f64 = -8.14978701074692612513997267357e0;
const A117: f64 = -1.85200656599969598641566180701e1;
const A118: f64 = 2.27394870993505042818970056734e1;
const A119: f64 = 2.49360555267965238987089396762e0;
const A1110: f64 = -3.0467644718982195003823669022e0;
const A121: f64 = 2.27331014751653820792359768449e0;
const A124: f64 = -1.05344954667372501984066689879e1;
const A125: f64 = -2.00087205822486249909675718444e0;
const A126: f64 = -1.79589318631187989172765950534e1;
const A127: f64 = 2.79488845294199600508499808837e1;
const A128: f64 = -2.85899827713502369474065508674e0;
const A129: f64 = -8.87285693353062954433549289258e0;
const A1210: f64 = 1.23605671757943030647266201528e1;
const A1211: f64 = 6.43392746015763530355970484046e-1;

const B1: f64 = 5.42937341165687622380535766363e-2;
const B6: f64 = 4.45031289275240888144113950566e0;
const B7: f64 = 1.89151789931450038304281599044e0;
const B8: f64 = -5.8012039600105847814672114227e0;
const B9: f64 = 3.1116436695781989440891606237e-1;
const B10: f64 = -1.52160949662516078556178806805e-1;
const B11: f64 = 2.01365400804030348374776537501e-1;
const B12: f64 = 4.47106157277725905176885569043e-2;

const BHH1: f64 = 0.244094488188976377952755905512e+00;
const BHH2: f64 = 0.733846688281611857341361741547e+00;
const BHH3: f64 = 0.220588235294117647058823529412e-01;

const ER1: f64 = 0.1312004499419488073250102996e-01;
const ER6: f64 = -0.1225156446376204440720569753e+01;
const ER7: f64 = -0.4957589496572501915214079952e+00;
const ER8: f64 = 0.1664377182454986536961530415e+01;
const ER9: f64 = -0.3503288487499736816886487290e+00;
const ER10: f64 = 0.3341791187130174790297318841e+00;
const ER11: f64 = 0.8192320648511571246570742613e-01;
const ER12: f64 = -0.2235530786388629525884427845e-01;

const A141: f64 = 5.61675022830479523392909219681e-2;
const A147: f64 = 2.53500210216624811088794765333e-1;
const A148: f64 = -2.46239037470802489917441475441e-1;
const A149: f64 = -1.24191423263816360469010140626e-1;
const A1410: f64 = 1.5329179827876569731206322685e-1;
const A1411: f64 = 8.20105229563468988491666602057e-3;
const A1412: f64 = 7.56789766054569976138603589584e-3;
const A1413: f64 = -8.298e-3;
const A151: f64 = 3.18346481635021405060768473261e-2;
const A156: f64 = 2.83009096723667755288322961402e-2;
const A157: f64 = 5.35419883074385676223797384372e-2;
const A158: f64 = -5.49237485713909884646569340306e-2;
const A1511: f64 = -1.08347328697249322858509316994e-4;
const A1512: f64 = 3.82571090835658412954920192323e-4;
const A1513: f64 = -3.40465008687404560802977114492e-4;
const A1514: f64 = 1.41312443674632500278074618366e-1;
const A161: f64 = -4.28896301583791923408573538692e-1;
const A166: f64 = -4.69762141536116384314449447206e0;
const A167: f64 = 7.68342119606259904184240953878e0;
const A168: f64 = 4.06898981839711007970213554331e0;
const A169: f64 = 3.56727187455281109270669543021e-1;
const A1613: f64 = -1.39902416515901462129418009734e-3;
const A1614: f64 = 2.9475147891527723389556272149e0;
const A1615: f64 = -9.15095847217987001081870187138e0;

/// Dense-output weights `d_{m,i}` for `i = 1, 6..16` (rows `m = 4..7` of `CONTD8`).
const D: [[f64; 12]; 4] = [
    [
        -0.84289382761090128651353491142e+01,
        0.56671495351937776962531783590e+00,
        -0.30689499459498916912797304727e+01,
        0.23846676565120698287728149680e+01,
        0.21170345824450282767155149946e+01,
        -0.87139158377797299206789907490e+00,
        0.22404374302607882758541771650e+01,
        0.63157877876946881815570249290e+00,
        -0.88990336451333310820698117400e-01,
        0.18148505520854727256656404962e+02,
        -0.91946323924783554000451984436e+01,
        -0.44360363875948939664310572000e+01,
    ],
    [
        0.10427508642579134603413151009e+02,
        0.24228349177525818288430175319e+03,
        0.16520045171727028198505394887e+03,
        -0.37454675472269020279518312152e+03,
        -0.22113666853125306036270938578e+02,
        0.77334326684722638389603898808e+01,
        -0.30674084731089398182061213626e+02,
        -0.93321305264302278729567221706e+01,
        0.15697238121770843886131091075e+02,
        -0.31139403219565177677282850411e+02,
        -0.93529243588444783865713862664e+01,
        0.35816841486394083752465898540e+02,
    ],
    [
        0.19985053242002433820987653617e+02,
        -0.38703730874935176555105901742e+03,
        -0.18917813819516756882830838328e+03,
        0.52780815920542364900561016686e+03,
        -0.11573902539959630126141871134e+02,
        0.68812326946963000169666922661e+01,
        -0.10006050966910838403183860980e+01,
        0.77771377980534432092869265740e+00,
        -0.27782057523535084065932004339e+01,
        -0.60196695231264120758267380846e+02,
        0.84320405506677161018159903784e+02,
        0.11992291136182789328035130030e+02,
    ],
    [
        -0.25693933462703749003312586129e+02,
        -0.15418974869023643374053993627e+03,
        -0.23152937917604549567536039109e+03,
        0.35763911791061412378285349910e+03,
        0.93405324183624310003907691704e+02,
        -0.37458323136451633156875139351e+02,
        0.10409964950896230045147246184e+03,
        0.29840293426660503123344363579e+02,
        -0.43533456590011143754432175058e+02,
        0.96324553959188282948394950600e+02,
        -0.39177261675615439165231486172e+02,
        -0.14972683625798562581422125276e+03,
    ],
];

// Hairer's DOP853 controller defaults.
const SAFE: f64 = 0.9;
const FACC1: f64 = 1.0 / 0.333;
const FACC2: f64 = 1.0 / 6.0;
const BETA: f64 = 0.0;
const EXPO1: f64 = 1.0 / 8.0 - BETA * 0.2;

// ---------------------------------------------------------------------------------------
// One step
// ---------------------------------------------------------------------------------------

/// Stages of one step needed after it (error estimate, dense output, FSAL): `k[0..8]` are
/// `k6..k13`.
pub(crate) struct Stages<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    y_new: OVector<f64, D>,
    k: [OVector<f64, D>; 8],
}

/// The new stages of a step from `(t, y)` with `k1 = f(t, y)`; `t_new` is the time of the
/// `c = 1` stages.
#[inline(always)]
fn stages<D: Dim, F, E, C>(
    f: &mut F,
    t: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    h: f64,
    t_new: f64,
    check: &mut C,
) -> Result<Stages<D>, E>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    C: FnMut(f64, &OVector<f64, D>) -> Result<(), E>,
{
    // One stage: evaluate and check (a macro, so that `check` stays usable for `y_new`).
    macro_rules! eval {
        ($t:expr, $y:expr $(,)?) => {{
            let tt = $t;
            let k = f(tt, &$y);
            check(tt, &k).map(|()| k)
        }};
    }
    let k2 = eval!(t + C2 * h, comb(y, h, [A21], [k1]))?;
    let k3 = eval!(t + C3 * h, comb(y, h, [A31, A32], [k1, &k2]))?;
    let k4 = eval!(t + C4 * h, comb(y, h, [A41, A43], [k1, &k3]))?;
    let k5 = eval!(t + C5 * h, comb(y, h, [A51, A53, A54], [k1, &k3, &k4]))?;
    let k6 = eval!(t + C6 * h, comb(y, h, [A61, A64, A65], [k1, &k4, &k5]))?;
    let k7 = eval!(
        t + C7 * h,
        comb(y, h, [A71, A74, A75, A76], [k1, &k4, &k5, &k6]),
    )?;
    let k8 = eval!(
        t + C8 * h,
        comb(y, h, [A81, A84, A85, A86, A87], [k1, &k4, &k5, &k6, &k7]),
    )?;
    let k9 = eval!(
        t + C9 * h,
        comb(
            y,
            h,
            [A91, A94, A95, A96, A97, A98],
            [k1, &k4, &k5, &k6, &k7, &k8],
        ),
    )?;
    let k10 = eval!(
        t + C10 * h,
        comb(
            y,
            h,
            [A101, A104, A105, A106, A107, A108, A109],
            [k1, &k4, &k5, &k6, &k7, &k8, &k9],
        ),
    )?;
    let k11 = eval!(
        t + C11 * h,
        comb(
            y,
            h,
            [A111, A114, A115, A116, A117, A118, A119, A1110],
            [k1, &k4, &k5, &k6, &k7, &k8, &k9, &k10],
        ),
    )?;
    let k12 = eval!(
        t_new,
        comb(
            y,
            h,
            [A121, A124, A125, A126, A127, A128, A129, A1210, A1211],
            [k1, &k4, &k5, &k6, &k7, &k8, &k9, &k10, &k11],
        ),
    )?;
    let y_new = comb(
        y,
        h,
        [B1, B6, B7, B8, B9, B10, B11, B12],
        [k1, &k6, &k7, &k8, &k9, &k10, &k11, &k12],
    );
    // k13 = f(t_new, y_new) is evaluated only once the step is accepted (`fsal`), as in Hairer's
    // code: a rejected step costs 11 evaluations, and a non-finite value there cannot end the run.
    let k13 = OVector::<f64, D>::zeros_generic(y.shape_generic().0, U1);
    Ok(Stages {
        y_new,
        k: [k6, k7, k8, k9, k10, k11, k12, k13],
    })
}

/// One raw DOP853 step (for benchmarks and fixed-step studies): `y_new` (8th order) at `t + h`,
/// `k_new = f(t + h, y_new)` and, as `err`, the 5th-order embedded difference `h Σ e5_i k_i`
/// (the controller combines it with the 3rd-order one, see the module docs). Twelve
/// evaluations of `f`; no finiteness checks and no allocation.
#[inline]
pub fn dop853_step<D: Dim, F>(
    f: &mut F,
    t: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    h: f64,
) -> RawStep<D>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    let mut no_check = |_: f64, _: &OVector<f64, D>| -> Result<(), Infallible> { Ok(()) };
    let Ok(mut s) = stages(f, t, y, k1, h, t + h, &mut no_check);
    s.k[7] = f(t + h, &s.y_new);
    let [k6, k7, k8, k9, k10, k11, k12, k13] = &s.k;
    let err = scaled(
        h,
        [ER1, ER6, ER7, ER8, ER9, ER10, ER11, ER12],
        [k1, k6, k7, k8, k9, k10, k11, k12],
    );
    RawStep {
        y_new: s.y_new.clone(),
        k_new: k13.clone(),
        err,
    }
}

/// `ln ‖err‖` of Hairer's DOP853 (see the module docs), the means taken over `count`
/// components.
#[inline(always)]
fn ln_error_norm<D: Dim>(
    h: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    s: &Stages<D>,
    atol: f64,
    rtol: f64,
    count: f64,
) -> f64
where
    DefaultAllocator: Allocator<D>,
{
    let n = y.len();
    if n == 0 {
        return f64::NEG_INFINITY;
    }
    let [k6, k7, k8, k9, k10, k11, k12, _] = &s.k;
    let mut e5 = [0.0f64; 2];
    let mut e3 = [0.0f64; 2];
    for i in 0..n {
        let sk = atol + rtol * y[i].abs().max(s.y_new[i].abs());
        let b = B1 * k1[i]
            + B6 * k6[i]
            + B7 * k7[i]
            + B8 * k8[i]
            + B9 * k9[i]
            + B10 * k10[i]
            + B11 * k11[i]
            + B12 * k12[i];
        let err3 = b - BHH1 * k1[i] - BHH2 * k9[i] - BHH3 * k12[i];
        let err5 = ER1 * k1[i]
            + ER6 * k6[i]
            + ER7 * k7[i]
            + ER8 * k8[i]
            + ER9 * k9[i]
            + ER10 * k10[i]
            + ER11 * k11[i]
            + ER12 * k12[i];
        let (q3, q5) = (err3 / sk, err5 / sk);
        e3[i % 2] += q3 * q3;
        e5[i % 2] += q5 * q5;
    }
    let err5 = e5[0] + e5[1];
    let err3 = e3[0] + e3[1];
    if err5 == 0.0 && err3 == 0.0 {
        return f64::NEG_INFINITY;
    }
    let deno = err5 + 0.01 * err3;
    h.abs().ln() + err5.ln() - 0.5 * (deno * count).ln()
}

/// The dense record of an accepted step: three more stages, then `CONTD8`'s coefficients.
#[inline(always)]
fn dense_step<D: Dim, F>(
    f: &mut F,
    t: f64,
    h: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    s: &Stages<D>,
) -> Result<DenseStep<D, 8>, IntegrateError>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    let [k6, k7, k8, k9, k10, k11, k12, k13] = &s.k;
    let mut eval = |tt: f64, yy: OVector<f64, D>| -> Result<OVector<f64, D>, IntegrateError> {
        let k = f(tt, &yy);
        check_finite(tt, &k)?;
        Ok(k)
    };
    let k14 = eval(
        t + C14 * h,
        comb(
            y,
            h,
            [A141, A147, A148, A149, A1410, A1411, A1412, A1413],
            [k1, k7, k8, k9, k10, k11, k12, k13],
        ),
    )?;
    let k15 = eval(
        t + C15 * h,
        comb(
            y,
            h,
            [A151, A156, A157, A158, A1511, A1512, A1513, A1514],
            [k1, k6, k7, k8, k11, k12, k13, &k14],
        ),
    )?;
    let k16 = eval(
        t + C16 * h,
        comb(
            y,
            h,
            [A161, A166, A167, A168, A169, A1613, A1614, A1615],
            [k1, k6, k7, k8, k9, k13, &k14, &k15],
        ),
    )?;
    let ks = [k1, k6, k7, k8, k9, k10, k11, k12, k13, &k14, &k15, &k16];
    let dim = y.shape_generic().0;
    let mut r: [OVector<f64, D>; 8] =
        std::array::from_fn(|_| OVector::<f64, D>::zeros_generic(dim, U1));
    r[0] = y.clone();
    for i in 0..y.len() {
        let dy = s.y_new[i] - y[i];
        let bspl = h * k1[i] - dy;
        r[1][i] = dy;
        r[2][i] = bspl;
        r[3][i] = dy - h * k13[i] - bspl;
    }
    for (m, d) in D.iter().enumerate() {
        r[4 + m] = scaled(h, *d, ks);
    }
    Ok(DenseStep { t_old: t, h, r })
}

// ---------------------------------------------------------------------------------------
// The method, for the shared driver
// ---------------------------------------------------------------------------------------

/// DOP853 for the shared driver.
pub(crate) struct Dop853;

impl<D: Dim> Scheme<D, 8> for Dop853
where
    DefaultAllocator: Allocator<D>,
{
    type Stages = Stages<D>;
    const STAGE_EVALS: usize = 11;
    const ACCEPT_EVALS: usize = 1;
    const DENSE_EVALS: usize = 3;
    const HINIT_ORDER: i32 = 8;
    const CONTROL: PiConstants = PiConstants::new(SAFE, FACC1, FACC2, BETA, EXPO1);

    #[inline(always)]
    fn stages<F, E, C>(
        f: &mut F,
        t: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        h: f64,
        t_new: f64,
        check: &mut C,
    ) -> Result<Stages<D>, E>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        C: FnMut(f64, &OVector<f64, D>) -> Result<(), E>,
    {
        stages(f, t, y, k1, h, t_new, check)
    }

    #[inline(always)]
    fn ln_error(
        h: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        s: &Stages<D>,
        atol: f64,
        rtol: f64,
        count: f64,
    ) -> f64 {
        ln_error_norm(h, y, k1, s, atol, rtol, count)
    }

    #[inline(always)]
    fn y_new(s: &Stages<D>) -> &OVector<f64, D> {
        &s.y_new
    }

    #[inline(always)]
    fn k_new(s: &Stages<D>) -> &OVector<f64, D> {
        &s.k[7]
    }

    #[inline(always)]
    fn fsal<F>(f: &mut F, t_new: f64, s: &mut Stages<D>) -> Result<(), IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    {
        check_finite(t_new, &s.y_new)?;
        let k13 = f(t_new, &s.y_new);
        check_finite(t_new, &k13)?;
        s.k[7] = k13;
        Ok(())
    }

    #[inline(always)]
    fn dense<F>(
        f: &mut F,
        t: f64,
        h: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        s: &Stages<D>,
    ) -> Result<DenseStep<D, 8>, IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    {
        dense_step(f, t, h, y, k1, s)
    }
}

// ---------------------------------------------------------------------------------------
// Drivers
// ---------------------------------------------------------------------------------------

/// Integrate `y' = f(t, y)` from `(t0, y0)` to `t1` with DOP853 (see the
/// [module docs](super#dop853)), restarting at the `breaks`; otherwise exactly like
/// [`dopri5`](super::dopri5): same arguments, [`Options`], callbacks and errors, the dense
/// output (if kept) of order 7 (`K = 8`).
///
/// # Errors
/// As [`dopri5`](super::dopri5).
#[allow(clippy::too_many_arguments)]
pub fn dop853<D: Dim, F, S>(
    f: F,
    t0: f64,
    y0: OVector<f64, D>,
    t1: f64,
    breaks: &[f64],
    opts: &Options,
    on_step: S,
) -> Result<Solution<D, 8>, IntegrateError>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    S: FnMut(&DenseStep<D, 8>) -> Control,
{
    piecewise::<Dop853, D, 8, _, _>(f, t0, y0, t1, breaks, opts, on_step)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Const, SVector};

    /// Nodes and rows of the 12-stage tableau, for the order conditions.
    fn tableau() -> ([f64; 12], [[f64; 12]; 12], [f64; 12]) {
        let c = [0.0, C2, C3, C4, C5, C6, C7, C8, C9, C10, C11, 1.0];
        let mut a = [[0.0; 12]; 12];
        a[1][0] = A21;
        a[2][..2].copy_from_slice(&[A31, A32]);
        a[3][0] = A41;
        a[3][2] = A43;
        a[4][0] = A51;
        a[4][2..4].copy_from_slice(&[A53, A54]);
        a[5][0] = A61;
        a[5][3..5].copy_from_slice(&[A64, A65]);
        a[6][0] = A71;
        a[6][3..6].copy_from_slice(&[A74, A75, A76]);
        a[7][0] = A81;
        a[7][3..7].copy_from_slice(&[A84, A85, A86, A87]);
        a[8][0] = A91;
        a[8][3..8].copy_from_slice(&[A94, A95, A96, A97, A98]);
        a[9][0] = A101;
        a[9][3..9].copy_from_slice(&[A104, A105, A106, A107, A108, A109]);
        a[10][0] = A111;
        a[10][3..10].copy_from_slice(&[A114, A115, A116, A117, A118, A119, A1110]);
        a[11][0] = A121;
        a[11][3..11].copy_from_slice(&[A124, A125, A126, A127, A128, A129, A1210, A1211]);
        let mut b = [0.0; 12];
        b[0] = B1;
        b[5..12].copy_from_slice(&[B6, B7, B8, B9, B10, B11, B12]);
        (c, a, b)
    }

    #[test]
    fn row_sums_equal_nodes() {
        let (c, a, _) = tableau();
        for i in 0..12 {
            let s: f64 = a[i].iter().sum();
            assert!((s - c[i]).abs() < 1e-13, "row {i}: {s} vs {}", c[i]);
        }
    }

    /// The error weights: `e5 = b - b̂5` with `b̂5` of order 5, so `Σ e5 c^(q-1) = 0` for
    /// `q <= 5` but not 6; `bhh` is the order-3 solution, `Σ bhh c^(q-1) = 1/q` for `q <= 3` but
    /// not 4 (a typo in any weight breaks one of these).
    #[test]
    fn error_weights_have_their_orders() {
        let (c, _, _) = tableau();
        let mut e5 = [0.0; 12];
        e5[0] = ER1;
        e5[5..12].copy_from_slice(&[ER6, ER7, ER8, ER9, ER10, ER11, ER12]);
        let mut bhh = [0.0; 12];
        (bhh[0], bhh[8], bhh[11]) = (BHH1, BHH2, BHH3);
        let moment =
            |w: &[f64; 12], q: i32| -> f64 { (0..12).map(|i| w[i] * c[i].powi(q - 1)).sum() };
        for q in 1..=5 {
            assert!(
                moment(&e5, q).abs() < 1e-14,
                "e5, q = {q}: {}",
                moment(&e5, q)
            );
        }
        assert!(moment(&e5, 6).abs() > 1e-6);
        for q in 1..=3 {
            let m = moment(&bhh, q);
            assert!((m - 1.0 / q as f64).abs() < 1e-14, "bhh, q = {q}: {m}");
        }
        assert!((moment(&bhh, 4) - 0.25).abs() > 1e-6);
    }

    /// The quadrature conditions `Σ b c^(q-1) = 1/q` hold to order 8, and a few others.
    #[test]
    fn eighth_order_conditions() {
        let (c, a, b) = tableau();
        for q in 1..=8 {
            let s: f64 = (0..12).map(|i| b[i] * c[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-13, "q = {q}: {s}");
        }
        let ac = |p: i32| -> Vec<f64> {
            (0..12)
                .map(|i| (0..12).map(|j| a[i][j] * c[j].powi(p)).sum())
                .collect()
        };
        let dot = |u: &[f64], v: &[f64]| -> f64 { u.iter().zip(v).map(|(x, y)| x * y).sum() };
        // b A c^(p) = 1 / ((p + 1)(p + 2)), p = 1..6.
        for p in 1..=6 {
            let want = 1.0 / ((p + 1) * (p + 2)) as f64;
            assert!((dot(&b, &ac(p)) - want).abs() < 1e-12, "p = {p}");
        }
    }

    /// The extension integrates polynomials up to degree 6 exactly at every θ (order 7).
    #[test]
    fn dense_output_exact_for_degree_six_quadrature() {
        let g = |t: f64| 1.0 - 2.0 * t + 3.0 * t.powi(2) - t.powi(3) + 0.5 * t.powi(5) - t.powi(6);
        let gi =
            |t: f64| t - t * t + t.powi(3) - 0.25 * t.powi(4) + t.powi(6) / 12.0 - t.powi(7) / 7.0;
        let mut f = |t: f64, _: &SVector<f64, 1>| SVector::<f64, 1>::new(g(t));
        for &(t, h) in &[(0.3, 0.7), (1.0, -0.4)] {
            let y = SVector::<f64, 1>::new(gi(t));
            let k1 = f(t, &y);
            let mut check = check_finite::<Const<1>>;
            let Ok(mut s) = stages(&mut f, t, &y, &k1, h, t + h, &mut check) else {
                panic!("finite")
            };
            let Ok(()) = <Dop853 as Scheme<Const<1>, 8>>::fsal(&mut f, t + h, &mut s) else {
                panic!("finite")
            };
            let Ok(d) = dense_step(&mut f, t, h, &y, &k1, &s) else {
                panic!("finite")
            };
            for j in 0..=10 {
                let tt = t + j as f64 / 10.0 * h;
                let v = d.eval(tt)[0];
                assert!((v - gi(tt)).abs() < 1e-13, "t {tt}: {v} vs {}", gi(tt));
            }
        }
    }

    #[test]
    fn raw_step_is_exact_for_degree_seven_quadrature() {
        let mut f = |t: f64, _: &SVector<f64, 1>| SVector::<f64, 1>::new(t.powi(7));
        let y = SVector::<f64, 1>::new(0.0);
        let k1 = f(0.0, &y);
        let h = 0.5;
        let s = dop853_step(&mut f, 0.0, &y, &k1, h);
        assert!((s.y_new[0] - h.powi(8) / 8.0).abs() < 1e-16);
        assert_eq!(s.k_new[0], h.powi(7));
    }
}
