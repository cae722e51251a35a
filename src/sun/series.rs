//! The sun over many instants: SPA's time-dependent part (heliocentric longitude, latitude and
//! radius, nutation, obliquity, aberration: steps 1-11 of Reda & Andreas) evaluated once per
//! node of a uniform time grid and interpolated between nodes, with the site-dependent part
//! (steps 12-15: hour angle, parallax, topocentric zenith and azimuth, refraction) exact for
//! every instant. That part is a few trigonometric functions; the time part is ~2,000 terms,
//! so a series of many instants costs about one site part each.
//!
//! What is interpolated: the geocentric right ascension α (unwrapped), the declination δ, the
//! Earth's radius vector R and the equation of the equinoxes ν − ν₀ (ν, the apparent
//! sidereal time, is its exact mean part ν₀, a polynomial in the UT Julian date, plus nutation
//! Δψ cos ε, which varies slowly). All four are smooth: their fastest terms are nutation's
//! (periods of 5.6, 9.1, 13.7 and 27.6 days, amplitudes under 0.25″) and the Sun's annual
//! motion. Four-point Lagrange interpolation on the middle interval of nodes spaced h apart
//! errs by at most (9/16) h⁴ M₄ / 4! = 0.0234 h⁴ M₄, with M₄ the bound of the fourth
//! derivative: Σ A (2π/P)⁴ over those terms is under 1e-5 °/day⁴, so h = 0.25 day bounds the
//! error of α, δ and ν by 1e-9°, three orders below the 1e-6° the series promises (the tests
//! and `daylit bench sun` measure the worst error against exact SPA).
//!
//! ν at a node is read back from the crate through its public API: at the north pole the
//! topocentric azimuth is 180° + the hour angle, which at longitude 0 is ν − α (the parallax
//! term vanishes there with cos φ to 1e-17).

use chrono::{DateTime, Utc};
use solar_positioning::time::JulianDate;
use solar_positioning::{Location, PreparedPositions, SolarPositions};

use crate::sun;
use crate::sun::SunError;
use crate::sun::{Atmosphere, Site, SunPosition};

/// Node spacing, days (see the module's error bound).
pub const NODE_SPACING_DAYS: f64 = 0.25;
/// Seconds per day.
const DAY_S: f64 = 86_400.0;

/// SPA's time-dependent values at one instant (the angles may lie outside [0, 360): only the
/// hour angle they make is used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimePart {
    /// Geocentric right ascension and declination, degrees.
    pub alpha_deg: f64,
    pub delta_deg: f64,
    /// The Earth's radius vector, AU.
    pub r_au: f64,
    /// Apparent sidereal time at Greenwich, degrees.
    pub nu_deg: f64,
}

/// The UT Julian date of an instant, as the crate computes it.
pub fn julian_date(when: &DateTime<Utc>) -> f64 {
    julian_date_from_unix(when.timestamp(), when.timestamp_subsec_nanos())
}

/// The UT Julian date of Unix seconds and nanoseconds (as `julian_date`, to the bit).
pub fn julian_date_from_unix(seconds: i64, nanos: u32) -> f64 {
    2_440_587.5 + seconds as f64 / DAY_S + f64::from(nanos) / 86_400e9
}

/// Mean sidereal time at Greenwich, degrees (SPA eq. 12, as the crate evaluates it).
pub fn mean_sidereal_time_deg(jd: f64) -> f64 {
    let jc = (jd - 2_451_545.0) / 36_525.0;
    (jc * jc)
        .mul_add(0.000387933 - jc / 38_710_000.0, 360.98564736629f64.mul_add(jd - 2_451_545.0, 280.46061837))
        .rem_euclid(360.0)
}

fn wrap_180(x: f64) -> f64 {
    (x + 180.0).rem_euclid(360.0) - 180.0
}

