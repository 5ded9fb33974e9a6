//! The raw probe log writer (docs/FORMATS.md section 1), CSV or JSON Lines, one sample at a
//! time: the simulator streams into it, and serial acquisition writes every sample as it
//! arrives. Per sample it formats into one reused buffer (no allocation) and hands that
//! to the writer in one `write_all`; give it a buffered writer (e.g.
//! [`crate::io::output::AtomicFile`]) unless every sample must reach the file at once.
//!
//! Numbers are written with fixed decimals, enough to keep a simulated MEMS probe's
//! noise: `t_s` 4, `depth_m` 3, `frame_deg` 4, `gyro_dph` 4, `a*_g` 7, `temp_c` 2.
//!
//! It never writes what the reader rejects: a NaN or infinite value, time that does not
//! increase, or a sample without a value for a column the log has, is an
//! [`std::io::ErrorKind::InvalidInput`] error and nothing of that sample is written.

use crate::core::sample::Sample;
use crate::io::meta::Metadata;
use crate::units::{mps2_to_g, rps_to_dph};
use std::io::{self, Write};

/// The form of a log, shared with the reader. Written as: CSV, `#` metadata lines, a
/// header line, one comma-separated row per sample; JSON Lines, first `{"meta": {...}}`
/// with the metadata (values as strings, the `# gyrosurvey-log 1` kind line under
/// `"kind"`), then one object per sample with the CSV column names as keys.
pub use crate::io::log_reader::LogFormat;

/// Which optional columns a log carries (the required `t_s, gyro_dph, ax_g, ay_g, az_g`
/// always are).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogColumns {
    pub depth: bool,
    pub frame: bool,
    pub temp: bool,
}

impl LogColumns {
    /// Every optional column: `depth_m`, `frame_deg`, `temp_c`.
    pub fn all() -> Self {
        LogColumns {
            depth: true,
            frame: true,
            temp: true,
        }
    }

    /// The column names in the order written: `t_s, depth_m, frame_deg, gyro_dph, ax_g,
    /// ay_g, az_g, temp_c` less the optional ones left out.
    pub fn names(&self) -> Vec<&'static str> {
        let mut v = vec!["t_s"];
        if self.depth {
            v.push("depth_m");
        }
        if self.frame {
            v.push("frame_deg");
        }
        v.extend(["gyro_dph", "ax_g", "ay_g", "az_g"]);
        if self.temp {
            v.push("temp_c");
        }
        v
    }
}

/// Decimals per column (module doc).
const T_DECIMALS: u32 = 4;
const DEPTH_DECIMALS: u32 = 3;
const FRAME_DECIMALS: u32 = 4;
const GYRO_DECIMALS: u32 = 4;
const ACCEL_DECIMALS: u32 = 7;
const TEMP_DECIMALS: u32 = 2;

/// Streams samples into `W` as a raw log.
pub struct LogWriter<W: Write> {
    out: W,
    format: LogFormat,
    columns: LogColumns,
    names: Vec<&'static str>,
    buf: Vec<u8>,
    last_t_s: f64,
}

impl<W: Write> LogWriter<W> {
    /// Writes the metadata block and the header (CSV) or the `meta` object (JSON Lines).
    pub fn new(mut out: W, meta: &Metadata, columns: LogColumns, format: LogFormat) -> io::Result<Self> {
        let names = columns.names();
        match format {
            LogFormat::Csv => {
                meta.write_to(&mut out)?;
                writeln!(out, "{}", names.join(","))?;
            }
            LogFormat::JsonLines => {
                let mut m = serde_json::Map::new();
                if let Some(k) = &meta.kind {
                    m.insert("kind".into(), k.clone().into());
                }
                for (k, v) in &meta.entries {
                    m.insert(k.clone(), v.clone().into());
                }
                let line = serde_json::json!({ "meta": m });
                writeln!(out, "{line}")?;
            }
        }
        Ok(LogWriter {
            out,
            format,
            columns,
            names,
            buf: Vec::with_capacity(160),
            last_t_s: f64::NEG_INFINITY,
        })
    }

