//! The 19 period features of Hoffmann et al. 2014 (docs/math.md §3).
//!
//! One gait period of one channel, `x[0..n]` sampled at `fs` Hz (`n >= 6`), gives, in
//! this order: min, max, mean, kurtosis `m4/m2²`, skewness `m3/m2^1.5` (central moments
//! with `1/n`; both 0 when `m2 = 0`), median, standard deviation (`n - 1`), `max|Δx|`,
//! `max|Δ²x|`, `mean|Δx|`, `mean|Δ²x|`, the trapezoidal integral with spacing `1/fs`,
//! the mean Hilbert envelope `|x + i·H(x)|` (FFT method of length `n`, as SciPy
//! `hilbert`), and the three largest amplitudes of the one-sided spectrum of
//! `x - mean(x)` over bins `k = 1..=n/2` as (frequency, amplitude) pairs, largest first.
//!
//! Choices made where the spec leaves room:
//! - A channel whose samples are all equal has `m2 = 0` exactly (its mean is taken to be
//!   its value, so no rounding of `Σx/n` makes it look non-constant): kurtosis and
//!   skewness 0, spectrum all zero, peaks at `k = 1, 2, 3` with amplitude 0. Any other
//!   channel follows the formulas literally, however small its spread; the centred
//!   samples `x - mean` are computed with a corrected mean (`m0 + mean(x - m0)`) so that
//!   they stay accurate when the spread is near the rounding of the mean.
//! - Amplitudes within [`PEAK_TIE_RTOL`] times the largest amplitude of the period count
//!   as equal (two FFT implementations round a true tie differently); among equal ones
//!   the lower bin wins.
//! - Every sum (the mean, the central moments, the sums of `|Δx|` and `|Δ²x|`, the
//!   trapezoid, the envelope) is taken in four lanes, value `i` into lane `i % 4`,
//!   folded `(l0 + l1) + (l2 + l3)`, then the last `n % 4` values in order: one fixed
//!   order, so the results are the same bits whether the CPU runs the lanes in AVX2,
//!   SSE2 or one at a time (it differs from a left-to-right sum by rounding only).
//!   The `1/n` of the amplitudes and of the inverse FFT is a product with the rounded
//!   reciprocal.
//! - The signal is scaled by a power of two before the arithmetic (exact, so results are
//!   rounded as without it) so that no intermediate overflows or underflows; a feature
//!   that itself does not fit in `f64` is an error, never an infinity.

use std::sync::Arc;

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

use crate::error::{Error, Result};
use crate::features::period_kernels::{
    centred_moments, differences, median, min_max, sum4, top_three,
};

/// Features per channel and period.
pub const N_PERIOD_FEATURES: usize = 19;

/// Feature-name suffixes in layout order (`CHANNEL.SUFFIX`).
pub const PERIOD_FEATURE_NAMES: [&str; N_PERIOD_FEATURES] = [
    "min",
    "max",
    "mean",
    "kurtosis",
    "skewness",
    "median",
    "std",
    "diff1_max",
    "diff2_max",
    "diff1_mean",
    "diff2_mean",
    "integral",
    "envelope_mean",
    "peak1_freq",
    "peak1_amp",
    "peak2_freq",
    "peak2_amp",
    "peak3_freq",
    "peak3_amp",
];

/// Fewest samples in a period (so that there are three spectral bins `1..=n/2`).
pub const MIN_PERIOD_SAMPLES: usize = 6;

/// Largest output of one batch call, in values (`n_periods × n_channels × 19`): 1 GiB.
pub const MAX_BATCH_VALUES: usize = 1 << 27;

/// Amplitudes closer than this times the period's largest amplitude are a tie.
pub use crate::features::period_kernels::PEAK_TIE_RTOL;

/// FFT plans kept per [`PeriodScratch`]; a batch of more period lengths re-plans.
const PLAN_CACHE: usize = 8;

/// Features proportional to the scale of `x` (computed on the scaled signal).
const SCALE_LINEAR: [usize; 12] = [2, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 18];

/// Forward and inverse real FFT of one period length.
struct Plan {
    n: usize,
    forward: Arc<dyn RealToComplex<f64>>,
    inverse: Arc<dyn ComplexToReal<f64>>,
}

