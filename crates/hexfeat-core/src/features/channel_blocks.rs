//! Best et al.'s phase-bin and spectrum blocks over any channels (docs/math.md §1),
//! for the feature sets of multi-channel recordings.
//!
//! The servo path computes the same statistics over `actual - goal` of a servo layout;
//! here the input is any signal, row-major `(n, C)`, and the blocks are laid out as the
//! Python feature set names them:
//!
//! - [`phase_bin_block`]: channel, bin, (min, max, mean, median, std with `n - 1`,
//!   0 for one sample), the bin of a sample `min(floor(phi B / 360), B - 1)` for a
//!   phase `phi` in `[0, 360)` degrees (other phases, NaN included: unused);
//! - [`spectrum_block`]: the `K` amplitudes of the Hamming-windowed DFT of each channel
//!   (channel, bin), then the spectral shape (channel, 4), then the energy (channel).

use std::cell::RefCell;

use crate::error::{check_finite, Error, Result};
use crate::features::phase_stats::{bin_statistics, N_PHASE_STATS as N_BIN_STATS};
use crate::features::spectrum::{Spectrum, SpectrumScratch, N_SHAPE_STATS};

/// Rows of a row-major `(rows, n_channels)` array `x`.
fn rows(x: &[f64], n_channels: usize) -> Result<usize> {
    if n_channels == 0 || !x.len().is_multiple_of(n_channels) {
        return Err(Error::shape(
            "x",
            format!("a (n, C) array with C >= 1 ({n_channels} channels)"),
            format!("{} values", x.len()),
        ));
    }
    Ok(x.len() / n_channels)
}

/// The phase-bin statistics of the columns of `x` (`n × n_channels`, row-major) with
/// the gait phase `phase_deg` (`n` values, degrees) in `n_bins` bins:
/// `n_channels × n_bins × 5` values. A bin that receives no sample is
/// [`Error::EmptyPhaseBin`].
pub fn phase_bin_block(
    x: &[f64],
    n_channels: usize,
    phase_deg: &[f64],
    n_bins: usize,
) -> Result<Vec<f64>> {
    let n = rows(x, n_channels)?;
    if phase_deg.len() != n {
        return Err(Error::shape(
            "phase_deg",
            format!("one phase per row of x ({n})"),
            format!("{} values", phase_deg.len()),
        ));
    }
    if n_bins == 0 {
        return Err(Error::config(
            "n_bins",
            0,
            "at least one phase bin is needed",
        ));
    }
    check_finite("x", x)?;
    // The bin of every used sample, then the samples of each bin in order.
    let mut count = vec![0usize; n_bins];
    let bin_of: Vec<Option<usize>> = phase_deg
        .iter()
        .map(|&phi| {
            (phi.is_finite() && (0.0..360.0).contains(&phi)).then(|| {
                let b = ((phi * n_bins as f64 / 360.0).floor() as usize).min(n_bins - 1);
                count[b] += 1;
                b
            })
        })
        .collect();
    if let Some(bin) = count.iter().position(|&c| c == 0) {
        return Err(Error::EmptyPhaseBin {
            arg: "phase_deg".into(),
            bin,
            n_bins,
            at: String::new(),
        });
    }
    let mut start = vec![0usize; n_bins + 1];
    for b in 0..n_bins {
        start[b + 1] = start[b] + count[b];
    }
    let used = start[n_bins];
    let mut order = vec![0usize; used];
    let mut fill = start.clone();
    for (i, b) in bin_of.iter().enumerate() {
        if let Some(b) = *b {
            order[fill[b]] = i;
            fill[b] += 1;
        }
    }
    let mut out = vec![0.0; n_channels * n_bins * N_BIN_STATS];
    let mut values = Vec::with_capacity(count.iter().copied().max().unwrap_or(0));
    for c in 0..n_channels {
        for b in 0..n_bins {
            values.clear();
            values.extend(
                order[start[b]..start[b + 1]]
                    .iter()
                    .map(|&i| x[i * n_channels + c]),
            );
            let at = (c * n_bins + b) * N_BIN_STATS;
            bin_statistics(&mut values, &mut out[at..at + N_BIN_STATS]);
        }
    }
    Ok(out)
}

/// A planned spectrum stage, keyed by (n, K, bits of fs), with its buffers.
type PlannedSpectrum = ((usize, usize, u64), Spectrum, SpectrumScratch);

thread_local! {
    /// The spectrum stage of the last (n, K, fs) seen on this thread.
    static SPECTRUM: RefCell<Option<PlannedSpectrum>> = const { RefCell::new(None) };
}

