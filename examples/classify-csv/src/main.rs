//! `hexfeat-classify-csv [--gait CODE] MODEL [LOG...]`: classify a recording with any
//! model file hexfeat exports (`LinearOvoSvm`, `KernelOvoSvm`, `GaussianNaiveBayes`,
//! `LogisticClassifier`, `GradientBoostedTrees`, `PerGaitModel`; `load_model` in Python
//! reads the same), with no Python. One line per window on stdout:
//!
//! ```text
//! <t_start> <t_end> <label>
//! <t_start> <t_end> skipped <reason>: <message>
//! ```
//!
//! - A servo-feature model (a file with a feature `config`): LOG is one hexfeat
//!   recording CSV (a path, or stdin when absent or `-`), the `hexfeat-recording` format
//!   (docs/streaming.md: `# key: value` metadata lines, a header of `t` or `t_<servo>`
//!   and `goal_<servo>`, `actual_<servo>` columns, one row per sample), streamed row by
//!   row through the core's `StreamingClassifier`, as `hexfeat.StreamingClassifier`.
//! - A feature-set model (a file with a `feature_set`, e.g. the BorealTC model of
//!   `hexfeat evaluate-borealtc --export`): LOG is one `NAME=FILE.csv` per sensor (a
//!   sensor CSV `time,CH1,...`, e.g. `imu=imu_02.csv pro=pro_02.csv`) or one servo
//!   recording CSV for a set with a `ServoError` block; every window of the window rule
//!   (`window_s`, `hop_s` from the model's metadata) is classified ([`channels`]), as
//!   `model.predict(fs.transform(cut_windows(rec, window_s, hop_s))[0])` in Python.
//!
//! - A per-gait model (`hexfeat.PerGaitModel`, `GaitConditionedClassifier.to_rust`): the
//!   recording was walked in one gait, given as `--gait CODE` (the gait's code, as in
//!   the model's gait column); every window is classified by that gait's model, as
//!   `model.predict(model.with_gait(X, CODE))` in Python. A code the model does not
//!   know is an error.
//!
//! Errors (an unknown model format, a feature-set block only Python computes, a channel
//! pattern matching none of the recording's channels, a malformed CSV) go to stderr
//! with exit status 1 (2 for usage); nothing panics.

mod channels;

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::ExitCode;

use hexfeat_core::streaming::{Outcome, StreamOptions, StreamingClassifier, WindowResult};
use hexfeat_core::{Classifier, SavedModel, WindowExtractor};

const USAGE: &str = "usage: hexfeat-classify-csv [--gait CODE] MODEL.json [RECORDING.csv | - | NAME=SENSOR.csv...]\n  --gait CODE  the gait code the recording was walked in (a per-gait model only)";

/// Rows pushed at once: a robot's read loop hands over a few samples at a time.
const CHUNK_ROWS: usize = 16;

/// Column indices of one servo's time, goal and actual.
struct Columns {
    t: Vec<usize>,
    goal: Vec<usize>,
    actual: Vec<usize>,
}

fn columns(header: &str, n_servos: usize) -> Result<Columns, String> {
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| names.iter().position(|n| *n == name);
    let goals: Vec<(usize, &str)> = names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| n.strip_prefix("goal_").map(|s| (i, s)))
        .collect();
    if goals.len() != n_servos {
        return Err(format!(
            "header: {} goal_<servo> columns, but the model's config has n_servos = {n_servos}",
            goals.len()
        ));
    }
    let mut cols = Columns {
        t: Vec::new(),
        goal: Vec::new(),
        actual: Vec::new(),
    };
    let shared = find("t");
    for (g, servo) in goals {
        cols.goal.push(g);
        cols.actual.push(
            find(&format!("actual_{servo}"))
                .ok_or_else(|| format!("header: no actual_{servo} column"))?,
        );
        if shared.is_none() {
            cols.t.push(
                find(&format!("t_{servo}"))
                    .ok_or_else(|| format!("header: no t or t_{servo} column"))?,
            );
        }
    }
    if let Some(t) = shared {
        cols.t.push(t);
    }
    Ok(cols)
}

fn print(
    results: &[WindowResult],
    model: &dyn Classifier,
    out: &mut impl Write,
) -> Result<(), String> {
    for r in results {
        let line = match &r.outcome {
            Outcome::Classified { smoothed, .. } => format!(
                "{:.3} {:.3} {}",
                r.t_start,
                r.t_end,
                model.classes()[*smoothed]
            ),
            Outcome::Skipped(reason) => format!(
                "{:.3} {:.3} skipped {}: {reason}",
                r.t_start,
                r.t_end,
                reason.kind()
            ),
        };
        writeln!(out, "{line}").map_err(|e| format!("stdout: {e}"))?;
    }
    Ok(())
}

