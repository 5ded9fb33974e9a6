//! The survey report in a real browser: headless Chromium (Debian's `chromium`) renders the
//! demo survey's report to a screenshot that must not be blank, and dumps the DOM it built,
//! which must hold every plot as an SVG element; its console must stay silent (a fetch the
//! page's Content-Security-Policy blocks, or anything that fails to load, is logged there).
//! Chromium is found on `PATH` (`chromium`, else `chromium-browser`); where it is not,
//! the test is skipped with a message, and fails under `CI=true` (`.ci/run` installs it).
//!
//! The PNG is decoded here (signature, chunk CRCs, IHDR, zlib inflate, scanline filters):
//! `png` is not a dependency of the crate.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{bin, root};

const PLOTS: usize = 4;
const WIDTH: u32 = 1280;
const HEIGHT: u32 = 4000;

/// Chromium with the flags that keep it off the network and out of the user's profile.
fn chromium(profile: &Path) -> Command {
    let mut c = Command::new(chromium_path().expect("chromium on PATH"));
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

/// Chromium on `PATH`.
fn chromium_path() -> Option<PathBuf> {
    common::on_path("chromium").or_else(|| common::on_path("chromium-browser"))
}

fn url(path: &Path) -> String {
    format!("file://{}", path.canonicalize().unwrap().display())
}

/// The page's console messages in Chromium's log (`INFO:CONSOLE`).
fn console_lines(stderr: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect()
}

/// Renders `page` and returns (DOM, console lines).
fn dump_dom(page: &Path, profile: &Path) -> (String, Vec<String>) {
    let out = chromium(profile).arg("--dump-dom").arg(url(page)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    (String::from_utf8(out.stdout).unwrap(), console_lines(&out.stderr))
}

fn make_report(dir: &Path) -> PathBuf {
    let html = dir.join("demo-report.html");
    bin()
        .arg("survey")
        .arg(root().join("data/demo-point.csv"))
        .arg("--report")
        .arg(&html)
        .args(["-q", "-o"])
        .arg(dir.join("demo.txt"))
        .assert()
        .success();
    html
}

#[test]
fn the_report_renders_in_headless_chromium() {
    if chromium_path().is_none() {
        common::missing_tool("chromium is not on PATH (Debian: apt-get install chromium)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let html = make_report(dir.path());
    let written = std::fs::read_to_string(&html).unwrap();
    assert_eq!(written.matches("<svg").count(), PLOTS);

    // The DOM Chromium built: every plot an SVG element with its drawing, nothing that
    // loads from elsewhere, and a silent console.
    let (dom, console) = dump_dom(&html, &dir.path().join("profile"));
    assert!(console.is_empty(), "the console reported: {console:#?}");
    assert_eq!(dom.matches("<svg").count(), PLOTS, "SVG elements in the rendered DOM");
    for id in [
        "plot-plan",
        "plot-section",
        "plot-inclination-azimuth",
        "plot-earth-rate",
    ] {
        let at = dom
            .find(&format!("id=\"log1-{id}\""))
            .unwrap_or_else(|| panic!("{id} not in the DOM"));
        let rest = &dom[at..];
        let svg = rest.find("<svg").unwrap();
        assert!(svg < rest.find("</section>").unwrap(), "{id} has no SVG");
    }
    for tag in ["<img", "<script", "<link", "<iframe", "<object", "<embed"] {
        assert!(!dom.contains(tag), "the DOM has {tag}");
    }

    // The same page with one missing image must make the console speak: the check above
    // can fail.
    let broken = dir.path().join("broken.html");
    std::fs::write(&broken, written.replace("</body>", "<img src=\"missing.png\"></body>")).unwrap();
    let (_, console) = dump_dom(&broken, &dir.path().join("profile"));
    assert!(!console.is_empty(), "a blocked image left no console message");

    // The screenshot: a PNG of the window's size with the page drawn on it.
    let png_path = dir.path().join("shot.png");
    let out = chromium(&dir.path().join("profile"))
        .arg(format!("--screenshot={}", png_path.display()))
        .arg(format!("--window-size={WIDTH},{HEIGHT}"))
        .arg(url(&html))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let png = std::fs::read(&png_path).expect("no screenshot");
    let img = png::decode(&png);
    assert_eq!((img.width, img.height), (WIDTH, HEIGHT));
    let (w, h) = (img.width as usize, img.height as usize);
    let px = |x: usize, y: usize| img.rgb[y * w + x];
    let ink = |p: [u8; 3]| p.iter().any(|&c| c < 200);
    let inked: usize = img.rgb.iter().filter(|&&p| ink(p)).count();
    let frac = inked as f64 / (w * h) as f64;
    assert!(
        frac > 0.02,
        "the page is nearly blank: {:.4} of the pixels have ink",
        frac
    );
    // Ink all the way down (the report is longer than the window), in most bands of 200 rows.
    let bands = (0..h / 200)
        .filter(|b| (b * 200..(b + 1) * 200).any(|y| (0..w).step_by(4).any(|x| ink(px(x, y)))))
        .count();
    assert!(bands >= h / 200 - 1, "ink in only {bands} of {} bands", h / 200);
    // Tables and text are drawn in dark colours; the plots' well path in its blue.
    let near = |p: [u8; 3], q: [u8; 3]| p.iter().zip(q).all(|(&a, b)| (i32::from(a) - i32::from(b)).abs() < 40);
    let dark = img.rgb.iter().filter(|&&p| p.iter().all(|&c| c < 80)).count();
    assert!(dark > 2000, "{dark} dark pixels");
    let blue = img.rgb.iter().filter(|&&p| near(p, [0, 84, 166])).count();
    assert!(blue > 200, "only {blue} pixels of the well path's blue");
}

/// A minimal PNG reader for the test: 8-bit RGB or RGBA, not interlaced.
mod png {
    pub struct Image {
        pub width: u32,
        pub height: u32,
        pub rgb: Vec<[u8; 3]>,
    }

    fn be32(b: &[u8]) -> u32 {
        u32::from_be_bytes([b[0], b[1], b[2], b[3]])
    }

    pub fn decode(data: &[u8]) -> Image {
        assert_eq!(&data[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
        let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
        let mut pos = 8;
        let (mut width, mut height, mut channels) = (0u32, 0u32, 0usize);
        let mut idat = Vec::new();
        loop {
            let len = be32(&data[pos..]) as usize;
            let kind = &data[pos + 4..pos + 8];
            let body = &data[pos + 8..pos + 8 + len];
            let stored = be32(&data[pos + 8 + len..]);
            assert_eq!(
                crc.checksum(&data[pos + 4..pos + 8 + len]),
                stored,
                "bad CRC in a chunk"
            );
            match kind {
                b"IHDR" => {
                    width = be32(body);
                    height = be32(&body[4..]);
                    assert_eq!(body[8], 8, "bit depth");
                    channels = match body[9] {
                        2 => 3,
                        6 => 4,
                        t => panic!("colour type {t}"),
                    };
                    assert_eq!(body[12], 0, "interlaced");
                }
                b"IDAT" => idat.extend_from_slice(body),
                b"IEND" => break,
                _ => {}
            }
            pos += 12 + len;
        }
        assert!(width > 0 && channels > 0, "no IHDR");
        // zlib: a 2-byte header, the deflate stream, Adler-32.
        assert_eq!(idat[0] & 0x0f, 8, "not deflate");
        let raw = inflate(&idat[2..]);
        let stride = width as usize * channels;
        assert_eq!(raw.len(), (stride + 1) * height as usize, "image data size");
        let mut prev = vec![0u8; stride];
        let mut rgb = Vec::with_capacity(width as usize * height as usize);
        for row in raw.chunks(stride + 1) {
            let mut cur = row[1..].to_vec();
            for i in 0..stride {
                let a = if i >= channels { cur[i - channels] } else { 0 };
                let (b, c) = (prev[i], if i >= channels { prev[i - channels] } else { 0 });
                let pred = match row[0] {
                    0 => 0,
                    1 => a,
                    2 => b,
                    3 => ((u16::from(a) + u16::from(b)) / 2) as u8,
                    4 => {
                        let p = i16::from(a) + i16::from(b) - i16::from(c);
                        let (pa, pb, pc) = (
                            (p - i16::from(a)).abs(),
                            (p - i16::from(b)).abs(),
                            (p - i16::from(c)).abs(),
                        );
                        if pa <= pb && pa <= pc {
                            a
                        } else if pb <= pc {
                            b
                        } else {
                            c
                        }
                    }
                    f => panic!("filter {f}"),
                };
                cur[i] = cur[i].wrapping_add(pred);
            }
            rgb.extend(cur.chunks(channels).map(|p| [p[0], p[1], p[2]]));
            prev = cur;
        }
        Image { width, height, rgb }
    }

    struct Bits<'a> {
        data: &'a [u8],
        pos: usize,
        buf: u32,
        n: u32,
    }

    impl Bits<'_> {
        fn bits(&mut self, n: u32) -> u32 {
            while self.n < n {
                self.buf |= u32::from(self.data[self.pos]) << self.n;
                self.pos += 1;
                self.n += 8;
            }
            let v = self.buf & ((1u32 << n) - 1);
            self.buf = if n == 32 { 0 } else { self.buf >> n };
            self.n -= n;
            v
        }
    }

    /// Canonical Huffman code (RFC 1951 section 3.2.2), decoded bit by bit (zlib's puff).
    struct Huffman {
        count: [u16; 16],
        symbol: Vec<u16>,
    }

    impl Huffman {
        fn new(lengths: &[u8]) -> Huffman {
            let mut count = [0u16; 16];
            for &l in lengths {
                count[l as usize] += 1;
            }
            count[0] = 0;
            let mut offs = [0u16; 16];
            for l in 1..15 {
                offs[l + 1] = offs[l] + count[l];
            }
            let mut symbol = vec![0u16; lengths.len()];
            for (s, &l) in lengths.iter().enumerate() {
                if l != 0 {
                    symbol[offs[l as usize] as usize] = s as u16;
                    offs[l as usize] += 1;
                }
            }
            Huffman { count, symbol }
        }

        fn decode(&self, b: &mut Bits) -> u16 {
            let (mut code, mut first, mut index) = (0i32, 0i32, 0i32);
            for len in 1..16 {
                code |= b.bits(1) as i32;
                let count = i32::from(self.count[len]);
                if code - count < first {
                    return self.symbol[(index + code - first) as usize];
                }
                index += count;
                first = (first + count) << 1;
                code <<= 1;
            }
            panic!("bad Huffman code");
        }
    }

    const LBASE: [u16; 29] = [
        3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227,
        258,
    ];
    const LEXT: [u8; 29] = [
        0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
    ];
    const DBASE: [u16; 30] = [
        1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097,
        6145, 8193, 12289, 16385, 24577,
    ];
    const DEXT: [u8; 30] = [
        0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13,
    ];

    /// RFC 1951 inflate.
    pub fn inflate(data: &[u8]) -> Vec<u8> {
        let mut b = Bits {
            data,
            pos: 0,
            buf: 0,
            n: 0,
        };
        let mut out = Vec::new();
        loop {
            let last = b.bits(1) == 1;
            match b.bits(2) {
                0 => {
                    // Stored: to the byte boundary, LEN, NLEN, the bytes.
                    b.buf = 0;
                    b.n = 0;
                    let len = u16::from_le_bytes([data[b.pos], data[b.pos + 1]]) as usize;
                    b.pos += 4;
                    out.extend_from_slice(&data[b.pos..b.pos + len]);
                    b.pos += len;
                }
                kind @ (1 | 2) => {
                    let (lit, dist) = if kind == 1 {
                        let mut l = [8u8; 288];
                        l[144..256].fill(9);
                        l[256..280].fill(7);
                        (Huffman::new(&l), Huffman::new(&[5u8; 30]))
                    } else {
                        dynamic_codes(&mut b)
                    };
                    loop {
                        let sym = lit.decode(&mut b) as usize;
                        if sym < 256 {
                            out.push(sym as u8);
                            continue;
                        }
                        if sym == 256 {
                            break;
                        }
                        let i = sym - 257;
                        let len = LBASE[i] as usize + b.bits(u32::from(LEXT[i])) as usize;
                        let d = dist.decode(&mut b) as usize;
                        let back = DBASE[d] as usize + b.bits(u32::from(DEXT[d])) as usize;
                        let start = out.len() - back;
                        for k in 0..len {
                            out.push(out[start + k]);
                        }
                    }
                }
                t => panic!("deflate block type {t}"),
            }
            if last {
                return out;
            }
        }
    }

    fn dynamic_codes(b: &mut Bits) -> (Huffman, Huffman) {
        const ORDER: [usize; 19] = [16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15];
        let nlen = b.bits(5) as usize + 257;
        let ndist = b.bits(5) as usize + 1;
        let ncode = b.bits(4) as usize + 4;
        let mut cl = [0u8; 19];
        for &i in &ORDER[..ncode] {
            cl[i] = b.bits(3) as u8;
        }
        let lencode = Huffman::new(&cl);
        let mut lengths = Vec::with_capacity(nlen + ndist);
        while lengths.len() < nlen + ndist {
            match lencode.decode(b) {
                s @ 0..=15 => lengths.push(s as u8),
                16 => {
                    let prev = *lengths.last().expect("repeat with no length");
                    let n = 3 + b.bits(2) as usize;
                    lengths.extend(std::iter::repeat(prev).take(n));
                }
                17 => {
                    let n = 3 + b.bits(3) as usize;
                    lengths.extend(std::iter::repeat(0).take(n));
                }
                _ => {
                    let n = 11 + b.bits(7) as usize;
                    lengths.extend(std::iter::repeat(0).take(n));
                }
            }
        }
        (Huffman::new(&lengths[..nlen]), Huffman::new(&lengths[nlen..]))
    }

    #[test]
    fn inflate_of_a_stored_and_a_fixed_block() {
        // "abc" stored (final block): 01, LEN 3, NLEN !3, bytes.
        assert_eq!(inflate(&[0x01, 0x03, 0x00, 0xfc, 0xff, b'a', b'b', b'c']), b"abc");
        // zlib's fixed-Huffman compression of "aaaaaaaaaa" (a literal, then a match).
        assert_eq!(inflate(&[0x4b, 0x4c, 0x84, 0x01, 0x00]), b"aaaaaaaaaa");
    }
}
