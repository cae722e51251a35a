//! NREL SPA through the `solar-positioning` crate: a faithful port of Reda & Andreas (2004,
//! rev. 2008), MIT-licensed, validated by its authors against NREL's reference values, with
//! prepared time terms for batches. Chosen over writing SPA again: the algorithm is long and a
//! transcription slip is easy to make and hard to see.

use chrono::{DateTime, Utc};
use solar_positioning::{Location, SolarPositions};

use crate::sun;
use crate::sun::SunError;
use crate::sun::{Atmosphere, Site, SunPosition};

pub fn position(site: &Site, when: &DateTime<Utc>, atmosphere: &Atmosphere) -> Result<SunPosition, SunError> {
    let location = Location { latitude: site.latitude, longitude: site.longitude };
    let positions = SolarPositions::new();
    atmosphere.check()?;
    let geometric = positions
        .at(when, location, site.elevation_m, atmosphere.delta_t_s, None)
        .map_err(|e| SunError::Spa(e.to_string()))?;
    Ok(refracted(&geometric, atmosphere))
}

/// SPA's refraction formula (eq. 42) applied here rather than by the crate, so that a vacuum
/// (0 hPa) and every algorithm get the same treatment.
fn refracted(geometric: &solar_positioning::SolarPosition, atmosphere: &Atmosphere) -> SunPosition {
    let zenith = geometric.zenith_angle();
    SunPosition {
        zenith_deg: zenith,
        apparent_zenith_deg: zenith - sun::spa_refraction_deg(90.0 - zenith, atmosphere),
        azimuth_deg: geometric.azimuth(),
    }
}

/// Geometric (unrefracted) topocentric elevation and azimuth, degrees: what the event search
/// evaluates many times.
pub fn geometric(site: &Site, when: &DateTime<Utc>, delta_t_s: f64) -> Result<(f64, f64), SunError> {
    Atmosphere { delta_t_s, ..Default::default() }.check()?;
    let location = Location { latitude: site.latitude, longitude: site.longitude };
    let p = SolarPositions::new()
        .at(when, location, site.elevation_m, delta_t_s, None)
        .map_err(|e| SunError::Spa(e.to_string()))?;
    Ok((90.0 - p.zenith_angle(), p.azimuth()))
}

/// Many sites at one instant: SPA's time-dependent terms (nutation, the Sun's geocentric
/// position) are computed once and shared, which is what a renderer placing many sites needs.
pub fn batch_at_instant(
    sites: &[Site],
    when: &DateTime<Utc>,
    atmosphere: &Atmosphere,
) -> Result<Vec<SunPosition>, SunError> {
    atmosphere.check()?;
    let prepared =
        SolarPositions::new().for_time(when, atmosphere.delta_t_s).map_err(|e| SunError::Spa(e.to_string()))?;
    sites
        .iter()
        .map(|site| {
            let p = prepared
                .at(Location { latitude: site.latitude, longitude: site.longitude }, site.elevation_m, None)
                .map_err(|e| SunError::Spa(e.to_string()))?;
            Ok(refracted(&p, atmosphere))
        })
        .collect()
}
