//! End-to-end tests of `stinv stream` in a pipe: the inputs against the hand-derived
//! partial-fraction expansion of the inverse of `(z - 2) / (z^2 - 1.3 z + 0.4)`.
//!
//! The live-pipe tests are lock-step, not timed: each input line is read back before the next
//! sample is written, which only succeeds if the command wrote (and flushed) it on its own.
//! Were it to buffer, the read would block; a guard then kills the child after a generous
//! bound so that the test fails (at end of file) instead of hanging. The bound is no assertion
//! on speed: it is reached only if the command buffers its output.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

fn config(name: &str, body: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stinv-stream-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plant.toml");
    std::fs::write(&path, body).unwrap();
    path
}

const PLANT: &str =
    "[system]\nkind = \"linear\"\nnum = [1.0, -2.0]\nden = [1.0, -1.3, 0.4]\ndt = 0.01\n";

/// `(z^2 - 1.3 z + 0.4) = (z - 2)(z + 0.7) + 1.8` and `1/(z - 2) = -sum z^j / 2^(j+1)`:
/// u[k] = y[k+1] + 0.7 y[k] - 1.8 (sum_{j<N} y[k+j] / 2^(j+1) + y[k+N] / 2^N), held after.
fn truth(y: &[f64], n: usize) -> Vec<f64> {
    let at = |i: usize| y[i.min(y.len() - 1)];
    (0..y.len())
        .map(|k| {
            let mut s = at(k + n) / 2f64.powi(n as i32);
            for j in 0..n {
                s += at(k + j) / 2f64.powi(j as i32 + 1);
            }
            at(k + 1) + 0.7 * at(k) - 1.8 * s
        })
        .collect()
}