/// Plans and buffers reused from one period to the next; one per thread.
pub struct PeriodScratch {
    planner: RealFftPlanner<f64>,
    plans: Vec<Plan>,
    u: Vec<f64>,
    work: Vec<f64>,
    hilbert: Vec<f64>,
    spectrum: Vec<Complex<f64>>,
    analytic: Vec<Complex<f64>>,
    fft_scratch: Vec<Complex<f64>>,
    amp: Vec<f64>,
    keys: Vec<i64>,
}

impl Default for PeriodScratch {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for PeriodScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lengths: Vec<usize> = self.plans.iter().map(|p| p.n).collect();
        f.debug_struct("PeriodScratch")
            .field("planned_lengths", &lengths)
            .finish()
    }
}

/// `2^e` for `e` in `[-1022, 1022]` (exact, normal).
fn pow2(e: i32) -> f64 {
    let e = e.clamp(-1022, 1022);
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// The exponent `e` of a power of two near `m > 0` (finite), with `m / 2^e` in `[2^-52, 4)`.
fn scale_exponent(m: f64) -> i32 {
    let biased = ((m.to_bits() >> 52) & 0x7ff) as i32;
    // subnormal m: the smallest normal exponent (m / 2^-1022 >= 2^-52)
    (biased - 1023).clamp(-1022, 1022)
}

fn check_fs(fs: f64) -> Result<()> {
    if fs.is_finite() && fs > 0.0 {
        Ok(())
    } else {
        Err(Error::Config {
            field: "fs".into(),
            value: fs.to_string(),
            reason: "the sampling rate must be a positive finite number of Hz".into(),
        })
    }
}

fn check_length(arg: &str, n: usize) -> Result<()> {
    if n < MIN_PERIOD_SAMPLES {
        return Err(Error::TooFewSamples {
            arg: arg.to_owned(),
            needed: MIN_PERIOD_SAMPLES,
            got: n,
        });
    }
    Ok(())
}

impl PeriodScratch {
    /// Empty scratch; plans are made on first use of each length.
    pub fn new() -> Self {
        PeriodScratch {
            planner: RealFftPlanner::new(),
            plans: Vec::new(),
            u: Vec::new(),
            work: Vec::new(),
            hilbert: Vec::new(),
            spectrum: Vec::new(),
            analytic: Vec::new(),
            fft_scratch: Vec::new(),
            amp: Vec::new(),
            keys: Vec::new(),
        }
    }

    /// Index in `plans` of the plan for length `n`, planning it if needed.
    fn plan(&mut self, n: usize) -> usize {
        if let Some(i) = self.plans.iter().position(|p| p.n == n) {
            return i;
        }
        if self.plans.len() == PLAN_CACHE {
            // the planner caches every length it saw: start afresh to bound memory
            self.plans.remove(0);
            self.planner = RealFftPlanner::new();
        }
        let forward = self.planner.plan_fft_forward(n);
        let inverse = self.planner.plan_fft_inverse(n);
        let need = forward
            .get_scratch_len()
            .max(inverse.get_scratch_len())
            .max(1);
        if self.fft_scratch.len() < need {
            self.fft_scratch.resize(need, Complex::default());
        }
        self.plans.push(Plan {
            n,
            forward,
            inverse,
        });
        self.plans.len() - 1
    }

    /// Features of one channel-period, the `n >= 6` finite samples `x[first + i *
    /// stride]`, into `out`: [`PeriodScratch::channel_kernel`] in 256-bit vectors on CPUs with AVX2
    /// (checked at run time through `pulp`, safe code). The sums run in the same four
    /// lanes either way and IEEE operations round alike in any vector width (no fused
    /// multiply-add), so the results are the same bits on every CPU.
    fn channel_into(
        &mut self,
        x: &[f64],
        first: usize,
        stride: usize,
        n: usize,
        fs: f64,
        out: &mut [f64],
    ) -> Result<()> {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            return simd.vectorize(
                #[inline(always)]
                || self.channel_kernel(x, first, stride, n, fs, out),
            );
        }
        self.channel_kernel(x, first, stride, n, fs, out)
    }

    /// The arithmetic of [`PeriodScratch::channel_into`].
    #[inline(always)]
    fn channel_kernel(
        &mut self,
        x: &[f64],
        first: usize,
        stride: usize,
        n: usize,
        fs: f64,
        out: &mut [f64],
    ) -> Result<()> {
        let p = self.plan(n);
        let half = n / 2;
        self.u.clear();
        if stride == 1 {
            self.u.extend_from_slice(&x[first..first + n]);
        } else {
            self.u
                .extend(x[first..].iter().step_by(stride).take(n).copied());
        }
        self.work.resize(n, 0.0);
        self.hilbert.resize(n, 0.0);
        self.spectrum.resize(half + 1, Complex::default());
        self.analytic.resize(half + 1, Complex::default());
        self.amp.resize(half, 0.0);

        let (lo, hi) = min_max(&self.u);
        let max_abs = (-lo).max(hi);
        // exact power-of-two scaling: |u| < 4, nothing below overflows
        let e = if max_abs > 0.0 {
            scale_exponent(max_abs)
        } else {
            0
        };
        let down = pow2(-e);
        for v in self.u.iter_mut() {
            *v *= down;
        }
        let u = &self.u;
        let nf = n as f64;
        let constant = lo == hi;
        // The mean as m0 + c, c = mean(x - m0): the centred samples (x - m0) - c then keep
        // their precision even when the spread is far below the rounding of the mean.
        let (m0, c) = if constant {
            (u[0], 0.0)
        } else {
            let m0 = sum4(u, |v| v) / nf;
            (m0, sum4(u, |v| v - m0) / nf)
        };
        let mean = m0 + c;

        let (s2, s3, s4) = if constant {
            self.work.fill(0.0);
            (0.0, 0.0, 0.0)
        } else {
            centred_moments(u, m0, c, &mut self.work)
        };
        let (m2, m3, m4) = (s2 / nf, s3 / nf, s4 / nf);
        let (kurtosis, skewness) = if m2 == 0.0 {
            (0.0, 0.0)
        } else {
            (m4 / (m2 * m2), m3 / (m2 * m2.sqrt()))
        };
        let std = (s2 / (nf - 1.0)).sqrt();

        // differences as numpy.diff(x, 1) and numpy.diff(x, 2), the trapezoid's pairs
        let d = differences(u);
        let integral = d.trapezoid * 0.5 * (1.0 / fs);

        // spectrum of x - mean(x); the centred samples are consumed by the FFT
        let plan = &self.plans[p];
        let fft_err =
            |err: realfft::FftError| Error::shape("x", format!("{n} samples"), err.to_string());
        plan.forward
            .process_with_scratch(&mut self.work, &mut self.spectrum, &mut self.fft_scratch)
            .map_err(fft_err)?;
        // |X| without hypot (the scaled signal cannot overflow the squares), times 2/n
        // (1/n at the Nyquist bin) as a product with the rounded reciprocal
        let inv_n = 1.0 / nf;
        let two_n = 2.0 * inv_n;
        for (a, s) in self.amp.iter_mut().zip(&self.spectrum[1..=half]) {
            *a = (s.re * s.re + s.im * s.im).sqrt() * two_n;
        }
        if n.is_multiple_of(2) {
            let s = self.spectrum[half];
            self.amp[half - 1] = (s.re * s.re + s.im * s.im).sqrt() * inv_n;
        }

        // Hilbert transform of x (the DC bin plays no part): -i·sgn(k)·X[k], Nyquist 0
        self.analytic[0] = Complex::default();
        for (a, s) in self.analytic[1..=half]
            .iter_mut()
            .zip(&self.spectrum[1..=half])
        {
            // (the inverse FFT's 1/n applied here, to the half spectrum)
            *a = Complex::new(s.im * inv_n, -s.re * inv_n);
        }
        if n.is_multiple_of(2) {
            self.analytic[half] = Complex::default();
        }
        plan.inverse
            .process_with_scratch(&mut self.analytic, &mut self.hilbert, &mut self.fft_scratch)
            .map_err(fft_err)?;
        for (h, &re) in self.hilbert.iter_mut().zip(u) {
            *h = (re * re + *h * *h).sqrt();
        }
        let envelope = sum4(&self.hilbert, |v| v) / nf;

        let median = median(u, half, &mut self.keys);

        out[..13].copy_from_slice(&[
            lo,
            hi,
            mean,
            kurtosis,
            skewness,
            median,
            std,
            d.d1_max,
            d.d2_max,
            d.d1_sum / (nf - 1.0),
            d.d2_sum / (nf - 2.0),
            integral,
            envelope,
        ]);
        let peaks = top_three(&self.amp);
        for (j, &i) in peaks.iter().enumerate() {
            out[13 + 2 * j] = ((i + 1) as f64 / nf) * fs;
            out[14 + 2 * j] = self.amp[i];
        }

        let up = pow2(e);
        for &j in &SCALE_LINEAR {
            out[j] *= up;
        }
        if constant {
            out[2] = x[first]; // the value itself, exactly
        }
        if let Some(j) = out[..N_PERIOD_FEATURES].iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                arg: format!(
                    "feature {} overflows float64 (max |x| = {max_abs}, fs = {fs} Hz)",
                    PERIOD_FEATURE_NAMES[j]
                ),
                index: j,
                value: out[j],
            });
        }
        Ok(())
    }

    /// The 19 features of one period of one channel `x` sampled at `fs` Hz into `out`.
    pub fn channel(&mut self, x: &[f64], fs: f64, out: &mut [f64]) -> Result<()> {
        check_fs(fs)?;
        check_length("x", x.len())?;
        check_out(out.len(), N_PERIOD_FEATURES)?;
        crate::error::check_finite("x", x)?;
        self.channel_into(x, 0, 1, x.len(), fs, out)
            .map_err(|e| located(e, "x"))
    }

    /// Features of one period of `n_channels` channels, `x` row-major `(n, n_channels)`,
    /// into `out` (`n_channels × 19`, channel after channel).
    pub fn period(&mut self, x: &[f64], n_channels: usize, fs: f64, out: &mut [f64]) -> Result<()> {
        check_fs(fs)?;
        let n = rows_of(x, n_channels)?;
        check_length("x", n)?;
        check_out(out.len(), n_channels * N_PERIOD_FEATURES)?;
        check_rows_finite(x, n_channels, 0, n)?;
        for (c, row) in out.chunks_exact_mut(N_PERIOD_FEATURES).enumerate() {
            self.channel_into(x, c, n_channels, n, fs, row)
                .map_err(|e| located(e, format_args!("x[:, {c}]")))?;
        }
        Ok(())
    }
}

