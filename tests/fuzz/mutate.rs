//! Mutators: byte-level ones for any file, and structure-aware ones that
//! keep a file parseable one level down (JSON and TOML values, CSV cells,
//! PNG chunks with their CRC fixed, GLB chunks with their lengths fixed,
//! header fields of EXR, RGL tensor and MERL files) so that mutants reach the
//! readers' deeper checks instead of dying at the first byte.

use crate::support::Pcg32;

/// A uniform integer in `0..n` (`n` > 0).
pub fn below(rng: &mut Pcg32, n: usize) -> usize {
    ((rng.next_u32() as u64 * n as u64) >> 32) as usize
}

fn chance(rng: &mut Pcg32, p: f32) -> bool {
    rng.next_f32() < p
}

/// Integers that break size and index arithmetic.
const INTERESTING: [i64; 22] = [
    0,
    1,
    -1,
    2,
    3,
    7,
    16,
    255,
    256,
    65_535,
    65_536,
    1 << 24,
    i32::MAX as i64,
    i32::MIN as i64,
    u32::MAX as i64,
    1 << 32,
    1 << 40,
    1 << 53,
    i64::MAX,
    i64::MIN,
    -128,
    100_000_000,
];

/// Floats that break arithmetic (NaN and the infinities through byte-level
/// mutators; TOML can spell them, JSON cannot).
const FLOATS: [f64; 14] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    1e-45,
    1e-300,
    1e38,
    3.5e38,
    1e300,
    -1e300,
    f64::MAX,
    f64::MIN_POSITIVE,
    2.0,
];

fn interesting(rng: &mut Pcg32) -> i64 {
    INTERESTING[below(rng, INTERESTING.len())]
}

// ------------------------------------------------------------------ bytes

/// One byte-level mutation anywhere in `data`.
pub fn bytes(rng: &mut Pcg32, data: &mut Vec<u8>) {
    let len = data.len();
    bytes_in(rng, data, 0..len);
}

/// One byte-level mutation inside `range` of `data` (a header, a table).
pub fn bytes_in(rng: &mut Pcg32, data: &mut Vec<u8>, range: std::ops::Range<usize>) {
    let range = range.start.min(data.len())..range.end.min(data.len());
    if range.is_empty() {
        data.push(rng.next_u32() as u8);
        return;
    }
    let at = range.start + below(rng, range.len());
    match below(rng, 11) {
        0 => data[at] ^= 1 << below(rng, 8),
        1 => data[at] = [0, 1, 0x7f, 0x80, 0xff, b'0', b'9'][below(rng, 7)],
        2 => data[at] = rng.next_u32() as u8,
        3 | 4 => {
            // An interesting integer, little- or big-endian, 2, 4 or 8 bytes.
            let width = [2, 4, 8][below(rng, 3)];
            let value = interesting(rng).to_le_bytes();
            let mut word = value[..width].to_vec();
            if chance(rng, 0.3) {
                word.reverse();
            }
            let end = (at + width).min(data.len());
            data[at..end].copy_from_slice(&word[..end - at]);
        }
        5 => {
            // A special float: NaN, ±∞, a huge or subnormal value.
            let value = [
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                3e38,
                1e-40,
                -1.0,
            ][below(rng, 6)]
            .to_le_bytes();
            let end = (at + 4).min(data.len());
            data[at..end].copy_from_slice(&value[..end - at]);
        }
        6 => {
            // Delete a run.
            let n = 1 + below(rng, (range.end - at).min(64));
            data.drain(at..at + n);
        }
        7 => {
            // Duplicate a run.
            let n = 1 + below(rng, (range.end - at).min(64));
            let run: Vec<u8> = data[at..at + n].to_vec();
            let to = range.start + below(rng, range.len());
            data.splice(to..to, run);
        }
        8 => {
            // Insert random bytes.
            let n = 1 + below(rng, 16);
            let run: Vec<u8> = (0..n).map(|_| rng.next_u32() as u8).collect();
            data.splice(at..at, run);
        }
        9 => data.truncate(at),
        _ => {
            // Copy a run over another place.
            let n = 1 + below(rng, (range.end - at).min(32));
            let run: Vec<u8> = data[at..at + n].to_vec();
            let to = range.start + below(rng, range.len());
            let end = (to + n).min(data.len());
            data[to..end].copy_from_slice(&run[..end - to]);
        }
    }
}