fn spawn(cfg: &Path, preview: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_stinv"))
        .args([
            "stream",
            "--config",
            cfg.to_str().unwrap(),
            "--preview",
            preview,
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The whole input at once; the output after the end.
fn stream(cfg: &Path, preview: &str, input: &str) -> std::process::Output {
    let mut child = spawn(cfg, preview);
    // A command that fails before reading (a bad plant or preview) closes its end: the write
    // then fails with a broken pipe, which is no failure of the test.
    match child.stdin.take().unwrap().write_all(input.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => panic!("writing stdin: {e}"),
        _ => {}
    }
    child.wait_with_output().unwrap()
}

fn numbers(text: &[u8]) -> Vec<f64> {
    String::from_utf8_lossy(text)
        .lines()
        .map(|l| l.parse().unwrap())
        .collect()
}

fn close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
}

/// A child in a live pipe, killed by a guard thread if the test does not finish it in time.
struct Live {
    child: Child,
    stdin: Option<ChildStdin>,
    stdout: BufReader<ChildStdout>,
    done: mpsc::Sender<()>,
}

impl Live {
    fn new(cfg: &Path, preview: &str) -> Self {
        let mut child = spawn(cfg, preview);
        let stdin = child.stdin.take();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        let (done, rx) = mpsc::channel::<()>();
        let pid = child.id().to_string();
        // The child is reaped only by `finish`, after the guard is told: the pid cannot be reused.
        std::thread::spawn(move || {
            if rx.recv_timeout(Duration::from_secs(120)).is_err() {
                let _ = Command::new("kill").args(["-9", &pid]).status();
            }
        });
        Self {
            child,
            stdin,
            stdout,
            done,
        }
    }

    /// Write one line. A broken pipe (the command has ended, e.g. after a bad line) is no
    /// failure here: a `receive` that expects more output then fails.
    fn send(&mut self, line: &str) {
        let stdin = self.stdin.as_mut().unwrap();
        let sent = stdin
            .write_all(format!("{line}\n").as_bytes())
            .and_then(|()| stdin.flush());
        match sent {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => panic!("writing stdin: {e}"),
            _ => {}
        }
    }

    /// The next output line (panics at end of output: the command did not write it).
    fn receive(&mut self) -> f64 {
        let mut line = String::new();
        let n = self.stdout.read_line(&mut line).unwrap();
        assert!(n > 0, "no output line: the input was not written per line");
        line.trim().parse().unwrap()
    }

    /// Close stdin; the rest of stdout, the stderr and the exit code.
    fn finish(mut self) -> (Vec<f64>, String, Option<i32>) {
        drop(self.stdin.take());
        let mut rest = Vec::new();
        self.stdout.read_to_end(&mut rest).unwrap();
        let mut err = String::new();
        self.child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        let _ = self.done.send(());
        let status = self.child.wait().unwrap();
        (numbers(&rest), err, status.code())
    }
}

fn signal(n: usize) -> Vec<f64> {
    (0..n).map(|k| (k as f64 * 0.1).sin()).collect()
}

#[test]
fn one_input_per_sample_the_truncated_inverse() {
    let cfg = config("ok", PLANT);
    let y = signal(60);
    let input: String = y.iter().map(|v| format!("{v}\n")).collect();
    let out = stream(&cfg, "5", &input);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    close(&numbers(&out.stdout), &truth(&y, 5));
    // Fewer samples than the preview: still one input each, the reference held after.
    let out = stream(&cfg, "5", "1\n2\n");
    close(&numbers(&out.stdout), &truth(&[1.0, 2.0], 5));
    // Blank lines (a trailing one included) are skipped; surrounding blanks trimmed.
    let out = stream(&cfg, "5", "\n 1 \n\n2\n\n");
    assert!(out.status.success());
    close(&numbers(&out.stdout), &truth(&[1.0, 2.0], 5));
    // No input, no output.
    let out = stream(&cfg, "5", "");
    assert!(out.status.success() && out.stdout.is_empty());
}

#[test]
fn in_a_live_pipe_each_input_comes_out_as_soon_as_its_preview_is_in() {
    let cfg = config("live", PLANT);
    let (n, y) = (4, signal(30));
    let want = truth(&y, n);
    let mut live = Live::new(&cfg, &n.to_string());
    let mut got = Vec::new();
    for (k, v) in y.iter().enumerate() {
        live.send(&v.to_string());
        // y[k] is in: u[k - N] is due, before any later sample is written.
        if k >= n {
            got.push(live.receive());
        }
    }
    assert_eq!(got.len(), y.len() - n);
    // The end of the input releases the last N inputs (the reference held at y[29]).
    let (rest, err, code) = live.finish();
    assert_eq!(code, Some(0), "{err}");
    got.extend(rest);
    close(&got, &want);
    // At rest at 1: u = 1 / G(1) = (1 - 1.3 + 0.4) / (1 - 2) = -0.1, one sample after y[2].
    let mut live = Live::new(&cfg, "2");
    for _ in 0..3 {
        live.send("1");
    }
    assert!((live.receive() + 0.1).abs() < 1e-12);
    assert_eq!(live.finish().2, Some(0));
}

#[test]
fn a_malformed_line_exits_2_naming_it_after_the_inputs_before() {
    let cfg = config("bad", PLANT);
    let y: Vec<f64> = (0..10).map(|k| f64::from(k) * 0.1).collect();
    // Live: the 7 inputs u[0..7] (preview 3) are read back before the bad line is even sent.
    let mut live = Live::new(&cfg, "3");
    let mut got = Vec::new();
    for (k, v) in y.iter().enumerate() {
        live.send(&v.to_string());
        if k >= 3 {
            got.push(live.receive());
        }
    }
    live.send("0.5x");
    live.send("1.0");
    let (rest, err, code) = live.finish();
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("line 11") && err.contains("'0.5x'"), "{err}");
    assert!(rest.is_empty(), "nothing after the error: {rest:?}");
    // u[k] for k < 7 uses y[k..=k + 3], all before the bad line.
    close(&got, &truth(&y, 3)[..7]);
    // All at once: the same 7 inputs on stdout, then the error.
    let mut input: String = y.iter().map(|v| format!("{v}\n")).collect();
    input.push_str("0.5x\n1.0\n");
    let out = stream(&cfg, "3", &input);
    assert_eq!(out.status.code(), Some(2));
    close(&numbers(&out.stdout), &got);
    // A non-finite sample names its line (blank lines counted) and value.
    let out = stream(&cfg, "3", "1\n\nnan\n");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3") && err.contains("NaN"), "{err}");
    let out = stream(&cfg, "3", "1\n2\n-inf\n");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 3") && err.contains("-inf"), "{err}");
}

#[test]
fn a_preview_below_the_delay_or_a_continuous_plant_exits_2() {
    let out = stream(&config("short", PLANT), "0", "1\n");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("preview = 0") && err.contains("delay d = 1"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    let out = stream(&config("long", PLANT), "1000001", "1\n");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("preview = 1000001"));
    let cont = "[system]\nkind = \"linear\"\nnum = [-1.0, 1.0]\nden = [1.0, 3.0, 2.0]\n";
    let out = stream(&config("cont", cont), "5", "1\n");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("discrete"));
    for bad in ["-1", "1.5", "x"] {
        let out = stream(&config("arg", PLANT), bad, "1\n");
        assert_eq!(out.status.code(), Some(2), "--preview {bad}");
    }
}

