//! The default solver of a continuous linear plant, the exponential convolution
//! (`Method::Modal`), on the plants of issue 22 against truths in extended precision: the
//! mpmath partial fractions of `den / num` applied to the septic reference
//! (`python/tests/lti_truth.py`, run once to give the tables below; they share no code with the
//! crate), in SI units and with time in milliseconds.

use stinv::inversion::{invert, InversionError, InversionOptions, Method, NoObserver, Termination};
use stinv::plants::linear::LinearPlant;
use stinv::reference::Trajectory;

/// 27 kg double mass (13.5 + 13.5 kg), 700 Hz, 1 % damping, a 0.2 ms first-order Padé delay: `num`, highest power first (SI units).
const PADE_NUM: [f64; 3] = [
    -0.05937610115284708,
    -12463.725611112746,
    130574866.22641218,
];
/// Its `den`.
const PADE_DEN: [f64; 6] = [
    0.018225,
    183.85315473112686,
    368583.6861225816,
    3525521388.1131287,
    0.0,
    0.0,
];
/// `u_d` at `t = -0.005 + 0.001 k`, `k = 0..=60`, for the septic move of 1 mm over `[0, 0.05]` s:
/// mpmath partial fractions of `den / num` (`python/tests/lti_truth.py`, 50 digits).
const PADE_TRUTH: [f64; 61] = [
    8.123589336831849e-23,
    1.789339626587834e-18,
    3.941282808032918e-14,
    8.681253095879689e-10,
    1.91217324372454e-05,
    0.42118418546643216,
    2.5057868750916814,
    7.418448875582153,
    14.259206240349654,
    22.378979771057278,
    31.204633795768085,
    40.23549252094518,
    49.03985638345166,
    57.25151840255058,
    64.56628053190505,
    70.73847001157812,
    75.57745572003293,
    78.94416452613252,
    80.74759764114,
    80.94134697071844,
    79.52011146693094,
    76.51621348024057,
    71.99611511151042,
    66.05693456400357,
    58.822962495383116,
    50.44217836971213,
    41.0827668094537,
    30.929633947470954,
    20.1809237790269,
    9.044534513784665,
    -2.2653650721926324,
    -13.531819284441983,
    -24.538569158100263,
    -35.07353610590439,
    -44.93230556619127,
    -53.92161065089782,
    -61.86281579356096,
    -68.59540039731758,
    -73.98044248290465,
    -77.90410233665904,
    -80.28110615851769,
    -81.05822971001749,
    -80.21778196229536,
    -77.78108874408822,
    -73.81197638973303,
    -68.42025538716663,
    -61.765204025925975,
    -54.05905204514797,
    -45.57046428156953,
    -36.62802431752757,
    -27.623718128959005,
    -19.01641773340076,
    -11.335364837989703,
    -5.183654486552101,
    -1.2416986502042435,
    0.17108374216366004,
    -4.516620368660892e-39,
    -4.516620368660892e-39,
    -4.516620368660892e-39,
    -4.516620368660892e-39,
    -4.516620368660892e-39,
];
/// 20 kg rigid body (10 + 10 kg) with a non-collocated 700 Hz mode, 2 % damping: `num`, highest power first (SI units).
const RIGID_NUM: [f64; 2] = [879.6459430051419, 96722123.13067569];
/// Its `den`.
const RIGID_DEN: [f64; 5] = [100.0, 17592.91886010284, 1934442462.6135137, 0.0, 0.0];
/// `u_d` at `t = -0.005 + 0.001 k`, `k = 0..=60`, for the septic move of 1 mm over `[0, 0.05]` s:
/// mpmath partial fractions of `den / num` (`python/tests/lti_truth.py`, 50 digits).
const RIGID_TRUTH: [f64; 61] = [
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    1.3466711806460858,
    4.637153634152575,
    9.458994702079643,
    15.319834427851804,
    21.784083414893548,
    28.47034234662939,
    35.048821506483854,
    41.23876029788143,
    46.80584676424663,
    51.559637109003944,
    55.35097521557792,
    58.06941216739303,
    59.64062576787381,
    60.02384006044473,
    59.20924484853033,
    57.215415215555105,
    54.08673104494357,
    49.89079654012021,
    44.71585974450956,
    38.6682320615361,
    31.86970777462436,
    24.454983567198866,
    16.569078042684072,
    8.364751244504513,
    -7.582391527403696e-05,
    -8.36490167915084,
    -16.56922483777765,
    -24.455124296371192,
    -31.869840011506962,
    -38.66835337976045,
    -44.71596771770715,
    -49.89088874192254,
    -54.086805048982136,
    -57.21546859546143,
    -59.2092751779359,
    -60.02384491298105,
    -59.64060271717236,
    -58.06935878708533,
    -55.35088907929547,
    -51.559515790378235,
    -46.805687836909144,
    -41.23856133546368,
    -35.04858008261734,
    -28.470056034945614,
    -21.783749789023993,
    -15.319451061427978,
    -9.458559168733055,
    -4.636663507514752,
    -1.3461240343484913,
    -0.1386517458098031,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
];

