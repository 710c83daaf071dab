//! Reading measured recordings: WAV, CSV and npy round trips, every refusal by its message,
//! and no panic on truncated or corrupted files.

use std::fs;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use epicycle_core::simulate::Simulation;
use epicycle_io::output::signals::{write_signal_csv, write_wav_f32};
use epicycle_io::output::Provenance;
use epicycle_io::recording::{
    read_recording, read_recording_bytes, Format, Recording, RecordingError, MAX_RECORDING_BYTES,
};

/// A fresh directory under the system's temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> TempDir {
        static N: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!(
            "epicycle-recording-{}-{nanos}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let p = self.0.join(name);
        fs::write(&p, bytes).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn read_file(dir: &TempDir, name: &str, bytes: &[u8], fs: Option<f64>) -> Recording {
    let p = dir.write(name, bytes);
    read_recording(&p, fs).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn err_bytes(bytes: &[u8], name: &str, format: Format, fs: Option<f64>) -> String {
    match read_recording_bytes(bytes, name, format, fs) {
        Ok(r) => panic!("{name} read, but should not have: {r:?}"),
        Err(e) => e.to_string(),
    }
}

fn csv(text: &str, fs: Option<f64>) -> Result<Recording, RecordingError> {
    read_recording_bytes(text.as_bytes(), "signal.csv", Format::Csv, fs)
}

fn csv_err(text: &str, fs: Option<f64>) -> String {
    err_bytes(text.as_bytes(), "signal.csv", Format::Csv, fs)
}

fn assert_contains(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "`{p}` not in the message: {msg}");
    }
}

// ---------------------------------------------------------------------------------------
// WAV

fn hound_wav<S: hound::Sample + Copy>(spec: hound::WavSpec, samples: &[S]) -> Vec<u8> {
    let mut cur = Cursor::new(Vec::new());
    let mut w = hound::WavWriter::new(&mut cur, spec).unwrap();
    for &s in samples {
        w.write_sample(s).unwrap();
    }
    w.finalize().unwrap();
    cur.into_inner()
}

/// Interleaved test values of `bits`-bit integers: both extremes, zero, and a spread.
fn int_samples(bits: u16, channels: u16, frames: usize) -> Vec<i32> {
    let max = (1i64 << (bits - 1)) - 1;
    let min = -(1i64 << (bits - 1));
    let n = frames * usize::from(channels);
    (0..n)
        .map(|k| match k {
            0 => min,
            1 => max,
            2 => 0,
            _ => {
                let x = (k as i64 * 7919) % (max - min + 1);
                min + x
            }
        })
        .map(|v| i32::try_from(v).unwrap())
        .collect()
}

#[test]
fn wav_integer_round_trips_at_every_depth_and_channel_count() {
    let dir = TempDir::new();
    for bits in [8u16, 16, 24, 32] {
        for channels in [1u16, 3] {
            let spec = hound::WavSpec {
                channels,
                sample_rate: 48_000,
                bits_per_sample: bits,
                sample_format: hound::SampleFormat::Int,
            };
            let frames = 11;
            let s = int_samples(bits, channels, frames);
            let r = read_file(&dir, "x.WAV", &hound_wav(spec, &s), None);
            let scale = 2f64.powi(i32::from(bits) - 1);
            assert_eq!(r.sample_rate, 48_000.0);
            assert_eq!(r.format, "wav");
            assert_eq!(r.channels.len(), usize::from(channels));
            assert!(
                r.detail.starts_with(&format!("WAV PCM {bits}-bit")),
                "{}",
                r.detail
            );
            let noun = if channels == 1 { "channel" } else { "channels" };
            assert!(
                r.detail.ends_with(&format!(", {channels} {noun}")),
                "{}",
                r.detail
            );
            for (c, ch) in r.channels.iter().enumerate() {
                assert_eq!(ch.len(), frames);
                assert_eq!(r.names[c], format!("channel {}", c + 1));
                for (i, &v) in ch.iter().enumerate() {
                    let expect = f64::from(s[i * usize::from(channels) + c]) / scale;
                    assert_eq!(v, expect, "{bits}-bit, channel {c}, sample {i}");
                    assert!((-1.0..1.0).contains(&v));
                }
            }
            // The extremes map to -1 and to just below 1.
            assert_eq!(r.channels[0][0], -1.0);
            assert_eq!(r.channel("1").unwrap(), &r.channels[0][..]);
            assert_eq!(r.duration_s(), frames as f64 / 48_000.0);
        }
    }
}

#[test]
fn wav_float_32_round_trips_mono_and_three_channels() {
    let dir = TempDir::new();
    for channels in [1u16, 3] {
        let spec = hound::WavSpec {
            channels,
            sample_rate: 51_200,
            bits_per_sample: 32,
            sample_format: hound::SampleFormat::Float,
        };
        let s: Vec<f32> = (0..usize::from(channels) * 9)
            .map(|k| (k as f32 * 0.37).sin() * 1.7)
            .collect();
        let r = read_file(&dir, "f.wav", &hound_wav(spec, &s), Some(51_200.0));
        assert_eq!(r.sample_rate, 51_200.0);
        assert!(
            r.detail.starts_with("WAV IEEE float 32-bit"),
            "{}",
            r.detail
        );
        for (c, ch) in r.channels.iter().enumerate() {
            for (i, &v) in ch.iter().enumerate() {
                assert_eq!(v, f64::from(s[i * usize::from(channels) + c]));
            }
        }
    }
}