/// Overwrites one aligned 32-bit word (a float or an index of a glTF
/// buffer) with a special value.
pub fn words(rng: &mut Pcg32, data: &mut [u8]) {
    if data.len() < 4 {
        return;
    }
    let at = 4 * below(rng, data.len() / 4);
    let word: [u8; 4] = match below(rng, 4) {
        0 => {
            [f32::NAN, f32::INFINITY, -f32::INFINITY, 1e30, 0.0, -0.0][below(rng, 6)].to_le_bytes()
        }
        1 => (interesting(rng) as u32).to_le_bytes(),
        2 => {
            // A 16-bit index out of range, in either half.
            let mut w = [data[at], data[at + 1], data[at + 2], data[at + 3]];
            let half = 2 * below(rng, 2);
            w[half..half + 2].copy_from_slice(&(0xffff - below(rng, 4) as u16).to_le_bytes());
            w
        }
        _ => rng.next_u32().to_le_bytes(),
    };
    data[at..at + 4].copy_from_slice(&word);
}

// ------------------------------------------------------------------- JSON

/// One mutation of a random node of a JSON document (falls back to bytes
/// when it does not parse).
pub fn json(rng: &mut Pcg32, data: &mut Vec<u8>) {
    let Ok(mut root) = serde_json::from_slice::<serde_json::Value>(data) else {
        bytes(rng, data);
        return;
    };
    let count = count_json(&root);
    let pick = below(rng, count.max(1));
    let donor = json_nth(&root, below(rng, count.max(1))).cloned();
    let mut index = 0;
    mutate_json_nth(&mut root, pick, &mut index, rng, donor);
    *data = serde_json::to_vec(&root).expect("JSON value serializes");
}

fn count_json(v: &serde_json::Value) -> usize {
    1 + match v {
        serde_json::Value::Array(a) => a.iter().map(count_json).sum(),
        serde_json::Value::Object(o) => o.values().map(count_json).sum(),
        _ => 0,
    }
}

fn json_nth(v: &serde_json::Value, n: usize) -> Option<&serde_json::Value> {
    fn walk<'a>(v: &'a serde_json::Value, n: &mut usize) -> Option<&'a serde_json::Value> {
        if *n == 0 {
            return Some(v);
        }
        *n -= 1;
        match v {
            serde_json::Value::Array(a) => a.iter().find_map(|x| walk(x, n)),
            serde_json::Value::Object(o) => o.values().find_map(|x| walk(x, n)),
            _ => None,
        }
    }
    let mut n = n;
    walk(v, &mut n)
}

fn mutate_json_nth(
    v: &mut serde_json::Value,
    pick: usize,
    index: &mut usize,
    rng: &mut Pcg32,
    donor: Option<serde_json::Value>,
) -> bool {
    use serde_json::Value;
    if *index == pick {
        mutate_json_value(v, rng, donor);
        return true;
    }
    *index += 1;
    match v {
        Value::Array(a) => {
            for x in a.iter_mut() {
                if mutate_json_nth(x, pick, index, rng, donor.clone()) {
                    return true;
                }
            }
            false
        }
        Value::Object(o) => {
            for x in o.values_mut() {
                if mutate_json_nth(x, pick, index, rng, donor.clone()) {
                    return true;
                }
            }
            false
        }
        _ => false,
    }
}

