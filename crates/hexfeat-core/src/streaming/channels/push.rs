//! The multi-channel stream's input: a sensor's chunk, or several sensors' chunks,
//! checked (shape, finite values, time order, exact duplicates, `max_rows`) and
//! appended as one transaction with the windows they complete
//! ([`ChannelStream::commit`], also the servo face's way in).

use super::{grid_origin, Buffer, ChannelStream, Saved};
use crate::error::{first_non_finite, Error, Refusal, Result};
use crate::streaming::{Smoother, WindowResult};

/// A Python float as `repr` shows it (`nan`, `inf`, `1.0`).
fn py_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:?}")
    }
}

/// A shape as NumPy shows it: `(2, 6)`, `(3,)`.
fn py_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// One sensor's chunk of a [`ChannelStream::push_many`]: the sensor's index
/// ([`ChannelStream::sensor_index`]), times `t` `(n,)` and row-major `data` of shape
/// `shape` (`(n, C)`, or `(n,)` for a one-channel sensor, one row when `C > 1`).
#[derive(Debug, Clone, Copy)]
pub struct SensorChunk<'a> {
    pub sensor: usize,
    pub t: &'a [f64],
    pub data: &'a [f64],
    pub shape: &'a [usize],
}

/// A checked chunk: the rows to keep (None: all).
struct Checked {
    keep: Option<Vec<bool>>,
}

impl ChannelStream {
    /// Push the samples of sensor `sensor` (an index, [`ChannelStream::sensor_index`]):
    /// times `t` `(n,)` and row-major `data` of shape `data_shape` — `(n, C)`, or
    /// `(n,)` for a one-channel sensor (one row when `C > 1`). Returns the results the
    /// samples completed, in window order. A refused chunk changes nothing.
    pub fn push(
        &mut self,
        sensor: usize,
        t: &[f64],
        data: &[f64],
        data_shape: &[usize],
    ) -> Result<Vec<WindowResult>> {
        self.push_chunks(
            &[SensorChunk {
                sensor,
                t,
                data,
                shape: data_shape,
            }],
            false,
        )
    }