fn run(
    file: &SavedModel,
    model: Box<dyn Classifier>,
    model_path: &str,
    input: Box<dyn Read>,
    label: &str,
) -> Result<usize, String> {
    let config = file.config.clone().ok_or_else(|| {
        format!("{model_path}: the model carries neither a feature config nor a feature set, so nothing says how to compute its features")
    })?;
    let n_servos = config.n_servos;
    let hop = config.gait_period;
    let extractor = WindowExtractor::new(config).map_err(|e| e.to_string())?;
    let options = StreamOptions {
        hop,
        max_gap: None,
        smoothing: None,
        keep_features: false,
    };
    let mut stream =
        StreamingClassifier::new(model, extractor, options).map_err(|e| e.to_string())?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut cols: Option<Columns> = None;
    let (mut t, mut goal, mut actual) = (Vec::new(), Vec::new(), Vec::new());
    let mut rows = 0;
    let mut windows = 0;
    let flush = |stream: &mut StreamingClassifier,
                 t: &mut Vec<f64>,
                 goal: &mut Vec<f64>,
                 actual: &mut Vec<f64>,
                 tw: usize,
                 out: &mut std::io::StdoutLock<'_>|
     -> Result<usize, String> {
        let n = goal.len() / n_servos;
        let t_shape = if tw == 1 { vec![n] } else { vec![n, n_servos] };
        let shape = [n, n_servos];
        let results = stream
            .push(t, &t_shape, goal, &shape, actual, &shape)
            .map_err(|e| e.to_string())?;
        t.clear();
        goal.clear();
        actual.clear();
        print(&results, stream.model(), out)?;
        Ok(results.len())
    };
    for (line_no, line) in BufReader::new(input).lines().enumerate() {
        let line = line.map_err(|e| format!("{label}: {e}"))?;
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let Some(c) = &cols else {
            cols = Some(columns(text, n_servos).map_err(|e| format!("{label}: {e}"))?);
            continue;
        };
        let values: Vec<&str> = text.split(',').collect();
        let num = |i: usize| -> Result<f64, String> {
            values
                .get(i)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .ok_or_else(|| format!("{label}:{}: column {} is not a number", line_no + 1, i + 1))
        };
        for &i in &c.t {
            t.push(num(i)?);
        }
        for &i in &c.goal {
            goal.push(num(i)?);
        }
        for &i in &c.actual {
            actual.push(num(i)?);
        }
        rows += 1;
        if rows % CHUNK_ROWS == 0 {
            let tw = c.t.len();
            windows += flush(&mut stream, &mut t, &mut goal, &mut actual, tw, &mut out)
                .map_err(|e| format!("{label}: {e}"))?;
        }
    }
    let Some(c) = &cols else {
        return Err(format!("{label}: no header line"));
    };
    if !goal.is_empty() {
        let tw = c.t.len();
        windows += flush(&mut stream, &mut t, &mut goal, &mut actual, tw, &mut out)
            .map_err(|e| format!("{label}: {e}"))?;
    }
    let tail = stream.finish().map_err(|e| e.to_string())?;
    print(&tail, stream.model(), &mut out)?;
    Ok(windows + tail.len())
}

/// `--gait CODE` taken out of the arguments: the code (None without it), or a usage
/// error.
fn gait_arg(args: &mut Vec<String>) -> Result<Option<f64>, String> {
    let Some(i) = args.iter().position(|a| a == "--gait") else {
        return Ok(None);
    };
    if i + 1 >= args.len() {
        return Err("--gait: expected a gait code after it (e.g. --gait 1)".into());
    }
    let text = args.remove(i + 1);
    args.remove(i);
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(format!(
            "--gait: expected a number (the gait code), got {text:?}"
        )),
    }
}

/// The classifier of `model`: itself, or, for a per-gait model, its model for the
/// recording's one gait `gait` (the core's gait rule, `AnyModel::for_gait`; its errors
/// name `gait`, here the option `--gait`).
fn classifier(model: &SavedModel, gait: Option<f64>) -> Result<Box<dyn Classifier>, String> {
    model
        .model
        .clone()
        .for_gait(gait)
        .map_err(|e| format!("--{e}").replace("pass gait=CODE", "pass --gait CODE"))
}

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}");
        println!("  A per-gait model (hexfeat.PerGaitModel) classifies a recording walked in one gait: give its code with --gait (docs: examples/classify-csv/README.md).");
        return ExitCode::SUCCESS;
    }
    let gait = match gait_arg(&mut args) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("hexfeat-classify-csv: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let Some((model_path, logs)) = args.split_first() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let fail = |e: String| {
        eprintln!("hexfeat-classify-csv: {e}");
        ExitCode::from(1)
    };
    let model = match SavedModel::load(Path::new(model_path)) {
        Ok(m) => m,
        Err(e) => return fail(e.to_string()),
    };
    let predictor = match classifier(&model, gait) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    let done = if model.feature_set.is_some() {
        let stdout = std::io::stdout();
        channels::run(&model, predictor.as_ref(), logs, &mut stdout.lock())
    } else {
        let csv = match logs {
            [] => "-",
            [c] => c.as_str(),
            _ => {
                eprintln!("usage: hexfeat-classify-csv SERVO_MODEL.json [RECORDING.csv | -] (a servo model reads one recording)");
                return ExitCode::from(2);
            }
        };
        let input: Box<dyn Read> = if csv == "-" {
            Box::new(std::io::stdin())
        } else {
            match std::fs::File::open(csv) {
                Ok(f) => Box::new(f),
                Err(e) => return fail(format!("{csv}: {e}")),
            }
        };
        let label = if csv == "-" { "<stdin>" } else { csv };
        run(&model, predictor, model_path, input, label)
    };
    match done {
        Ok(n) => {
            eprintln!("hexfeat-classify-csv: {n} results");
            ExitCode::SUCCESS
        }
        Err(e) => fail(e),
    }
}