/// A 64-bit float WAV by hand: plain (format 3) or WAVE_FORMAT_EXTENSIBLE.
fn f64_wav(channels: u16, rate: u32, values: &[f64], extensible: bool) -> Vec<u8> {
    let block = channels * 8;
    let mut fmt = Vec::new();
    fmt.extend_from_slice(&(if extensible { 0xFFFEu16 } else { 3 }).to_le_bytes());
    fmt.extend_from_slice(&channels.to_le_bytes());
    fmt.extend_from_slice(&rate.to_le_bytes());
    fmt.extend_from_slice(&(rate * u32::from(block)).to_le_bytes());
    fmt.extend_from_slice(&block.to_le_bytes());
    fmt.extend_from_slice(&64u16.to_le_bytes());
    if extensible {
        fmt.extend_from_slice(&22u16.to_le_bytes());
        fmt.extend_from_slice(&64u16.to_le_bytes());
        fmt.extend_from_slice(&0u32.to_le_bytes());
        fmt.extend_from_slice(&[
            0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x10, 0x00, 0x80, 0x00, 0x00, 0xAA, 0x00, 0x38,
            0x9B, 0x71,
        ]);
    }
    let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut b = Vec::new();
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&(4 + 8 + fmt.len() as u32 + 8 + data.len() as u32).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&(fmt.len() as u32).to_le_bytes());
    b.extend_from_slice(&fmt);
    b.extend_from_slice(b"data");
    b.extend_from_slice(&(data.len() as u32).to_le_bytes());
    b.extend_from_slice(&data);
    b
}

#[test]
fn wav_float_64_plain_and_extensible_read_exactly() {
    let v = [0.1, -0.25, 1e-300, 3.5, -7.0, 0.0];
    for extensible in [false, true] {
        let b = f64_wav(2, 1000, &v, extensible);
        let r = read_recording_bytes(&b, "d.wav", Format::Wav, None).unwrap();
        assert_eq!(
            r.channels,
            vec![vec![0.1, 1e-300, -7.0], vec![-0.25, 3.5, 0.0]]
        );
        assert_eq!(r.sample_rate, 1000.0);
        assert!(
            r.detail.starts_with("WAV IEEE float 64-bit"),
            "{}",
            r.detail
        );
        assert_eq!(r.detail.contains("EXTENSIBLE"), extensible);
    }
    // Cut short in its data: refused, and said so.
    let b = f64_wav(1, 1000, &v, false);
    let msg = err_bytes(&b[..b.len() - 3], "d.wav", Format::Wav, None);
    assert_contains(&msg, &["d.wav", "48 bytes", "45", "truncated"]);
}

#[test]
fn epicycles_own_wav_reads_back() {
    let fs = 25_600.0;
    let x: Vec<f64> = (0..500)
        .map(|i| 3.0 + 2.0 * (i as f64 * 0.05).sin() + 0.5 * (i as f64 * 0.31).cos())
        .collect();
    let mut b = Vec::new();
    let full_scale = write_wav_f32(&mut b, &x, fs).unwrap();
    let dir = TempDir::new();
    let r = read_file(&dir, "sim.wav", &b, None);
    assert_eq!(r.sample_rate, fs);
    assert_eq!(r.detail, "WAV IEEE float 32-bit, 1 channel");
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let ch = r.channel("channel 1").unwrap();
    assert_eq!(ch.len(), x.len());
    for (a, b) in ch.iter().zip(&x) {
        assert!((a * full_scale - (b - mean)).abs() < 1e-6 * full_scale);
    }
}

#[test]
fn wav_rate_given_must_agree_with_the_header() {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 8000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let b = hound_wav(spec, &[1i16, 2, 3]);
    assert!(read_recording_bytes(&b, "a.wav", Format::Wav, Some(8000.0)).is_ok());
    let msg = err_bytes(&b, "a.wav", Format::Wav, Some(48_000.0));
    assert_eq!(
        msg,
        "a.wav: the WAV header gives 8000 Hz but 48000 Hz was given"
    );
}

#[test]
fn wav_of_another_encoding_or_no_rate_is_refused() {
    // ADPCM (format 2).
    let mut b = f64_wav(1, 1000, &[0.0], false);
    b[20] = 2;
    let msg = err_bytes(&b, "c.wav", Format::Wav, None);
    assert_contains(&msg, &["c.wav", "not PCM integer or IEEE float", "0x0002"]);
    // A header rate of 0 Hz (hound's writer will not write one: patched in).
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 8000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut b = hound_wav(spec, &[1i16, 2]);
    assert_eq!(&b[12..20], b"fmt \x10\0\0\0");
    b[24..32].fill(0);
    let msg = err_bytes(&b, "z.wav", Format::Wav, None);
    assert_eq!(
        msg,
        "z.wav: the sample rate 0 Hz (WAV header) is not positive and finite"
    );
    // No samples.
    let b = hound_wav::<i16>(spec, &[]);
    assert_eq!(
        err_bytes(&b, "e.wav", Format::Wav, None),
        "e.wav: the recording holds no samples"
    );
    // Not a WAV at all.
    let msg = err_bytes(b"hello, world", "h.wav", Format::Wav, None);
    assert_contains(&msg, &["h.wav", "RIFF"]);
}

