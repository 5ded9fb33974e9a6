//! The fuzz targets' byte-level equivalent in `cargo test` (docs/FUZZING.md): per target,
//! arbitrary bytes and the committed seeds of `fuzz/seeds/<target>/` with bytes flipped,
//! inserted and deleted, through the very harnesses of `gyrosurvey::fuzzing` that the
//! libFuzzer targets call. A harness panics when a reader panics or breaks a promise of its
//! documentation (error locations, finite SI values, chunking, counters).

use gyrosurvey::fuzzing;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

/// The committed seeds of `target`, in file-name order.
fn seeds(target: &str) -> Vec<Vec<u8>> {
    let dir = fuzz_dir().join("seeds").join(target);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

/// Bytes that matter to some format: separators, quotes, line ends, number parts, JSON.
const TOKENS: [&[u8]; 16] = [
    b",", b"\n", b"\r\n", b"\"", b"#", b"{", b"}", b"[", b":", b"e308", b"-", b".", b"nan", b"\x00", b"(", b"^",
];

/// One edit of a seed; positions are taken modulo the current length.
#[derive(Debug, Clone)]
enum Edit {
    Flip(usize, u8),
    Set(usize, u8),
    Insert(usize, usize),
    Delete(usize, usize),
    Duplicate(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(i, bit)| Edit::Flip(i, 1 << bit)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Edit::Insert(i, t)),
        (any::<usize>(), 1usize..64).prop_map(|(i, n)| Edit::Delete(i, n)),
        (any::<usize>(), 1usize..64).prop_map(|(i, n)| Edit::Duplicate(i, n)),
    ]
}

fn mutate(mut data: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let len = data.len();
        let at = |i: usize| if len == 0 { 0 } else { i % len };
        match *e {
            Edit::Flip(i, mask) if len > 0 => data[at(i)] ^= mask,
            Edit::Set(i, b) if len > 0 => data[at(i)] = b,
            Edit::Insert(i, t) => {
                let p = if len == 0 { 0 } else { i % (len + 1) };
                data.splice(p..p, TOKENS[t].iter().copied());
            }
            Edit::Delete(i, n) if len > 0 => {
                let p = at(i);
                data.drain(p..(p + n).min(len));
            }
            Edit::Duplicate(i, n) if len > 0 => {
                let p = at(i);
                let piece = data[p..(p + n).min(len)].to_vec();
                data.splice(p..p, piece);
            }
            _ => {}
        }
    }
    data
}

#[test]
fn every_target_has_a_fuzz_target_and_seeds_and_the_seeds_pass() {
    for t in fuzzing::TARGETS {
        let src = fuzz_dir().join("fuzz_targets").join(format!("{t}.rs"));
        let text = std::fs::read_to_string(&src).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
        assert!(text.contains(&format!("gyrosurvey::fuzzing::{t}(data)")), "{t}: {text}");
        let seeds = seeds(t);
        assert!(!seeds.is_empty(), "{t} has no seeds");
        for s in &seeds {
            assert!(fuzzing::run(t, s));
        }
    }
    assert!(!fuzzing::run("no_such_target", b""));
}

/// Proptest cases per target and kind of input: the whole file runs in seconds in a
/// debug build.
const CASES: u32 = 2048;

macro_rules! smoke {
    ($($name:ident),* $(,)?) => {$(
        mod $name {
            use super::*;

            proptest! {
                #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]

                #[test]
                fn arbitrary_bytes(data in proptest::collection::vec(any::<u8>(), 0..768)) {
                    fuzzing::run(stringify!($name), &data);
                }

                #[test]
                fn mutated_seeds(which in any::<usize>(), edits in proptest::collection::vec(edit(), 1..10)) {
                    let seeds = seeds(stringify!($name));
                    let data = mutate(seeds[which % seeds.len()].clone(), &edits);
                    fuzzing::run(stringify!($name), &data);
                }
            }
        }
    )*};
}

smoke!(
    log_csv,
    log_jsonl,
    positions,
    stations,
    calibration,
    sensor_file,
    error_model,
    frame_decoder,
    column,
    number
);
