//! Mutation fuzzing of the three readers on stable Rust: deterministic (a seeded xorshift
//! generator), bounded, no external tools. Each case takes a seed log (small synthetic ULog,
//! DataFlash and CSV files built here, plus the real logs of `../shared/data/external/` when they
//! are present), applies a few random mutations (bit flips, extreme integers, cut, inserted,
//! duplicated or deleted runs) and reads the result. A reader may refuse the bytes with a
//! [`LogError`]; it must not panic, and what it accepts must list and extract without panicking.
//!
//! `mutations_never_panic` runs a few hundred cases per reader in the test suite (seconds);
//! `long_fuzz` (ignored) runs `FUZZ_ITERATIONS` cases per reader (default 100 000) from
//! `FUZZ_SEED`, for `tests/fuzz_readers.sh`. A failure prints the reader, the case number and the
//! seed, which reproduce it exactly.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use idtool_logs::{ExtractSettings, Format, LogError, OpenOptions, from_bytes};

/// xorshift64*: small, fast and the same on every platform.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One random change of `b`.
fn mutate(b: &mut Vec<u8>, rng: &mut Rng) {
    let len = b.len();
    if len == 0 {
        b.push(rng.next() as u8);
        return;
    }
    let at = rng.below(len);
    match rng.below(9) {
        0 => b[at] ^= 1 << rng.below(8),
        1 => b[at] = [0x00, 0xFF, 0x7F, 0x80, 0xA3, 0x95, b'D', b'F', b'A', b'\n', b',', b'-'][rng.below(12)],
        2 => {
            // An extreme integer of 2, 4 or 8 bytes (sizes, counts, timestamps).
            let width = [2, 4, 8][rng.below(3)];
            let v: u64 = [0, u64::MAX, 1 << 63, u32::MAX as u64, u16::MAX as u64, 1][rng.below(6)];
            for k in 0..width.min(len - at) {
                b[at + k] = (v >> (8 * k)) as u8;
            }
        }
        3 => b.truncate(at),
        4 => {
            let n = 1 + rng.below(16);
            let fill: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            b.splice(at..at, fill);
        }
        5 => {
            let n = (1 + rng.below(64)).min(len - at);
            b.drain(at..at + n);
        }
        6 => {
            let n = (1 + rng.below(256)).min(len - at);
            let chunk = b[at..at + n].to_vec();
            let to = rng.below(b.len());
            b.splice(to..to, chunk);
        }
        7 => {
            // Text-level damage for CSV: a digit turned into a huge exponent or a sign.
            let s: &[u8] = [&b"e308"[..], b"1e-320", b"-", b"nan", b"99999999999999999999"][rng.below(5)];
            b.splice(at..at, s.iter().copied());
        }
        _ => {
            let n = (1 + rng.below(8)).min(len - at);
            for x in &mut b[at..at + n] {
                *x = rng.next() as u8;
            }
        }
    }
}

/// Reads `bytes` as `format` and uses what was read; panics propagate to the caller.
fn exercise(format: Format, bytes: &[u8]) -> Result<(), LogError> {
    let options = OpenOptions { columns: (format == Format::Csv).then(|| vec!["t".into(), "u".into(), "y".into()]), ..OpenOptions::default() };
    for allow_truncated in [false, true] {
        let log = match from_bytes(format, "fuzz", bytes, &OpenOptions { allow_truncated, ..options.clone() }) {
            Ok(log) => log,
            Err(e) => {
                // Every error renders to one line naming the source.
                let text = e.to_string();
                assert!(text.contains("fuzz") || matches!(e, LogError::Series(_) | LogError::Settings(_)), "{text}");
                continue;
            }
        };
        let channels = log.channels();
        for c in channels.iter().take(3) {
            let _ = log.extract(&[c.name.as_str()], &ExtractSettings::default());
            let _ = log.extract(&[c.name.as_str()], &ExtractSettings { rate_hz: Some(50.0), segments: vec![(c.t_start, c.t_end)] });
        }
        let _ = log.channel("no.such_channel");
    }
    Ok(())
}

