//! Millimetres at the interfaces, SI inside: every conversion between the two goes through
//! these functions, so a bare `1e-3` in the code is never a unit change.

// Both directions multiply (by 1e-3 and by 1e3): the two are not exact inverses in
// floating point, and multiplying is what every result on record was computed with.
// An nalgebra vector converts with `v.map(mm_to_m)`: the same per-component product as
// `v * 1e-3`.

/// Millimetres to metres.
pub fn mm_to_m(mm: f64) -> f64 {
    mm * 1e-3
}

/// Metres to millimetres.
pub fn m_to_mm(m: f64) -> f64 {
    m * 1e3
}

/// A point or vector in millimetres to metres.
pub fn mm3_to_m(mm: [f64; 3]) -> [f64; 3] {
    mm.map(mm_to_m)
}

/// A point or vector in metres to millimetres.
pub fn m3_to_mm(m: [f64; 3]) -> [f64; 3] {
    m.map(m_to_mm)
}

/// A volume in cubic metres to cubic millimetres (volumes in messages).
pub fn volume_m3_to_mm3(m3: f64) -> f64 {
    m3 * 1e9
}

/// Seconds to milliseconds (timings in reports).
pub fn s_to_ms(s: f64) -> f64 {
    s * 1e3
}

/// Milliseconds to seconds. It divides, where the other conversions multiply: the app's
/// budget slider has always turned its milliseconds into seconds so.
pub fn ms_to_s(ms: f64) -> f64 {
    ms / 1e3
}

/// How often per second something happens that lasts `period_ms` (frames per second of a
/// frame time).
pub fn per_s_from_ms(period_ms: f64) -> f64 {
    1e3 / period_ms
}