/// Say where an overflow happened: `at` is e.g. `x[:, 2], period 5`.
fn located(e: Error, at: impl std::fmt::Display) -> Error {
    match e {
        Error::NonFinite { arg, index, value } => Error::NonFinite {
            arg: format!("{at}: {arg}"),
            index,
            value,
        },
        other => other,
    }
}

fn check_out(got: usize, want: usize) -> Result<()> {
    if got != want {
        return Err(Error::shape(
            "out",
            format!("{want} values"),
            got.to_string(),
        ));
    }
    Ok(())
}

/// Rows of a row-major `(n, n_channels)` slice.
fn rows_of(x: &[f64], n_channels: usize) -> Result<usize> {
    if n_channels == 0 {
        return Err(Error::shape("x", "at least one channel", "0 channels"));
    }
    if !x.len().is_multiple_of(n_channels) {
        return Err(Error::shape(
            "x",
            format!("a row-major (n, {n_channels}) array"),
            format!("{} values", x.len()),
        ));
    }
    Ok(x.len() / n_channels)
}

/// The first non-finite sample of rows `start..end`, in row-major order.
fn check_rows_finite(x: &[f64], n_channels: usize, start: usize, end: usize) -> Result<()> {
    let rows = &x[start * n_channels..end * n_channels];
    match rows.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NonFinite {
            arg: format!("x[:, {}]", i % n_channels),
            index: start + i / n_channels,
            value: rows[i],
        }),
    }
}