/// Mostly type-preserving (a glTF reader refuses most type changes at the
/// first field, which teaches nothing): integers stay integers — off by a
/// little, the classic out-of-range index, or an interesting value —
/// floats stay floats; now and then a node changes type or is replaced by
/// another node of the document.
fn mutate_json_value(v: &mut serde_json::Value, rng: &mut Pcg32, donor: Option<serde_json::Value>) {
    use serde_json::{json, Value};
    let retype = chance(rng, 0.1);
    match v.clone() {
        _ if retype && donor.is_some() && chance(rng, 0.5) => *v = donor.expect("donor"),
        _ if retype => {
            *v = match below(rng, 6) {
                0 => Value::Null,
                1 => json!(true),
                2 => json!(-1),
                3 => json!([]),
                4 => json!({}),
                _ => json!("x"),
            }
        }
        Value::Number(n) if n.is_f64() => *v = json!(FLOATS[below(rng, FLOATS.len())]),
        Value::Number(n) => {
            *v = match below(rng, 10) {
                0..=4 => json!(n
                    .as_i64()
                    .unwrap_or(0)
                    .saturating_add([1, -1, 2, 10, 1000][below(rng, 5)])),
                5..=8 => json!(interesting(rng)),
                _ => json!(FLOATS[below(rng, FLOATS.len())]),
            }
        }
        Value::String(s) => {
            *v = json!(
                [
                    "",
                    "missing.bin",
                    "../../../etc/passwd",
                    "/etc/passwd",
                    "data:application/octet-stream;base64,AAAA",
                    "data:image/png;base64,iVBORw0KGgo=",
                    "file:///etc/passwd",
                    "%zz",
                    "image/jpeg",
                    "image/png",
                    "MASK",
                    "VEC3",
                    "SCALAR",
                    "MAT4",
                ][below(rng, 14)]
                .to_string()
                    + if s.is_empty() || chance(rng, 0.8) {
                        ""
                    } else {
                        &s
                    }
            );
        }
        Value::Array(mut a) if !a.is_empty() => {
            let i = below(rng, a.len());
            match below(rng, 4) {
                0 => {
                    a.remove(i);
                }
                1 => {
                    let x = a[i].clone();
                    a.insert(i, x);
                }
                2 => a.truncate(i),
                _ => {
                    let j = below(rng, a.len());
                    a.swap(i, j);
                }
            }
            *v = Value::Array(a);
        }
        Value::Object(mut o) if !o.is_empty() => {
            let key = o.keys().nth(below(rng, o.len())).cloned().expect("key");
            if chance(rng, 0.7) {
                o.remove(&key);
            } else {
                let value = o[&key].clone();
                o.insert(format!("{key}_"), value);
            }
            *v = Value::Object(o);
        }
        Value::Bool(b) => *v = json!(!b),
        _ => *v = json!(0),
    }
}

// ------------------------------------------------------------------- TOML

/// One mutation of a random value of a TOML document.
pub fn toml(rng: &mut Pcg32, data: &mut Vec<u8>) {
    let Some(mut table) = std::str::from_utf8(data)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
    else {
        bytes(rng, data);
        return;
    };
    let mut paths = Vec::new();
    toml_paths(
        &toml::Value::Table(table.clone()),
        &mut Vec::new(),
        &mut paths,
    );
    if paths.is_empty() {
        bytes(rng, data);
        return;
    }
    let path = paths[below(rng, paths.len())].clone();
    let mut root = toml::Value::Table(std::mem::take(&mut table));
    if let Some(value) = toml_at(&mut root, &path) {
        mutate_toml_value(value, rng);
    }
    *data = toml::to_string(&root)
        .map(String::into_bytes)
        .unwrap_or_else(|_| {
            let mut d = data.clone();
            bytes(rng, &mut d);
            d
        });
}