/// The exact time part at one instant (the crate's SPA).
pub fn exact_time_part(jd: f64, delta_t_s: f64) -> Result<TimePart, SunError> {
    let time = JulianDate::new(jd, delta_t_s).map_err(|e| SunError::Spa(e.to_string()))?;
    let prepared: PreparedPositions =
        SolarPositions::new().for_time_from_julian(time).map_err(|e| SunError::Spa(e.to_string()))?;
    let pole = prepared
        .at(Location { latitude: 90.0, longitude: 0.0 }, 0.0, None)
        .map_err(|e| SunError::Spa(e.to_string()))?;
    let alpha_deg = prepared.right_ascension();
    Ok(TimePart {
        alpha_deg,
        delta_deg: prepared.declination(),
        r_au: prepared.earth_radius_vector().unwrap_or(1.0),
        nu_deg: (pole.azimuth() - 180.0 + alpha_deg).rem_euclid(360.0),
    })
}

/// What SPA's site part needs of the site alone (computed once for a run of instants there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteTerms {
    pub site: Site,
    sin_phi: f64,
    cos_phi: f64,
    x: f64,
    y: f64,
}

impl SiteTerms {
    pub fn new(site: &Site) -> Self {
        const FLATTENING: f64 = 0.99664719;
        const EARTH_RADIUS_M: f64 = 6_378_140.0;
        let phi = site.latitude.to_radians();
        let (sin_phi, cos_phi) = phi.sin_cos();
        let u = (FLATTENING * phi.tan()).atan();
        let (sin_u, cos_u) = u.sin_cos();
        SiteTerms {
            site: *site,
            sin_phi,
            cos_phi,
            y: FLATTENING.mul_add(sin_u, (site.elevation_m / EARTH_RADIUS_M) * sin_phi),
            x: (site.elevation_m / EARTH_RADIUS_M).mul_add(cos_phi, cos_u),
        }
    }
}

/// SPA's site-dependent part (steps 12-15) from the time part: the topocentric position with
/// SPA's refraction. Mirrors the crate's `solar_position` (but for the parallax's series).
pub fn site_part(site: &Site, t: &TimePart, atmosphere: &Atmosphere) -> SunPosition {
    site_part_with(&SiteTerms::new(site), t, atmosphere)
}

/// (Plain products and sums, not `mul_add`: without the FMA instruction in the build's target
/// features, `mul_add` is a library call, and these terms need no fused rounding.)
pub fn site_part_with(terms: &SiteTerms, t: &TimePart, atmosphere: &Atmosphere) -> SunPosition {
    let SiteTerms { site, sin_phi, cos_phi, x, y } = *terms;
    // The hour angle enters only through its sine and cosine: it needs no reduction to a turn.
    let h = (t.nu_deg + site.longitude - t.alpha_deg).to_radians();
    // The equatorial horizontal parallax ξ is ≈ 4.3e-5 rad, so sin ξ = ξ − ξ³/6 to 1e-23.
    let xi = (8.794 / (3600.0 * t.r_au)).to_radians();
    let sin_xi = xi - xi * xi * xi / 6.0;
    let (sin_delta, cos_delta) = t.delta_deg.to_radians().sin_cos();
    let (sin_h, cos_h) = h.sin_cos();
    let denominator = cos_delta - x * sin_xi * cos_h;
    // The parallax in right ascension Δα is under 3e-3° (5e-5 rad), so its atan2, sine and
    // cosine are their series: z − z³/3, Δα − Δα³/6 and 1 − Δα²/2 err by under 1e-20 (the
    // crate calls atan2, sin and cos; the results agree to rounding).
    let z = -x * sin_xi * sin_h / denominator;
    let delta_alpha = z - z * z * z / 3.0;
    let (sin_da, cos_da) = (delta_alpha - delta_alpha.powi(3) / 6.0, 1.0 - 0.5 * delta_alpha * delta_alpha);
    // The topocentric declination δ' = atan2(numerator, denominator): its sine and cosine
    // straight from the two (denominator > 0: cos δ ≥ cos 23.5° against x sin ξ < 5e-5).
    let numerator = (sin_delta - y * sin_xi) * cos_da;
    // Both are within [-1, 1] and the denominator near 1: no overflow for `hypot` to guard.
    let hypot = (numerator * numerator + denominator * denominator).sqrt();
    let (sin_dp, cos_dp) = (numerator / hypot, denominator / hypot);
    // H' = H − Δα by the angle-difference formulas.
    let sin_hp = sin_h * cos_da - cos_h * sin_da;
    let cos_hp = cos_h * cos_da + sin_h * sin_da;
    let cos_zenith = sin_phi * sin_dp + cos_phi * cos_dp * cos_hp;
    let zenith_deg = cos_zenith.clamp(-1.0, 1.0).acos().to_degrees();
    // 180° + atan2 lies in [0, 360]; 360 folds to 0 as rem_euclid would.
    let azimuth_deg = 180.0 + sin_hp.atan2(cos_hp * sin_phi - sin_dp / cos_dp * cos_phi).to_degrees();
    let azimuth_deg = if azimuth_deg >= 360.0 { azimuth_deg - 360.0 } else { azimuth_deg };
    SunPosition {
        zenith_deg,
        apparent_zenith_deg: zenith_deg - sun::spa_refraction_deg(90.0 - zenith_deg, atmosphere),
        azimuth_deg,
    }
}

