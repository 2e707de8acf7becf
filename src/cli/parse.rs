//! Value parsers of the command-line arguments: numbers must be finite, lists have the
//! length they name. clap reports their `Err` text as the argument's problem.

/// Parses "a,b,c,d" into four finite numbers.
pub fn parse_four(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<&str> = s.split(',').map(str::trim).collect();
    if v.len() != 4 {
        return Err(format!(
            "expected 4 comma-separated values, got {} in '{s}'",
            v.len()
        ));
    }
    let mut out = [0.0; 4];
    for (o, t) in out.iter_mut().zip(&v) {
        *o = t
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("'{t}' is not a finite number"))?;
    }
    Ok(out)
}

/// Parses a finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("'{s}' is not a finite number"))
}

/// Parses X,Y,Z (mm), each within the app's coordinate limit.
pub fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|c| parse_finite(c.trim()))
        .collect::<Result<_, _>>()?;
    let p = <[f64; 3]>::try_from(v).map_err(|_| format!("'{s}' is not X,Y,Z"))?;
    let limit = crate::app::autotest::MAX_COORD_MM;
    if p.iter().any(|c| c.abs() > limit) {
        return Err(format!("'{s}' is beyond ±{limit} mm"));
    }
    Ok(p)
}