fn toml_paths(v: &toml::Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    if !at.is_empty() {
        out.push(at.clone());
    }
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                at.push(k.clone());
                toml_paths(x, at, out);
                at.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(format!("#{i}"));
                toml_paths(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn toml_at<'a>(v: &'a mut toml::Value, path: &[String]) -> Option<&'a mut toml::Value> {
    let Some((first, rest)) = path.split_first() else {
        return Some(v);
    };
    let next = match (v, first.strip_prefix('#')) {
        (toml::Value::Array(a), Some(i)) => a.get_mut(i.parse::<usize>().ok()?)?,
        (toml::Value::Table(t), None) => t.get_mut(first)?,
        _ => return None,
    };
    toml_at(next, rest)
}

fn mutate_toml_value(v: &mut toml::Value, rng: &mut Pcg32) {
    use toml::Value;
    let floats = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -1.0,
        0.0,
        1e-30,
        1e30,
        1e300,
        2.0,
        0.999_999,
    ];
    *v = match (v.clone(), below(rng, 5)) {
        (Value::Float(_) | Value::Integer(_), 0..=2) => {
            if chance(rng, 0.6) {
                Value::Float(floats[below(rng, floats.len())])
            } else {
                Value::Integer(interesting(rng))
            }
        }
        (Value::String(s), 0..=2) => Value::String(
            [
                "",
                "nonexistent",
                "../../../etc/passwd",
                "/etc/passwd",
                "ggx-conductor",
                "rgl",
                "merl",
                "sgd-fit",
                "abc-fit",
                "lambertian",
                "0000000000000000000000000000000000000000000000000000000000000000",
                "scene.gltf",
                "missing.gltf",
            ][below(rng, 13)]
            .to_string()
                + if chance(rng, 0.8) { "" } else { &s },
        ),
        (Value::Array(mut a), 0..=2) if !a.is_empty() => {
            let i = below(rng, a.len());
            match below(rng, 3) {
                0 => {
                    a.remove(i);
                }
                1 => {
                    let x = a[i].clone();
                    a.push(x);
                }
                _ => a[i] = Value::Float(floats[below(rng, floats.len())]),
            }
            Value::Array(a)
        }
        (Value::Table(mut t), 0..=2) if !t.is_empty() => {
            let key = t.keys().nth(below(rng, t.len())).cloned().expect("key");
            if chance(rng, 0.7) {
                t.remove(&key);
            } else {
                t.insert(format!("{key}_extra"), Value::Integer(1));
            }
            Value::Table(t)
        }
        _ => match below(rng, 5) {
            0 => Value::Boolean(true),
            1 => Value::Integer(-1),
            2 => Value::Array(vec![]),
            3 => Value::Table(toml::Table::new()),
            _ => Value::String("x".into()),
        },
    };
}

// -------------------------------------------------------------------- CSV

/// One mutation of a cell, row or the header of a CSV file.
pub fn csv(rng: &mut Pcg32, data: &mut Vec<u8>) {
    let Ok(text) = std::str::from_utf8(data) else {
        bytes(rng, data);
        return;
    };
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        bytes(rng, data);
        return;
    }
    let i = below(rng, lines.len());
    match below(rng, 5) {
        0 => {
            lines.remove(i);
        }
        1 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        _ => {
            let mut cells: Vec<String> = lines[i].split(',').map(str::to_string).collect();
            let c = below(rng, cells.len());
            match below(rng, 4) {
                0 => {
                    cells.remove(c);
                }
                1 => cells.insert(c, "0".into()),
                _ => {
                    cells[c] = [
                        "nan",
                        "NaN",
                        "inf",
                        "-inf",
                        "-1",
                        "0",
                        "1e39",
                        "1e309",
                        "",
                        "x",
                        "-0",
                        "1e-45",
                        "\"",
                        "99999999999",
                    ][below(rng, 14)]
                    .into()
                }
            }
            lines[i] = cells.join(",");
        }
    }
    *data = (lines.join("\n") + "\n").into_bytes();
}

// -------------------------------------------------------------------- PNG