/// One node: α unwrapped against the previous node, δ, R, and ν − ν₀.
#[derive(Debug, Clone, Copy)]
struct Node {
    alpha: f64,
    delta: f64,
    r: f64,
    equinoxes: f64,
}

/// SPA's time part over a span of UT Julian dates at one ΔT, on nodes `NODE_SPACING_DAYS`
/// apart, for `position` at any instant inside the span.
#[derive(Debug, Clone)]
pub struct SunSeries {
    first_jd: f64,
    delta_t_s: f64,
    nodes: Vec<Node>,
}

impl SunSeries {
    /// Nodes covering `[from_jd, to_jd]` (with one more on each side for the cubic).
    pub fn new(from_jd: f64, to_jd: f64, delta_t_s: f64) -> Result<Self, SunError> {
        if !(from_jd.is_finite() && to_jd.is_finite() && from_jd <= to_jd) {
            return Err(SunError::OutOfRange(format!(
                "sun series: the span {from_jd}..{to_jd} is not a finite interval"
            )));
        }
        let first = ((from_jd / NODE_SPACING_DAYS).floor() - 1.0) * NODE_SPACING_DAYS;
        let count = ((to_jd - first) / NODE_SPACING_DAYS).floor() as usize + 3;
        // The nodes' exact time parts (each a full SPA time part, ~6 µs), on every core for
        // long spans; a short one is not worth waking the pool.
        use rayon::prelude::*;
        let node = |i: usize| exact_time_part(first + i as f64 * NODE_SPACING_DAYS, delta_t_s);
        let exact: Vec<TimePart> = if count >= 64 {
            (0..count).into_par_iter().map(node).collect::<Result<_, _>>()?
        } else {
            (0..count).map(node).collect::<Result<_, _>>()?
        };
        let mut nodes: Vec<Node> = Vec::with_capacity(count);
        for (i, t) in exact.into_iter().enumerate() {
            let jd = first + i as f64 * NODE_SPACING_DAYS;
            let alpha = match nodes.last() {
                Some(prev) => prev.alpha + wrap_180(t.alpha_deg - prev.alpha),
                None => t.alpha_deg,
            };
            let equinoxes = wrap_180(t.nu_deg - mean_sidereal_time_deg(jd));
            nodes.push(Node { alpha, delta: t.delta_deg, r: t.r_au, equinoxes });
        }
        Ok(SunSeries { first_jd: first, delta_t_s, nodes })
    }

    /// How many nodes a span needs (to choose between the series and per-instant SPA).
    pub fn nodes_for(from_jd: f64, to_jd: f64) -> f64 {
        (to_jd - from_jd) / NODE_SPACING_DAYS + 4.0
    }

