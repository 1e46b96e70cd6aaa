//! Channel patterns: which of a recording's channels a feature-set block takes.
//!
//! A pattern is a shell-style pattern matched against a full channel name
//! (`SENSOR.CHANNEL`) as Python's `fnmatch.fnmatchcase` matches it: `*` any run of
//! characters, `?` one character, `[seq]` one character of `seq` (ranges `a-z`), `[!seq]`
//! one character not in it, anything else itself (case-sensitive, `/` and `.` plain
//! characters). A `[` without a closing `]` is a plain `[`. The set is read exactly as
//! `fnmatch.translate` reads it (a `]` first in the set is a member, a range whose ends
//! are in the wrong order is dropped), so every pattern selects the channels Python
//! selects (`tests/features/test_channel_pattern.py` checks it against `fnmatch` with
//! hypothesis).
//!
//! [`resolve`] is `hexfeat.features.featureset.resolve`: pattern after pattern, each
//! pattern's matches in the recording's order, each channel once; a pattern that matches
//! nothing is an error naming it.

use crate::error::{Error, Result};

/// One piece of a pattern.
#[derive(Debug, Clone, PartialEq)]
enum Token {
    /// `*`: any run of characters.
    Star,
    /// `?`: any one character.
    Any,
    Char(char),
    /// `[...]`: one character in (or, negated, not in) the ranges.
    Set {
        negated: bool,
        ranges: Vec<(char, char)>,
    },
}

/// A compiled pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelPattern {
    tokens: Vec<Token>,
}

/// The character class `fnmatch.translate` writes for `[` + `body` + `]` (`body` without
/// the brackets, its `!` included), as (negated, ranges); `None` for a class that never
/// matches (`(?!)`).
fn set_of(body: &[char]) -> Option<(bool, Vec<(char, char)>)> {
    // The regex class text Python builds: each item an (escaped?, char).
    let mut items: Vec<(bool, char)> = Vec::new();
    if !body.contains(&'-') {
        items.extend(body.iter().map(|&c| (false, c)));
    } else {
        let mut chunks: Vec<Vec<char>> = Vec::new();
        let mut i = 0;
        let mut k = if body.first() == Some(&'!') { 2 } else { 1 };
        while let Some(p) = (k.min(body.len())..body.len()).find(|&p| body[p] == '-') {
            chunks.push(body[i..p].to_vec());
            i = p + 1;
            k = p + 3;
        }
        let chunk = body[i.min(body.len())..].to_vec();
        if !chunk.is_empty() {
            chunks.push(chunk);
        } else if let Some(last) = chunks.last_mut() {
            last.push('-');
        }
        // Remove empty ranges (their ends in the wrong order), as Python does.
        let mut k = chunks.len();
        while k > 1 {
            k -= 1;
            let (a, b) = (chunks[k - 1].last().copied(), chunks[k].first().copied());
            if let (Some(a), Some(b)) = (a, b) {
                if a > b {
                    let mut merged = chunks[k - 1][..chunks[k - 1].len() - 1].to_vec();
                    merged.extend_from_slice(&chunks[k][1..]);
                    chunks[k - 1] = merged;
                    chunks.remove(k);
                }
            }
        }
        for (n, ch) in chunks.iter().enumerate() {
            if n > 0 {
                items.push((false, '-')); // the range operator between two chunks
            }
            // inside a chunk, a '-' is escaped (a member)
            items.extend(ch.iter().map(|&c| (c == '-', c)));
        }
    }
    if items.is_empty() {
        return None;
    }
    let negated = items[0] == (false, '!');
    if negated && items.len() == 1 {
        // `[!]`: Python writes `.`, any character
        return Some((true, Vec::new()));
    }
    let rest = if negated { &items[1..] } else { &items[..] };
    // Read the class as `re` does: an unescaped '-' between two members is a range.
    let mut ranges = Vec::new();
    let mut j = 0;
    while j < rest.len() {
        let (_, lo) = rest[j];
        if j + 2 < rest.len() && rest[j + 1] == (false, '-') {
            ranges.push((lo, rest[j + 2].1));
            j += 3;
        } else {
            ranges.push((lo, lo));
            j += 1;
        }
    }
    Some((negated, ranges))
}

impl ChannelPattern {
    /// Compile `pattern` (any text; a pattern is never malformed, as in `fnmatch`).
    pub fn new(pattern: &str) -> Self {
        let p: Vec<char> = pattern.chars().collect();
        let mut tokens = Vec::new();
        let mut i = 0;
        while i < p.len() {
            let c = p[i];
            i += 1;
            match c {
                '*' => {
                    if tokens.last() != Some(&Token::Star) {
                        tokens.push(Token::Star);
                    }
                }
                '?' => tokens.push(Token::Any),
                '[' => {
                    let mut j = i;
                    if j < p.len() && p[j] == '!' {
                        j += 1;
                    }
                    if j < p.len() && p[j] == ']' {
                        j += 1;
                    }
                    while j < p.len() && p[j] != ']' {
                        j += 1;
                    }
                    if j >= p.len() {
                        tokens.push(Token::Char('['));
                    } else {
                        match set_of(&p[i..j]) {
                            Some((negated, ranges)) => tokens.push(Token::Set { negated, ranges }),
                            // never matches: a set of no character
                            None => tokens.push(Token::Set {
                                negated: false,
                                ranges: Vec::new(),
                            }),
                        }
                        i = j + 1;
                    }
                }
                c => tokens.push(Token::Char(c)),
            }
        }
        ChannelPattern { tokens }
    }

