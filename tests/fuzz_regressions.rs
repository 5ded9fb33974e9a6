//! Every crash, hang or broken promise the fuzz targets found (docs/FUZZING.md), as the
//! input libFuzzer reported (minimised), through the same harness, plus the behaviour the
//! fix restored checked directly on the parser.

use gyrosurvey::fuzzing;

/// The 1-based column an error names, if any.
fn column(e: &gyrosurvey::error::DataError) -> Option<usize> {
    e.location().column.as_ref().map(|(c, _)| *c)
}

/// calibration, 30-s run of 2026-12-13: the empty file's error named column 0 (serde_json
/// counts the start of a line as column 0; a location's columns are 1-based).
#[test]
fn calibration_crash_empty_file_names_column_0() {
    fuzzing::calibration(b"");
    let e = gyrosurvey::io::calibration::parse_calibration("", "a.cal.json").unwrap_err();
    assert_eq!((e.location().line, column(&e)), (Some(1), Some(1)), "{e}");
}

/// sensor_file, 30-s run of 2026-12-13: as [`calibration_crash_empty_file_names_column_0`].
#[test]
fn sensor_file_crash_empty_file_names_column_0() {
    fuzzing::sensor_file(b"");
    let e = gyrosurvey::io::sensor_file::SensorFile::parse("", "a.sensor.json").unwrap_err();
    assert_eq!((e.location().line, column(&e)), (Some(1), Some(1)), "{e}");
}

/// error_model, 30-s run of 2026-12-13: as [`calibration_crash_empty_file_names_column_0`].
#[test]
fn error_model_crash_empty_file_names_column_0() {
    fuzzing::error_model(b"");
    let e = gyrosurvey::io::error_model::compile_text("", "a.model.json").unwrap_err();
    assert_eq!((e.location().line, column(&e)), (Some(1), Some(1)), "{e}");
}

/// Reads a whole raw log from memory, as the commands do.
fn read_log(text: &str, format: gyrosurvey::io::log_reader::LogFormat) -> Result<usize, gyrosurvey::error::DataError> {
    use gyrosurvey::io::log_reader::{LogReader, ReadOptions};
    let mut r = LogReader::new(text.as_bytes(), "log", format, ReadOptions::default())?;
    let mut n = 0;
    while r.next_sample()?.is_some() {
        n += 1;
    }
    Ok(n)
}

/// log_jsonl, found by the proptest smoke (tests/fuzz_smoke.rs) on 2026-12-13: a line that is
/// JSON but not an object (`[...]`) was reported at column 0.
#[test]
fn log_jsonl_crash_array_line_names_column_0() {
    use gyrosurvey::io::log_reader::LogFormat;
    fuzzing::log_jsonl(b"[1]\n");
    let e = read_log("[1]\n", LogFormat::JsonLines).unwrap_err();
    assert_eq!((e.location().line, column(&e)), (Some(1), Some(1)), "{e}");
    let head = "{\"t_s\": 0, \"gyro_dph\": 1, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n";
    let e = read_log(&format!("{head}[{head}"), LogFormat::JsonLines).unwrap_err();
    assert_eq!((e.location().line, column(&e)), (Some(2), Some(1)), "{e}");
}

/// log_csv, found by the proptest smoke on 2026-12-13: an accelerometer cell in g near the
/// largest f64 (here -1e308) was accepted and became -infinity in m/s^2; JSON Lines took
/// the same conversion.
#[test]
fn log_csv_crash_accel_1e308_g_is_infinite_in_si() {
    use gyrosurvey::io::log_reader::LogFormat;
    let csv = "t_s,gyro_dph,ax_g,ay_g,az_g\n0,1,0,0,1\n1,1,-1e308,0,1\n";
    let jsonl = "{\"t_s\": 0, \"gyro_dph\": 1, \"ax_g\": 0, \"ay_g\": 0, \"az_g\": 1}\n\
                 {\"t_s\": 1, \"gyro_dph\": 1, \"ax_g\": -1e308, \"ay_g\": 0, \"az_g\": 1}\n";
    for (text, format, line) in [(csv, LogFormat::Csv, 3), (jsonl, LogFormat::JsonLines, 2)] {
        fuzzing::raw_log(text.as_bytes(), format);
        let e = read_log(text, format).unwrap_err();
        assert_eq!(e.location().line, Some(line), "{e}");
        assert_eq!(e.location().column, Some((3, "ax_g".to_string())), "{e}");
        // The value as written (CSV) or as serde_json prints it (`-1e+308`), refused by
        // the physical range (docs/LIMITS.md).
        assert!(
            e.to_string().contains("308") && e.to_string().contains("out of range"),
            "{e}"
        );
    }
    // A finite value in m/s^2 beyond the physical range is refused too; within it, data.
    assert!(read_log("t_s,gyro_dph,ax_g,ay_g,az_g\n0,1,1e307,0,1\n", LogFormat::Csv).is_err());
    assert_eq!(
        read_log("t_s,gyro_dph,ax_g,ay_g,az_g\n0,1,999,0,1\n", LogFormat::Csv).unwrap(),
        1
    );
}