thread_local! {
    static SCRATCH: std::cell::RefCell<PeriodScratch> = std::cell::RefCell::new(PeriodScratch::new());
}

/// `f` with this thread's scratch (its FFT plans kept from call to call, on rayon's
/// threads too), or with a new one if the thread's is in use.
fn with_scratch<T>(f: impl FnOnce(&mut PeriodScratch) -> T) -> T {
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut s) => f(&mut s),
        Err(_) => f(&mut PeriodScratch::new()),
    })
}

/// The 19 features of one period of one channel `x` (`n >= 6` samples at `fs` Hz).
pub fn channel_period_features(x: &[f64], fs: f64) -> Result<[f64; N_PERIOD_FEATURES]> {
    let mut out = [0.0; N_PERIOD_FEATURES];
    with_scratch(|s| s.channel(x, fs, &mut out))?;
    Ok(out)
}

/// The `n_channels × 19` features of one period, `x` row-major `(n, n_channels)`.
pub fn period_features(x: &[f64], n_channels: usize, fs: f64) -> Result<Vec<f64>> {
    rows_of(x, n_channels)?;
    let mut out = vec![0.0; n_channels * N_PERIOD_FEATURES];
    with_scratch(|s| s.period(x, n_channels, fs, &mut out))?;
    Ok(out)
}

