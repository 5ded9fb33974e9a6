#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| gyrosurvey::fuzzing::column(data));
