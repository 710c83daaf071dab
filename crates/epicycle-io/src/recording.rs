//! Measured recordings read from WAV, CSV or numpy `.npy` files, for `epicycle diagnose`.
//!
//! A [`Recording`] is one or more channels at one uniform sample rate. Where the rate
//! comes from depends on the format:
//!
//! - **WAV**: the header's rate. A rate given as well must agree with it.
//! - **CSV**: a time column, or the rate given when there is none.
//! - **npy**: the array carries no rate, so it must be given.
//!
//! No unit is read from any file: WAV has none (integer samples are scaled to its full
//! scale, \[-1, 1)), CSV and npy values are taken as written (a CSV column's unit, if its
//! name has one, stays in the name). The caller states the unit and any calibration.
//!
//! Nothing read from a file can make these functions panic: every length from a header is
//! checked against the bytes there are, with checked arithmetic, before it is used.

use std::fmt::Write as _;
use std::fs;
use std::io::Read;
use std::path::Path;

/// The largest file [`read_recording`] reads: 2 GiB (2,147,483,648 bytes). A larger
/// recording is refused before anything is read; [`read_recording_bytes`] applies the
/// same limit to its bytes. The samples are held as `f64`, 8 bytes each: up to 8 times
/// the file for 8-bit data, 16 GiB at the limit.
pub const MAX_RECORDING_BYTES: u64 = 2 << 30;

/// The most channels a recording may have: 65,535, the most a WAV header holds. CSV
/// files of more columns and npy arrays of more channels are refused before their
/// channels are made.
pub const MAX_CHANNELS: usize = 65_535;

/// A recording read from a file: one or more channels at one uniform sample rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample rate, Hz: positive and finite.
    pub sample_rate: f64,
    /// The samples, `channels[c][i]`: at least one channel, all of the same length (at
    /// least one sample), every value finite.
    pub channels: Vec<Vec<f64>>,
    /// One name per channel: the CSV header's names (`channel 1`, `channel 2`, ... for a
    /// CSV file without a header, a WAV or an npy file).
    pub names: Vec<String>,
    /// The format read: `"wav"`, `"csv"` or `"npy"`.
    pub format: &'static str,
    /// What was read, in words, e.g. `WAV PCM 24-bit, 2 channels` or
    /// ``CSV, time column `t`, 3 channels``.
    pub detail: String,
}

/// The file formats [`read_recording_bytes`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// RIFF WAVE: PCM integer of 8, 16, 24 or 32 bits, or IEEE float of 32 or 64 bits,
    /// plain or WAVE_FORMAT_EXTENSIBLE.
    Wav,
    /// Comma-, semicolon- or tab-separated text, with an optional header line.
    Csv,
    /// A numpy `.npy` array, versions 1.0, 2.0 and 3.0.
    Npy,
}

impl Format {
    /// The format of a file from its extension, in any case: `.wav`, `.csv` or `.txt`,
    /// `.npy`.
    ///
    /// # Errors
    /// [`RecordingError::UnknownFormat`] for a missing or other extension, naming it and
    /// the accepted ones.
    pub fn from_path(path: &Path) -> Result<Format, RecordingError> {
        let file = path.display().to_string();
        let Some(ext) = path.extension() else {
            return Err(RecordingError::UnknownFormat {
                file,
                why: "no extension to tell the format by".into(),
            });
        };
        let ext = ext.to_string_lossy();
        match ext.to_ascii_lowercase().as_str() {
            "wav" => Ok(Format::Wav),
            "csv" | "txt" => Ok(Format::Csv),
            "npy" => Ok(Format::Npy),
            _ => Err(RecordingError::UnknownFormat {
                file,
                why: format!("unknown extension `.{ext}`"),
            }),
        }
    }

    /// The format's short name, as in [`Recording::format`].
    pub fn name(self) -> &'static str {
        match self {
            Format::Wav => "wav",
            Format::Csv => "csv",
            Format::Npy => "npy",
        }
    }
}

/// Why a recording could not be read. Every message names the file, and where it applies
/// the line, column, field or channel, the value found and the rule it breaks.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be inspected, opened or read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The error of the system.
        source: std::io::Error,
    },
    /// The path is a directory, FIFO, socket or device, not a regular file.
    #[error("{file}: is {kind}, not a regular file")]
    NotARegularFile {
        /// The file.
        file: String,
        /// What it is instead, e.g. `a directory`.
        kind: &'static str,
    },
    /// The file is larger than [`MAX_RECORDING_BYTES`].
    #[error("{file}: {size} bytes is more than the {MAX_RECORDING_BYTES} bytes (2 GiB) a recording may have")]
    TooLarge {
        /// The file.
        file: String,
        /// Its size, bytes.
        size: u64,
    },
    /// The extension names no format this reads.
    #[error("{file}: {why}; the accepted extensions are .wav, .csv, .txt and .npy (in any case)")]
    UnknownFormat {
        /// The file.
        file: String,
        /// The extension found, or that there is none.
        why: String,
    },
    /// The file is not a well-formed file of its format, or uses a variant this does not
    /// read (a WAV or npy header field, a truncated data block, an npy dtype, ...).
    #[error("{file}: {message}")]
    Malformed {
        /// The file.
        file: String,
        /// The format it was read as, as in [`Format::name`].
        format: &'static str,
        /// The field, its value and the rule.
        message: String,
    },
    /// A CSV cell that should be a number is not one.
    #[error("{file} line {line}, column `{column}`: `{text}` is not a number")]
    NotANumber {
        /// The file.
        file: String,
        /// The line, counting from 1 (comment lines included).
        line: usize,
        /// The column's name (its header name, or `column N` counting from 1).
        column: String,
        /// The cell's text.
        text: String,
    },
    /// A CSV line breaks a rule other than a cell's number: the count of its cells, the
    /// step of its time.
    #[error("{file} line {line}: {message}")]
    Csv {
        /// The file.
        file: String,
        /// The line, counting from 1 (comment lines included).
        line: usize,
        /// The rule and the values.
        message: String,
    },
    /// A sample rate, given or read, that is not positive and finite.
    #[error("{file}: the sample rate {value} Hz ({from}) is not positive and finite")]
    BadSampleRate {
        /// The file.
        file: String,
        /// The rate, Hz.
        value: f64,
        /// Where it came from: `given`, `WAV header`, ``time column `t` ``.
        from: String,
    },
    /// A sample rate was given and the file has its own, which differs.
    #[error("{file}: the {found_in} gives {found} Hz but {given} Hz was given")]
    SampleRateMismatch {
        /// The file.
        file: String,
        /// Where the file's rate is: `WAV header`, ``time column `t` ``.
        found_in: String,
        /// The file's rate, Hz.
        found: f64,
        /// The rate given, Hz.
        given: f64,
    },
    /// No sample rate: the file has none and none was given.
    #[error("{file}: {why}")]
    NoSampleRate {
        /// The file.
        file: String,
        /// Why the file has none, and what would give one.
        why: String,
    },
    /// The recording holds no samples (or no channels).
    #[error("{file}: the recording holds no samples{why}")]
    Empty {
        /// The file.
        file: String,
        /// More detail, starting with `: ` or empty.
        why: String,
    },
    /// A sample that is NaN or infinite.
    #[error("{file}: channel `{channel}` sample {index} (counting from 0) is {value}, not a finite number")]
    NonFinite {
        /// The file.
        file: String,
        /// The channel's name.
        channel: String,
        /// The sample's index, counting from 0.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Channels of different lengths.
    #[error("{file}: channel `{channel}` has {len} samples but channel `{first}` has {first_len}: all channels must have the same length")]
    UnequalLength {
        /// The file.
        file: String,
        /// The first channel's name.
        first: String,
        /// Its length.
        first_len: usize,
        /// The channel of another length.
        channel: String,
        /// Its length.
        len: usize,
    },
    /// [`Recording::channel`] found no channel by that index or name.
    #[error("no channel `{spec}` in the recording: {rule}; the channels are {available}")]
    NoSuchChannel {
        /// What was asked for.
        spec: String,
        /// How channels are named.
        rule: &'static str,
        /// The channels there are, by index and name.
        available: String,
    },
}