/// The frequency block of the columns of `x` (`n × n_channels`, row-major) sampled at
/// `fs` Hz: `n_channels × (n_bins + 5)` values, amplitudes, shape, energy. `n_bins`
/// must not exceed `n / 2 + 1` ([`Error::Config`]).
pub fn spectrum_block(x: &[f64], n_channels: usize, fs: f64, n_bins: usize) -> Result<Vec<f64>> {
    let n = rows(x, n_channels)?;
    if !(fs.is_finite() && fs > 0.0) {
        return Err(Error::config(
            "fs",
            fs,
            "the sampling rate must be a positive number",
        ));
    }
    check_finite("x", x)?;
    let key = (n, n_bins, fs.to_bits());
    SPECTRUM.with(|cell| {
        let mut slot = cell.borrow_mut();
        if slot.as_ref().map(|(k, _, _)| *k) != Some(key) {
            let spectrum = Spectrum::new(n, n_bins, fs)?;
            let scratch = spectrum.scratch();
            *slot = Some((key, spectrum, scratch));
        }
        let Some((_, spectrum, scratch)) = slot.as_mut() else {
            return Err(Error::shape("x", "a planned spectrum", "none"));
        };
        let k = n_bins;
        let mut out = vec![0.0; n_channels * (k + N_SHAPE_STATS + 1)];
        let (amps, rest) = out.split_at_mut(n_channels * k);
        let (shapes, energies) = rest.split_at_mut(n_channels * N_SHAPE_STATS);
        let mut column = vec![0.0; n];
        for c in 0..n_channels {
            for (i, v) in column.iter_mut().enumerate() {
                *v = x[i * n_channels + c];
            }
            energies[c] = spectrum.features_into(
                &column,
                scratch,
                &mut amps[c * k..(c + 1) * k],
                &mut shapes[c * N_SHAPE_STATS..(c + 1) * N_SHAPE_STATS],
            )?;
        }
        Ok(out)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-12 * (1.0 + y.abs()), "{a:?} != {b:?}");
        }
    }

    #[test]
    fn phase_bins_by_hand() {
        // two channels, four samples, two bins: phases 10, 200, 90, NaN
        let x = [1.0, 10.0, 2.0, 20.0, 4.0, 40.0, 8.0, 80.0];
        let phase = [10.0, 200.0, 90.0, f64::NAN];
        let out = phase_bin_block(&x, 2, &phase, 2).unwrap();
        // bin 0 of channel 0 holds 1 and 4; bin 1 holds 2
        let sd = (4.5f64).sqrt(); // std of [1, 4] with n - 1
        close(&out[..5], &[1.0, 4.0, 2.5, 2.5, sd]);
        close(&out[5..10], &[2.0, 2.0, 2.0, 2.0, 0.0]);
        close(&out[10..15], &[10.0, 40.0, 25.0, 25.0, 10.0 * sd]);
        close(&out[15..20], &[20.0, 20.0, 20.0, 20.0, 0.0]);
    }

    #[test]
    fn phase_bin_errors() {
        let x = [1.0, 2.0, 3.0];
        assert!(matches!(
            phase_bin_block(&x, 1, &[10.0, 20.0, 30.0], 2),
            Err(Error::EmptyPhaseBin { bin: 1, .. })
        ));
        // 360 and negative phases are unused
        assert!(phase_bin_block(&x, 1, &[360.0, -1.0, 30.0], 1).is_ok());
        assert!(matches!(
            phase_bin_block(&x, 1, &[10.0, 20.0], 1),
            Err(Error::Shape { .. })
        ));
        assert!(matches!(
            phase_bin_block(&[1.0, f64::NAN], 1, &[1.0, 2.0], 1),
            Err(Error::NonFinite { .. })
        ));
        assert!(phase_bin_block(&x, 0, &[1.0], 1).is_err());
    }

    #[test]
    fn spectrum_equals_a_direct_dft() {
        // two channels of 16 samples: the amplitudes by the definition, summed term by term
        let n = 16;
        let fs = 50.0;
        let col = |c: usize, i: usize| (0.7 * i as f64 + c as f64).sin() + 0.1 * (i * i) as f64;
        let x: Vec<f64> = (0..n)
            .flat_map(|i| (0..2).map(move |c| col(c, i)))
            .collect();
        let k = 5;
        let out = spectrum_block(&x, 2, fs, k).unwrap();
        let w: Vec<f64> = (0..n)
            .map(|i| 0.54 - 0.46 * (2.0 * std::f64::consts::PI * i as f64 / (n - 1) as f64).cos())
            .collect();
        let wsum: f64 = w.iter().sum();
        for c in 0..2 {
            let mut energy = 0.0;
            for b in 0..k {
                let (mut re, mut im) = (0.0, 0.0);
                for (i, wi) in w.iter().enumerate() {
                    let ang = -2.0 * std::f64::consts::PI * (b * i) as f64 / n as f64;
                    re += wi * col(c, i) * ang.cos();
                    im += wi * col(c, i) * ang.sin();
                }
                let a = if b == 0 { 1.0 } else { 2.0 } * (re * re + im * im).sqrt() / wsum;
                energy += a * a;
                let got = out[c * k + b];
                assert!(
                    (got - a).abs() <= 1e-12 * (1.0 + a),
                    "bin {b}: {got} vs {a}"
                );
            }
            let got = out[2 * k + 2 * N_SHAPE_STATS + c];
            assert!((got - energy).abs() <= 1e-12 * energy);
        }
        assert!(matches!(
            spectrum_block(&x, 2, fs, 10),
            Err(Error::Config { .. })
        ));
        assert!(spectrum_block(&x, 2, 0.0, 5).is_err());
    }
}
