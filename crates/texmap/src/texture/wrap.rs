//! Wrap modes: what a texel index outside the texture reads.

use std::fmt;
use std::str::FromStr;

use glam::Vec4;

use crate::error::Error;
use crate::texture::Rgba;

/// How one axis treats indices outside `0..size`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// Periodic: index `i` reads `i mod size`.
    #[default]
    Repeat,
    /// The nearest edge texel (OpenCV's `BORDER_REPLICATE`).
    Clamp,
    /// Reflected with the edge texel repeated, period `2·size`: `…cba|abc…xyz|zyx…`
    /// (OpenGL's `MIRRORED_REPEAT`, OpenCV's `BORDER_REFLECT`).
    Mirror,
    /// A constant colour, [`WrapMode::border`] (OpenCV's `BORDER_CONSTANT`).
    Border,
}

impl Wrap {
    /// All modes, in the order they are documented.
    pub const ALL: [Wrap; 4] = [Wrap::Repeat, Wrap::Clamp, Wrap::Mirror, Wrap::Border];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::Clamp => "clamp",
            Wrap::Mirror => "mirror",
            Wrap::Border => "border",
        }
    }

    /// The in-range index that `i` reads, or `None` when it reads the border colour.
    ///
    /// `size` is at least 1 (guaranteed by [`crate::Image`]).
    #[inline]
    pub fn resolve(self, i: i32, size: u32) -> Option<u32> {
        let n = size as i32;
        if (0..n).contains(&i) {
            return Some(i as u32);
        }
        match self {
            Wrap::Repeat => Some(i.rem_euclid(n) as u32),
            Wrap::Clamp => Some(i.clamp(0, n - 1) as u32),
            Wrap::Mirror => {
                // Period 2n; the second half runs backwards. Done in i64 so 2n cannot overflow.
                let period = 2 * i64::from(n);
                let k = i64::from(i).rem_euclid(period);
                Some(if k < i64::from(n) { k } else { period - 1 - k } as u32)
            }
            Wrap::Border => None,
        }
    }
}

impl fmt::Display for Wrap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Wrap {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        Wrap::ALL.into_iter().find(|w| w.name() == s).ok_or_else(|| {
            Error::invalid(
                "wrap",
                format!("unknown wrap mode {s:?}; valid modes: repeat, clamp, mirror, border"),
            )
        })
    }
}

/// Wrap modes for both axes and the border colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapMode {
    /// Along u (columns).
    pub s: Wrap,
    /// Along v (rows).
    pub t: Wrap,
    /// What [`Wrap::Border`] reads, premultiplied linear RGBA. Also the value of screen pixels
    /// with no pre-image (behind the eye, past the horizon).
    pub border: Rgba,
}

impl WrapMode {
    /// The same mode on both axes, transparent black border.
    pub fn uniform(wrap: Wrap) -> Self {
        Self { s: wrap, t: wrap, border: Vec4::ZERO }
    }

    /// This mode with another border colour.
    pub fn with_border(self, border: Rgba) -> Self {
        Self { border, ..self }
    }
}

impl Default for WrapMode {
    fn default() -> Self {
        Self::uniform(Wrap::Repeat)
    }
}

impl fmt::Display for WrapMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.s == self.t {
            write!(f, "{}", self.s)
        } else {
            write!(f, "{},{}", self.s, self.t)
        }
    }
}

impl FromStr for WrapMode {
    type Err = Error;

    /// `MODE` for both axes or `MODE_S,MODE_T`; the border colour is transparent black.
    fn from_str(s: &str) -> Result<Self, Error> {
        let mut parts = s.split(',');
        let (a, b, rest) = (parts.next(), parts.next(), parts.next());
        match (a, b, rest) {
            (Some(a), None, None) => Ok(Self::uniform(a.trim().parse()?)),
            (Some(a), Some(b), None) => {
                Ok(Self { s: a.trim().parse()?, t: b.trim().parse()?, border: Vec4::ZERO })
            }
            _ => Err(Error::invalid("wrap", format!("{s:?}: expected MODE or MODE_S,MODE_T"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolve_matches_the_definitions() {
        let n = 3;
        let got =
            |w: Wrap| (-7..10).map(|i| w.resolve(i, n).map(|k| k as i32).unwrap_or(-1)).collect::<Vec<_>>();
        // indices -7..=9
        assert_eq!(got(Wrap::Repeat), [2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0]);
        assert_eq!(got(Wrap::Clamp), [0, 0, 0, 0, 0, 0, 0, 0, 1, 2, 2, 2, 2, 2, 2, 2, 2]);
        assert_eq!(got(Wrap::Mirror), [0, 0, 1, 2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0, 1, 2, 2]);
        assert_eq!(got(Wrap::Border), [-1, -1, -1, -1, -1, -1, -1, 0, 1, 2, -1, -1, -1, -1, -1, -1, -1]);
    }

    #[test]
    fn extreme_indices_do_not_overflow() {
        for w in Wrap::ALL {
            for i in [i32::MIN, i32::MIN + 1, -1, i32::MAX] {
                if let Some(k) = w.resolve(i, 65_535) {
                    assert!(k < 65_535);
                }
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for w in Wrap::ALL {
            assert_eq!(w.to_string().parse::<Wrap>().unwrap(), w);
        }
        let m: WrapMode = "repeat,clamp".parse().unwrap();
        assert_eq!((m.s, m.t), (Wrap::Repeat, Wrap::Clamp));
        assert_eq!(m.to_string().parse::<WrapMode>().unwrap(), m);
        let err = "tile".parse::<Wrap>().unwrap_err().to_string();
        assert!(err.contains("wrap") && err.contains("repeat, clamp, mirror, border"), "{err}");
    }
}