impl Recording {
    /// A channel by its index counting from 1 (`"2"`) or its name (exactly, or ignoring
    /// case when that is unique). An index is tried first.
    ///
    /// # Errors
    /// [`RecordingError::NoSuchChannel`], listing the channels by index and name.
    pub fn channel(&self, spec: &str) -> Result<&[f64], RecordingError> {
        let s = spec.trim();
        let found = match s.parse::<usize>() {
            Ok(k) if k >= 1 => self.channels.get(k - 1),
            _ => None,
        }
        .or_else(|| {
            let exact = self.names.iter().position(|n| n == s);
            let position = exact.or_else(|| {
                let mut m = self
                    .names
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| n.eq_ignore_ascii_case(s));
                match (m.next(), m.next()) {
                    (Some((i, _)), None) => Some(i),
                    _ => None,
                }
            });
            position.and_then(|i| self.channels.get(i))
        });
        found.map(Vec::as_slice).ok_or_else(|| {
            const SHOWN: usize = 20;
            let mut available = String::new();
            for (i, n) in self.names.iter().enumerate().take(SHOWN) {
                if i > 0 {
                    available.push_str(", ");
                }
                let _ = write!(available, "{} `{n}`", i + 1);
            }
            if self.names.len() > SHOWN {
                let _ = write!(available, " and {} more", self.names.len() - SHOWN);
            }
            RecordingError::NoSuchChannel {
                spec: spec.to_string(),
                rule: "give an index counting from 1 or a name",
                available,
            }
        })
    }

    /// The recording's length, s: its samples over its rate (`n / sample_rate`, so the
    /// span from the first sample to one step past the last).
    pub fn duration_s(&self) -> f64 {
        let n = self.channels.first().map_or(0, Vec::len);
        n as f64 / self.sample_rate
    }
}

