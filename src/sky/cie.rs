//! CIE standard general skies (CIE S 011/E:2003 = ISO 15469:2004), the clear types 11-13, as
//! relative luminance L/Lz: the yardstick `daylit bench sky` holds the models against.

/// (a, b, c, d, e) of the gradation and indicatrix functions.
pub fn parameters(sky_type: u32) -> Option<[f64; 5]> {
    Some(match sky_type {
        11 => [-1.0, -0.55, 10.0, -3.0, 0.45],
        12 => [-1.0, -0.32, 10.0, -3.0, 0.45],
        13 => [-1.0, -0.32, 16.0, -3.0, 0.30],
        _ => return None,
    })
}

/// L/Lz for a view at zenith angle `z` and angle `chi` from the sun, with the sun at zenith
/// angle `zs` (radians).
pub fn relative_luminance(p: [f64; 5], z: f64, chi: f64, zs: f64) -> f64 {
    let [a, b, c, d, e] = p;
    let gradation = |z: f64| 1.0 + a * (b / z.cos()).exp();
    let indicatrix = |x: f64| 1.0 + c * ((d * x).exp() - (d * std::f64::consts::FRAC_PI_2).exp()) + e * x.cos().powi(2);
    indicatrix(chi) * gradation(z) / (indicatrix(zs) * gradation(0.0))
}
