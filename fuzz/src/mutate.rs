//! The mutator: seeded (the same seed gives the same inputs) stacks of byte-level edits (bit flips,
//! interesting bytes, inserts, deletes, duplicated and repeated chunks, truncation), token-level
//! edits (a dictionary token inserted, a number swapped for an edge value, a word for another word),
//! a nesting edit (a range wrapped in thousands of brackets of some format) and line-level edits that keep the format's structure (a line of another corpus file inserted,
//! lines deleted or swapped, two files spliced).

use resgen_runtime::rng::SplitMix64;

use crate::dictionary::{NUMBERS, SPECIAL};

/// Bytes worth trying in place of any other.
const BYTES: &[u8] = b"\0\xff\x7f\x80\n\r\t \"'<>/{}[]()=,;:.-+eE0123456789#&*^";

/// Brackets that nest in some format, for the nesting edit.
const PAIRS: &[(&str, &str)] = &[
    ("<a>", "</a>"),
    ("<link name=\"n\">", "</link>"),
    ("<visual>", "</visual>"),
    ("[", "]"),
    ("{", "}"),
    ("(", ")"),
    ("(*", "*)"),
    ("{\"a\": ", "}"),
    ("[[", "]]"),
    ("sin(", ")"),
    ("-", ""),
];

/// Produces new inputs from old ones.
pub struct Mutator {
    rng: SplitMix64,
    dictionary: &'static [&'static str],
    max_len: usize,
}

/// Byte ranges of the lines of `v`, each with its `\n`.
fn lines(v: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, b) in v.iter().enumerate() {
        if *b == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < v.len() {
        out.push((start, v.len()));
    }
    out
}