/// Reads a recording, its format from the file's extension ([`Format::from_path`]).
///
/// The file must be a regular file of at most [`MAX_RECORDING_BYTES`]: a directory, FIFO,
/// socket or device is refused from its metadata, before it is opened, so a FIFO never
/// blocks. `sample_rate`, Hz, is needed for npy files and for CSV files without a time
/// column; a WAV header's rate, or a time column's, must agree with it if it is given.
/// See [`read_recording_bytes`] for the formats.
///
/// # Errors
/// A [`RecordingError`] naming the file and what in it is wrong.
pub fn read_recording(path: &Path, sample_rate: Option<f64>) -> Result<Recording, RecordingError> {
    let file = path.display().to_string();
    let format = Format::from_path(path)?;
    let io = |source| RecordingError::Io {
        file: file.clone(),
        source,
    };
    // The metadata first: opening a FIFO would block until a writer comes.
    check_regular(&file, &fs::metadata(path).map_err(io)?)?;
    let f = fs::File::open(path).map_err(io)?;
    // Again on what was opened, in case the path changed in between.
    check_regular(&file, &f.metadata().map_err(io)?)?;
    let mut bytes = Vec::new();
    // One byte more than the limit, so a file that grew since is still caught.
    f.take(MAX_RECORDING_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    read_recording_bytes(&bytes, &file, format, sample_rate)
}

fn check_regular(file: &str, m: &fs::Metadata) -> Result<(), RecordingError> {
    let t = m.file_type();
    if !t.is_file() {
        return Err(RecordingError::NotARegularFile {
            file: file.to_string(),
            kind: file_kind(&t),
        });
    }
    if m.len() > MAX_RECORDING_BYTES {
        return Err(RecordingError::TooLarge {
            file: file.to_string(),
            size: m.len(),
        });
    }
    Ok(())
}

fn file_kind(t: &fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

/// Reads a recording from its bytes; `name_for_errors` names it in the errors.
///
/// - **WAV**: PCM integer samples of 8, 16, 24 or 32 bits (24 also in 4-byte
///   containers) are scaled to \[-1, 1) by dividing by 2^(bits-1) (8-bit WAV is unsigned:
///   its offset of 128 is removed first); IEEE float samples of 32 or 64 bits are taken
///   as they are. WAV carries no physical unit: the values are fractions of the
///   recorder's full scale. The header's rate is the rate; a `sample_rate` given must
///   agree with it to 1e-9 relative. Channels are named `channel 1`, `channel 2`, ...
/// - **CSV** and **npy**: see below; npy needs `sample_rate`.
///
/// **CSV.** Lines whose first non-blank character is `#` (epicycle's provenance
/// lines) and blank lines are skipped. The separator is taken from the first other line:
/// `;` if it has one, else a tab if it has one, else `,`; numbers use `.` as the decimal
/// point. That first line is a header when none of its cells is a number (surrounding
/// double quotes are taken off its names). With a header, a column named `t`, `time`, or
/// either with a unit of seconds (`time_s`, `time [s]`, `t (s)`, `time/s`, `time_sec`,
/// in any case) is the time column (the first such one); without a header, the first
/// column is the time column when `sample_rate` is `None`. Every other column is a
/// channel; every line must have as many cells as the first.
///
/// The rate is derived from the time column: the times must increase in uniform steps,
/// each within 1e-6 (relative) of the mean step (from the first time to the last), plus
/// the rounding of the times as written: each time may be off by half its last written
/// decimal, where that decimal is below 1 % of the step (epicycle writes 8 decimals, so at
/// 51.2 kHz a step of 19.53 µs is only known to 0.01 µs; a coarse `0` is taken as exact).
/// A `sample_rate` given too must fit the mean step to the same rule, and is then the
/// rate (it is exact where the derived one carries the rounding of the times). Without a
/// time column, `sample_rate` is the rate and must be given.
///
/// **npy.** Versions 1.0, 2.0 and 3.0 of the format; dtypes `f8`, `f4`, `i1`, `i2`, `i4`,
/// `i8`, `u1`, `u2`, `u4`, `u8` in little-endian (`<`, or `|` for one byte) or
/// big-endian (`>`) order. A 1-D array is one channel; a 2-D array is
/// **(samples, channels)**, in C order or Fortran order (`fortran_order: True`): an array
/// of (channels, samples) must be transposed first, since its shape alone does not tell.
/// Integers are taken as their values (no scaling; `i8` and `u8` beyond 2^53 round to the
/// nearest `f64`).
///
/// For all formats: the sample rate must be positive and finite, the recording must hold
/// at least one sample, and every value must be finite.
///
/// # Errors
/// A [`RecordingError`] naming the file and what in it is wrong.
pub fn read_recording_bytes(
    bytes: &[u8],
    name_for_errors: &str,
    format: Format,
    sample_rate: Option<f64>,
) -> Result<Recording, RecordingError> {
    let file = name_for_errors;
    if let Ok(size) = u64::try_from(bytes.len()) {
        if size > MAX_RECORDING_BYTES {
            return Err(RecordingError::TooLarge {
                file: file.to_string(),
                size,
            });
        }
    }
    if let Some(fs) = sample_rate {
        check_rate(file, fs, "given")?;
    }
    let r = match format {
        Format::Wav => wav::read(bytes, file, sample_rate)?,
        Format::Csv => csv::read(bytes, file, sample_rate)?,
        Format::Npy => npy::read(bytes, file, sample_rate)?,
    };
    check_recording(file, &r)?;
    Ok(r)
}

fn check_rate(file: &str, fs: f64, from: &str) -> Result<(), RecordingError> {
    if fs.is_finite() && fs > 0.0 {
        Ok(())
    } else {
        Err(RecordingError::BadSampleRate {
            file: file.to_string(),
            value: fs,
            from: from.to_string(),
        })
    }
}

/// The rules every recording keeps, whatever its format.
fn check_recording(file: &str, r: &Recording) -> Result<(), RecordingError> {
    check_rate(file, r.sample_rate, "of the recording")?;
    let name = |c: usize| r.names.get(c).cloned().unwrap_or_default();
    let Some(first) = r.channels.first() else {
        return Err(RecordingError::Empty {
            file: file.to_string(),
            why: ": no channels".into(),
        });
    };
    for (c, ch) in r.channels.iter().enumerate() {
        if ch.len() != first.len() {
            return Err(RecordingError::UnequalLength {
                file: file.to_string(),
                first: name(0),
                first_len: first.len(),
                channel: name(c),
                len: ch.len(),
            });
        }
    }
    if first.is_empty() {
        return Err(RecordingError::Empty {
            file: file.to_string(),
            why: String::new(),
        });
    }
    for (c, ch) in r.channels.iter().enumerate() {
        if let Some((index, &value)) = ch.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(RecordingError::NonFinite {
                file: file.to_string(),
                channel: name(c),
                index,
                value,
            });
        }
    }
    Ok(())
}

fn numbered_names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("channel {i}")).collect()
}

fn plural(n: usize, one: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{n} {one}s")
    }
}

fn malformed(file: &str, format: Format, message: String) -> RecordingError {
    RecordingError::Malformed {
        file: file.to_string(),
        format: format.name(),
        message,
    }
}

/// Collects interleaved values (frame after frame, one value per channel) into channels
/// as they are decoded, so a recording is held once.
struct Interleaved {
    channels: Vec<Vec<f64>>,
    next: usize,
}

impl Interleaved {
    /// `n` channels with room for `frames` each (the caller bounds it by the bytes there
    /// are, not by a header).
    fn new(n: usize, frames: usize) -> Interleaved {
        Interleaved {
            channels: (0..n).map(|_| Vec::with_capacity(frames)).collect(),
            next: 0,
        }
    }

    fn push(&mut self, v: f64) {
        if let Some(ch) = self.channels.get_mut(self.next) {
            ch.push(v);
        }
        self.next += 1;
        if self.next >= self.channels.len() {
            self.next = 0;
        }
    }
}

/// Copies the first `N` bytes of `b` (zero-padded if shorter, which callers rule out).
fn array<const N: usize>(b: &[u8]) -> [u8; N] {
    let mut a = [0u8; N];
    for (d, s) in a.iter_mut().zip(b) {
        *d = *s;
    }
    a
}

fn le_u16(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(array(b.get(at..at.checked_add(2)?)?)))
}

fn le_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(array(b.get(at..at.checked_add(4)?)?)))
}

mod wav {
    //! WAV through `hound`, which reads PCM 8/16/24/32-bit and 32-bit float, plain and
    //! WAVE_FORMAT_EXTENSIBLE, but refuses 64-bit float: that one case is decoded here
    //! from the chunks, which are walked anyway to describe the format in words.

    use super::{
        array, check_rate, le_u16, le_u32, malformed, numbered_names, plural, Format, Interleaved,
        Recording, RecordingError,
    };

    const IEEE_FLOAT: u16 = 3;
    const EXTENSIBLE: u16 = 0xFFFE;
    /// The last 14 bytes of the KSDATAFORMAT_SUBTYPE GUIDs of WAVE_FORMAT_EXTENSIBLE; the
    /// first two are the format code (1 PCM, 3 IEEE float).
    const GUID_TAIL: [u8; 14] = [
        0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xAA, 0x00, 0x38, 0x9B, 0x71,
    ];

