//! Parsers for the CLI's values; each error names what is wrong (clap adds the flag).

use texmap::filter::FilterKind;
use texmap::mapping::Homography;
use texmap::texture::MAX_SIDE;
use texmap::WrapMode;

/// A reference pixel filter by name: `box` or `gaussian`.
pub fn pixel_filter(s: &str) -> Result<texmap::reference::PixelFilter, String> {
    use texmap::reference::PixelFilter;
    PixelFilter::ALL
        .into_iter()
        .find(|f| f.name() == s)
        .ok_or_else(|| format!("unknown pixel filter {s:?}; valid: box, gaussian"))
}

/// A `WxH` size, each side in 1..=65535 and the area within texmap's limit.
pub fn size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("{s:?} is not of the form WxH"))?;
    let side = |t: &str, which: &str| -> Result<u32, String> {
        let n: u64 = t.trim().parse().map_err(|_| format!("{which} {t:?} is not a whole number"))?;
        if n == 0 || n > u64::from(MAX_SIDE) {
            return Err(format!("{which} {n} is outside 1..={MAX_SIDE}"));
        }
        Ok(n as u32)
    };
    let (w, h) = (side(w, "width")?, side(h, "height")?);
    texmap::texture::check_size("size", w, h).map_err(|e| strip_name(&e.to_string()))?;
    Ok((w, h))
}

/// Comma-separated finite numbers, exactly `n` of them (or between `min` and `n`).
fn numbers(s: &str, min: usize, n: usize) -> Result<Vec<f64>, String> {
    let values = s
        .split(',')
        .map(|t| {
            let v: f64 = t.trim().parse().map_err(|_| format!("{:?} is not a number", t.trim()))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{:?} is not finite", t.trim()))
            }
        })
        .collect::<Result<Vec<f64>, String>>()?;
    if values.len() < min || values.len() > n {
        let want = if min == n { format!("{n}") } else { format!("{min} to {n}") };
        return Err(format!("expected {want} comma-separated numbers, got {}", values.len()));
    }
    Ok(values)
}

/// Four corners `"x0,y0 x1,y1 x2,y2 x3,y3"`.
pub fn quad(s: &str) -> Result<[[f64; 2]; 4], String> {
    let corners: Vec<&str> = s.split_whitespace().collect();
    if corners.len() != 4 {
        return Err(format!("expected 4 corners \"x,y\" separated by spaces, got {}", corners.len()));
    }
    let mut out = [[0.0; 2]; 4];
    for (slot, c) in out.iter_mut().zip(&corners) {
        let v = numbers(c, 2, 2).map_err(|e| format!("corner {c:?}: {e}"))?;
        *slot = [v[0], v[1]];
    }
    Ok(out)
}

/// Nine numbers, row-major, checked to be a usable (non-singular, finite) homography.
pub fn homography(s: &str) -> Result<Homography, String> {
    let v = numbers(s, 9, 9)?;
    Homography::from_rows([[v[0], v[1], v[2]], [v[3], v[4], v[5]], [v[6], v[7], v[8]]])
        .map_err(|e| strip_name(&e.to_string()))
}

/// `R,G,B` or `R,G,B,A`, each in 0..=1.
pub fn border(s: &str) -> Result<[f64; 4], String> {
    let v = numbers(s, 3, 4)?;
    if let Some(bad) = v.iter().find(|c| !(0.0..=1.0).contains(*c)) {
        return Err(format!("component {bad} is outside 0..=1"));
    }
    Ok([v[0], v[1], v[2], v.get(3).copied().unwrap_or(1.0)])
}

/// A filter name (the valid ones are listed on error).
pub fn filter(s: &str) -> Result<FilterKind, String> {
    s.parse().map_err(|e: texmap::Error| strip_name(&e.to_string()))
}

/// A wrap mode, `MODE` or `MODE_S,MODE_T`.
pub fn wrap(s: &str) -> Result<WrapMode, String> {
    s.parse().map_err(|e: texmap::Error| strip_name(&e.to_string()))
}

/// Drop a library message's leading `name: ` (clap names the flag instead).
pub fn strip_name(msg: &str) -> String {
    match msg.split_once(": ") {
        Some((head, rest)) if !head.contains(' ') => rest.to_string(),
        _ => msg.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(size("640x480"), Ok((640, 480)));
        assert!(size("0x480").unwrap_err().contains("width 0"));
        assert!(size("640x65536").unwrap_err().contains("height 65536"));
        assert!(size("640").is_err());
        assert!(size("axb").is_err());
    }

    #[test]
    fn quads_and_numbers() {
        assert_eq!(quad("0,0 1,0 1,1 0,1").unwrap()[2], [1.0, 1.0]);
        assert!(quad("0,0 1,0 1,1").unwrap_err().contains("4 corners"));
        assert!(quad("0,0 1,0 1,1 0,x").unwrap_err().contains("\"x\" is not a number"));
        assert!(quad("0,0 1,0 1,1 0,nan").unwrap_err().contains("not finite"));
        assert_eq!(border("1,0,0"), Ok([1.0, 0.0, 0.0, 1.0]));
        assert!(border("2,0,0").is_err());
    }
}