/// CRC-32 (ISO 3309, the PNG chunk checksum; bitwise, reflected 0xEDB88320).
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// One mutation of a PNG: a chunk's data (IHDR fields most often), with its
/// CRC fixed so the decoder reads on; sometimes a raw byte mutation.
pub fn png(rng: &mut Pcg32, data: &mut Vec<u8>) {
    // Chunks: (offset of the length field, data length).
    let mut chunks = Vec::new();
    let mut at = 8;
    while at + 12 <= data.len() {
        let n = u32::from_be_bytes([data[at], data[at + 1], data[at + 2], data[at + 3]]) as usize;
        if at + 12 + n > data.len() {
            break;
        }
        chunks.push((at, n));
        at += 12 + n;
    }
    if chunks.is_empty() || chance(rng, 0.15) {
        bytes(rng, data);
        return;
    }
    let (at, n) = if chance(rng, 0.5) {
        chunks[0]
    } else {
        chunks[below(rng, chunks.len())]
    };
    let mut body = data[at + 4..at + 8 + n].to_vec(); // type + data
    if &body[..4] == b"IHDR" && body.len() >= 17 {
        let field = [4usize, 8, 12, 13, 14, 15, 16][below(rng, 7)];
        if field < 12 {
            let v = [
                0u32,
                1,
                2,
                8192,
                16_384,
                16_385,
                65_535,
                1 << 20,
                i32::MAX as u32,
                u32::MAX,
            ][below(rng, 10)];
            body[field..field + 4].copy_from_slice(&v.to_be_bytes());
        } else {
            body[field] = [0, 1, 2, 3, 4, 6, 8, 16, 255][below(rng, 9)];
        }
    } else if chance(rng, 0.2) {
        // Drop the chunk or duplicate it.
        let chunk: Vec<u8> = data[at..at + 12 + n].to_vec();
        if chance(rng, 0.5) {
            data.drain(at..at + 12 + n);
        } else {
            data.splice(at..at, chunk);
        }
        return;
    } else {
        let len = body.len();
        bytes_in(rng, &mut body, 4..len);
    }
    let crc = crc32(&body);
    let mut chunk = ((body.len() - 4) as u32).to_be_bytes().to_vec();
    chunk.extend_from_slice(&body);
    chunk.extend_from_slice(&crc.to_be_bytes());
    data.splice(at..at + 12 + n, chunk);
}

// -------------------------------------------------------------------- GLB

/// One mutation of a GLB container: its JSON chunk (as JSON), its binary
/// chunk (as words), or its header, with chunk and file lengths kept right
/// unless the header itself is the target.
pub fn glb(rng: &mut Pcg32, data: &mut Vec<u8>) {
    let parsed = parse_glb(data);
    let Some((json, bin)) = parsed.filter(|_| !chance(rng, 0.1)) else {
        bytes_in(rng, data, 0..32);
        return;
    };
    let (mut json, mut bin) = (json, bin);
    match below(rng, 10) {
        0..=5 => self::json(rng, &mut json),
        6..=8 => {
            if let Some(b) = bin.as_mut() {
                words(rng, b)
            } else {
                self::json(rng, &mut json)
            }
        }
        _ => {
            if let Some(b) = bin.as_mut() {
                let len = b.len();
                b.truncate(below(rng, len.max(1)));
            }
        }
    }
    *data = build_glb(&json, bin.as_deref());
}