/// `num(s)` or `den(s)` with time in units of `unit` seconds (`s = p / unit`): the coefficient
/// of `p^k` is that of `s^k` over `unit^k`.
fn in_time_unit(c: &[f64], unit: f64) -> Vec<f64> {
    let n = c.len() - 1;
    c.iter()
        .enumerate()
        .map(|(i, v)| v / unit.powi((n - i) as i32))
        .collect()
}

/// The largest `|u_d - truth|` over the table's times relative to the truth's peak, for the
/// plant `num / den` with time in units of `unit` seconds (default options).
fn relative_error(num: &[f64], den: &[f64], truth: &[f64; 61], unit: f64) -> f64 {
    let plant = LinearPlant::from_tf(&in_time_unit(num, unit), &in_time_unit(den, unit))
        .expect("a valid plant");
    let reference = Trajectory::septic(0.0, 0.05 / unit, 0.0, 1e-3).expect("septic");
    let inv = invert(
        &plant,
        &reference,
        &InversionOptions::default(),
        &mut NoObserver,
    )
    .expect("the inverse");
    assert_eq!(inv.method, Method::Modal);
    assert_eq!(inv.termination, Termination::Linear);
    assert!(inv.converged() && inv.iterations == 0 && inv.changes.is_empty());
    assert_eq!(inv.replay_max_error, None);
    let peak = truth.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for (k, want) in truth.iter().enumerate() {
        let t = (-0.005 + 0.001 * k as f64) / unit;
        let got = inv.eval(t).expect("u_d").u;
        worst = worst.max((got - want).abs());
    }
    // After the move a mass rests with no input (y_end / G(0) = 0), exactly.
    for t in [0.1, 1.0, 100.0] {
        let u = inv.eval(t / unit).expect("u_d").u;
        assert!(u.abs() <= 1e-14 * peak, "u_d({t} s) = {u:e}");
    }
    worst / peak
}

#[test]
fn raw_double_mass_with_pade_delay_matches_extended_precision_in_s_and_ms() {
    for unit in [1.0, 1e-3] {
        let err = relative_error(&PADE_NUM, &PADE_DEN, &PADE_TRUTH, unit);
        eprintln!("double mass, time unit {unit} s: {err:e} of the peak");
        assert!(err < 1e-9, "time unit {unit} s: {err:e} of the peak");
    }
}

#[test]
fn rigid_body_with_non_collocated_mode_matches_extended_precision_in_s_and_ms() {
    for unit in [1.0, 1e-3] {
        let err = relative_error(&RIGID_NUM, &RIGID_DEN, &RIGID_TRUTH, unit);
        eprintln!("rigid body, time unit {unit} s: {err:e} of the peak");
        assert!(err < 1e-9, "time unit {unit} s: {err:e} of the peak");
    }
}

/// The explicit methods stay selectable; `modal` is refused, by name, for a plant whose zero
/// dynamics are not linear, and its report has no integrator.
#[test]
fn methods_stay_selectable_and_modal_needs_a_linear_plant() {
    let plant = LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).expect("plant");
    let reference = Trajectory::septic(1.0, 2.0, 0.0, 1.0).expect("septic");
    for method in [
        Method::Exact,
        Method::Spectral,
        Method::Paper,
        Method::Modal,
    ] {
        let inv = invert(
            &plant,
            &reference,
            &InversionOptions::with_method(method),
            &mut NoObserver,
        )
        .expect("inverse");
        assert_eq!(inv.method, method);
        let report = inv.report("linear", None).expect("report");
        assert_eq!(
            report.integrator.is_none(),
            matches!(method, Method::Spectral | Method::Modal)
        );
        assert_eq!(
            method == Method::Modal,
            inv.termination == Termination::Linear
        );
    }
    let cart = stinv::plants::CartPole::default()
        .plant()
        .expect("cart-pole");
    let move_ = Trajectory::septic(1.0, 2.5, 0.0, 0.2).expect("septic");
    match invert(
        &cart,
        &move_,
        &InversionOptions::with_method(Method::Modal),
        &mut NoObserver,
    ) {
        Err(e @ InversionError::NotLinear { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("cart-pole") && text.contains("modal"),
                "{text}"
            );
        }
        other => panic!("expected NotLinear, got {other:?}"),
    }
}

/// A window given (1 s of padding around a 50 ms move, 4e5 pieces of the fastest zero's
/// length) is where the results are shown: the convolution's pieces span the transition, its
/// tails are exact beyond, and `u_d` is the same.
#[test]
fn a_padded_window_shows_the_same_inverse() {
    let plant = LinearPlant::from_tf(&PADE_NUM, &PADE_DEN).expect("plant");
    let reference = Trajectory::septic(0.0, 0.05, 0.0, 1e-3).expect("septic");
    let opts = InversionOptions {
        padding: Some(1.0),
        ..InversionOptions::default()
    };
    let inv = invert(&plant, &reference, &opts, &mut NoObserver).expect("inverse");
    assert_eq!(inv.output_window, [-1.0, 1.05]);
    let peak = PADE_TRUTH.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (k, want) in PADE_TRUTH.iter().enumerate() {
        let got = inv.eval(-0.005 + 0.001 * k as f64).expect("u_d").u;
        assert!((got - want).abs() < 1e-9 * peak, "k = {k}: {got} vs {want}");
    }
}