    /// Writes one sample (SI in, the log's units out).
    pub fn write(&mut self, s: &Sample) -> io::Result<()> {
        let need = |v: Option<f64>, name: &str| v.ok_or_else(|| invalid(format!("sample lacks `{name}`")));
        let mut values = [(0.0, 0); 8];
        let mut n = 0;
        let mut put = |x: f64, d: u32| {
            values[n] = (x, d);
            n += 1;
        };
        put(s.t_s, T_DECIMALS);
        if self.columns.depth {
            put(need(s.depth_m, "depth_m")?, DEPTH_DECIMALS);
        }
        if self.columns.frame {
            put(need(s.frame_rad, "frame_deg")?.to_degrees(), FRAME_DECIMALS);
        }
        put(rps_to_dph(s.gyro_rps), GYRO_DECIMALS);
        for a in s.accel_mps2.iter() {
            put(mps2_to_g(*a), ACCEL_DECIMALS);
        }
        if self.columns.temp {
            put(need(s.temp_c, "temp_c")?, TEMP_DECIMALS);
        }
        let values = &values[..n];
        if let Some(i) = values.iter().position(|(x, _)| !x.is_finite()) {
            return Err(invalid(format!(
                "`{}` is not finite at t_s = {}",
                self.names[i],
                crate::error::Short(s.t_s)
            )));
        }
        if s.t_s <= self.last_t_s {
            return Err(invalid(format!(
                "t_s = {} does not increase (previous {})",
                s.t_s, self.last_t_s
            )));
        }
        self.buf.clear();
        let json = self.format == LogFormat::JsonLines;
        if json {
            self.buf.push(b'{');
        }
        for (i, ((x, d), name)) in values.iter().zip(&self.names).enumerate() {
            if i > 0 {
                self.buf.push(b',');
            }
            if json {
                self.buf.push(b'"');
                self.buf.extend_from_slice(name.as_bytes());
                self.buf.extend_from_slice(b"\":");
            }
            crate::io::number::write_fixed_half_away(&mut self.buf, *x, *d as usize);
        }
        if json {
            self.buf.push(b'}');
        }
        self.buf.push(b'\n');
        self.out.write_all(&self.buf)?;
        self.last_t_s = s.t_s;
        Ok(())
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flushes and gives the writer back (e.g. to commit an `AtomicFile`).
    pub fn into_inner(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn sample(t_s: f64) -> Sample {
        Sample {
            t_s,
            depth_m: Some(250.0),
            frame_rad: Some(90f64.to_radians()),
            gyro_rps: crate::units::dph_to_rps(-5.468),
            accel_mps2: Vector3::new(1.2e-4, -4e-5, 0.99991).map(crate::units::g_to_mps2),
            temp_c: Some(31.2),
        }
    }

    fn meta() -> Metadata {
        let mut m = Metadata {
            kind: Some("gyrosurvey-log 1".into()),
            ..Default::default()
        };
        m.set("latitude_deg", "61.2");
        m
    }

    #[test]
    fn csv_rows_have_fixed_decimals() {
        let mut w = LogWriter::new(Vec::new(), &meta(), LogColumns::all(), LogFormat::Csv).unwrap();
        w.write(&sample(0.0)).unwrap();
        w.write(&sample(0.01)).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let want = "# gyrosurvey-log 1\n# latitude_deg = 61.2\n\
                    t_s,depth_m,frame_deg,gyro_dph,ax_g,ay_g,az_g,temp_c\n\
                    0.0000,250.000,90.0000,-5.4680,0.0001200,-0.0000400,0.9999100,31.20\n\
                    0.0100,250.000,90.0000,-5.4680,0.0001200,-0.0000400,0.9999100,31.20\n";
        assert_eq!(text, want);
    }

    #[test]
    fn json_lines_are_json_with_the_column_keys() {
        let cols = LogColumns {
            depth: false,
            frame: true,
            temp: false,
        };
        let mut w = LogWriter::new(Vec::new(), &meta(), cols, LogFormat::JsonLines).unwrap();
        w.write(&sample(1.5)).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(lines[0]["meta"]["kind"], "gyrosurvey-log 1");
        assert_eq!(lines[0]["meta"]["latitude_deg"], "61.2");
        let row = lines[1].as_object().unwrap();
        assert_eq!(row.keys().collect::<Vec<_>>().len(), 6);
        assert_eq!(row["t_s"].as_f64(), Some(1.5));
        assert_eq!(row["frame_deg"].as_f64(), Some(90.0));
        assert_eq!(row["az_g"].as_f64(), Some(0.99991));
        assert!(row.get("depth_m").is_none());
    }

    #[test]
    fn refuses_what_a_reader_would_reject() {
        let mut w = LogWriter::new(Vec::new(), &meta(), LogColumns::all(), LogFormat::Csv).unwrap();
        w.write(&sample(1.0)).unwrap();
        let kind = |r: io::Result<()>| r.unwrap_err().kind();
        assert_eq!(kind(w.write(&sample(1.0))), io::ErrorKind::InvalidInput);
        let nan = Sample {
            gyro_rps: f64::NAN,
            ..sample(2.0)
        };
        let e = w.write(&nan).unwrap_err().to_string();
        assert!(e.contains("gyro_dph"), "{e}");
        let no_depth = Sample {
            depth_m: None,
            ..sample(2.0)
        };
        assert!(w.write(&no_depth).unwrap_err().to_string().contains("depth_m"));
        // Nothing of the refused samples was written; the stream goes on.
        w.write(&sample(2.0)).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().count(), 5);
    }

    #[test]
    fn the_reader_reads_back_what_was_written() {
        use crate::core::simulate::{PointSimulator, PointSurveyPlan, StationPlan};
        use crate::io::log_reader::{LogReader, ReadOptions};
        let stations = [(100.0, 0.0, 0.0), (130.0, 20.0, 200.0)]
            .map(|(md_m, inc, azi): (f64, f64, f64)| StationPlan {
                md_m,
                inclination_rad: inc.to_radians(),
                azimuth_rad: azi.to_radians(),
                housing_toolface_rad: None,
            })
            .to_vec();
        let mut plan = PointSurveyPlan::new(stations, crate::core::earth::Site::at_latitude(1.0));
        plan.acquisition.sample_rate_hz = 10.0;
        plan.acquisition.tau_s = 3.0;
        for format in [LogFormat::Csv, LogFormat::JsonLines] {
            let mut w = LogWriter::new(Vec::new(), &meta(), LogColumns::all(), format).unwrap();
            let written: Vec<Sample> = PointSimulator::new(&plan).collect();
            for s in &written {
                w.write(s).unwrap();
            }
            let bytes = w.into_inner().unwrap();
            let mut r = LogReader::new(bytes.as_slice(), "mem", format, ReadOptions::default()).unwrap();
            assert_eq!(r.header().metadata.get("latitude_deg"), Some("61.2"), "{format:?}");
            let mut n = 0;
            while let Some(back) = r.next_sample().unwrap() {
                let s = &written[n];
                // Within half the last written digit of each column.
                assert!((back.t_s - s.t_s).abs() <= 0.5e-4 + 1e-12);
                assert!((back.depth_m.unwrap() - s.depth_m.unwrap()).abs() <= 0.5e-3 + 1e-9);
                let frame_deg = back.frame_rad.unwrap().to_degrees() - s.frame_rad.unwrap().to_degrees();
                assert!(frame_deg.abs() <= 0.5e-4 + 1e-9);
                assert!((rps_to_dph(back.gyro_rps) - rps_to_dph(s.gyro_rps)).abs() <= 0.5e-4 + 1e-9);
                let accel_g = (back.accel_mps2 - s.accel_mps2).map(mps2_to_g);
                assert!(accel_g.amax() <= 0.5e-7 + 1e-12);
                assert!((back.temp_c.unwrap() - s.temp_c.unwrap()).abs() <= 0.5e-2 + 1e-9);
                n += 1;
            }
            assert_eq!(n, written.len(), "{format:?}");
        }
    }
}
