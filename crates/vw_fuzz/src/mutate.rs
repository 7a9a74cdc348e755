//! The mutations: byte-level (as libFuzzer's), text-aware (numbers in TOML and JSON) and
//! structural (parts, splices with seeds).

use crate::rng::Rng;

/// Numbers, as text, that loaders mishandle: signs, zero, type limits and one past them,
/// tiny and huge floats, NaN and infinities (TOML spells them `nan` and `inf`).
pub const INTERESTING_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "255",
    "256",
    "-129",
    "65535",
    "65536",
    "2147483647",
    "-2147483649",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "18446744073709551615",
    "18446744073709551616",
    "1e9",
    "1e12",
    "1e38",
    "3.5e38",
    "1e308",
    "1e-45",
    "1e-300",
    "0.5",
    "-0.5",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "1.0",
    "0.0",
    "-1e9",
];

const INTERESTING_INTS: &[u64] = &[
    0,
    1,
    0x7f,
    0x80,
    0xff,
    0x100,
    0x7fff,
    0x8000,
    0xffff,
    0x1_0000,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0x1_0000_0000,
    i64::MAX as u64,
    u64::MAX,
    u64::MAX - 1,
];

/// Tokens every text format shares.
const TEXT_TOKENS: &[&str] = &[
    "\n", " = ", "\"", "\"\"", "[", "]", "[[", "]]", "{", "}", ",", ":", "true", "false", "null",
    "=", "#", "\\u0000", "'", "\n[x]\n", "\r\n", "\u{feff}", "\u{00e9}",
];

/// Mutates inputs drawn from a target's seeds and dictionary.
#[derive(Debug)]
pub struct Mutator<'a> {
    dict: &'a [Vec<u8>],
    seeds: &'a [Vec<Vec<u8>>],
}

impl<'a> Mutator<'a> {
    pub fn new(dict: &'a [Vec<u8>], seeds: &'a [Vec<Vec<u8>>]) -> Self {
        Self { dict, seeds }
    }

    /// A copy of `base` with one part changed by one to four stacked mutations (or,
    /// rarely, a part dropped, or a part replaced by arbitrary bytes).
    pub fn mutate(&self, base: &[Vec<u8>], rng: &mut Rng) -> Vec<Vec<u8>> {
        let mut input = base.to_vec();
        if input.is_empty() {
            input.push(Vec::new());
        }
        let roll = rng.below(100);
        if roll == 0 && input.len() > 1 {
            input.pop();
            return input;
        }
        let i = rng.below(input.len());
        if roll < 4 {
            let len = rng.below(512);
            input[i] = (0..len).map(|_| rng.byte()).collect();
            return input;
        }
        let stack = 1 + rng.below(4);
        for _ in 0..stack {
            self.mutate_part(&mut input[i], i, rng);
        }
        input
    }

    fn mutate_part(&self, data: &mut Vec<u8>, part: usize, rng: &mut Rng) {
        if data.is_empty() {
            data.push(rng.byte());
            return;
        }
        match rng.below(12) {
            0 => {
                let at = rng.below(data.len());
                data[at] ^= 1 << rng.below(8);
            }
            1 => {
                let at = rng.below(data.len());
                data[at] = *rng.pick(&[0u8, 1, 0x7f, 0x80, 0xff, b'0', b'-', b' ']);
            }
            2 => overwrite_int(data, rng),
            3 => {
                let at = rng.below(data.len());
                let len = 1 + rng.below((data.len() - at).min(64));
                data.drain(at..at + len);
            }
            4 => {
                let at = rng.below(data.len() + 1);
                let len = 1 + rng.below(16);
                let bytes: Vec<u8> = (0..len).map(|_| rng.byte()).collect();
                data.splice(at..at, bytes);
            }
            5 => {
                let from = rng.below(data.len());
                let len = 1 + rng.below((data.len() - from).min(128));
                let chunk = data[from..from + len].to_vec();
                let at = rng.below(data.len() + 1);
                data.splice(at..at, chunk);
            }
            6 | 7 => replace_number(data, rng),
            8 => self.insert_token(data, rng),
            9 => self.splice_seed(data, part, rng),
            10 => data.truncate(rng.below(data.len())),
            _ => {
                let at = rng.below(data.len());
                data[at] = rng.byte();
            }
        }
    }