/// A small ULog: header, flag bits, formats (a nested type, an array, padding), parameters,
/// two subscriptions (one multi-instance), data, a logged string and a dropout.
fn ulog_seed() -> Vec<u8> {
    let mut b = b"ULog\x01\x12\x35\x01".to_vec();
    b.extend(1_000_000u64.to_le_bytes());
    let msg = |b: &mut Vec<u8>, kind: u8, body: &[u8]| {
        b.extend((body.len() as u16).to_le_bytes());
        b.push(kind);
        b.extend(body);
    };
    msg(&mut b, b'B', &[0u8; 40]);
    msg(&mut b, b'F', b"vec3:float x;float y;float z");
    msg(&mut b, b'F', b"att:uint64_t timestamp;float[4] q;vec3 rate;uint8_t[3] _padding0");
    msg(&mut b, b'F', b"imu:uint64_t timestamp;int16_t[3] g;uint8_t id");
    let mut info = vec![b"char[5] sys_name".len() as u8];
    info.extend(b"char[5] sys_name");
    info.extend(b"PX4xx");
    msg(&mut b, b'I', &info);
    let mut param = vec![b"float MC_ROLL_P".len() as u8];
    param.extend(b"float MC_ROLL_P");
    param.extend(6.5f32.to_le_bytes());
    msg(&mut b, b'P', &param);
    msg(&mut b, b'A', b"\x00\x01\x00att");
    msg(&mut b, b'A', b"\x00\x02\x00imu");
    msg(&mut b, b'A', b"\x01\x03\x00imu");
    for k in 0..40u64 {
        let t = 1_000_000 + 10_000 * k;
        let mut d = 1u16.to_le_bytes().to_vec();
        d.extend(t.to_le_bytes());
        for v in [1.0f32, 0.0, 0.0, 0.0, 0.1 * k as f32, 0.2, -0.3] {
            d.extend(v.to_le_bytes());
        }
        msg(&mut b, b'D', &d);
        for id in [2u16, 3] {
            let mut d = id.to_le_bytes().to_vec();
            d.extend((t + 3_000).to_le_bytes());
            for g in [k as i16, -(k as i16), 7] {
                d.extend(g.to_le_bytes());
            }
            d.push(id as u8);
            msg(&mut b, b'D', &d);
        }
        if k == 20 {
            let mut l = vec![b'6'];
            l.extend(t.to_le_bytes());
            l.extend(b"halfway");
            msg(&mut b, b'L', &l);
            msg(&mut b, b'O', &5u16.to_le_bytes());
            msg(&mut b, b'S', &[0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12]);
        }
    }
    b
}

/// A small DataFlash log: FMT, UNIT and FMTU definitions, an instanced IMU, PARM and MSG.
fn dataflash_seed() -> Vec<u8> {
    let size = |c: u8| match c {
        b'b' | b'B' | b'M' => 1,
        b'h' | b'H' | b'c' | b'C' | b'g' => 2,
        b'i' | b'I' | b'f' | b'e' | b'E' | b'L' | b'n' => 4,
        b'q' | b'Q' | b'd' => 8,
        b'N' => 16,
        b'Z' => 64,
        b'a' => 64,
        _ => unreachable!(),
    };
    let fmt = |id: u8, name: &str, format: &str, columns: &str| {
        let len = 3 + format.bytes().map(size).sum::<usize>();
        let mut m = vec![0xA3, 0x95, 0x80, id, len as u8];
        for (s, n) in [(name, 4), (format, 16), (columns, 64)] {
            let mut x = s.as_bytes().to_vec();
            x.resize(n, 0);
            m.extend(x);
        }
        m
    };
    let mut b = fmt(0x81, "IMU", "QBfcL", "TimeUS,I,GyrX,T,Lat");
    b.extend(fmt(0x82, "UNIT", "QbZ", "TimeUS,Id,Label"));
    b.extend(fmt(0x83, "FMTU", "QBNN", "TimeUS,FmtType,UnitIds,MultIds"));
    b.extend(fmt(0x84, "PARM", "QNf", "TimeUS,Name,Value"));
    b.extend(fmt(0x85, "MSG", "QZ", "TimeUS,Message"));
    b.extend(fmt(0x86, "RCOU", "Qa", "TimeUS,C"));
    for (id, label) in [(b's', "s"), (b'E', "rad/s"), (b'O', "degC"), (b'D', "deglatitude")] {
        b.extend([0xA3, 0x95, 0x82]);
        b.extend(0u64.to_le_bytes());
        b.push(id);
        let mut l = label.as_bytes().to_vec();
        l.resize(64, 0);
        b.extend(l);
    }
    b.extend([0xA3, 0x95, 0x83]);
    b.extend(0u64.to_le_bytes());
    b.push(0x81);
    let mut u = b"s#EOD".to_vec();
    u.resize(16, 0);
    b.extend(&u);
    b.extend([0u8; 16]);
    b.extend([0xA3, 0x95, 0x84]);
    b.extend(5u64.to_le_bytes());
    let mut name = b"ATC_RAT_RLL_P".to_vec();
    name.resize(16, 0);
    b.extend(name);
    b.extend(0.135f32.to_le_bytes());
    for k in 0..60u64 {
        b.extend([0xA3, 0x95, 0x81]);
        b.extend((1_000_000 + 10_000 * k).to_le_bytes());
        b.push((k % 3) as u8);
        b.extend((0.5 * k as f32).to_le_bytes());
        b.extend(2512i16.to_le_bytes());
        b.extend(473_977_000i32.to_le_bytes());
        if k % 10 == 0 {
            b.extend([0xA3, 0x95, 0x86]);
            b.extend((1_000_500 + 10_000 * k).to_le_bytes());
            for j in 0..32i16 {
                b.extend((1500 + j).to_le_bytes());
            }
            b.extend([0xA3, 0x95, 0x85]);
            b.extend((1_000_700 + 10_000 * k).to_le_bytes());
            let mut m = format!("step {k}").into_bytes();
            m.resize(64, 0);
            b.extend(m);
        }
    }
    b
}

