//! End-to-end tests of the `stinv` binary (built from `crates/cli`): its outputs against
//! independent truths (Table 2 of the paper, the partial-fraction inverse of a transfer function)
//! and its exit status for each kind of failure.

use std::process::{Command, Output};

mod common;
use common::{file, scratch, stinv};

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn eig_prints_table_2() {
    let out = stinv(&["eig", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let mut got: Vec<(f64, f64)> = json["eigenvalues"]
        .as_array()
        .expect("eigenvalues")
        .iter()
        .map(|e| {
            let (re, im) = (
                e["re"].as_f64().unwrap_or(f64::NAN),
                e["im"].as_f64().unwrap_or(f64::NAN),
            );
            (
                (re * 100.0).round() / 100.0,
                (im.abs() * 100.0).round() / 100.0,
            )
        })
        .collect();
    got.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    got.dedup();
    // Table 2 of the paper: three stable pairs and one unstable pair.
    let want = [
        (-9.91, 27.47),
        (-1.41, 22.82),
        (-1.40, 22.76),
        (6.12, 29.84),
    ];
    assert_eq!(got, want);
    assert_eq!(json["relative_degree"], 2);
}

#[test]
fn a_transfer_function_is_inverted_as_partial_fractions_say() {
    // G(s) = (1 - s) / ((s + 1)(s + 2)(s + 3)): 1 / G has the residue 24 at the zero s = 1, so
    // before the move u_d(t) = 24 e^t * int_{t0}^inf e^-tau y_d(tau) dtau (the anti-causal part;
    // the polynomial part vanishes where y_d does), and after it u_d = 1 / G(0) = 6.
    let dir = scratch("cli", "tf");
    let cfg = file(
        &dir,
        "tf.toml",
        "[system]\nkind = \"linear\"\nnum = [-1.0, 1.0]\nden = [1.0, 6.0, 11.0, 6.0]\n\
         [trajectory]\nkind = \"septic\"\nt0 = 1.0\ntf = 2.0\nheight = 1.0\n",
    );
    // Both exact solvers: the DOP853 sweeps and the Chebyshev collocation.
    for method in ["exact", "spectral"] {
        let csv = dir.join(format!("u-{method}.csv"));
        let out = stinv(&[
            "invert",
            "--config",
            &cfg,
            "--quiet",
            "--method",
            method,
            "--dt",
            "0.01",
            "--out",
            csv.to_str().unwrap_or_default(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = std::fs::read_to_string(&csv).expect("the CSV");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
        assert_eq!(header.first(), Some(&"t"));
        assert_eq!(header.last(), Some(&"u_d"));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
            .collect();
        // The septic y_d = 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7, s = t - 1 on [1, 2] (a unit duration:
        // derivatives in s are those in t), and its first two derivatives.
        let y = |s: f64| s.powi(4) * (35.0 - 84.0 * s + 70.0 * s * s - 20.0 * s.powi(3));
        let dy = |s: f64| s.powi(3) * (140.0 - 420.0 * s + 420.0 * s * s - 140.0 * s.powi(3));
        let ddy = |s: f64| s * s * (420.0 - 1680.0 * s + 2100.0 * s * s - 840.0 * s.powi(3));
        // x(t) for t <= 2: e^t (int_max(t,1)^2 e^-tau y_d dtau + e^-2), by Simpson's rule.
        let x = |t: f64| {
            let a = t.max(1.0);
            let n = 2000;
            let h = (2.0 - a) / n as f64;
            let mut sum = 0.0;
            for k in 0..=n {
                let tau = a + k as f64 * h;
                let w = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                sum += w * (-tau).exp() * y(tau - 1.0);
            }
            t.exp() * (sum * h / 3.0 + (-2.0f64).exp())
        };
        let (mut before, mut during) = (0, 0);
        for r in &rows {
            let (t, u) = (r[0], r[r.len() - 1]);
            let truth = if t <= 1.0 {
                before += 1;
                24.0 * x(t)
            } else if t < 2.0 {
                during += 1;
                let s = t - 1.0;
                -(ddy(s) + 7.0 * dy(s) + 18.0 * y(s)) + 24.0 * x(t)
            } else {
                continue;
            };
            assert!(
                (u - truth).abs() < 1e-8 * truth.abs().max(1.0),
                "{method}, t = {t}: {u} vs {truth}"
            );
        }
        assert!(
            before > 50,
            "the output window reaches before the move ({before} rows)"
        );
        assert!(during > 90, "rows inside the move: {during}");
        let last = rows.last().expect("rows");
        assert!(
            (last[last.len() - 1] - 6.0).abs() < 1e-8,
            "{method}: u_d ends at {}",
            last[last.len() - 1]
        );
    }
}

/// The exit status and the error message of `stinv invert` with the configuration `text`.
fn invert_fails(test: &str, text: &str) -> (Option<i32>, String) {
    let dir = scratch("cli", test);
    let cfg = file(&dir, "c.toml", text);
    let out = stinv(&["invert", "--config", &cfg, "--quiet"]);
    assert!(!out.status.success(), "{test}: expected a failure");
    (out.status.code(), stderr(&out))
}

/// `stinv invert` with the configuration `text` exits with `code`, and its message contains
/// each of `needles`.
fn expect_status(test: &str, text: &str, code: i32, needles: &[&str]) {
    let (got, msg) = invert_fails(test, text);
    assert_eq!(got, Some(code), "{test}: {msg}");
    for needle in needles {
        assert!(msg.contains(needle), "{test}: {needle:?} not in {msg}");
    }
}

#[test]
fn invalid_input_exits_with_2_and_names_the_value() {
    expect_status("param", "[parameters]\nk3 = -2.0\n", 2, &["k3", "-2"]);
    expect_status("traj", "[trajectory]\nt0 = 2.0\ntf = 1.0\n", 2, &[]);
    let usage = stinv(&["invert", "--no-such-flag"]);
    assert_eq!(usage.status.code(), Some(2));
}

#[test]
fn no_stable_inverse_exits_with_3() {
    // Zeros at +-i: the zero dynamics are not hyperbolic.
    expect_status(
        "hyperbolic",
        "[system]\nkind = \"linear\"\nnum = [1.0, 0.0, 1.0]\nden = [1.0, 4.0, 6.0, 4.0, 1.0]\n",
        3,
        &["not hyperbolic"],
    );
}

#[test]
fn no_convergence_exits_with_4() {
    // A move of 100 rad in 50 ms: the iteration leaves the divergence bound.
    expect_status(
        "diverged",
        "[trajectory]\nkind = \"septic\"\nt0 = 1.0\ntf = 1.05\nheight = 100.0\n",
        4,
        &["diverged"],
    );
    expect_status(
        "cap",
        "[solver]\nmax_iterations = 2\n",
        4,
        &["no convergence in 2 iterations"],
    );
    // The spectral method's linearised iteration on a cart-pole swung far from upright.
    expect_status(
        "spectral",
        "[system]\nkind = \"cart-pole\"\n[trajectory]\nkind = \"septic\"\nt0 = 1.0\ntf = 2.5\nheight = 20.0\n[solver]\nmethod = \"spectral\"\nreplay = false\n",
        4,
        &["does not contract", "exact method"],
    );
}

#[test]
fn reproduce_reports_the_same_statuses() {
    let dir = scratch("cli", "reproduce");
    let cfg = file(&dir, "c.toml", "[solver]\nmax_iterations = 2\n");
    let out_dir = dir.join("out");
    let out = stinv(&[
        "reproduce",
        "--config",
        &cfg,
        "--no-figures",
        "--out-dir",
        out_dir.to_str().unwrap_or_default(),
    ]);
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    assert!(stderr(&out).contains("no convergence in 2 iterations"));
}

#[test]
fn a_numerical_failure_exits_with_5() {
    expect_status(
        "steps",
        "[solver]\nmax_steps = 10\n",
        5,
        &["max_steps = 10"],
    );
}

/// `stinv eig` on a sampled double integrator with a non-minimum-phase zero: the two poles at
/// `z = 1` are named (no huge finite `G(1)` from a round-off solve), and a small gain is shown
/// in exponent form, not as 0.000000; the JSON has no static gain.
#[test]
fn eig_names_poles_at_z_1() {
    let dir = scratch("cli", "eig-integrator");
    // 1e-12 (z - 1.5)(z + 0.4) / ((z - 1)^2 (z - 0.5)), dt = 0.01: issue 22's gain, which
    // `eig` once printed as 0.000000.
    let cfg = file(
        &dir,
        "c.toml",
        "[system]\nkind = \"linear\"\nnum = [1e-12, -1.1e-12, -0.6e-12]\nden = [1.0, -2.5, 2.0, -0.5]\ndt = 0.01\n",
    );
    let out = stinv(&["eig", "--config", &cfg]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("two poles at z = 1"), "{text}");
    assert!(!text.contains("G(1) ="), "{text}");
    assert!(text.contains("C A^(d-1) B = 1.000000e-12"), "{text}");
    let out = stinv(&["eig", "--config", &cfg, "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(json["dc_gain"].is_null(), "{json}");
}

/// The `u_d` column of a discrete inverse's CSV, by `k`.
fn discrete_inputs(csv: &str) -> Vec<(i64, f64)> {
    let text = std::fs::read_to_string(csv).expect("the CSV");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let u = header.iter().position(|h| *h == "u_d").expect("u_d column");
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().expect("k"), f[u].parse().expect("u_d"))
        })
        .collect()
}

/// Raw samples of a discrete plant's output from a CSV: `stinv invert --samples`, and the TOML
/// `file` key, give the same inputs as the samples written as `values`; for `G = 0.5 / z` the
/// input is `u[k] = 2 y[k + 1]` by hand. Bad files are refused naming the line.
#[test]
fn invert_takes_raw_samples_from_a_csv() {
    let dir = scratch("cli", "samples-csv");
    let y = [0.0, 0.0, 0.1, 0.4, 0.8, 1.0, 1.0, 1.0];
    let column: String = y.iter().map(|v| format!("{v}\n")).collect();
    file(&dir, "y.csv", &format!("y\n{column}"));
    let values = y.map(|v| v.to_string()).join(", ");
    for (num, den) in [
        ("[0.5]", "[1.0, 0.0]"),
        ("[1.0, -1.1, -0.6]", "[1.0, -2.5, 2.0, -0.5]"),
    ] {
        let system = format!("[system]\nkind = \"linear\"\nnum = {num}\nden = {den}\ndt = 0.01\n");
        let inline = file(
            &dir,
            "inline.toml",
            &format!("{system}[trajectory]\nkind = \"sequence\"\ndt = 0.01\nvalues = [{values}]\n"),
        );
        let from_file = file(
            &dir,
            "from_file.toml",
            &format!("{system}[trajectory]\nkind = \"sequence\"\ndt = 0.01\nfile = \"y.csv\"\n"),
        );
        let plain = file(&dir, "plain.toml", &system);
        let run = |args: &[&str], out: &str| {
            let csv = dir.join(out).to_string_lossy().into_owned();
            let mut a = vec!["invert"];
            a.extend_from_slice(args);
            a.extend_from_slice(&["--out", &csv]);
            let o = stinv(&a);
            assert!(o.status.success(), "{args:?}: {}", stderr(&o));
            discrete_inputs(&csv)
        };
        let a = run(&["--config", &inline], "a.csv");
        let b = run(&["--config", &from_file], "b.csv");
        let samples = dir.join("y.csv").to_string_lossy().into_owned();
        let c = run(&["--config", &plain, "--samples", &samples], "c.csv");
        assert_eq!(a, b);
        assert_eq!(a, c);
        if num == "[0.5]" {
            for (k, u) in &a {
                let next = y[((k + 1).max(0) as usize).min(y.len() - 1)];
                assert!(
                    (u - 2.0 * next).abs() < 1e-12,
                    "k = {k}: {u} against {}",
                    2.0 * next
                );
            }
        }
    }
    // Refusals: a bad line named; a continuous plant; a time off the grid.
    let plain = file(
        &dir,
        "p.toml",
        "[system]\nkind = \"linear\"\nnum = [0.5]\nden = [1.0, 0.0]\ndt = 0.01\n",
    );
    let bad = file(&dir, "bad.csv", "y\n0\nzero\n");
    let out = stinv(&["invert", "--config", &plain, "--samples", &bad]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("line 3: 'zero' is not a number"),
        "{}",
        stderr(&out)
    );
    let off = file(&dir, "off.csv", "t,y\n0,0\n0.015,1\n");
    let out = stinv(&["invert", "--config", &plain, "--samples", &off]);
    assert!(stderr(&out).contains("t = 0.015"), "{}", stderr(&out));
    let cont = file(
        &dir,
        "c.toml",
        "[system]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 1.0]\n",
    );
    let out = stinv(&["invert", "--config", &cont, "--samples", &bad]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("is continuous"), "{}", stderr(&out));
    let missing = file(
        &dir,
        "m.toml",
        "[system]\nkind = \"linear\"\nnum = [0.5]\nden = [1.0, 0.0]\ndt = 0.01\n[trajectory]\nkind = \"sequence\"\ndt = 0.01\nfile = \"nowhere.csv\"\n",
    );
    let out = stinv(&["invert", "--config", &missing]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("nowhere.csv"), "{}", stderr(&out));
}

/// `stinv eig` names a near pole-zero cancellation (continuous and discrete) with the pair and
/// their distance, and says what to do; a plant without one prints no such line.
#[test]
fn eig_names_a_near_pole_zero_cancellation() {
    let dir = scratch("cli", "eig-cancellation");
    // (s - 1.00002)/((s - 1)(s + 2)): the zero 2e-5 (relative) from the unstable pole.
    let cont = file(
        &dir,
        "c.toml",
        "[system]\nkind = \"linear\"\nnum = [1.0, -1.00002]\nden = [1.0, 1.0, -2.0]\n",
    );
    // (z - 0.50001)(z - 1.5)/((z - 0.5)(z - 0.2)(z + 0.3)), dt = 0.01.
    let disc = file(
        &dir,
        "d.toml",
        "[system]\nkind = \"linear\"\nnum = [1.0, -2.00001, 0.750015]\nden = [1.0, -0.4, -0.11, 0.03]\ndt = 0.01\n",
    );
    for (cfg, zero, pole) in [
        (&cont, "1.000020", "1.000000"),
        (&disc, "0.500010", "0.500000"),
    ] {
        let out = stinv(&["eig", "--config", cfg]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text
            .lines()
            .find(|l| l.starts_with("pole-zero cancellation"))
            .unwrap_or_else(|| panic!("no cancellation line in {text}"));
        assert!(line.contains(zero) && line.contains(pole), "{line}");
        assert!(line.contains("2.0e-5"), "{line}");
        assert!(line.contains("minimal realisation"), "{line}");
        let out = stinv(&["eig", "--config", cfg, "--json"]);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let d = json["cancellations"][0]["distance"]
            .as_f64()
            .expect("distance");
        assert!(
            (d - 2e-5 / 1.00002).abs() < 1e-9 || (d - 1e-5 / 0.50001).abs() < 1e-9,
            "{d}"
        );
    }
    // (1 - s)/((s + 1)(s + 2)(s + 3)): no cancellation, no line, no JSON key.
    let plain = file(
        &dir,
        "p.toml",
        "[system]\nkind = \"linear\"\nnum = [-1.0, 1.0]\nden = [1.0, 6.0, 11.0, 6.0]\n",
    );
    let out = stinv(&["eig", "--config", &plain]);
    assert!(!String::from_utf8_lossy(&out.stdout).contains("cancellation"));
    let out = stinv(&["eig", "--config", &plain, "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(json.get("cancellations").is_none(), "{json}");
}

#[cfg(unix)]
#[test]
fn out_writes_like_a_unix_tool_stdout_symlinks_and_pipes() {
    use std::os::unix::fs::FileTypeExt;
    let dir = scratch("cli", "out-unix");
    let args = |out: &str| -> Vec<String> {
        ["invert", "--quiet", "--dt", "0.01", "--out", out]
            .map(String::from)
            .to_vec()
    };
    let run = |out: &str| {
        let a = args(out);
        stinv(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    // `-`: the CSV on stdout, the summary on stderr.
    let out = run("-");
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("t,y_d,"),
        "{}",
        &text[..text.len().min(200)]
    );
    assert!(stderr(&out).contains("u_max"), "{}", stderr(&out));
    // The same CSV as written to a regular file.
    let regular = dir.join("regular.csv");
    let out = run(regular.to_str().unwrap());
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&regular).unwrap(), text);
    // A symlink is written through, not replaced by a regular file.
    let real = dir.join("real.csv");
    std::fs::write(&real, "old").unwrap();
    let link = dir.join("link.csv");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let out = run(link.to_str().unwrap());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(&real)
        .unwrap()
        .starts_with("t,y_d,"));
    // A named pipe gets the CSV (it was renamed over, and the reader waited forever).
    let fifo = dir.join("pipe.csv");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let path = fifo.clone();
    let reader = std::thread::spawn(move || std::fs::read_to_string(path).unwrap());
    let out = run(fifo.to_str().unwrap());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(reader.join().unwrap().starts_with("t,y_d,"));
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // No temporary file is left beside any of them.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[cfg(unix)]
#[test]
fn a_signal_during_a_long_write_removes_the_temporary_file() {
    use std::os::unix::process::ExitStatusExt;
    let dir = scratch("cli", "out-signal");
    let target = dir.join("big.csv");
    let tmp_of = |pid: u32| dir.join(format!(".big.csv.tmp-{pid}"));
    // The write of the paper's inverse every 2 us (1.5e6 rows, ~300 MB) takes seconds; the
    // signal is sent once the temporary file has data (the run's own progress, not a timer).
    // Should the write still finish first, a finer grid is tried.
    let mut signalled = 0;
    for (signal, dt) in [("-TERM", "2e-6"), ("-INT", "2e-6"), ("-TERM", "1e-6")] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_stinv"))
            .args(["invert", "--quiet", "--dt", dt, "--out"])
            .arg(&target)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let tmp = tmp_of(child.id());
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if std::fs::metadata(&tmp).is_ok_and(|m| m.len() > 1_000_000) {
                let sent = Command::new("kill")
                    .args([signal, &child.id().to_string()])
                    .status()
                    .unwrap();
                assert!(sent.success());
                break child.wait().unwrap();
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        };
        assert!(!tmp.exists(), "{} left behind ({status:?})", tmp.display());
        if status.signal().is_some() {
            signalled += 1;
            assert!(
                !target.exists(),
                "a partial {} was renamed",
                target.display()
            );
        }
        let _ = std::fs::remove_file(&target);
    }
    assert!(signalled > 0, "every write finished before the signal");
}

#[test]
fn negative_infinity_is_a_value_and_a_too_fine_dt_is_refused_first() {
    // `--at -inf` and `--dt -inf` were taken for unknown flags (`-i`).
    let out = stinv(&["eig", "--at", "-inf"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        !stderr(&out).contains("unexpected argument"),
        "{}",
        stderr(&out)
    );
    assert!(stderr(&out).contains("inf"), "{}", stderr(&out));
    let out = stinv(&["invert", "--quiet", "--dt", "-inf"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("--dt must be finite"),
        "{}",
        stderr(&out)
    );
    // A dt too fine for the window is refused before the inversion: with an iteration cap of
    // 2 the inversion itself would fail with exit 4.
    let dir = scratch("cli", "fine-dt");
    let cfg = file(&dir, "capped.toml", "[solver]\nmax_iterations = 2\n");
    let csv = dir.join("u.csv");
    let out = stinv(&[
        "invert",
        "--config",
        &cfg,
        "--quiet",
        "--dt",
        "1e-12",
        "--out",
        csv.to_str().unwrap_or_default(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("dt"), "{}", stderr(&out));
    assert!(!csv.exists());
}

/// The CSV of `stinv invert --out` as its header and rows of numbers.
fn read_csv(path: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("the CSV is written");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("a number"))
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn a_2x2_linear_plant_is_inverted_to_its_static_inverse_gain() {
    // G = [[1/(s+1), 2/(s+3)], [1/(s+1), 1/(s+1)]]: G(0) = [[1, 2/3], [1, 1]], so after the
    // move of y_0 by 1 the input is G(0)^-1 (1, 0) = (3, -3) (by hand: det G(0) = 1/3).
    let cfg = "examples/mimo2x2.toml";
    let config = format!("{}/../../{cfg}", env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("cli", "mimo2x2");
    let csv = dir.join("u.csv").to_string_lossy().into_owned();
    let out = stinv(&[
        "invert", "--config", &config, "--range", "-4", "8", "--dt", "0.01", "--out", &csv,
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (header, rows) = read_csv(&csv);
    assert_eq!(
        header,
        ["t", "u_d_0", "u_d_1", "y_d_0", "y_d_1", "x0", "x1", "x2"]
    );
    let last = rows.last().expect("rows");
    assert!((last[0] - 8.0).abs() < 1e-12, "{last:?}");
    assert!(
        (last[1] - 3.0).abs() < 1e-9 && (last[2] + 3.0).abs() < 1e-9,
        "{last:?}"
    );
    assert!((last[3] - 1.0).abs() < 1e-15 && last[4] == 0.0, "{last:?}");
    // The zero at s = +1: before the move the inputs grow like e^t (the anti-causal tail),
    // u(t) = u(0) e^t for t <= 1 exactly; at t = -4 that is e^-4 of u(0) ~ 2 % of it.
    let at = |t: f64| {
        rows.iter()
            .find(|r| (r[0] - t).abs() < 1e-9)
            .expect("the time is on the grid")
    };
    for j in [1, 2] {
        let ratio = at(-4.0)[j] / at(0.0)[j];
        assert!((ratio - (-4.0f64).exp()).abs() < 1e-8, "{j}: {ratio}");
        assert!(at(0.0)[j].abs() > 1e-3);
    }
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["inputs"], 2);
    assert_eq!(json["relative_degrees"], serde_json::json!([1, 1]));
    assert_eq!(json["u_max"].as_array().map(Vec::len), Some(2));
    // The same plant in discrete time (A = diag(0.5, 0.2, 0.5), dt = 0.1): G(1) =
    // [[2, 2.5], [2, 2]], so the final input is G(1)^-1 (1, 0) = (-2, 2).
    let text = std::fs::read_to_string(&config)
        .expect("the example")
        .replace(
            "A = [[-1, 0, 0], [0, -3, 0], [0, 0, -1]]",
            "A = [[0.5, 0, 0], [0, 0.2, 0], [0, 0, 0.5]]\ndt = 0.1",
        );
    let discrete = file(&dir, "discrete.toml", &text);
    let out = stinv(&[
        "invert", "--config", &discrete, "--range", "0", "30", "--out", &csv,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (_, rows) = read_csv(&csv);
    let last = rows.last().expect("rows");
    assert!((last[0] - 30.0).abs() < 1e-9, "{last:?}");
    assert!(
        (last[1] + 2.0).abs() < 1e-9 && (last[2] - 2.0).abs() < 1e-9,
        "{last:?}"
    );
    let out = stinv(&["eig", "--config", &discrete, "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["relative_degrees"], serde_json::json!([1, 1]));
    // The transmission zero of the continuous plant: det G(s) = (1 - s) / ((s+1)^2 (s+3)) by
    // hand, one zero at s = +1.
    let out = stinv(&["eig", "--config", &config, "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["unstable"], 1);
    let zero = json["zeros"][0]["re"].as_f64().expect("a zero");
    assert!((zero - 1.0).abs() < 1e-10, "{zero}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn single_input_commands_refuse_a_plant_with_several_inputs_by_name() {
    let config = format!("{}/../../examples/pvtol.toml", env!("CARGO_MANIFEST_DIR"));
    for (command, extra) in [
        ("learn", None),
        ("stream", Some(["--preview", "5"])),
        ("sweep", Some(["--param", "eps=0.1,0.2"])),
    ] {
        let mut args = vec![command, "--config", &config];
        args.extend(extra.iter().flatten());
        let out = stinv(&args);
        assert_eq!(out.status.code(), Some(2), "{command}: {}", stderr(&out));
        let e = stderr(&out);
        assert!(
            e.contains(&format!("stinv {command} takes single-input plants"))
                && e.contains("2 inputs and outputs")
                && !e.contains("panicked"),
            "{command}: {e}"
        );
    }
    // A reference count that does not match the outputs names both.
    let dir = scratch("cli", "mimo_count");
    let text = std::fs::read_to_string(&config).expect("the example");
    let cut = text.rfind("[[trajectory]]").expect("two tables");
    let one = file(&dir, "one.toml", &text[..cut]);
    let out = stinv(&["invert", "--config", &one]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("1 [[trajectory]] table for a plant with 2 outputs"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `stinv invert` on a sampled continuous plant (`discretize`) shows the multirate perfect
/// tracking control row, in the table, the JSON and the CSV; on a plant given in discrete time
/// the row says why it is not available.
#[test]
fn invert_shows_ptc_for_a_sampled_continuous_plant() {
    let dir = scratch("cli", "ptc");
    let traj = "[trajectory]\nkind = \"septic\"\nt0 = 1.0\ntf = 2.0\nheight = 1.0\n";
    let cfg = file(
        &dir,
        "c.toml",
        &format!("[system]\nkind = \"linear\"\nnum = [-1.0, 1.0]\nden = [1.0, 6.0, 11.0, 6.0]\ndiscretize = 0.01\n{traj}"),
    );
    let csv = dir.join("u.csv").to_string_lossy().into_owned();
    let out = stinv(&["invert", "--config", &cfg, "--out", &csv]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let row = text
        .lines()
        .find(|l| l.trim_start().starts_with("ptc "))
        .unwrap_or_else(|| panic!("no ptc row: {text}"));
    let fields: Vec<&str> = row.split_whitespace().collect();
    let max_error: f64 = fields[1].parse().expect("max |e|");
    assert!(max_error > 0.0 && max_error < 0.05, "{row}");
    assert!(row.ends_with("no"), "{row}");
    assert!(text.contains("every n = 3 samples"), "{text}");
    let header = std::fs::read_to_string(&csv).expect("CSV");
    assert!(
        header.lines().next().unwrap().ends_with(",u_ptc"),
        "{header}"
    );
    let out = stinv(&["invert", "--config", &cfg, "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let results = json["results"].as_array().expect("results");
    assert_eq!(results.last().unwrap()["name"], "ptc", "{json}");
    assert_eq!(json["unavailable"].as_array().map(Vec::len), Some(0));

    let plain = file(
        &dir,
        "d.toml",
        &format!("[system]\nkind = \"linear\"\nnum = [1.0, -0.5]\nden = [1.0, -1.2, 0.35]\ndt = 0.01\n{traj}"),
    );
    let out = stinv(&["invert", "--config", &plain]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.lines().any(|l| l.trim_start().starts_with("ptc")
            && l.contains("not available")
            && l.contains("discretize = 0.01")),
        "{text}"
    );
    let out = stinv(&["invert", "--config", &plain, "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["unavailable"][0]["name"], "ptc", "{json}");
}

#[test]
fn simulate_runs_a_plant_with_several_inputs_in_closed_loop() {
    // The PVTOL example under LQR from a perturbed start: one entry per output and input.
    let config = format!("{}/../../examples/pvtol.toml", env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("cli", "mimo_simulate");
    let csv = dir.join("run.csv");
    let out = stinv(&[
        "simulate",
        "--config",
        &config,
        "--json",
        "--out",
        csv.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["feedback"], "lqr");
    assert_eq!(v["output_names"], serde_json::json!(["x", "z"]));
    let errors = v["max_abs_error"].as_array().expect("per output");
    assert_eq!(errors.len(), 2);
    // The perturbation of x (0.1) is the largest error; it decays by the end.
    assert!((errors[0].as_f64().unwrap() - 0.1).abs() < 1e-9, "{v}");
    for e in v["final_abs_error"].as_array().expect("per output") {
        assert!(e.as_f64().unwrap() < 1e-3, "{v}");
    }
    assert_eq!(v["u_max"].as_array().expect("per input").len(), 2);
    assert_eq!(v["gains"].as_array().expect("rows").len(), 2);
    let text = std::fs::read_to_string(&csv).expect("the CSV");
    assert_eq!(
        text.lines().next(),
        Some("t,y_0,y_1,y_d_0,y_d_1,u_0,u_1,x,z,th,dx,dz,dth")
    );
    // Gains of the wrong shape: refused naming rows against m and columns against n.
    let text = std::fs::read_to_string(&config).expect("the example");
    let cut = text.find("[controller]").expect("a [controller]");
    let bad = file(
        &dir,
        "bad.toml",
        &format!(
            "{}[controller]\ngains = [[1, 2, 3, 4, 5, 6]]\n",
            &text[..cut]
        ),
    );
    let out = stinv(&["simulate", "--config", &bad]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("K is 1 x 6, but the plant needs 2 x 6"),
        "{}",
        stderr(&out)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