    /// What the fmt chunk says, as far as the choice of decoder and the words need.
    struct Fmt {
        /// PCM or IEEE_FLOAT (resolved through the extensible subformat), or another code.
        code: u16,
        extensible: bool,
        channels: u16,
        rate: u32,
        block_align: u16,
        /// Bits per sample of the container.
        bits: u16,
    }

    /// The data chunk: its declared length and its body, as far as the file holds it.
    struct Data<'a> {
        declared: u32,
        body: &'a [u8],
    }

    /// The fmt chunk and the data chunk of a RIFF WAVE file; `None` where the walk fails,
    /// which `hound` then reports in its words.
    fn chunks(b: &[u8]) -> Option<(Fmt, Option<Data<'_>>)> {
        if b.get(0..4)? != b"RIFF" || b.get(8..12)? != b"WAVE" {
            return None;
        }
        let mut at = 12usize;
        let mut fmt = None;
        loop {
            let Some(id) = b.get(at..at.checked_add(4)?) else {
                // No data chunk.
                return Some((fmt?, None));
            };
            let declared = le_u32(b, at.checked_add(4)?)?;
            let len = usize::try_from(declared).ok()?;
            let body = at.checked_add(8)?;
            let end = body.checked_add(len)?;
            if id == b"fmt " {
                let f = b.get(body..end)?;
                let tag = le_u16(f, 0)?;
                let extensible = tag == EXTENSIBLE;
                let code = if extensible {
                    let sub = f.get(24..40)?;
                    if sub.get(2..)? == GUID_TAIL {
                        le_u16(sub, 0)?
                    } else {
                        0
                    }
                } else {
                    tag
                };
                fmt = Some(Fmt {
                    code,
                    extensible,
                    channels: le_u16(f, 2)?,
                    rate: le_u32(f, 4)?,
                    block_align: le_u16(f, 12)?,
                    bits: le_u16(f, 14)?,
                });
            } else if id == b"data" {
                let body = b.get(body..end.min(b.len()))?;
                return Some((fmt?, Some(Data { declared, body })));
            }
            // Chunks are padded to an even length.
            at = end.checked_add(len % 2)?;
        }
    }

    pub(super) fn read(
        b: &[u8],
        file: &str,
        given: Option<f64>,
    ) -> Result<Recording, RecordingError> {
        let bad = |m: String| malformed(file, Format::Wav, m);
        let fmt = chunks(b);
        let (channels, rate, words) = match &fmt {
            Some((f, data)) if f.code == IEEE_FLOAT && f.bits == 64 => {
                let data = data.as_ref().ok_or_else(|| bad("no data chunk".into()))?;
                (
                    read_f64(f, data, file)?,
                    f.rate,
                    "IEEE float 64-bit".to_string(),
                )
            }
            _ => read_hound(b, file)?,
        };
        let extensible = match &fmt {
            Some((f, _)) if f.extensible => " (WAVE_FORMAT_EXTENSIBLE)",
            _ => "",
        };
        let n = channels.len();
        let rate = f64::from(rate);
        check_rate(file, rate, "WAV header")?;
        if let Some(g) = given {
            if (g - rate).abs() > 1e-9 * rate {
                return Err(RecordingError::SampleRateMismatch {
                    file: file.to_string(),
                    found_in: "WAV header".into(),
                    found: rate,
                    given: g,
                });
            }
        }
        Ok(Recording {
            sample_rate: rate,
            channels,
            names: numbered_names(n),
            format: "wav",
            detail: format!("WAV {words}{extensible}, {}", plural(n, "channel")),
        })
    }

    /// Everything but 64-bit float: the channels, the rate and the encoding in words.
    fn read_hound(b: &[u8], file: &str) -> Result<(Vec<Vec<f64>>, u32, String), RecordingError> {
        let bad = |m: String| malformed(file, Format::Wav, m);
        let reader = hound::WavReader::new(b).map_err(|e| {
            bad(match e {
                hound::Error::Unsupported => {
                    let what = match chunks(b) {
                        Some((f, _)) => format!(" (format code {:#06x}, {} bits)", f.code, f.bits),
                        None => String::new(),
                    };
                    format!("not PCM integer or IEEE float samples{what}: only those are read")
                }
                // From a slice, the only I/O error is running out of bytes.
                hound::Error::IoError(_) => {
                    "the file ends inside its header (no data chunk): truncated, or not a WAV file"
                        .into()
                }
                other => format!("not a WAV file that can be read: {other}"),
            })
        })?;
        let spec = reader.spec();
        let total = reader.len();
        let n = usize::from(spec.channels);
        // Room from the header only as far as the bytes could hold it (hound refuses 0
        // channels and 0 bits).
        let frames = usize::try_from(reader.duration())
            .unwrap_or(0)
            .min(b.len() / n.max(1) / usize::from(spec.bits_per_sample / 8).max(1));
        let mut values = Interleaved::new(n, frames);
        let truncated = |k: usize, e: hound::Error| {
            bad(match e {
                hound::Error::IoError(_) => {
                    format!("the data chunk says {total} samples but the file ends after {k}: truncated")
                }
                other => format!("sample {k} (counting from 0, all channels interleaved): {other}"),
            })
        };
        let words = match spec.sample_format {
            hound::SampleFormat::Int => {
                let bits = i32::from(spec.bits_per_sample);
                if !matches!(bits, 8 | 16 | 24 | 32) {
                    return Err(bad(format!(
                        "{bits} valid bits per integer sample: 8, 16, 24 or 32 are read"
                    )));
                }
                let full_scale = 2f64.powi(bits - 1);
                for (k, s) in reader.into_samples::<i32>().enumerate() {
                    values.push(f64::from(s.map_err(|e| truncated(k, e))?) / full_scale);
                }
                format!("PCM {bits}-bit")
            }
            hound::SampleFormat::Float => {
                for (k, s) in reader.into_samples::<f32>().enumerate() {
                    values.push(f64::from(s.map_err(|e| truncated(k, e))?));
                }
                format!("IEEE float {}-bit", spec.bits_per_sample)
            }
        };
        Ok((values.channels, spec.sample_rate, words))
    }

    /// 64-bit float samples, which `hound` does not read: the channels.
    fn read_f64(f: &Fmt, data: &Data<'_>, file: &str) -> Result<Vec<Vec<f64>>, RecordingError> {
        let bad = |m: String| malformed(file, Format::Wav, m);
        if f.channels == 0 {
            return Err(bad("the fmt chunk says 0 channels".into()));
        }
        let frame = u32::from(f.channels) * 8;
        if u32::from(f.block_align) != frame {
            return Err(bad(format!(
                "block align {} for {} of 64-bit float: it must be {frame}",
                f.block_align,
                plural(usize::from(f.channels), "channel")
            )));
        }
        if usize::try_from(data.declared).ok() != Some(data.body.len()) {
            return Err(bad(format!(
                "the data chunk says {} bytes but the file holds {} after its header: truncated",
                data.declared,
                data.body.len()
            )));
        }
        if !data.declared.is_multiple_of(frame) {
            return Err(bad(format!(
                "the data chunk's {} bytes are not a whole number of {frame}-byte frames",
                data.declared
            )));
        }
        let n = usize::from(f.channels);
        let mut values = Interleaved::new(n, data.body.len() / 8 / n);
        for c in data.body.chunks_exact(8) {
            values.push(f64::from_le_bytes(array(c)));
        }
        Ok(values.channels)
    }
}