/// A headerless CSV like `x8yaw.csv`, with jittered time steps.
fn csv_seed() -> Vec<u8> {
    let mut s = String::new();
    for k in 0..200 {
        let t = k as f64 * 0.01 + if k % 7 == 0 { 1e-4 } else { 0.0 };
        s.push_str(&format!("{t},{},{}\n", (0.3 * k as f64).sin(), (0.3 * k as f64).cos() * 4.0));
    }
    s.into_bytes()
}

fn external(name: &str) -> Option<Vec<u8>> {
    let shared = std::env::var_os("IDTOOL_SHARED").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")));
    std::fs::read(shared.join("data").join("external").join(name)).ok()
}

/// Seeds per reader: the synthetic one always, the real logs when present.
fn seeds(format: Format) -> Vec<Vec<u8>> {
    let (own, real): (Vec<u8>, &[&str]) = match format {
        Format::Ulog => (ulog_seed(), &["px4_sample_appended_multiple.ulg", "px4_sample_log_small.ulg"]),
        Format::DataFlash => (dataflash_seed(), &["ardupilot_copter_2014_53.BIN", "ardupilot_copter_2015_7.BIN"]),
        Format::Csv => (csv_seed(), &["x8yaw.csv", "x8pitch_sim.csv"]),
    };
    let mut out = vec![own];
    out.extend(real.iter().filter_map(|n| external(n)));
    out
}

/// Runs `cases` mutated inputs per reader from `seed` (or, with `seconds`, as many as fit in that
/// time per reader); returns the number of cases run per reader and panics with the reader, case
/// and seed of the first input that made a reader panic.
fn fuzz(cases: u64, seed: u64, seconds: Option<f64>, only: Option<&str>) -> Vec<(Format, u64)> {
    let mut counts = Vec::new();
    for (f, format) in [Format::Ulog, Format::DataFlash, Format::Csv].into_iter().enumerate() {
        if only.is_some_and(|o| !format!("{format:?}").eq_ignore_ascii_case(o)) {
            continue;
        }
        let corpus = seeds(format);
        // Every seed must read cleanly before it is mutated.
        for s in &corpus {
            let options = OpenOptions { columns: (format == Format::Csv).then(|| vec!["t".into(), "u".into(), "y".into()]), ..OpenOptions::default() };
            if let Err(e) = from_bytes(format, "seed", s, &options) {
                panic!("{format:?} seed does not read: {e}");
            }
        }
        let start = std::time::Instant::now();
        let mut run = 0;
        for case in 0..cases {
            if seconds.is_some_and(|s| start.elapsed().as_secs_f64() > s) {
                break;
            }
            let case_seed = seed ^ ((f as u64) << 56) ^ case.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
            let mut rng = Rng(case_seed);
            // Small seeds get most of the cases: they parse fastest.
            let pick = if rng.below(4) == 0 { rng.below(corpus.len()) } else { 0 };
            let mut bytes = corpus[pick].clone();
            for _ in 0..1 + rng.below(4) {
                mutate(&mut bytes, &mut rng);
            }
            if catch_unwind(AssertUnwindSafe(|| exercise(format, &bytes))).is_err() {
                let dump = std::env::temp_dir().join(format!("idtool-fuzz-{format:?}-{case_seed:016x}.bin"));
                let _ = std::fs::write(&dump, &bytes);
                panic!("{format:?} reader panicked on case {case} (case seed {case_seed:#x}, seed file {}, input saved to {})", pick, dump.display());
            }
            run += 1;
        }
        counts.push((format, run));
    }
    counts
}

#[test]
fn mutations_never_panic() {
    let counts = fuzz(300, 0x1D70_0150, None, None);
    assert!(counts.iter().all(|c| c.1 == 300), "{counts:?}");
}

/// The long run: `FUZZ_ITERATIONS` cases per reader (default 100 000) from `FUZZ_SEED`, or, with
/// `FUZZ_SECONDS`, for that long per reader; `FUZZ_READER` (ulog, dataflash or csv) runs one reader
/// only, so the three can run as parallel processes (see tests/fuzz_readers.sh).
#[test]
#[ignore]
fn long_fuzz() {
    let env = |k: &str| std::env::var(k).ok();
    let seconds: Option<f64> = env("FUZZ_SECONDS").and_then(|v| v.parse().ok());
    let cases = env("FUZZ_ITERATIONS").and_then(|v| v.parse().ok()).unwrap_or(if seconds.is_some() { u64::MAX } else { 100_000 });
    let seed = env("FUZZ_SEED").and_then(|v| v.parse().ok()).unwrap_or(0x5EED);
    let start = std::time::Instant::now();
    let only = env("FUZZ_READER");
    let counts = fuzz(cases, seed, seconds, only.as_deref());
    assert!(!counts.is_empty(), "FUZZ_READER={only:?}: expected ulog, dataflash or csv");
    eprintln!("fuzz: seed {seed}, {:.1} s in all, no panic: {counts:?} cases per reader", start.elapsed().as_secs_f64());
}