    pub fn delta_t_s(&self) -> f64 {
        self.delta_t_s
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Whether `jd` lies where the series interpolates.
    pub fn covers(&self, jd: f64) -> bool {
        let s = (jd - self.first_jd) / NODE_SPACING_DAYS;
        s >= 1.0 && s <= (self.nodes.len() - 2) as f64
    }

    /// The interpolated time part at `jd` (inside the span).
    pub fn time_part(&self, jd: f64) -> TimePart {
        let s = (jd - self.first_jd) / NODE_SPACING_DAYS;
        let i = (s.floor() as usize).clamp(1, self.nodes.len() - 3);
        let t = s - i as f64;
        // Lagrange weights of nodes i-1, i, i+1, i+2 at t (0 at node i, 1 at node i+1).
        let w = [
            -t * (t - 1.0) * (t - 2.0) / 6.0,
            (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
            -(t + 1.0) * t * (t - 2.0) / 2.0,
            (t + 1.0) * t * (t - 1.0) / 6.0,
        ];
        let n = &self.nodes[i - 1..i + 3];
        let mix = |f: fn(&Node) -> f64| n.iter().zip(w).map(|(n, w)| f(n) * w).sum::<f64>();
        // α stays unwrapped and ν unreduced (within a turn of [0, 360)): the hour angle
        // ν + λ − α is reduced once, in the site part.
        TimePart {
            alpha_deg: mix(|n| n.alpha),
            delta_deg: mix(|n| n.delta),
            r_au: mix(|n| n.r),
            nu_deg: mean_sidereal_time_deg(jd) + mix(|n| n.equinoxes),
        }
    }

    /// The sun at `site` at UT Julian date `jd` (inside the span).
    pub fn position(&self, site: &Site, jd: f64, atmosphere: &Atmosphere) -> SunPosition {
        site_part(site, &self.time_part(jd), atmosphere)
    }

    /// As `position`, with the site's own terms already computed.
    pub fn position_with(&self, terms: &SiteTerms, jd: f64, atmosphere: &Atmosphere) -> SunPosition {
        site_part_with(terms, &self.time_part(jd), atmosphere)
    }
}

#[cfg(test)]
mod tests {
    use crate::sun::series::*;
    use crate::sun::{angular_distance_deg, spa};

    fn instant(jd: f64) -> DateTime<Utc> {
        let s = (jd - 2_440_587.5) * DAY_S;
        DateTime::from_timestamp(s.floor() as i64, ((s - s.floor()) * 1e9) as u32).unwrap()
    }

    #[test]
    fn the_site_part_on_exact_time_parts_reproduces_spa() {
        let atm = Atmosphere::default();
        for (k, (lat, lon, elev)) in
            [(39.74, -105.18, 1830.14), (-33.9, 18.4, 10.0), (78.2, 15.6, 0.0), (0.0, 179.9, 4000.0)]
                .into_iter()
                .enumerate()
        {
            let site = Site::new(lat, lon, elev).unwrap();
            for i in 0..200 {
                let jd = 2_451_545.0 + 3.7 * i as f64 + 0.013 * k as f64;
                let when = instant(jd);
                let exact = spa::position(&site, &when, &atm).unwrap();
                let ours = site_part(&site, &exact_time_part(julian_date(&when), atm.delta_t_s).unwrap(), &atm);
                assert!(angular_distance_deg(&exact, &ours) < 1e-9, "{exact:?} against {ours:?}");
                assert!((exact.apparent_zenith_deg - ours.apparent_zenith_deg).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn interpolation_stays_within_its_bound_over_two_years() {
        let atm = Atmosphere::default();
        let site = Site::new(39.74, -105.18, 1830.14).unwrap();
        let (from, to) = (2_460_000.3, 2_460_730.9);
        let series = SunSeries::new(from, to, atm.delta_t_s).unwrap();
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            // Irregular instants, most between nodes.
            let jd = from + (to - from) * ((i as f64 * 0.618_033_988_75) % 1.0);
            let exact = spa::position(&site, &instant(jd), &atm).unwrap();
            let ours = series.position(&site, julian_date(&instant(jd)), &atm);
            worst = worst
                .max(angular_distance_deg(&exact, &ours))
                .max((exact.apparent_zenith_deg - ours.apparent_zenith_deg).abs());
        }
        eprintln!("worst difference from exact SPA over two years: {worst:.2e} deg");
        assert!(worst < 1e-8, "{worst}");
    }
}