mod csv {
    //! CSV: comment lines, an optional header, a time column or a given rate.

    use super::{check_rate, numbered_names, plural, Recording, RecordingError, MAX_CHANNELS};

    /// Whether a header name is a time column: `t` or `time`, with or without a unit of
    /// seconds.
    pub(super) fn is_time_name(name: &str) -> bool {
        let n: String = name
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect::<String>()
            .to_ascii_lowercase();
        let base = [
            "[s]", "(s)", "_s", "/s", "[sec]", "(sec)", "_sec", "_seconds",
        ]
        .iter()
        .find_map(|unit| n.strip_suffix(unit))
        .unwrap_or(&n);
        matches!(base, "t" | "time")
    }

    /// A cell read as a number, if it is one (a name like `nan` is not, for the header).
    fn looks_numeric(cell: &str) -> bool {
        cell.chars().any(|c| c.is_ascii_digit()) && cell.parse::<f64>().is_ok()
    }

    /// The resolution a decimal number is written at: `0.00001953` is 1e-8, `1.5e-3` is
    /// 1e-4.
    pub(super) fn resolution(cell: &str) -> f64 {
        let (mantissa, exp) = match cell.split_once(['e', 'E']) {
            Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
            None => (cell, 0),
        };
        let decimals = mantissa
            .split_once('.')
            .map_or(0, |(_, f)| f.chars().filter(char::is_ascii_digit).count());
        let decimals = i32::try_from(decimals).unwrap_or(i32::MAX);
        10f64.powi(exp.clamp(-400, 400).saturating_sub(decimals).max(-400))
    }

    fn unquote(s: &str) -> &str {
        let s = s.trim();
        s.strip_prefix('"')
            .and_then(|s| s.strip_suffix('"'))
            .unwrap_or(s)
    }