#[test]
fn wav_with_a_non_finite_sample_names_it() {
    let b = f64_wav(1, 1000, &[0.0, 1.0, f64::NAN], false);
    assert_eq!(
        err_bytes(&b, "n.wav", Format::Wav, None),
        "n.wav: channel `channel 1` sample 2 (counting from 0) is NaN, not a finite number"
    );
}

// ---------------------------------------------------------------------------------------
// CSV

#[test]
fn csv_with_a_header_and_a_time_column() {
    let r = csv("t,a1,a2\n0,1,2\n0.001,3,4\n0.002,5,-6e-3\n", None).unwrap();
    assert!((r.sample_rate - 1000.0).abs() < 1e-9);
    assert_eq!(r.names, ["a1", "a2"]);
    assert_eq!(r.channels, vec![vec![1.0, 3.0, 5.0], vec![2.0, 4.0, -6e-3]]);
    assert_eq!(r.format, "csv");
    assert_eq!(r.detail, "CSV, time column `t`, 2 channels");
    assert_eq!(r.channel("a2").unwrap(), [2.0, 4.0, -6e-3]);
    assert_eq!(r.channel("A1").unwrap(), [1.0, 3.0, 5.0]);
    assert_eq!(r.channel("2").unwrap(), [2.0, 4.0, -6e-3]);
    assert!((r.duration_s() - 0.003).abs() < 1e-12);
    // The time column anywhere, named in other ways.
    for name in ["time", "Time [s]", "TIME_S", "t (s)", "\"time\""] {
        let r = csv(&format!("x,{name}\n1,0\n2,0.5\n"), None).unwrap();
        assert_eq!(r.sample_rate, 2.0, "{name}");
        assert_eq!(r.names, ["x"]);
    }
}

#[test]
fn csv_without_a_header() {
    // No rate: the first column is the time.
    let r = csv("0.0,1,2\n0.5,3,4\n", None).unwrap();
    assert_eq!(r.sample_rate, 2.0);
    assert_eq!(r.names, ["channel 1", "channel 2"]);
    assert_eq!(r.channels, vec![vec![1.0, 3.0], vec![2.0, 4.0]]);
    // A rate: every column is a channel.
    let r = csv("0.0,1,2\n0.5,3,4\n", Some(100.0)).unwrap();
    assert_eq!(r.sample_rate, 100.0);
    assert_eq!(r.names, ["channel 1", "channel 2", "channel 3"]);
    assert_eq!(r.detail, "CSV, no time column, rate given, 3 channels");
    // One column and a rate.
    let r = csv("1\n2\n3\n", Some(10.0)).unwrap();
    assert_eq!(r.channels, vec![vec![1.0, 2.0, 3.0]]);
}

#[test]
fn csv_with_a_header_and_a_rate() {
    let r = csv("a,b\n1,2\n3,4\n", Some(51_200.0)).unwrap();
    assert_eq!(r.sample_rate, 51_200.0);
    assert_eq!(r.names, ["a", "b"]);
    // A rate given that fits the time column: the given one (exact) is the rate.
    let r = csv("t,a\n0,1\n0.00001953,2\n0.00003906,3\n", Some(51_200.0)).unwrap();
    assert_eq!(r.sample_rate, 51_200.0);
    assert_eq!(
        r.detail,
        "CSV, time column `t`, rate given and consistent, 1 channel"
    );
    // One that does not fit.
    assert_eq!(
        csv_err("t,a\n0,1\n0.001,2\n0.002,3\n", Some(2000.0)),
        "signal.csv: the time column `t` gives 1000 Hz but 2000 Hz was given"
    );
}

#[test]
fn csv_comments_blank_lines_and_other_separators() {
    let text = "# epicycle 0.1.0 simulated signal; gearbox: x\n\n  # another\ntime;a\n# mid\n0;1.5\n\n0.25;2.5\r\n";
    let r = csv(text, None).unwrap();
    assert_eq!(r.sample_rate, 4.0);
    assert_eq!(r.channels, vec![vec![1.5, 2.5]]);
    assert_eq!(
        r.detail,
        "CSV, semicolon-separated, time column `time`, 1 channel"
    );
    let r = csv("t\ta\tb\n0\t1\t2\n1\t3\t4\n", None).unwrap();
    assert_eq!(r.names, ["a", "b"]);
    assert_eq!(r.sample_rate, 1.0);
    // A byte-order mark before the header.
    let r = csv("\u{feff}t,a\n0,1\n1,2\n", None).unwrap();
    assert_eq!(r.names, ["a"]);
}

