//! Hamming-windowed amplitude spectrum of the servo error, its shape and its energy.

use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};

use crate::error::{Error, Result};

/// Number of spectral-shape statistics per servo.
pub const N_SHAPE_STATS: usize = 4;

/// Names of the spectral-shape statistics in layout order.
pub const SHAPE_STAT_NAMES: [&str; N_SHAPE_STATS] = ["centroid", "spread", "skewness", "kurtosis"];

/// Symmetric Hamming window `0.54 - 0.46 cos(2 pi n / (N - 1))` (MATLAB `hamming(N)`).
pub fn hamming(n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![1.0];
    }
    let denom = (n - 1) as f64;
    (0..n)
        .map(|k| 0.54 - 0.46 * (2.0 * std::f64::consts::PI * k as f64 / denom).cos())
        .collect()
}

/// Centroid, spread, skewness and kurtosis of the amplitudes `amp` over `freqs`.
///
/// Weights `p = A / sum(A)`; all four are 0 when `sum(A) = 0`, the last two when the
/// spread is 0.
pub fn spectral_shape(amp: &[f64], freqs: &[f64]) -> [f64; N_SHAPE_STATS] {
    let total: f64 = amp.iter().sum();
    if total == 0.0 {
        return [0.0; N_SHAPE_STATS];
    }
    let mut mu = 0.0;
    for (a, f) in amp.iter().zip(freqs) {
        mu += f * (a / total);
    }
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for (a, f) in amp.iter().zip(freqs) {
        let p = a / total;
        let d = f - mu;
        let d2 = d * d;
        m2 += d2 * p;
        m3 += d2 * d * p;
        m4 += d2 * d2 * p;
    }
    let sigma = m2.sqrt();
    if sigma == 0.0 {
        return [mu, 0.0, 0.0, 0.0];
    }
    [mu, sigma, m3 / (sigma * sigma * sigma), m4 / (m2 * m2)]
}

/// The spectrum stage for windows of `N` samples keeping `K` amplitude bins.
#[derive(Clone)]
pub struct Spectrum {
    fft: Arc<dyn RealToComplex<f64>>,
    window: Vec<f64>,
    window_sum: f64,
    freqs: Vec<f64>,
}

impl std::fmt::Debug for Spectrum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Spectrum")
            .field("n", &self.window.len())
            .field("k", &self.freqs.len())
            .finish()
    }
}

/// Reusable buffers for [`Spectrum::features_into`].
#[derive(Debug, Default, Clone)]
pub struct SpectrumScratch {
    input: Vec<f64>,
    output: Vec<Complex<f64>>,
    fft: Vec<Complex<f64>>,
}

impl Spectrum {
    /// Plan the FFT of length `n` and the first `k` bins at rate `fs` (Hz).
    pub fn new(n: usize, k: usize, fs: f64) -> Result<Self> {
        if n < 2 {
            return Err(Error::TooFewSamples {
                arg: "e".into(),
                needed: 2,
                got: n,
            });
        }
        if k == 0 || k > n / 2 + 1 {
            return Err(Error::config(
                "n_freq_bins",
                k,
                format!(
                    "too few frequency bins: N = {n} samples give only N//2+1 = {}",
                    n / 2 + 1
                ),
            ));
        }
        let window = hamming(n);
        let window_sum = window.iter().sum();
        let freqs = (0..k).map(|i| i as f64 * fs / n as f64).collect();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
        Ok(Spectrum {
            fft,
            window,
            window_sum,
            freqs,
        })
    }

    /// Bin frequencies `k * fs / N` in Hz.
    pub fn freqs(&self) -> &[f64] {
        &self.freqs
    }

    /// Fresh buffers sized for this spectrum.
    pub fn scratch(&self) -> SpectrumScratch {
        SpectrumScratch {
            input: self.fft.make_input_vec(),
            output: self.fft.make_output_vec(),
            fft: self.fft.make_scratch_vec(),
        }
    }

    /// Amplitudes `A[0..K]` into `amp`, then shape statistics into `shape`; returns the energy.
    ///
    /// `e` has exactly `N` samples.
    pub fn features_into(
        &self,
        e: &[f64],
        scratch: &mut SpectrumScratch,
        amp: &mut [f64],
        shape: &mut [f64],
    ) -> Result<f64> {
        if scratch.input.len() != self.window.len() {
            *scratch = self.scratch();
        }
        for ((x, w), v) in scratch.input.iter_mut().zip(&self.window).zip(e) {
            *x = w * v;
        }
        self.fft
            .process_with_scratch(&mut scratch.input, &mut scratch.output, &mut scratch.fft)
            .map_err(|err| {
                Error::shape(
                    "e",
                    format!("{} samples", self.window.len()),
                    err.to_string(),
                )
            })?;
        let mut energy = 0.0;
        for (k, (a, x)) in amp.iter_mut().zip(&scratch.output).enumerate() {
            let c = if k == 0 { 1.0 } else { 2.0 };
            *a = c * x.norm() / self.window_sum;
            energy += *a * *a;
        }
        shape.copy_from_slice(&spectral_shape(amp, &self.freqs));
        Ok(energy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hamming_is_symmetric_with_ends_008() {
        let w = hamming(9);
        assert!((w[0] - 0.08).abs() < 1e-15 && (w[8] - 0.08).abs() < 1e-15);
        assert!((w[4] - 1.0).abs() < 1e-15);
        for k in 0..9 {
            assert!((w[k] - w[8 - k]).abs() < 1e-15);
        }
    }

    #[test]
    fn pure_tone_amplitude() {
        // A cosine of amplitude 3 on bin 5 of N = 200, DC 2: the window's leakage is
        // symmetric, the peak amplitude is 3 * (coherent gain) / (coherent gain) = 3.
        let n = 200;
        let fs = 100.0;
        let e: Vec<f64> = (0..n)
            .map(|i| 2.0 + 3.0 * (2.0 * std::f64::consts::PI * 5.0 * i as f64 / n as f64).cos())
            .collect();
        let s = Spectrum::new(n, 20, fs).unwrap();
        let mut amp = vec![0.0; 20];
        let mut shape = [0.0; 4];
        let mut scratch = s.scratch();
        s.features_into(&e, &mut scratch, &mut amp, &mut shape)
            .unwrap();
        let argmax = (1..20).max_by(|&a, &b| amp[a].total_cmp(&amp[b])).unwrap();
        assert_eq!(argmax, 5);
        assert!((amp[5] - 3.0).abs() < 0.05, "{}", amp[5]);
        assert!((amp[0] - 2.0).abs() < 0.05, "{}", amp[0]);
        assert!((s.freqs()[5] - 2.5).abs() < 1e-15);
    }

    #[test]
    fn shape_degenerate_cases() {
        let f = [0.0, 1.0, 2.0];
        assert_eq!(spectral_shape(&[0.0, 0.0, 0.0], &f), [0.0; 4]);
        assert_eq!(spectral_shape(&[0.0, 4.0, 0.0], &f), [1.0, 0.0, 0.0, 0.0]);
        // two equal weights at 0 and 2: mean 1, spread 1, skew 0, kurtosis 1
        assert_eq!(spectral_shape(&[1.0, 0.0, 1.0], &f), [1.0, 1.0, 0.0, 1.0]);
    }

    #[test]
    fn too_many_bins() {
        assert!(Spectrum::new(10, 6, 1.0).is_ok());
        assert!(Spectrum::new(10, 7, 1.0).is_err());
    }
}