/// Byte ranges of the maximal runs of `v` whose bytes are `accept`ed, keeping those `keep` likes.
fn spans(v: &[u8], accept: impl Fn(u8) -> bool, keep: impl Fn(&[u8]) -> bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < v.len() {
        if accept(v[i]) {
            let start = i;
            while i < v.len() && accept(v[i]) {
                i += 1;
            }
            if keep(&v[start..i]) {
                out.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

fn numbers(v: &[u8]) -> Vec<(usize, usize)> {
    spans(v, |b| b.is_ascii_digit() || b"+-.eE".contains(&b), |s| s.iter().any(u8::is_ascii_digit))
}

fn words(v: &[u8]) -> Vec<(usize, usize)> {
    spans(v, |b| b.is_ascii_alphanumeric() || b == b'_', |s| s[0].is_ascii_alphabetic())
}

impl Mutator {
    /// A mutator drawing from `seed`, inserting tokens of `dictionary`, making inputs of at most
    /// `max_len` bytes.
    pub fn new(seed: u64, dictionary: &'static [&'static str], max_len: usize) -> Self {
        Mutator { rng: SplitMix64::new(seed), dictionary, max_len }
    }

    /// A number in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        self.rng.below(n)
    }

    /// A new input: `input` with 1 to 8 stacked edits (fewer more often), `others` (the pool)
    /// lending lines and splices.
    pub fn mutate(&mut self, input: &[u8], others: &[Vec<u8>]) -> Vec<u8> {
        let mut v = input.to_vec();
        let mut count = 1;
        while count < 8 && self.rng.below(2) == 0 {
            count += 1;
        }
        for _ in 0..count {
            self.once(&mut v, others);
            if v.len() > self.max_len {
                v.truncate(self.max_len);
            }
        }
        v
    }

    fn pos(&mut self, v: &[u8]) -> usize {
        self.rng.below(v.len() + 1)
    }

    /// A range of `v` of at most `max` bytes (short ones more often).
    fn range(&mut self, v: &[u8], max: usize) -> (usize, usize) {
        let start = self.rng.below(v.len());
        let room = (v.len() - start.min(v.len())).min(max).max(1);
        let upto = self.rng.below(room) + 1;
        let len = 1 + self.rng.below(upto);
        (start, (start + len).min(v.len()))
    }

    fn token(&mut self) -> &'static str {
        match self.rng.below(10) {
            0..=5 => self.dictionary[self.rng.below(self.dictionary.len())],
            6..=8 => NUMBERS[self.rng.below(NUMBERS.len())],
            _ => SPECIAL[self.rng.below(SPECIAL.len())],
        }
    }

    /// A line boundary of `v` (or any position, one time in four).
    fn line_pos(&mut self, v: &[u8]) -> usize {
        let l = lines(v);
        if l.is_empty() || self.rng.below(4) == 0 {
            return self.pos(v);
        }
        l[self.rng.below(l.len())].0
    }

    fn other<'o>(&mut self, others: &'o [Vec<u8>]) -> Option<&'o [u8]> {
        (!others.is_empty()).then(|| others[self.rng.below(others.len())].as_slice())
    }

    /// Line-level edit `which` (0 to 4) of `v`: a line of `others` inserted (0, 1), a line deleted
    /// (2), two lines swapped (3), or `v` cut at a line and continued with the rest of another input.
    fn line_edit(&mut self, which: usize, v: &mut Vec<u8>, others: &[Vec<u8>]) {
        match which {
            0 | 1 => {
                if let Some(o) = self.other(others) {
                    let l = lines(o);
                    if !l.is_empty() {
                        let (a, b) = l[self.rng.below(l.len())];
                        let line = o[a..b].to_vec();
                        let at = self.line_pos(v);
                        v.splice(at..at, line);
                    }
                }
            }
            2 => {
                let l = lines(v);
                if !l.is_empty() {
                    let (a, b) = l[self.rng.below(l.len())];
                    v.drain(a..b);
                }
            }
            3 => {
                let l = lines(v);
                if l.len() >= 2 {
                    let (i, j) = (self.rng.below(l.len()), self.rng.below(l.len()));
                    let (first, second) = if l[i].0 <= l[j].0 { (l[i], l[j]) } else { (l[j], l[i]) };
                    if first.1 <= second.0 {
                        let mut out = v[..first.0].to_vec();
                        out.extend_from_slice(&v[second.0..second.1]);
                        out.extend_from_slice(&v[first.1..second.0]);
                        out.extend_from_slice(&v[first.0..first.1]);
                        out.extend_from_slice(&v[second.1..]);
                        *v = out;
                    }
                }
            }
            _ => {
                if let Some(o) = self.other(others) {
                    let cut = self.line_pos(v);
                    let from = self.line_pos(o);
                    v.truncate(cut);
                    v.extend_from_slice(&o[from..]);
                }
            }
        }
    }

    /// One edit of `v`.
    fn once(&mut self, v: &mut Vec<u8>, others: &[Vec<u8>]) {
        match self.rng.below(19) {
            0 if !v.is_empty() => {
                let i = self.rng.below(v.len());
                v[i] ^= 1 << self.rng.below(8);
            }
            1 if !v.is_empty() => {
                let i = self.rng.below(v.len());
                v[i] = BYTES[self.rng.below(BYTES.len())];
            }
            2 => {
                let at = self.pos(v);
                let n = 1 + self.rng.below(8);
                let bytes: Vec<u8> = (0..n).map(|_| self.rng.next_u64() as u8).collect();
                v.splice(at..at, bytes);
            }
            3 | 4 if !v.is_empty() => {
                let (a, b) = self.range(v, 64);
                v.drain(a..b);
            }
            5 if !v.is_empty() => {
                let (a, b) = self.range(v, 256);
                let chunk = v[a..b].to_vec();
                let at = self.pos(v);
                v.splice(at..at, chunk);
            }
            6 => {
                // A chunk repeated up to 4096 times: deep nesting, long lines, many rows.
                let chunk = if v.is_empty() || self.rng.below(2) == 0 {
                    self.token().as_bytes().to_vec()
                } else {
                    let (a, b) = self.range(v, 16);
                    v[a..b].to_vec()
                };
                let times = 2usize << self.rng.below(11);
                let at = self.pos(v);
                let budget = self.max_len.saturating_sub(v.len()) / chunk.len().max(1);
                v.splice(at..at, chunk.repeat(times.min(budget)));
            }
            7..=9 => {
                let t = self.token().as_bytes();
                let at = if self.rng.below(2) == 0 { self.line_pos(v) } else { self.pos(v) };
                v.splice(at..at, t.iter().copied());
            }
            10 => {
                let n = numbers(v);
                if !n.is_empty() {
                    let (a, b) = n[self.rng.below(n.len())];
                    let with = NUMBERS[self.rng.below(NUMBERS.len())].as_bytes();
                    v.splice(a..b, with.iter().copied());
                }
            }
            11 => {
                let w = words(v);
                if !w.is_empty() {
                    let (a, b) = w[self.rng.below(w.len())];
                    let with = if self.rng.below(2) == 0 {
                        let (c, d) = w[self.rng.below(w.len())];
                        v[c..d].to_vec()
                    } else {
                        let t = self.token().as_bytes();
                        let tw = words(t);
                        match tw.first() {
                            Some(&(c, d)) => t[c..d].to_vec(),
                            None => t.to_vec(),
                        }
                    };
                    v.splice(a..b, with);
                }
            }
            n @ 12..=16 => self.line_edit(n - 12, v, others),
            17 => {
                // A range wrapped in up to 16384 brackets: deep nesting that stays well-formed.
                let (open, close) = PAIRS[self.rng.below(PAIRS.len())];
                let times = 1usize << self.rng.below(15);
                let budget = self.max_len.saturating_sub(v.len()) / (open.len() + close.len());
                let times = times.min(budget);
                let (a, b) = if v.is_empty() { (0, 0) } else { self.range(v, v.len()) };
                v.splice(b..b, close.repeat(times).into_bytes());
                v.splice(a..a, open.repeat(times).into_bytes());
            }
            _ => {
                if !v.is_empty() {
                    let at = self.rng.below(v.len());
                    v.truncate(at);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_inputs() {
        let seed = b"<robot name=\"r\">\n<link name=\"a\"/>\n</robot>\n".to_vec();
        let run = |s| {
            let mut m = Mutator::new(s, crate::dictionary::URDF, 4096);
            (0..200).map(|_| m.mutate(&seed, std::slice::from_ref(&seed))).collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        assert!(run(7).iter().all(|v| v.len() <= 4096));
    }

    #[test]
    fn spans_of_numbers_and_words() {
        assert_eq!(numbers(b"a=1.5e-3 b=-2 c=e"), vec![(2, 8), (11, 13)]);
        assert_eq!(words(b"a=1 bc_d 9x"), vec![(0, 1), (4, 8)]);
        assert_eq!(lines(b"a\nb\nc"), vec![(0, 2), (2, 4), (4, 5)]);
    }
}