    /// Whether the whole of `name` matches.
    pub fn matches(&self, name: &str) -> bool {
        let s: Vec<char> = name.chars().collect();
        // Iterative glob matching with one backtrack point per star (linear-ish).
        let (mut ti, mut si) = (0, 0);
        let mut star: Option<(usize, usize)> = None;
        while si < s.len() {
            let step = match self.tokens.get(ti) {
                Some(Token::Star) => {
                    star = Some((ti, si));
                    ti += 1;
                    continue;
                }
                Some(Token::Any) => true,
                Some(Token::Char(c)) => *c == s[si],
                Some(Token::Set { negated, ranges }) => {
                    let inside = ranges.iter().any(|&(lo, hi)| lo <= s[si] && s[si] <= hi);
                    inside != *negated
                }
                None => false,
            };
            if step {
                ti += 1;
                si += 1;
            } else if let Some((st, ss)) = star {
                ti = st + 1;
                si = ss + 1;
                star = Some((st, ss + 1));
            } else {
                return false;
            }
        }
        self.tokens[ti..].iter().all(|t| *t == Token::Star)
    }
}

/// The channels `patterns` select among `channels`, as indices into `channels`:
/// pattern after pattern, each pattern's matches in the recording's order, each channel
/// name once (a repeated name is its first index). A pattern matching nothing is an
/// error naming it and the channels.
pub fn resolve<P: AsRef<str>, C: AsRef<str>>(patterns: &[P], channels: &[C]) -> Result<Vec<usize>> {
    let mut out: Vec<usize> = Vec::new();
    for p in patterns {
        let pat = ChannelPattern::new(p.as_ref());
        let hits: Vec<usize> = (0..channels.len())
            .filter(|&i| pat.matches(channels[i].as_ref()))
            .collect();
        if hits.is_empty() {
            let names: Vec<&str> = channels.iter().map(AsRef::as_ref).collect();
            return Err(Error::model(
                "channels",
                format!("pattern {:?} matches no channel of {names:?}", p.as_ref()),
            ));
        }
        for i in hits {
            let name = channels[i].as_ref();
            let first = (0..channels.len())
                .find(|&j| channels[j].as_ref() == name)
                .unwrap_or(i);
            if !out.contains(&first) {
                out.push(first);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(p: &str, s: &str) -> bool {
        ChannelPattern::new(p).matches(s)
    }

    #[test]
    fn patterns_match_as_fnmatchcase() {
        // each case's answer is fnmatch.fnmatchcase(s, p) in CPython 3.11
        let cases = [
            ("imu.*", "imu.ax", true),
            ("imu.*", "pro.ax", false),
            ("*", "", true),
            ("imu.a?", "imu.ax", true),
            ("imu.a?", "imu.axx", false),
            ("imu.[aw]x", "imu.wx", true),
            ("imu.[!aw]x", "imu.wx", false),
            ("imu.[!aw]x", "imu.bx", true),
            ("[a-c]", "b", true),
            ("[c-a]", "b", false),
            ("[]]", "]", true),
            ("[!]]", "]", false),
            ("[!]]", "a", true),
            ("[", "[", true),
            ("a[b", "a[b", true),
            ("[!]", "!", false),
            ("[a-]", "-", true),
            ("[-a]", "-", true),
            ("[a-c-e]", "-", true),
            ("[a-c-e]", "d", false),
            ("[a-c-e]", "e", true),
            ("*.kn*ee", "leg.knee", true),
            ("*a*a", "aaa", true),
            ("IMU.*", "imu.ax", false),
            ("a*b*c", "abxbc", true),
            ("a*b*c", "abxbd", false),
        ];
        for (p, s, want) in cases {
            assert_eq!(m(p, s), want, "fnmatchcase({s:?}, {p:?})");
        }
    }

    #[test]
    fn resolve_is_pattern_order_then_recording_order_each_once() {
        let chans = ["imu.wx", "imu.ax", "pro.vl", "imu.ay"];
        assert_eq!(resolve(&["imu.a*", "imu.*"], &chans).unwrap(), [1, 3, 0]);
        assert_eq!(resolve(&["pro.*", "*"], &chans).unwrap(), [2, 0, 1, 3]);
        let e = resolve(&["leg.*"], &chans).unwrap_err();
        assert!(
            e.to_string().contains("\"leg.*\" matches no channel"),
            "{e}"
        );
    }
}