fn simulation(fs: f64, n: usize) -> Simulation {
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let wave = |a: f64, f: f64| -> Vec<f64> {
        t.iter()
            .map(|&t| a * (std::f64::consts::TAU * f * t).sin() + 0.1 * a)
            .collect()
    };
    Simulation {
        model: "torsional".into(),
        sample_rate: fs,
        time_s: t.clone(),
        sun_rpm: vec![1500.0; n],
        sun_revolutions: t.iter().map(|t| 25.0 * t).collect(),
        acceleration: wave(3.2, 611.0),
        acceleration_clean: wave(3.0, 611.0),
        extra_sensors: vec![wave(1.5, 97.0)],
        ring_mesh_force: vec![wave(1200.0, 611.0), wave(1100.0, 611.0)],
        coordinates: None,
        coordinate_names: Vec::new(),
        impacts_s: Vec::new(),
        step_s: 1.0 / fs,
        highest_natural_hz: 5000.0,
        static_sun_mesh_deflection_m: 1e-5,
        separation: Vec::new(),
        bearing_contact: Vec::new(),
    }
}

#[test]
fn epicycles_own_signal_csv_reads_back() {
    let p = Provenance {
        gearbox: "test box".into(),
        source: "built-in".into(),
        model: "torsional".into(),
        model_description: "torsional".into(),
    };
    let dir = TempDir::new();
    // 51.2 kHz: the 8 decimals of the times round each step by up to 0.01 µs in 19.53.
    for (fs, n) in [(51_200.0, 3000), (10_000.0, 500), (44_100.0, 1000)] {
        let sim = simulation(fs, n);
        let mut b = Vec::new();
        write_signal_csv(&mut b, &p, &sim, "snr 20 dB").unwrap();
        let r = read_file(&dir, "signal.csv", &b, None);
        assert!(
            (r.sample_rate - fs).abs() < 1e-6 * fs,
            "{} for {fs}",
            r.sample_rate
        );
        assert_eq!(
            r.names,
            [
                "sun_rpm",
                "sun_revolutions",
                "acceleration_m_per_s2",
                "acceleration_clean_m_per_s2",
                "ring_mesh_force_planet_1_N",
                "ring_mesh_force_planet_2_N",
                "acceleration_sensor_2_m_per_s2",
            ]
        );
        assert_eq!(r.detail, "CSV, time column `time_s`, 7 channels");
        let close = |got: &[f64], want: &[f64]| {
            assert_eq!(got.len(), want.len());
            for (a, b) in got.iter().zip(want) {
                assert!((a - b).abs() <= 1e-6 * b.abs().max(1e-30), "{a} vs {b}");
            }
        };
        close(
            r.channel("acceleration_m_per_s2").unwrap(),
            &sim.acceleration,
        );
        close(
            r.channel("ring_mesh_force_planet_2_N").unwrap(),
            &sim.ring_mesh_force[1],
        );
        close(r.channel("7").unwrap(), &sim.extra_sensors[0]);
        // The rate given as well: it fits, and is taken.
        let r = read_recording(&dir.0.join("signal.csv"), Some(fs)).unwrap();
        assert_eq!(r.sample_rate, fs);
    }
}

#[test]
fn csv_errors_name_the_line_column_and_text() {
    assert_eq!(
        csv_err("t,a1\n0,1\n0.001,abc\n", None),
        "signal.csv line 3, column `a1`: `abc` is not a number"
    );
    // Comment lines count in the line numbers; an empty cell is shown as such.
    assert_eq!(
        csv_err("# x\n# y\nt,a1,a2\n0,1,2\n0.001,,4\n", None),
        "signal.csv line 5, column `a1`: `` is not a number"
    );
    // A headerless file names the column by number.
    assert_eq!(
        csv_err("0,1\n1,2,3\n", None),
        "signal.csv line 2: 3 cells where the first line has 2 (comma-separated)"
    );
    assert_eq!(
        csv_err("0,1\n1,x\n", None),
        "signal.csv line 2, column `column 2`: `x` is not a number"
    );
    assert_eq!(
        csv_err("t,a\n0,1\n1\n", None),
        "signal.csv line 3: 1 cell where the header has 2 (comma-separated)"
    );
}

#[test]
fn csv_time_steps_must_be_uniform_and_increasing() {
    let msg = csv_err("t,a\n0,1\n0.001,1\n0.0021,1\n0.003,1\n", None);
    assert_contains(
        &msg,
        &[
            "signal.csv line 4:",
            "time `t` steps from 0.001 s to 0.0021 s",
            "mean step is 0.001 s",
            "uniform to within 1e-6",
        ],
    );
    let msg = csv_err("t,a\n0.003,1\n0.002,1\n0.001,1\n", None);
    assert_contains(&msg, &["signal.csv line 4:", "times must increase"]);
    let msg = csv_err("t,a\n0,1\n0,1\n", None);
    assert_contains(&msg, &["line 3", "times must increase"]);
    // A step off by 2e-6 relative, where the times are written to 1e-12: refused.
    let msg = csv_err(
        "t,a\n0,1\n1.000000000000,1\n2.000002000000,1\n3.000000000000,1\n",
        None,
    );
    assert_contains(&msg, &["line 4:", "steps from 1 s to 2.000002 s"]);
    // Off by 5e-7 relative: accepted.
    assert!(csv("t,a\n0,1\n1.0000005,1\n2,1\n", None).is_ok());
    let msg = csv_err("t,a\n0,1\nnan,1\n", None);
    assert_contains(&msg, &["signal.csv line 3:", "time `t` is NaN", "finite"]);
    assert_eq!(
        csv_err("t,a\n0,1\n", None),
        "signal.csv: one row only: the time column `t` needs two to give a sample rate"
    );
}

