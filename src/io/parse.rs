//! Parsers for command-line values. They return `String` errors so that clap's `value_parser`
//! can use them directly and print them after the argument name.

/// Parses `WIDTHxHEIGHT` (e.g. `640x480`; `X` also accepted), both positive integers.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!("invalid size '{s}': expected WIDTHxHEIGHT with positive integers, e.g. 640x480")
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    // u32::from_str accepts a leading '+'; a size like "+640x480" is almost surely a typo.
    let side = |t: &str| {
        if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        t.parse::<u32>().ok().filter(|&v| v > 0)
    };
    match (side(w), side(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(bad()),
    }
}

/// Parses `X,Y` (e.g. `320.5,240`), two finite numbers, as used by `--center`. Whitespace around
/// either number is allowed.
pub fn parse_point(s: &str) -> Result<(f32, f32), String> {
    let bad = || format!("invalid point '{s}': expected X,Y with finite numbers, e.g. 320,240");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    let coord = |t: &str| t.trim().parse::<f32>().ok().filter(|v| v.is_finite());
    match (coord(x), coord(y)) {
        (Some(x), Some(y)) => Ok((x, y)),
        _ => Err(bad()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(parse_size("640x480"), Ok((640, 480)));
        assert_eq!(parse_size("1X2"), Ok((1, 2)));
        for bad in [
            "",
            "640",
            "640x",
            "x480",
            "0x480",
            "640x0",
            "-1x5",
            "+640x480",
            "6 40x480",
            "640x480x3",
            "1.5x2",
            "99999999999x1",
            "axb",
        ] {
            let e = parse_size(bad).unwrap_err();
            assert!(e.contains(&format!("'{bad}'")), "{bad}: {e}");
        }
    }

    #[test]
    fn points() {
        assert_eq!(parse_point("320.5,240"), Ok((320.5, 240.0)));
        assert_eq!(parse_point(" -1 , 2e1 "), Ok((-1.0, 20.0)));
        for bad in ["", "1", "1,", ",2", "a,b", "1,2,3", "nan,1", "1,inf"] {
            assert!(parse_point(bad).is_err(), "{bad}");
        }
    }
}