    pub(super) fn read(
        bytes: &[u8],
        file: &str,
        given: Option<f64>,
    ) -> Result<Recording, RecordingError> {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            let upto = bytes.get(..e.valid_up_to()).unwrap_or_default();
            let line = 1 + upto.iter().filter(|&&c| c == b'\n').count();
            RecordingError::Csv {
                file: file.to_string(),
                line,
                message: format!(
                    "byte {} is not UTF-8 text: is this a CSV file?",
                    e.valid_up_to()
                ),
            }
        })?;
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l))
            .filter(|(_, l)| {
                let t = l.trim();
                !t.is_empty() && !t.starts_with('#')
            });
        let Some((first_no, first)) = lines.next() else {
            return Err(RecordingError::Empty {
                file: file.to_string(),
                why: ": no lines but comments and blank ones".into(),
            });
        };
        let sep = if first.contains(';') {
            ';'
        } else if first.contains('\t') {
            '\t'
        } else {
            ','
        };
        let sep_name = match sep {
            ';' => "semicolon",
            '\t' => "tab",
            _ => "comma",
        };
        let ncols = first.split(sep).count();
        if ncols > MAX_CHANNELS + 1 {
            return Err(RecordingError::Csv {
                file: file.to_string(),
                line: first_no,
                message: format!(
                    "{ncols} columns: a recording may have at most {MAX_CHANNELS} channels \
                     and a time column"
                ),
            });
        }
        let first_cells: Vec<&str> = first.split(sep).map(str::trim).collect();
        let header = first_cells.iter().all(|c| !looks_numeric(c));
        let names: Vec<String> = if header {
            first_cells
                .iter()
                .enumerate()
                .map(|(i, c)| match unquote(c) {
                    "" => format!("column {}", i + 1),
                    n => n.to_string(),
                })
                .collect()
        } else {
            (1..=ncols).map(|i| format!("column {i}")).collect()
        };
        let time_col = if header {
            names.iter().position(|n| is_time_name(n))
        } else if given.is_none() {
            Some(0)
        } else {
            None
        };
        let channel_cols: Vec<usize> = (0..ncols).filter(|&c| Some(c) != time_col).collect();
        if channel_cols.is_empty() {
            return Err(RecordingError::Empty {
                file: file.to_string(),
                why: format!(
                    ": no channel columns besides the time column `{}`",
                    time_col.and_then(|c| names.get(c)).map_or("", |s| s)
                ),
            });
        }
        if time_col.is_none() && given.is_none() {
            return Err(RecordingError::NoSampleRate {
                file: file.to_string(),
                why: "no time column (a header named `t`, `time`, `time_s`, `time [s]`, ...) \
                      and no sample rate given: one of them is needed"
                    .into(),
            });
        }

        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); ncols];
        // Each time's line and the resolution it is written at, for the step check.
        let mut time_lines = Vec::new();
        let mut time_resolution = Vec::new();
        let data_lines = (!header)
            .then_some((first_no, first))
            .into_iter()
            .chain(lines);
        for (no, line) in data_lines {
            let mut count = 0usize;
            for (c, cell) in line.split(sep).enumerate() {
                count += 1;
                let Some(col) = columns.get_mut(c) else {
                    continue;
                };
                let cell = cell.trim();
                let v = cell
                    .parse::<f64>()
                    .map_err(|_| RecordingError::NotANumber {
                        file: file.to_string(),
                        line: no,
                        column: names.get(c).cloned().unwrap_or_default(),
                        text: cell.to_string(),
                    })?;
                col.push(v);
                if Some(c) == time_col {
                    time_resolution.push(resolution(cell));
                }
            }
            if count != ncols {
                return Err(RecordingError::Csv {
                    file: file.to_string(),
                    line: no,
                    message: format!(
                        "{} where the {} has {ncols} ({sep_name}-separated)",
                        plural(count, "cell"),
                        if header { "header" } else { "first line" }
                    ),
                });
            }
            if time_col.is_some() {
                time_lines.push(no);
            }
        }

        let (rate, how) = match time_col {
            Some(tc) => {
                let name = names.get(tc).cloned().unwrap_or_default();
                let t = columns.get(tc).map_or(&[][..], Vec::as_slice);
                let times = Times {
                    name: &name,
                    t,
                    lines: &time_lines,
                    resolution: &time_resolution,
                };
                let derived = times.rate(file, given)?;
                let how = match given {
                    Some(_) => format!("time column `{name}`, rate given and consistent"),
                    None => format!("time column `{name}`"),
                };
                (derived, how)
            }
            // Checked above: without a time column a rate was given.
            None => (
                given.unwrap_or(f64::NAN),
                "no time column, rate given".to_string(),
            ),
        };
        let channel_names: Vec<String> = if header {
            channel_cols
                .iter()
                .filter_map(|&c| names.get(c).cloned())
                .collect()
        } else {
            numbered_names(channel_cols.len())
        };
        let mut taken: Vec<Option<Vec<f64>>> = columns.into_iter().map(Some).collect();
        let channels: Vec<Vec<f64>> = channel_cols
            .iter()
            .filter_map(|&c| taken.get_mut(c).and_then(Option::take))
            .collect();
        let sep_words = if sep == ',' {
            String::new()
        } else {
            format!(", {sep_name}-separated")
        };
        Ok(Recording {
            sample_rate: rate,
            detail: format!(
                "CSV{sep_words}, {how}, {}",
                plural(channels.len(), "channel")
            ),
            channels,
            names: channel_names,
            format: "csv",
        })
    }

    /// A time column: its name, values, and each value's line and written resolution.
    struct Times<'a> {
        name: &'a str,
        t: &'a [f64],
        lines: &'a [usize],
        resolution: &'a [f64],
    }

    impl Times<'_> {
        /// The rate: uniform, increasing steps (see [`super::read_recording_bytes`]). With a
        /// rate given that fits, that rate.
        fn rate(&self, file: &str, given: Option<f64>) -> Result<f64, RecordingError> {
            let (name, t) = (self.name, self.t);
            let at = |i: usize, message: String| RecordingError::Csv {
                file: file.to_string(),
                line: self.lines.get(i).copied().unwrap_or(0),
                message,
            };
            if let Some((i, v)) = t.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(at(i, format!("time `{name}` is {v}: times must be finite")));
            }
            let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
                return Err(RecordingError::Empty {
                    file: file.to_string(),
                    why: String::new(),
                });
            };
            if t.len() < 2 {
                return Err(RecordingError::NoSampleRate {
                    file: file.to_string(),
                    why: format!(
                        "one row only: the time column `{name}` needs two to give a sample rate"
                    ),
                });
            }
            let steps = (t.len() - 1) as f64;
            let mean = (last - first) / steps;
            if !(mean > 0.0 && mean.is_finite()) {
                return Err(at(
                    t.len() - 1,
                    format!(
                        "time `{name}` goes from {first} s to {last} s over {} rows: times must \
                         increase",
                        t.len()
                    ),
                ));
            }
            // How far each written time may be from the true one: half its last decimal,
            // where that is fine against the step (a coarse `0` is taken as exact).
            let half = |i: usize| {
                let r = self.resolution.get(i).copied().unwrap_or(0.0);
                if r <= 0.01 * mean {
                    0.5 * r
                } else {
                    0.0
                }
            };
            let mean_slack = (half(0) + half(t.len() - 1)) / steps;
            let relative = 1e-6 * mean;
            // The times are finite (checked above), so no comparison below meets a NaN.
            for (i, w) in t.windows(2).enumerate() {
                if let [a, b] = w {
                    let step = b - a;
                    let slack = half(i) + half(i + 1) + mean_slack;
                    if (step - mean).abs() > relative + slack {
                        return Err(at(
                            i + 1,
                            format!(
                                "time `{name}` steps from {a} s to {b} s, a step of {step} s \
                                 where the mean step is {mean} s: steps must be uniform to \
                                 within 1e-6 of the mean (relative){}",
                                if slack > 0.0 {
                                    format!(", plus {slack:.3e} s for the decimals written")
                                } else {
                                    String::new()
                                }
                            ),
                        ));
                    }
                }
            }
            let derived = 1.0 / mean;
            check_rate(file, derived, &format!("time column `{name}`"))?;
            match given {
                Some(g) if (1.0 / g - mean).abs() > relative + mean_slack => {
                    Err(RecordingError::SampleRateMismatch {
                        file: file.to_string(),
                        found_in: format!("time column `{name}`"),
                        found: derived,
                        given: g,
                    })
                }
                Some(g) => Ok(g),
                None => Ok(derived),
            }
        }
    }
}

mod npy {
    //! numpy's `.npy` format, parsed by hand: a magic string, two version bytes, a header
    //! length and a Python dict literal with `descr`, `fortran_order` and `shape`, then the
    //! raw array. That is a few dozen lines, not worth a dependency and its tree.

    use super::{array, le_u16, le_u32, malformed, numbered_names, Format, Recording};
    use super::{plural, Interleaved, RecordingError, MAX_CHANNELS};

    const MAGIC: &[u8] = b"\x93NUMPY";

    /// A value of the header's dict.
    #[derive(Debug, PartialEq)]
    enum Value {
        Str(String),
        Bool(bool),
        Tuple(Vec<u64>),
    }

    /// Parses the dict literal: string keys; string, `True`/`False` or tuple-of-integers
    /// values; a trailing comma allowed.
    pub(super) struct Dict {
        entries: Vec<(String, Value)>,
    }

    impl Dict {
        pub(super) fn parse(s: &str) -> Result<Dict, String> {
            let mut p = Parser {
                s: s.as_bytes(),
                i: 0,
            };
            p.ws();
            p.expect(b'{')?;
            let mut entries = Vec::new();
            loop {
                p.ws();
                if p.eat(b'}') {
                    break;
                }
                let key = p.string()?;
                p.ws();
                p.expect(b':')?;
                p.ws();
                let value = p.value()?;
                entries.push((key, value));
                p.ws();
                if p.eat(b',') {
                    continue;
                }
                p.expect(b'}')?;
                break;
            }
            Ok(Dict { entries })
        }

        fn get(&self, key: &str) -> Option<&Value> {
            self.entries.iter().find(|(k, _)| k == key).map(|(_, v)| v)
        }