/// [`period_features`] into `out` (exactly `n_channels × 19` values), allocating nothing.
pub fn period_features_into(x: &[f64], n_channels: usize, fs: f64, out: &mut [f64]) -> Result<()> {
    rows_of(x, n_channels)?;
    let want = n_channels.saturating_mul(N_PERIOD_FEATURES);
    if out.len() != want {
        return Err(Error::shape(
            "out",
            format!("{want} values (n_channels × 19)"),
            format!("{} values", out.len()),
        ));
    }
    with_scratch(|s| s.period(x, n_channels, fs, out))
}

/// One period of a long signal: `length` rows from row `start`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    pub start: usize,
    pub length: usize,
}

/// Features of many periods of a long signal `x`, row-major `(n_total, n_channels)`,
/// in parallel: row-major `(segments.len(), n_channels × 19)`.
///
/// Every segment must lie inside `x` and have at least 6 samples; only the samples
/// inside some segment need to be finite. The output is capped at
/// [`MAX_BATCH_VALUES`] values.
pub fn period_features_batch(
    x: &[f64],
    n_channels: usize,
    fs: f64,
    segments: &[Segment],
) -> Result<Vec<f64>> {
    check_fs(fs)?;
    let n_total = rows_of(x, n_channels)?;
    let width = n_channels * N_PERIOD_FEATURES;
    let size = segments
        .len()
        .checked_mul(width)
        .filter(|&v| v <= MAX_BATCH_VALUES);
    let Some(size) = size else {
        return Err(Error::shape(
            "starts",
            format!("at most {MAX_BATCH_VALUES} output values (n_periods × n_channels × 19)"),
            format!(
                "{} periods × {n_channels} channels × {N_PERIOD_FEATURES}",
                segments.len()
            ),
        ));
    };
    for (i, s) in segments.iter().enumerate() {
        check_length(&format!("length[{i}]"), s.length)?;
        let end = s.start.checked_add(s.length).filter(|&e| e <= n_total);
        if end.is_none() {
            return Err(Error::shape(
                &format!("starts[{i}]"),
                format!("start + length <= {n_total}, the number of samples in x"),
                format!("{} + {}", s.start, s.length),
            ));
        }
    }
    // finiteness of every sample used, each checked once, first bad sample reported
    let mut spans: Vec<(usize, usize)> = segments
        .iter()
        .map(|s| (s.start, s.start + s.length))
        .collect();
    spans.sort_unstable();
    let mut checked_to = 0;
    for (a, b) in spans {
        let a = a.max(checked_to);
        if a < b {
            check_rows_finite(x, n_channels, a, b)?;
            checked_to = b;
        }
    }

    let mut out = vec![0.0; size];
    if size == 0 {
        return Ok(out);
    }
    let failed = out
        .par_chunks_mut(width)
        .zip(segments.par_iter())
        .enumerate()
        .map(|(p, (row, s))| {
            with_scratch(|scratch| {
                let base = s.start * n_channels;
                for (c, block) in row.chunks_exact_mut(N_PERIOD_FEATURES).enumerate() {
                    if let Err(e) =
                        scratch.channel_into(x, base + c, n_channels, s.length, fs, block)
                    {
                        return Some((p, located(e, format_args!("x[:, {c}], period {p}"))));
                    }
                }
                None
            })
        })
        .flatten()
        .min_by_key(|(p, _)| *p);
    match failed {
        None => Ok(out),
        Some((_, e)) => Err(e),
    }
}