#[test]
fn csv_refusals_without_rate_samples_or_channels() {
    let msg = csv_err("a,b\n1,2\n3,4\n", None);
    assert_contains(
        &msg,
        &[
            "signal.csv: no time column",
            "`time_s`",
            "no sample rate given",
        ],
    );
    assert_eq!(
        csv_err("t\n0\n1\n", None),
        "signal.csv: the recording holds no samples: no channel columns besides the time column `t`"
    );
    assert_eq!(
        csv_err("0\n1\n", None),
        "signal.csv: the recording holds no samples: no channel columns besides the time column `column 1`"
    );
    assert_eq!(
        csv_err("# only a comment\n\n", None),
        "signal.csv: the recording holds no samples: no lines but comments and blank ones"
    );
    assert_eq!(csv_err("", Some(10.0)), csv_err("\n", Some(10.0)));
    assert_eq!(
        csv_err("a,b\n", Some(10.0)),
        "signal.csv: the recording holds no samples"
    );
    assert_eq!(
        csv_err("t,a\n0,1\n1,inf\n2,3\n", None),
        "signal.csv: channel `a` sample 1 (counting from 0) is inf, not a finite number"
    );
    let wide = format!("# wide\n{}\n", vec!["1"; 70_000].join(","));
    assert_eq!(
        csv_err(&wide, Some(1.0)),
        "signal.csv line 2: 70000 columns: a recording may have at most 65535 channels and a \
         time column"
    );
    let msg = err_bytes(b"t,a\n0,1\n1,\xff\n", "signal.csv", Format::Csv, None);
    assert_contains(&msg, &["signal.csv line 3:", "not UTF-8"]);
}

// ---------------------------------------------------------------------------------------
// npy

/// An npy file by hand: magic, version, header length, the dict padded to a multiple of
/// 64 bytes with spaces and a newline, then the data.
fn npy(major: u8, descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
    let dict = format!(
        "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}",
        if fortran { "True" } else { "False" }
    );
    let pre = if major == 1 { 10 } else { 12 };
    let mut header = dict.into_bytes();
    while (pre + header.len() + 1) % 64 != 0 {
        header.push(b' ');
    }
    header.push(b'\n');
    let mut b = b"\x93NUMPY".to_vec();
    b.push(major);
    b.push(0);
    if major == 1 {
        b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    } else {
        b.extend_from_slice(&(header.len() as u32).to_le_bytes());
    }
    b.extend_from_slice(&header);
    b.extend_from_slice(data);
    b
}

fn npy_read(b: &[u8], fs: Option<f64>) -> Result<Recording, RecordingError> {
    read_recording_bytes(b, "a.npy", Format::Npy, fs)
}

#[test]
fn npy_f8_one_channel() {
    let v = [0.5f64, -1.25, 3e-7, 42.0];
    let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    let dir = TempDir::new();
    let r = read_file(
        &dir,
        "a.NPY",
        &npy(1, "<f8", false, "(4,)", &data),
        Some(1000.0),
    );
    assert_eq!(r.channels, vec![v.to_vec()]);
    assert_eq!(r.names, ["channel 1"]);
    assert_eq!(r.sample_rate, 1000.0);
    assert_eq!(r.format, "npy");
    assert_eq!(
        r.detail,
        "npy 1.0 `<f8`, shape (4,): 1 channel of 4 samples"
    );
}

#[test]
fn npy_f4_three_channels_c_and_fortran_order() {
    // (samples, channels) = (4, 3); element [i][c] = i + c / 10.
    let at = |i: usize, c: usize| i as f32 + c as f32 / 10.0;
    let c_order: Vec<u8> = (0..4)
        .flat_map(|i| (0..3).map(move |c| at(i, c)))
        .flat_map(f32::to_le_bytes)
        .collect();
    let f_order: Vec<u8> = (0..3)
        .flat_map(|c| (0..4).map(move |i| at(i, c)))
        .flat_map(f32::to_le_bytes)
        .collect();
    for (fortran, data) in [(false, c_order), (true, f_order)] {
        let r = npy_read(&npy(1, "<f4", fortran, "(4, 3)", &data), Some(10.0)).unwrap();
        assert_eq!(r.channels.len(), 3);
        for (c, ch) in r.channels.iter().enumerate() {
            let want: Vec<f64> = (0..4).map(|i| f64::from(at(i, c))).collect();
            assert_eq!(ch, &want, "fortran {fortran}");
        }
        assert_eq!(r.names, ["channel 1", "channel 2", "channel 3"]);
        assert_eq!(r.detail.contains("Fortran"), fortran);
    }
}