/// calibration, 10-min run with the dictionary (fuzz/dicts) on 2026-12-13, after 5.4
/// million inputs: `accel_bias_g` of 1.01e308 passed the finiteness check in g and became
/// infinity in m/s^2 (the reported input, reduced to the key that matters).
#[test]
fn calibration_crash_accel_bias_1e308_g_is_infinite_in_si() {
    let text = r#"{"gyro_bias_dph": 2.5, "accel_bias_g": [1000, 0.9998, 1.01e308], "frame_offset_deg": 0.3}"#;
    fuzzing::calibration(text.as_bytes());
    let e = gyrosurvey::io::calibration::parse_calibration(text, "a.cal.json").unwrap_err();
    assert!(
        e.to_string().contains("accel_bias_g") && e.to_string().contains("out of range"),
        "{e}"
    );
    // Finite in m/s^2 but beyond the physical range (docs/LIMITS.md) is refused as well;
    // within it, a value (the harness checks the SI form).
    let big = r#"{"accel_bias_g": [0, 0, 1e307]}"#;
    fuzzing::calibration(big.as_bytes());
    assert!(gyrosurvey::io::calibration::parse_calibration(big, "a.cal.json").is_err());
    let ok = r#"{"accel_bias_g": [0, 0, 0.5]}"#;
    fuzzing::calibration(ok.as_bytes());
    assert!(gyrosurvey::io::calibration::parse_calibration(ok, "a.cal.json").is_ok());
}

/// positions, 10-min run with the dictionary on 2026-12-13, after 0.68 million inputs: an
/// `az_g` of 1.0e308 became infinity in m/s^2 (the reported input, cut to one station).
#[test]
fn positions_crash_accel_1e308_g_is_infinite_in_si() {
    let text = "# gyrosurvey-positions 1\nstation,md_m,position,t_s,frame_deg,gyro_dph,ax_g,ay_g,az_g\n\
                1,0.0,1,40,0,5.468,0.0,0.0,1.0\n1,0.0,2,80,90,13.165,0.0,0.0,1.0e308\n";
    fuzzing::positions(text.as_bytes());
    let e = gyrosurvey::io::positions::read_positions(text.as_bytes(), "p.csv").unwrap_err();
    assert_eq!(e.location().line, Some(4), "{e}");
    assert_eq!(e.location().column, Some((9, "az_g".to_string())), "{e}");
    assert!(e.to_string().contains("1.0e308"), "{e}");
}

/// number, the proptest smoke of the new target on 2026-12-22: `round_half_away_fixed`
/// (the Monte Carlo's as-logged value) of a value the writer writes through `format!`
/// (beyond 9e15 units of the last place) was not what the written text reads back to:
/// 1e308 at 1 decimal gave infinity (the product overflows), 9.007199254740994e27 at 2
/// decimals a neighbour of the value.
#[test]
fn number_crash_round_half_away_fixed_beyond_the_integer_range() {
    use gyrosurvey::io::number::{parse_f64, round_half_away_fixed, write_fixed_half_away};
    for (x, d) in [(1e308, 1), (9.007199254740994e27, 2), (-3.5e20, 3), (1.25, 30)] {
        fuzzing::number(x.to_string().as_bytes());
        let mut text = Vec::new();
        write_fixed_half_away(&mut text, x, d);
        let back = parse_f64(std::str::from_utf8(&text).unwrap()).unwrap();
        assert_eq!(round_half_away_fixed(x, d), back, "{x:e} at {d}");
    }
    // Within the integer range the digits are unchanged: 2.675 at 2 is 2.68 (half away
    // from zero on the product as computed), -0.0004 at 3 is 0.
    assert_eq!(round_half_away_fixed(2.675, 2), 2.68);
    assert_eq!(round_half_away_fixed(-0.0004, 3).to_bits(), 0.0f64.to_bits());
}