/// Feature names `CHANNEL.SUFFIX`, channel after channel.
pub fn period_feature_names<S: AsRef<str>>(channels: &[S]) -> Vec<String> {
    channels
        .iter()
        .flat_map(|c| {
            PERIOD_FEATURE_NAMES
                .iter()
                .map(move |f| format!("{}.{f}", c.as_ref()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn sine_at_a_bin_by_hand() {
        // x = sin(2π·2i/8): one full amplitude-1 component at k = 2
        let x = [0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, -1.0];
        let f = channel_period_features(&x, 8.0).unwrap();
        let want = [
            -1.0,
            1.0,
            0.0,
            2.0, // m4 / m2² = 0.5 / 0.25
            0.0,
            0.0,
            (4.0f64 / 7.0).sqrt(),
            1.0,
            2.0,
            1.0,
            1.0,
            0.5 / 8.0, // trapezoid = Σx - (x0 + x7)/2 = 0.5, spacing 1/8
            1.0,       // |sin - i·cos| = 1
            2.0,
            1.0,
            1.0, // the zero bins tie: k = 1, then k = 3
            0.0,
            3.0,
            0.0,
        ];
        for (j, (g, w)) in f.iter().zip(want).enumerate() {
            assert!(
                close(*g, w, 1e-12),
                "{}: {g} != {w}",
                PERIOD_FEATURE_NAMES[j]
            );
        }
    }

    #[test]
    fn constant_channel() {
        let x = [0.1; 7];
        let f = channel_period_features(&x, 50.0).unwrap();
        assert_eq!(f[2], 0.1);
        assert_eq!(f[3], 0.0);
        assert_eq!(f[4], 0.0);
        assert_eq!(f[6], 0.0);
        let want = [50.0 / 7.0, 0.0, 100.0 / 7.0, 0.0, 150.0 / 7.0, 0.0];
        for (g, w) in f[13..].iter().zip(want) {
            assert!(close(*g, w, 1e-15), "{g} != {w}");
        }
        assert!(close(f[12], 0.1, 1e-15));
    }

    #[test]
    fn errors() {
        assert!(matches!(
            channel_period_features(&[1.0; 5], 50.0),
            Err(Error::TooFewSamples {
                needed: 6,
                got: 5,
                ..
            })
        ));
        assert!(matches!(
            channel_period_features(&[1.0; 6], 0.0),
            Err(Error::Config { .. })
        ));
        let mut x = vec![1.0; 12];
        x[7] = f64::NAN;
        let e = period_features(&x, 2, 50.0).unwrap_err();
        assert_eq!(e.to_string(), "x[:, 1]: non-finite value NaN at index 3");
        let seg = [Segment {
            start: 4,
            length: 6,
        }];
        assert!(matches!(
            period_features_batch(&[0.0; 18], 2, 50.0, &seg),
            Err(Error::Shape { .. })
        ));
        assert!(matches!(
            period_features_batch(
                &[f64::MAX, -f64::MAX, 0.0, 0.0, 0.0, 0.0],
                1,
                50.0,
                &[Segment {
                    start: 0,
                    length: 6
                }]
            ),
            Err(Error::NonFinite { index: 7, .. })
        ));
    }

    #[test]
    fn batch_equals_single_and_names() {
        let x: Vec<f64> = (0..300).map(|i| ((i * 37 % 101) as f64).sin()).collect();
        let segs = [
            Segment {
                start: 0,
                length: 50,
            },
            Segment {
                start: 17,
                length: 7,
            },
            Segment {
                start: 50,
                length: 49,
            },
        ];
        let b = period_features_batch(&x, 3, 50.0, &segs).unwrap();
        for (row, s) in b.chunks_exact(57).zip(&segs) {
            let one = period_features(&x[s.start * 3..(s.start + s.length) * 3], 3, 50.0).unwrap();
            assert_eq!(row, &one[..]);
        }
        let names = period_feature_names(&["knee_FL", "hip"]);
        assert_eq!(names.len(), 38);
        assert_eq!(names[10], "knee_FL.diff2_mean");
        assert_eq!(names[19], "hip.min");
    }

    proptest! {
        #[test]
        fn never_panics(
            n in 0usize..300,
            seed in any::<u64>(),
            scale in prop::sample::select(vec![1e-310, 1e-200, 1e-3, 1.0, 512.0, 1e200, 1e307, f64::MAX]),
            fs in prop::sample::select(vec![1e-300, 1e-3, 50.0, 1e300]),
        ) {
            let mut state = seed | 1;
            let x: Vec<f64> = (0..n).map(|_| {
                state ^= state << 13; state ^= state >> 7; state ^= state << 17;
                ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * scale
            }).collect();
            if let Ok(f) = channel_period_features(&x, fs) {
                prop_assert!(f.iter().all(|v| v.is_finite()));
            }
            let segs: Vec<Segment> = (0..n / 7).map(|i| Segment { start: i, length: n - i }).collect();
            if let Ok(f) = period_features_batch(&x, 1, fs, &segs) {
                prop_assert!(f.iter().all(|v| v.is_finite()));
            }
        }
    }
}