#[test]
fn npy_integers_versions_and_byte_orders() {
    let v = [i16::MIN, -1, 0, 7, i16::MAX];
    let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    let r = npy_read(&npy(1, "<i2", false, "(5,)", &data), Some(8.0)).unwrap();
    assert_eq!(
        r.channels,
        vec![v.iter().map(|&x| f64::from(x)).collect::<Vec<_>>()]
    );

    // Versions 2.0 and 3.0: a 4-byte header length.
    let d: Vec<u8> = [1.5f64, 2.5].iter().flat_map(|x| x.to_le_bytes()).collect();
    for major in [2, 3] {
        let r = npy_read(&npy(major, "<f8", false, "(2,)", &d), Some(8.0)).unwrap();
        assert_eq!(r.channels, vec![vec![1.5, 2.5]]);
        assert!(r.detail.starts_with(&format!("npy {major}.0")));
    }
    // Big-endian.
    let d: Vec<u8> = [1.5f64, -2.5]
        .iter()
        .flat_map(|x| x.to_be_bytes())
        .collect();
    let r = npy_read(&npy(1, ">f8", false, "(2,)", &d), Some(8.0)).unwrap();
    assert_eq!(r.channels, vec![vec![1.5, -2.5]]);
    let d: Vec<u8> = [-3i32, 70_000]
        .iter()
        .flat_map(|x| x.to_be_bytes())
        .collect();
    let r = npy_read(&npy(1, ">i4", false, "(2, 1)", &d), Some(8.0)).unwrap();
    assert_eq!(r.channels, vec![vec![-3.0, 70_000.0]]);
    // The other integer types.
    let r = npy_read(&npy(1, "|u1", false, "(3,)", &[0, 128, 255]), Some(8.0)).unwrap();
    assert_eq!(r.channels, vec![vec![0.0, 128.0, 255.0]]);
    let d: Vec<u8> = [0u16, 65_535]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let r = npy_read(&npy(1, "<u2", false, "(2,)", &d), Some(8.0)).unwrap();
    assert_eq!(r.channels, vec![vec![0.0, 65_535.0]]);
    let d: Vec<u8> = [i64::MIN, 5].iter().flat_map(|x| x.to_le_bytes()).collect();
    let r = npy_read(&npy(1, "<i8", false, "(2,)", &d), Some(8.0)).unwrap();
    assert_eq!(r.channels, vec![vec![-9.223372036854776e18, 5.0]]);
    let d: Vec<u8> = [-1i32, 2].iter().flat_map(|x| x.to_le_bytes()).collect();
    let r = npy_read(&npy(1, "<i4", false, "(2,)", &d), Some(8.0)).unwrap();
    assert_eq!(r.channels, vec![vec![-1.0, 2.0]]);
}

#[test]
fn npy_refusals_name_the_field_and_value() {
    let d: Vec<u8> = [1.0f64, 2.0].iter().flat_map(|x| x.to_le_bytes()).collect();
    let good = npy(1, "<f8", false, "(2,)", &d);
    assert_eq!(
        npy_read(&good, None).unwrap_err().to_string(),
        "a.npy: an npy file carries no sample rate: it must be given"
    );
    let msg = npy_read(&npy(1, "<c16", false, "(1,)", &[0; 16]), Some(1.0))
        .unwrap_err()
        .to_string();
    assert_contains(&msg, &["a.npy: dtype `<c16`", "f8, f4", "are read"]);
    let msg = npy_read(&npy(1, "|f8", false, "(2,)", &d), Some(1.0))
        .unwrap_err()
        .to_string();
    assert_contains(&msg, &["dtype `|f8`"]);
    let msg = npy_read(&npy(1, "<f8", false, "(1, 1, 2)", &d), Some(1.0))
        .unwrap_err()
        .to_string();
    assert_contains(&msg, &["shape (1, 1, 2)", "1-D", "2-D"]);
    let msg = npy_read(&npy(1, "<f8", false, "()", &d[..8]), Some(1.0))
        .unwrap_err()
        .to_string();
    assert_contains(&msg, &["shape ()"]);
    assert_eq!(
        npy_read(&npy(1, "<f8", false, "(3,)", &d), Some(1.0))
            .unwrap_err()
            .to_string(),
        "a.npy: shape (3,) of `<f8` needs 24 bytes of data but the file has 16: truncated"
    );
    assert_eq!(
        npy_read(&npy(1, "<f8", false, "(1,)", &d), Some(1.0))
            .unwrap_err()
            .to_string(),
        "a.npy: shape (1,) of `<f8` needs 8 bytes of data but the file has 16"
    );
    assert_eq!(
        npy_read(&npy(1, "<f8", false, "(0,)", &[]), Some(1.0))
            .unwrap_err()
            .to_string(),
        "a.npy: the recording holds no samples: shape (0,)"
    );
    assert_eq!(
        npy_read(&npy(1, "<f8", false, "(5, 0)", &[]), Some(1.0))
            .unwrap_err()
            .to_string(),
        "a.npy: the recording holds no samples: shape (5, 0)"
    );
    let msg = npy_read(
        &npy(1, "<f8", false, "(18446744073709551615, 3)", &d),
        Some(1.0),
    )
    .unwrap_err()
    .to_string();
    assert_contains(&msg, &["shape (18446744073709551615, 3)"]);
    let msg = npy_read(&npy(1, "|u1", false, "(1, 70000)", &[0; 70_000]), Some(1.0))
        .unwrap_err()
        .to_string();
    assert_contains(
        &msg,
        &[
            "shape (1, 70000)",
            "70000 channels",
            "65535",
            "(samples, channels)",
        ],
    );
    let mut v4 = good.clone();
    v4[6] = 4;
    assert_eq!(
        npy_read(&v4, Some(1.0)).unwrap_err().to_string(),
        "a.npy: npy version 4.0: versions 1.0, 2.0 and 3.0 are read"
    );
    let msg = npy_read(b"PK\x03\x04 a zip file", Some(1.0))
        .unwrap_err()
        .to_string();
    assert_contains(&msg, &["a.npy: no npy magic", "not an npy file"]);
    let msg = npy_read(
        &npy(1, "<f8", false, "(2,)", &d).replacen(b"False", b"Nope!"),
        Some(1.0),
    )
    .unwrap_err()
    .to_string();
    assert_contains(&msg, &["a.npy: header:", "`N`"]);
    let nan: Vec<u8> = [1.0f64, f64::INFINITY]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    assert_eq!(
        npy_read(&npy(1, "<f8", false, "(2,)", &nan), Some(1.0))
            .unwrap_err()
            .to_string(),
        "a.npy: channel `channel 1` sample 1 (counting from 0) is inf, not a finite number"
    );
}