    fn insert_token(&self, data: &mut Vec<u8>, rng: &mut Rng) {
        let token: Vec<u8> = if !self.dict.is_empty() && rng.below(3) < 2 {
            rng.pick(self.dict).clone()
        } else {
            rng.pick(TEXT_TOKENS).as_bytes().to_vec()
        };
        let at = rng.below(data.len() + 1);
        if rng.below(2) == 0 {
            data.splice(at..at, token);
        } else {
            let end = (at + token.len()).min(data.len());
            data.splice(at..end, token);
        }
    }

    /// This input's head followed by a seed's tail (the same part of another seed).
    fn splice_seed(&self, data: &mut Vec<u8>, part: usize, rng: &mut Rng) {
        let Some(other) = rng.pick(self.seeds).get(part) else {
            return;
        };
        if other.is_empty() {
            return;
        }
        let cut = rng.below(data.len() + 1);
        let from = rng.below(other.len());
        data.truncate(cut);
        data.extend_from_slice(&other[from..]);
    }
}

/// Writes an interesting integer, 1 to 8 bytes wide, little or big endian, at a random
/// offset.
fn overwrite_int(data: &mut [u8], rng: &mut Rng) {
    let width = *rng.pick(&[1usize, 2, 4, 8]);
    if data.len() < width {
        return;
    }
    let mut value = *rng.pick(INTERESTING_INTS);
    if rng.below(4) == 0 {
        value = value.wrapping_add(rng.below(3) as u64).wrapping_sub(1);
    }
    let bytes = if rng.below(2) == 0 {
        value.to_le_bytes()
    } else {
        value.to_be_bytes()
    };
    let at = rng.below(data.len() - width + 1);
    let src = if rng.below(2) == 0 {
        &bytes[..width]
    } else {
        &bytes[8 - width..]
    };
    data[at..at + width].copy_from_slice(src);
}

/// Replaces a number written in text (a run of digits with its sign, point and exponent)
/// with an interesting one; inserts one if the text holds none.
fn replace_number(data: &mut Vec<u8>, rng: &mut Rng) {
    let starts: Vec<usize> = (0..data.len())
        .filter(|&i| data[i].is_ascii_digit() && !continues_number(data, i))
        .collect();
    let new = rng.pick(INTERESTING_NUMBERS).as_bytes().to_vec();
    if starts.is_empty() {
        let at = rng.below(data.len() + 1);
        data.splice(at..at, new);
        return;
    }
    let mut start = *rng.pick(&starts);
    if start > 0 && matches!(data[start - 1], b'-' | b'+') {
        start -= 1;
    }
    let mut end = start + 1;
    while end < data.len() && is_number_byte(data[end]) {
        end += 1;
    }
    data.splice(start..end, new);
}

/// Whether the digit at `i` continues a number begun before it (after a digit, point or
/// separator, or an exponent's `e` or sign).
fn continues_number(data: &[u8], i: usize) -> bool {
    match i.checked_sub(1).map(|j| data[j]) {
        Some(b) if b.is_ascii_digit() || matches!(b, b'.' | b'_') => true,
        Some(b'e' | b'E' | b'+' | b'-') => {
            i >= 2 && matches!(data[i - 2], b'0'..=b'9' | b'e' | b'E')
        }
        _ => false,
    }
}

fn is_number_byte(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'E' | b'_' | b'+' | b'-')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_text_are_replaced_whole() {
        let mut rng = Rng::new(3);
        for _ in 0..200 {
            let mut text = b"a = -12.5e3\n".to_vec();
            replace_number(&mut text, &mut rng);
            let s = String::from_utf8(text).unwrap();
            let value = s.trim_start_matches("a = ").trim_end();
            assert!(INTERESTING_NUMBERS.contains(&value), "{s:?}");
        }
    }
}