        #[cfg(test)]
        pub(super) fn shape(&self) -> Option<Vec<u64>> {
            match self.get("shape") {
                Some(Value::Tuple(t)) => Some(t.clone()),
                _ => None,
            }
        }
    }

    struct Parser<'a> {
        s: &'a [u8],
        i: usize,
    }

    impl Parser<'_> {
        fn peek(&self) -> Option<u8> {
            self.s.get(self.i).copied()
        }
        fn ws(&mut self) {
            while self.peek().is_some_and(|c| c.is_ascii_whitespace()) {
                self.i += 1;
            }
        }
        fn eat(&mut self, c: u8) -> bool {
            if self.peek() == Some(c) {
                self.i += 1;
                true
            } else {
                false
            }
        }
        fn expect(&mut self, c: u8) -> Result<(), String> {
            if self.eat(c) {
                Ok(())
            } else {
                Err(format!(
                    "expected `{}` at character {} of the header, found {}",
                    char::from(c),
                    self.i,
                    self.found()
                ))
            }
        }
        fn found(&self) -> String {
            match self.peek() {
                Some(c) => format!("`{}`", char::from(c).escape_default()),
                None => "its end".into(),
            }
        }
        fn string(&mut self) -> Result<String, String> {
            let q = match self.peek() {
                Some(q @ (b'\'' | b'"')) => q,
                _ => {
                    return Err(format!(
                        "expected a quoted string at character {} of the header, found {}",
                        self.i,
                        self.found()
                    ))
                }
            };
            self.i += 1;
            let start = self.i;
            while let Some(c) = self.peek() {
                if c == q {
                    let s = self.s.get(start..self.i).unwrap_or_default();
                    self.i += 1;
                    return Ok(String::from_utf8_lossy(s).into_owned());
                }
                self.i += 1;
            }
            Err("a string in the header is not closed".into())
        }
        fn value(&mut self) -> Result<Value, String> {
            match self.peek() {
                Some(b'\'' | b'"') => Ok(Value::Str(self.string()?)),
                Some(b'(') => {
                    self.i += 1;
                    let mut dims = Vec::new();
                    loop {
                        self.ws();
                        if self.eat(b')') {
                            break;
                        }
                        let start = self.i;
                        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
                            self.i += 1;
                        }
                        let digits = self.s.get(start..self.i).unwrap_or_default();
                        let text = String::from_utf8_lossy(digits);
                        let d = text.parse::<u64>().map_err(|_| {
                            format!(
                                "expected a dimension at character {start} of the shape, found {}",
                                if text.is_empty() { self.found() } else { format!("`{text}`") }
                            )
                        })?;
                        dims.push(d);
                        // Python 2 wrote long integers with an L.
                        self.eat(b'L');
                        self.ws();
                        if self.eat(b',') {
                            continue;
                        }
                        self.expect(b')')?;
                        break;
                    }
                    Ok(Value::Tuple(dims))
                }
                _ if self.s.get(self.i..).is_some_and(|r| r.starts_with(b"True")) => {
                    self.i += 4;
                    Ok(Value::Bool(true))
                }
                _ if self.s.get(self.i..).is_some_and(|r| r.starts_with(b"False")) => {
                    self.i += 5;
                    Ok(Value::Bool(false))
                }
                Some(b'[') => Err(
                    "the dtype is a list (a structured array): only plain numeric arrays are read"
                        .into(),
                ),
                _ => Err(format!(
                    "expected a string, True, False or a tuple at character {} of the header, found {}",
                    self.i,
                    self.found()
                )),
            }
        }
    }

    /// How to turn an element's bytes into a value.
    type Decode = fn(&[u8]) -> f64;

    fn decoder(descr: &str) -> Option<(Decode, usize)> {
        let (order, kind) = (descr.get(..1)?, descr.get(1..)?);
        let little = match (order, kind) {
            ("<", _) => true,
            (">", _) => false,
            ("|", "i1" | "u1") => true,
            _ => return None,
        };
        macro_rules! d {
            ($t:ty, $n:literal) => {
                if little {
                    (|b: &[u8]| <$t>::from_le_bytes(array::<$n>(b)) as f64) as Decode
                } else {
                    (|b: &[u8]| <$t>::from_be_bytes(array::<$n>(b)) as f64) as Decode
                }
            };
        }
        Some(match kind {
            "f8" => (d!(f64, 8), 8),
            "f4" => (d!(f32, 4), 4),
            "i1" => (d!(i8, 1), 1),
            "i2" => (d!(i16, 2), 2),
            "i4" => (d!(i32, 4), 4),
            "i8" => (d!(i64, 8), 8),
            "u1" => (d!(u8, 1), 1),
            "u2" => (d!(u16, 2), 2),
            "u4" => (d!(u32, 4), 4),
            "u8" => (d!(u64, 8), 8),
            _ => return None,
        })
    }

    pub(super) fn read(
        b: &[u8],
        file: &str,
        given: Option<f64>,
    ) -> Result<Recording, RecordingError> {
        let bad = |m: String| malformed(file, Format::Npy, m);
        if b.get(..MAGIC.len()) != Some(MAGIC) {
            return Err(bad(
                "no npy magic (the bytes \\x93NUMPY) at the start: not an npy file".into(),
            ));
        }
        let (Some(&major), Some(&minor)) = (b.get(6), b.get(7)) else {
            return Err(bad("the file ends inside its version bytes".into()));
        };
        let (len, start) = match major {
            1 => (le_u16(b, 8).map(u32::from), 10usize),
            2 | 3 => (le_u32(b, 8), 12usize),
            _ => {
                return Err(bad(format!(
                    "npy version {major}.{minor}: versions 1.0, 2.0 and 3.0 are read"
                )))
            }
        };
        let len = len
            .and_then(|l| usize::try_from(l).ok())
            .ok_or_else(|| bad("the file ends inside its header length".into()))?;
        let data_at = start
            .checked_add(len)
            .filter(|&e| e <= b.len())
            .ok_or_else(|| {
                bad(format!(
                    "the header says it is {len} bytes but the file has {} after the header length",
                    b.len().saturating_sub(start)
                ))
            })?;
        let header = String::from_utf8_lossy(b.get(start..data_at).unwrap_or_default());
        let dict = Dict::parse(&header).map_err(|e| bad(format!("header: {e}")))?;

        let descr = match dict.get("descr") {
            Some(Value::Str(s)) => s.clone(),
            Some(_) => return Err(bad("header: `descr` is not a string".into())),
            None => return Err(bad("header: no `descr` (the dtype)".into())),
        };
        let (decode, size) = decoder(&descr).ok_or_else(|| {
            bad(format!(
                "dtype `{descr}`: f8, f4, i1, i2, i4, i8, u1, u2, u4 or u8, little-endian (<, | \
                 for one byte) or big-endian (>), are read"
            ))
        })?;
        let fortran = match dict.get("fortran_order") {
            Some(Value::Bool(f)) => *f,
            Some(_) => return Err(bad("header: `fortran_order` is not True or False".into())),
            None => return Err(bad("header: no `fortran_order`".into())),
        };
        let shape = match dict.get("shape") {
            Some(Value::Tuple(s)) => s.clone(),
            Some(_) => return Err(bad("header: `shape` is not a tuple".into())),
            None => return Err(bad("header: no `shape`".into())),
        };
        // As Python writes it: `(4,)`, `(4, 3)`.
        let shape_text = match shape.as_slice() {
            [n] => format!("({n},)"),
            dims => format!(
                "({})",
                dims.iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let dim = |d: u64| {
            usize::try_from(d)
                .map_err(|_| bad(format!("shape {shape_text}: a dimension too large")))
        };
        let (samples, nch) = match shape.as_slice() {
            [n] => (dim(*n)?, 1usize),
            [n, c] => (dim(*n)?, dim(*c)?),
            _ => {
                return Err(bad(format!(
                    "shape {shape_text}: a 1-D array (samples) or a 2-D array (samples, channels) \
                     is read"
                )))
            }
        };
        if nch > MAX_CHANNELS {
            return Err(bad(format!(
                "shape {shape_text}: {nch} channels, more than the {MAX_CHANNELS} a recording \
                 may have (is the array (channels, samples)? it must be (samples, channels))"
            )));
        }
        if samples == 0 || nch == 0 {
            return Err(RecordingError::Empty {
                file: file.to_string(),
                why: format!(": shape {shape_text}"),
            });
        }
        let need = samples
            .checked_mul(nch)
            .and_then(|e| e.checked_mul(size))
            .ok_or_else(|| {
                bad(format!(
                    "shape {shape_text}: more bytes than can be addressed"
                ))
            })?;
        let data = b.get(data_at..).unwrap_or_default();
        if data.len() != need {
            return Err(bad(format!(
                "shape {shape_text} of `{descr}` needs {need} bytes of data but the file has {}{}",
                data.len(),
                if data.len() < need { ": truncated" } else { "" }
            )));
        }
        let Some(rate) = given else {
            return Err(RecordingError::NoSampleRate {
                file: file.to_string(),
                why: "an npy file carries no sample rate: it must be given".into(),
            });
        };
        let channels = if fortran && nch > 1 {
            // Column-major: one channel after the other.
            data.chunks_exact(size.saturating_mul(samples).max(1))
                .map(|ch| ch.chunks_exact(size).map(decode).collect())
                .collect()
        } else {
            let mut values = Interleaved::new(nch, samples);
            for e in data.chunks_exact(size) {
                values.push(decode(e));
            }
            values.channels
        };
        Ok(Recording {
            sample_rate: rate,
            channels,
            names: numbered_names(nch),
            format: "npy",
            detail: format!(
                "npy {major}.{minor} `{descr}`{}, shape {shape_text}: {} of {}",
                if fortran { " (Fortran order)" } else { "" },
                plural(nch, "channel"),
                plural(samples, "sample")
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_column_names() {
        for n in [
            "t", "T", "time", "Time", "time_s", "TIME_S", "time [s]", "Time (s)", "t [s]", "t_s",
            "time/s", "time_sec", " time ",
        ] {
            assert!(csv::is_time_name(n), "{n}");
        }
        for n in ["a1", "ts", "timer", "t1", "times", "time_ms", ""] {
            assert!(!csv::is_time_name(n), "{n}");
        }
    }

    #[test]
    fn resolution_of_written_numbers() {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        assert!(close(csv::resolution("0.00001953"), 1e-8));
        assert!(close(csv::resolution("12"), 1.0));
        assert!(close(csv::resolution("1.5e-3"), 1e-4));
        assert!(close(csv::resolution("2.50E2"), 1.0));
        assert!(csv::resolution("1e-999").is_finite());
    }

    #[test]
    fn npy_header_dicts() {
        let d = npy::Dict::parse("{'descr': '<f8', 'fortran_order': False, 'shape': (3, 2), }")
            .unwrap();
        assert!(d.shape() == Some(vec![3, 2]));
        let d = npy::Dict::parse("{\"shape\":(5L,),'descr':'|u1','fortran_order':True}").unwrap();
        assert!(d.shape() == Some(vec![5]));
        for bad in [
            "",
            "{",
            "{'descr'",
            "{'descr': }",
            "{'shape': (3, x)}",
            "{'shape': (3,",
            "{'descr': [('a', '<f8')]}",
            "{'descr': '<f8' 'x'}",
        ] {
            assert!(npy::Dict::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn channels_of_unequal_length_are_refused() {
        let r = Recording {
            sample_rate: 10.0,
            channels: vec![vec![1.0, 2.0], vec![1.0]],
            names: vec!["a".into(), "b".into()],
            format: "csv",
            detail: String::new(),
        };
        assert_eq!(
            check_recording("r.csv", &r).unwrap_err().to_string(),
            "r.csv: channel `b` has 1 samples but channel `a` has 2: all channels must have \
             the same length"
        );
        let none = Recording {
            channels: Vec::new(),
            names: Vec::new(),
            ..r
        };
        assert_eq!(
            check_recording("r.csv", &none).unwrap_err().to_string(),
            "r.csv: the recording holds no samples: no channels"
        );
    }

    #[test]
    fn a_hound_wav_header_is_walked() {
        let spec = hound::WavSpec {
            channels: 3,
            sample_rate: 8000,
            bits_per_sample: 24,
            sample_format: hound::SampleFormat::Int,
        };
        let mut cur = std::io::Cursor::new(Vec::new());
        let mut w = hound::WavWriter::new(&mut cur, spec).unwrap();
        for k in 0..6 {
            w.write_sample(k).unwrap();
        }
        w.finalize().unwrap();
        let r = read_recording_bytes(cur.get_ref(), "x.wav", Format::Wav, None).unwrap();
        assert_eq!(
            r.detail,
            "WAV PCM 24-bit (WAVE_FORMAT_EXTENSIBLE), 3 channels"
        );
    }
}