/// The JSON and binary chunks of a GLB file.
pub fn parse_glb(data: &[u8]) -> Option<(Vec<u8>, Option<Vec<u8>>)> {
    let u32_at = |at: usize| {
        data.get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    if data.get(..4)? != b"glTF" {
        return None;
    }
    let json_len = u32_at(12)?;
    let json = data.get(20..20 + json_len)?.to_vec();
    let bin_at = 20 + json_len;
    let bin = u32_at(bin_at).and_then(|n| data.get(bin_at + 8..bin_at + 8 + n).map(<[u8]>::to_vec));
    Some((json, bin))
}

/// A GLB file (version 2) of a JSON chunk and an optional binary chunk.
pub fn build_glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut json = json.to_vec();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if let Some(bin) = bin {
        let mut bin = bin.to_vec();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    let total = out.len() as u32;
    out[8..12].copy_from_slice(&total.to_le_bytes());
    out
}

// ------------------------------------------------------- binary headers

/// One mutation that keeps the file's length (values changed in place, so
/// offsets stay valid and the reader gets past its framing).
pub fn in_place(rng: &mut Pcg32, data: &mut [u8], range: std::ops::Range<usize>) {
    let range = range.start.min(data.len())..range.end.min(data.len());
    if range.is_empty() {
        return;
    }
    let at = range.start + below(rng, range.len());
    match below(rng, 4) {
        0 => data[at] ^= 1 << below(rng, 8),
        1 => data[at] = [0, 1, 0x7f, 0x80, 0xff][below(rng, 5)],
        _ => {
            let width = [2, 4, 8][below(rng, 3)];
            let value = interesting(rng).to_le_bytes();
            let end = (at + width).min(data.len());
            data[at..end].copy_from_slice(&value[..end - at]);
        }
    }
}

/// FNV-1a, 64 bits (the checksum trailer of radcache's `.hsh` tables).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// One mutation of a file ending in an FNV-1a trailer over the rest, the
/// trailer fixed four times in five so the reader gets past it.
pub fn checksummed(rng: &mut Pcg32, data: &mut Vec<u8>, header: usize) {
    if data.len() < 8 || chance(rng, 0.2) {
        header_biased(rng, data, header);
        return;
    }
    let mut body = data[..data.len() - 8].to_vec();
    header_biased(rng, &mut body, header);
    let sum = fnv1a(&body);
    body.extend_from_slice(&sum.to_le_bytes());
    *data = body;
}

/// A cache file (`.rcache`): its 40-byte header, JSON metadata (length at
/// byte 16), records and SHA-256 trailer. Two times in five the metadata is
/// mutated as JSON and its length fixed, else the bytes (biased to the header
/// and metadata); the trailer is recomputed four times in five, so most
/// mutants reach the checks behind the checksum.
pub fn rcache(rng: &mut Pcg32, data: &mut Vec<u8>) {
    const HEADER: usize = 40;
    const TRAILER: usize = 32;
    if data.len() < HEADER + TRAILER {
        bytes(rng, data);
        return;
    }
    let mut body = data[..data.len() - TRAILER].to_vec();
    let meta_len = u32::from_le_bytes([body[16], body[17], body[18], body[19]]) as usize;
    if chance(rng, 0.4) && HEADER + meta_len <= body.len() {
        let mut meta = body[HEADER..HEADER + meta_len].to_vec();
        json(rng, &mut meta);
        let rest = body.split_off(HEADER + meta_len);
        body.truncate(HEADER);
        body[16..20].copy_from_slice(&(meta.len() as u32).to_le_bytes());
        body.extend_from_slice(&meta);
        body.extend_from_slice(&rest);
    } else {
        header_biased(rng, &mut body, (HEADER + meta_len).min(4096));
    }
    if chance(rng, 0.8) {
        let sum = radcache::brdf::library::sha256(&body);
        body.extend_from_slice(&sum);
    } else {
        body.extend_from_slice(&data[data.len() - TRAILER..]);
    }
    *data = body;
}

/// One mutation biased to a binary file's header (EXR attributes, the RGL
/// tensor file's field table, MERL's dimensions): three times in four
/// inside its first `header` bytes.
pub fn header_biased(rng: &mut Pcg32, data: &mut Vec<u8>, header: usize) {
    match below(rng, 8) {
        0..=3 => in_place(rng, data, 0..header),
        4 | 5 => bytes_in(rng, data, 0..header),
        6 => {
            let len = data.len();
            in_place(rng, data, 0..len)
        }
        _ => bytes(rng, data),
    }
}