#[test]
fn a_zero_on_the_unit_circle_exits_3() {
    // (z + 1) / (z^2 - 0.25): a zero at z = -1, no stable inverse.
    let plant =
        "[system]\nkind = \"linear\"\nnum = [1.0, 1.0]\nden = [1.0, 0.0, -0.25]\ndt = 0.01\n";
    let out = stream(&config("circle", plant), "5", "1\n");
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_stream_splits_the_zeros_with_the_configured_tolerance() {
    // (z + 1.000001) / (z^2 - 0.25): a zero 1e-6 outside the unit circle. Split with the
    // default tolerance (1e-8) it streams; with `[solver] hyperbolicity_tol = 1e-5` the zero
    // counts as on the circle, for the stream as for `stinv invert` (exit 3 both).
    let plant =
        "[system]\nkind = \"linear\"\nnum = [1.0, 1.000001]\nden = [1.0, 0.0, -0.25]\ndt = 0.01\n";
    let out = stream(&config("near", plant), "5", "1\n2\n");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let strict = format!("{plant}[solver]\nhyperbolicity_tol = 1e-5\n");
    let path = config("near-strict", &strict);
    let out = stream(&path, "5", "1\n");
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let invert = Command::new(env!("CARGO_BIN_EXE_stinv"))
        .args(["invert", "--quiet", "--config"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(
        invert.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&invert.stderr)
    );
}

#[test]
fn a_continuous_plant_with_discretize_streams_its_zero_order_hold_sampling() {
    // a/(s + a) through a zero-order hold at dt: (1 - e)/(z - e), e = e^{-a dt}, by hand; a
    // minimum-phase plant of delay 1, so u[k] = (y[k+1] - e y[k]) / (1 - e) exactly for any
    // preview >= 1 (the reference held after the last sample).
    let (a, dt) = (2.0f64, 0.1f64);
    let body = format!(
        "[system]\nkind = \"linear\"\nnum = [{a:?}]\nden = [1.0, {a:?}]\ndiscretize = {dt:?}\n"
    );
    let cfg = config("zoh", &body);
    let y = signal(30);
    let input: String = y.iter().map(|v| format!("{v}\n")).collect();
    let out = stream(&cfg, "3", &input);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e = (-a * dt).exp();
    let at = |i: usize| y[i.min(y.len() - 1)];
    let want: Vec<f64> = (0..y.len())
        .map(|k| (at(k + 1) - e * at(k)) / (1.0 - e))
        .collect();
    close(&numbers(&out.stdout), &want);
    // dt and discretize together: exit 2 naming both.
    let both = format!("{body}dt = 0.1\n");
    let out = stream(&config("both", &both), "3", "1\n");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("dt") && err.contains("discretize"), "{err}");
    // A bad period: exit 2 naming it.
    let bad = body.replace("discretize = 0.1", "discretize = -0.1");
    let out = stream(&config("neg", &bad), "3", "1\n");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dt = -0.1"));
}