    /// Push the chunks of several sensors as one transaction: the results are those of
    /// pushing them one after the other (in any order: a window's result depends only
    /// on the samples), and a refused chunk (an error naming it, `chunks['NAME']`)
    /// changes nothing of any of them. A sensor may appear once.
    pub fn push_many(&mut self, chunks: &[SensorChunk<'_>]) -> Result<Vec<WindowResult>> {
        self.push_chunks(chunks, true)
    }

    fn push_chunks(
        &mut self,
        chunks: &[SensorChunk<'_>],
        named: bool,
    ) -> Result<Vec<WindowResult>> {
        if self.finished {
            return Err(Error::refused(
                Refusal::Input,
                "push",
                "the stream is finished; call reset() to start again",
            ));
        }
        let mut checked = Vec::with_capacity(chunks.len());
        for (i, ch) in chunks.iter().enumerate() {
            if chunks[..i].iter().any(|o| o.sensor == ch.sensor) {
                let name = self.sensors.get(ch.sensor).map_or("?", |s| s.name.as_str());
                return Err(Error::refused(
                    Refusal::Input,
                    "chunks",
                    format!(
                        "sensor '{name}' appears twice; concatenate its samples into one chunk"
                    ),
                ));
            }
            checked.push(self.check_chunk(ch, named)?);
        }
        let mut duplicates = 0;
        let mut owned: Vec<(usize, Vec<f64>, Vec<f64>)> = Vec::new();
        for (ch, c) in chunks.iter().zip(&checked) {
            let n_keep = c
                .keep
                .as_ref()
                .map_or(ch.t.len(), |k| k.iter().filter(|&&k| k).count());
            duplicates += (ch.t.len() - n_keep) as u64;
            self.check_room(ch.sensor, n_keep)?;
            if let Some(keep) = &c.keep {
                let w = self.buffers[ch.sensor].c;
                let (mut kt, mut kx) = (Vec::with_capacity(n_keep), Vec::with_capacity(n_keep * w));
                for (i, _) in keep.iter().enumerate().filter(|(_, &k)| k) {
                    kt.push(ch.t[i]);
                    kx.extend_from_slice(&ch.data[i * w..(i + 1) * w]);
                }
                owned.push((ch.sensor, kt, kx));
            }
        }
        let mut own = owned.iter();
        let parts: Vec<(usize, &[f64], &[f64])> = chunks
            .iter()
            .zip(&checked)
            .filter(|(ch, _)| !ch.t.is_empty())
            .map(|(ch, c)| match c.keep {
                None => (ch.sensor, ch.t, ch.data),
                Some(_) => own
                    .next()
                    .map(|(s, t, x)| (*s, t.as_slice(), x.as_slice()))
                    .unwrap_or((ch.sensor, &[], &[])),
            })
            .collect();
        if parts.is_empty() {
            return Ok(Vec::new());
        }
        self.commit(&parts, duplicates)
    }

    /// Check one chunk (sensor, shape, finite values, time order): which rows to keep.
    /// `named`: the arguments are named `chunks['NAME'].t`, `chunks['NAME'].data`.
    fn check_chunk(&self, ch: &SensorChunk<'_>, named: bool) -> Result<Checked> {
        let SensorChunk {
            sensor,
            t,
            data,
            shape: data_shape,
        } = *ch;
        let Some(spec) = self.sensors.get(sensor) else {
            return Err(Error::refused(
                Refusal::Input,
                "sensor",
                format!("no sensor {sensor} (the stream has {})", self.sensors.len()),
            ));
        };
        // the arguments' prefix, written only for an error
        let prefix = || {
            if named {
                format!("chunks['{}'].", spec.name)
            } else {
                String::new()
            }
        };
        let c = spec.channels.len();
        let n = t.len();
        let rows = match *data_shape {
            [len] if c == 1 => Some(len),
            [len] if len == c => Some(1),
            [r, w] if w == c => Some(r),
            _ => None,
        };
        if rows != Some(n) || data.len() != n * c {
            return Err(Error::refused(
                Refusal::Shape,
                format!("{}data", prefix()),
                format!(
                    "expected shape ({n}, {c}) for sensor '{}' ({n} times, {c} channels), got {}",
                    spec.name,
                    py_shape(data_shape)
                ),
            ));
        }
        if let Some(i) = first_non_finite(t) {
            return Err(Error::refused(
                Refusal::NonFinite,
                format!("{}t[{i}]", prefix()),
                format!("timestamp is {}", py_float(t[i])),
            ));
        }
        if let Some(p) = first_non_finite(data) {
            let (r, j) = (p / c, p % c);
            return Err(Error::refused(
                Refusal::NonFinite,
                format!("{}data[{r}, {j}]", prefix()),
                format!(
                    "{}.{} is {}",
                    spec.name,
                    spec.channels[j],
                    py_float(data[p])
                ),
            ));
        }
        if n == 0 {
            return Ok(Checked { keep: None });
        }
        let keep = self.check_order(sensor, t, data, &prefix)?;
        Ok(Checked { keep })
    }

    /// Refuse `n` more samples of `sensor` past `max_rows`.
    fn check_room(&self, sensor: usize, n: usize) -> Result<()> {
        if self.buffers[sensor].len() + n > self.max_rows {
            return Err(Error::refused(
                Refusal::Shape,
                "data",
                self.full_message(sensor, n),
            ));
        }
        Ok(())
    }

    /// Append checked samples `(sensor, t, row-major data)` of one or more sensors and
    /// compute the windows they complete, as one transaction: what it changes is saved
    /// (the rows it appends are cut off again, samples are only dropped once its
    /// windows are computed), and an error while its windows are computed restores it.
    /// `duplicates`: the exact duplicates the caller dropped.
    pub(crate) fn commit(
        &mut self,
        parts: &[(usize, &[f64], &[f64])],
        duplicates: u64,
    ) -> Result<Vec<WindowResult>> {
        let saved = self.save(parts.iter().map(|p| p.0));
        self.duplicates += duplicates;
        for &(sensor, t, data) in parts {
            let buf = &mut self.buffers[sensor];
            buf.t.extend_from_slice(t);
            buf.x.extend_from_slice(data);
            if buf.first.is_none() {
                buf.first = buf.t.first().copied();
            }
        }
        let mut out = Vec::new();
        let mut history = None;
        if let Err(e) = self.advance(&mut out, false, &mut history) {
            self.restore(saved, history);
            return Err(e);
        }
        self.trim();
        Ok(out)
    }

    /// What a push or finish may change, to undo it ([`ChannelStream::restore`]).
    pub(super) fn save(&self, sensors: impl Iterator<Item = usize>) -> Saved {
        Saved {
            sensors: sensors
                .map(|i| (i, self.buffers[i].len(), self.buffers[i].first))
                .collect(),
            t0: self.t0,
            next: self.next,
            duplicates: self.duplicates,
            seen: self.seen.clone(),
        }
    }

    /// Undo a push or finish: cut the rows it appended, restore the window count, the
    /// start, the duplicate count and (when windows were classified) the smoothing.
    pub(super) fn restore(&mut self, saved: Saved, history: Option<Smoother>) {
        for (i, rows, first) in saved.sensors {
            let b = &mut self.buffers[i];
            b.t.truncate(rows);
            b.x.truncate(rows * b.c);
            b.first = first;
        }
        self.seen = saved.seen;
        self.t0 = saved.t0;
        self.next = saved.next;
        self.duplicates = saved.duplicates;
        if let Some(h) = history {
            self.smoother = h;
        }
    }

    /// Drop every sensor's samples no window from the next on depends on.
    pub(super) fn trim(&mut self) {
        if let Some(t0) = self.t0 {
            let (t_ref, _) = grid_origin(t0);
            let q = self.first_q(t0, self.next);
            for b in &mut self.buffers {
                b.drop_before(t_ref, q);
            }
        }
    }

    /// None when every sample is later than the one before it (the common case), else
    /// the rows to keep: an exact duplicate of the row before is dropped, any other
    /// sample not later than the one before is refused.
    fn check_order(
        &self,
        sensor: usize,
        t: &[f64],
        data: &[f64],
        prefix: &dyn Fn() -> String,
    ) -> Result<Option<Vec<bool>>> {
        let buf = &self.buffers[sensor];
        let c = buf.c;
        let last_t = buf.t.last().copied();
        let steps_ok = t.windows(2).all(|w| w[1] > w[0]);
        if steps_ok && last_t.is_none_or(|l| t[0] > l) {
            return Ok(None);
        }
        let mut keep = vec![true; t.len()];
        for i in 0..t.len() {
            let (prev_t, prev_x) = if i > 0 {
                (t[i - 1], &data[(i - 1) * c..i * c])
            } else if let Some(l) = last_t {
                (l, &buf.x[buf.x.len() - c..])
            } else {
                continue;
            };
            if t[i] > prev_t {
                continue;
            }
            let row = &data[i * c..(i + 1) * c];
            if t[i] == prev_t && row.iter().zip(prev_x).all(|(a, b)| a == b) {
                keep[i] = false;
                continue;
            }
            return Err(Error::refused(
                Refusal::Timestamp,
                format!("{}t[{i}]", prefix()),
                format!(
                    "samples of sensor '{}' must come in time order, got {} after {}; nothing of this chunk was kept",
                    self.sensors[sensor].name,
                    py_float(t[i]),
                    py_float(prev_t)
                ),
            ));
        }
        Ok(Some(keep))
    }

    /// Why a chunk of `n` samples of `sensor` does not fit: the sensors the windows
    /// wait for.
    fn full_message(&self, sensor: usize, n: usize) -> String {
        let names = |pred: &dyn Fn(&Buffer) -> bool| -> String {
            let v: Vec<String> = self
                .buffers
                .iter()
                .zip(&self.sensors)
                .filter(|(b, _)| pred(b))
                .map(|(_, s)| format!("'{}'", s.name))
                .collect();
            format!("[{}]", v.join(", "))
        };
        let why = match self.t0 {
            None => format!("no sample yet from {}", names(&|b| b.first.is_none())),
            Some(t0) => {
                let (t_ref, _) = grid_origin(t0);
                let last = self.first_q(t0, self.next) + (self.n - 1) as f64 / self.rate;
                format!(
                    "the window at t = {} s waits for {}",
                    self.start_time(t0, self.next),
                    names(&|b| b.after(t_ref, last) < 2)
                )
            }
        };
        format!(
            "sensor '{}' holds {} samples and this chunk adds {n}, more than max_rows = {} per sensor ({why}); nothing of this chunk was kept (push the silent sensors, or reset())",
            self.sensors[sensor].name,
            self.buffers[sensor].len(),
            self.max_rows
        )
    }
}