trait ReplaceBytes {
    fn replacen(&self, from: &[u8], to: &[u8]) -> Vec<u8>;
}

impl ReplaceBytes for Vec<u8> {
    fn replacen(&self, from: &[u8], to: &[u8]) -> Vec<u8> {
        let at = self.windows(from.len()).position(|w| w == from).unwrap();
        let mut out = self[..at].to_vec();
        out.extend_from_slice(to);
        out.extend_from_slice(&self[at + from.len()..]);
        out
    }
}

// ---------------------------------------------------------------------------------------
// Files, rates, channels

#[test]
fn the_extension_chooses_the_format() {
    let dir = TempDir::new();
    let p = dir.write("x.mat", b"whatever");
    assert_eq!(
        read_recording(&p, None).unwrap_err().to_string(),
        format!(
            "{}: unknown extension `.mat`; the accepted extensions are .wav, .csv, .txt and .npy (in any case)",
            p.display()
        )
    );
    let p = dir.write("noext", b"whatever");
    let msg = read_recording(&p, None).unwrap_err().to_string();
    assert_contains(&msg, &["noext: no extension", ".wav, .csv, .txt and .npy"]);
    let r = read_file(&dir, "x.TXT", b"t,a\n0,1\n1,2\n", None);
    assert_eq!(r.format, "csv");
    assert_eq!(Format::from_path(Path::new("a.Wav")).unwrap(), Format::Wav);
    assert_eq!(Format::from_path(Path::new("a.npy")).unwrap(), Format::Npy);
}

#[test]
fn only_regular_files_are_read() {
    let dir = TempDir::new();
    let d = dir.0.join("folder.csv");
    fs::create_dir(&d).unwrap();
    assert_eq!(
        read_recording(&d, None).unwrap_err().to_string(),
        format!("{}: is a directory, not a regular file", d.display())
    );
    let missing = dir.0.join("missing.wav");
    let msg = read_recording(&missing, None).unwrap_err().to_string();
    assert!(
        msg.starts_with(&format!("{}: ", missing.display())),
        "{msg}"
    );
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = TempDir::new();
    let f = dir.0.join("pipe.csv");
    let made = std::process::Command::new("mkfifo").arg(&f).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("no mkfifo here: skipped");
        return;
    }
    // Opening a FIFO with no writer would block: the metadata check comes first.
    assert_eq!(
        read_recording(&f, Some(10.0)).unwrap_err().to_string(),
        format!(
            "{}: is a FIFO (named pipe), not a regular file",
            f.display()
        )
    );
}

#[test]
fn a_file_over_2_gib_is_refused_before_reading() {
    let dir = TempDir::new();
    let p = dir.0.join("huge.csv");
    // Sparse: no disk is used.
    let f = fs::File::create(&p).unwrap();
    f.set_len(MAX_RECORDING_BYTES + 1).unwrap();
    drop(f);
    assert_eq!(
        read_recording(&p, Some(10.0)).unwrap_err().to_string(),
        format!(
            "{}: 2147483649 bytes is more than the 2147483648 bytes (2 GiB) a recording may have",
            p.display()
        )
    );
    // Exactly at the limit is not refused for its size (it is then read as CSV and
    // found to be NUL bytes), but that reads 2 GiB: not done here.
}

#[test]
fn a_sample_rate_given_must_be_positive_and_finite() {
    for (fs, shown) in [
        (0.0, "0"),
        (-51_200.0, "-51200"),
        (f64::NAN, "NaN"),
        (f64::INFINITY, "inf"),
    ] {
        for format in [Format::Csv, Format::Npy, Format::Wav] {
            let msg = err_bytes(b"a\n1\n", "r.x", format, Some(fs));
            assert_eq!(
                msg,
                format!("r.x: the sample rate {shown} Hz (given) is not positive and finite")
            );
        }
    }
    // A time column that gives an infinite rate (a step too small for an f64).
    let msg = csv_err("t,a\n0,1\n1e-320,2\n", None);
    assert_contains(&msg, &["time column `t`", "not positive and finite"]);
}

#[test]
fn channel_lookup_errors_list_the_channels() {
    let r = csv("t,acc,force\n0,1,2\n1,3,4\n", None).unwrap();
    for spec in ["3", "0", "nope", "-1", ""] {
        assert_eq!(
            r.channel(spec).unwrap_err().to_string(),
            format!(
                "no channel `{spec}` in the recording: give an index counting from 1 or a name; \
                 the channels are 1 `acc`, 2 `force`"
            )
        );
    }
    assert_eq!(r.channel(" 2 ").unwrap(), [2.0, 4.0]);
    // Many channels: the list is cut.
    let header: Vec<String> = (0..30).map(|i| format!("c{i}")).collect();
    let row = vec!["1"; 30].join(",");
    let r = csv(&format!("{}\n{row}\n", header.join(",")), Some(1.0)).unwrap();
    let msg = r.channel("x").unwrap_err().to_string();
    assert_contains(&msg, &["1 `c0`", "20 `c19`", "and 10 more"]);
    assert!(!msg.contains("c20"));
}

// ---------------------------------------------------------------------------------------
// Damaged files: an error, never a panic

/// Reads every prefix of `good` and `good` with each byte replaced by a few values: none
/// may panic; prefixes shorter than the file must fail when `prefixes_fail`.
fn survives_damage(good: &[u8], format: Format, fs: Option<f64>, prefixes_fail: bool) {
    assert!(read_recording_bytes(good, "good", format, fs).is_ok());
    for n in 0..good.len() {
        let r = read_recording_bytes(&good[..n], "cut", format, fs);
        if prefixes_fail {
            assert!(
                r.is_err(),
                "{format:?} cut to {n} of {} bytes read",
                good.len()
            );
        }
    }
    let mut b = good.to_vec();
    for i in 0..b.len() {
        let keep = b[i];
        for v in [0x00, 0xFF, 0x7F, 0x80, keep ^ 0x01, b'(', b',', b'\''] {
            b[i] = v;
            let _ = read_recording_bytes(&b, "flipped", format, fs);
        }
        b[i] = keep;
    }
    // Garbage of many lengths.
    let mut x = 0x2545_F491_4F6C_DD1Du64;
    for n in [0usize, 1, 4, 12, 44, 100, 1000] {
        let bytes: Vec<u8> = (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        assert!(
            read_recording_bytes(&bytes, "garbage", format, fs).is_err() || format == Format::Csv
        );
        // With the right magic in front too.
        let mut m = match format {
            Format::Wav => b"RIFF\x10\x00\x00\x00WAVEfmt ".to_vec(),
            Format::Npy => b"\x93NUMPY\x01\x00".to_vec(),
            Format::Csv => b"t,a\n".to_vec(),
        };
        m.extend_from_slice(&bytes);
        let _ = read_recording_bytes(&m, "garbage", format, fs);
    }
}

#[test]
fn damaged_wav_files_give_errors() {
    for (bits, fmt) in [
        (8, hound::SampleFormat::Int),
        (16, hound::SampleFormat::Int),
        (24, hound::SampleFormat::Int),
        (32, hound::SampleFormat::Float),
    ] {
        let spec = hound::WavSpec {
            channels: 3,
            sample_rate: 8000,
            bits_per_sample: bits,
            sample_format: fmt,
        };
        let b = if fmt == hound::SampleFormat::Float {
            hound_wav(spec, &[0.5f32; 6])
        } else {
            hound_wav(spec, &[1i32; 6])
        };
        survives_damage(&b, Format::Wav, None, true);
    }
    survives_damage(&f64_wav(2, 1000, &[0.5; 4], true), Format::Wav, None, true);
    survives_damage(&f64_wav(1, 1000, &[0.5; 3], false), Format::Wav, None, true);
    // A truncated data chunk says so.
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 8000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let b = hound_wav(spec, &[1i16; 10]);
    let msg = err_bytes(&b[..b.len() - 5], "t.wav", Format::Wav, None);
    assert_eq!(
        msg,
        "t.wav: the data chunk says 10 samples but the file ends after 7: truncated"
    );
}

#[test]
fn damaged_csv_files_give_errors_or_read() {
    let good = b"# c\nt,a,b\n0,1,2\n0.5,3,4\n1.0,5,6\n";
    survives_damage(good, Format::Csv, None, false);
    survives_damage(b"1;2\n3;4\n", Format::Csv, Some(2.0), false);
}

#[test]
fn damaged_npy_files_give_errors() {
    let d: Vec<u8> = (0..6).flat_map(|k| (k as f32).to_le_bytes()).collect();
    survives_damage(
        &npy(1, "<f4", false, "(3, 2)", &d),
        Format::Npy,
        Some(10.0),
        true,
    );
    let d: Vec<u8> = (0..3i16).flat_map(|k| k.to_be_bytes()).collect();
    survives_damage(
        &npy(2, ">i2", true, "(3,)", &d),
        Format::Npy,
        Some(10.0),
        true,
    );
}
