//! `daylit sky --batch`: a sky model's own values (unclamped) for many (turbidity, sun, view)
//! rows, with the model's validity problems named in `flags`. The renderer clamps; the batch
//! reports.

use std::path::PathBuf;

use glam::DVec3;

use crate::cli::batch::{self, number, Columns, Get};
use crate::sky::colour::{linear_srgb_to_xyz, luminance};
use crate::sky::hosek::HosekSky;
use crate::sky::preetham::{gamma, CoefficientSet, PreethamSky};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BatchModel {
    Preetham,
    PreethamReferenceCode,
    Hosek,
}

#[derive(Debug, clap::Args)]
pub struct SkyArgs {
    /// Input CSV: turbidity,theta_sun_deg,theta_view_deg,dphi_deg[,albedo].
    #[arg(long)]
    pub batch: PathBuf,
    #[arg(long)]
    pub output: PathBuf,
    #[arg(long, value_enum)]
    pub model: BatchModel,
    #[arg(long)]
    pub keep_going: bool,
}

pub const COLUMNS: Columns = Columns {
    required: &["turbidity", "theta_sun_deg", "theta_view_deg", "dphi_deg"],
    added: &["x", "y", "Y_kcd_m2", "X", "Y_XYZ", "Z", "lin_sRGB_R", "lin_sRGB_G", "lin_sRGB_B", "flags"],
};

pub fn run(args: SkyArgs) -> Result<(), String> {
    let model = args.model;
    let n = batch::run_files(&args.batch, &args.output, &COLUMNS, args.keep_going, |get| row(model, get))?;
    eprintln!("wrote {n} rows to {}", args.output.display());
    Ok(())
}

/// One row of `sky --batch`.
pub fn row(model: BatchModel, get: &Get) -> Result<Vec<String>, String> {
    let t = number(get, "turbidity")?;
    let ts = number(get, "theta_sun_deg")?.to_radians();
    let tv = number(get, "theta_view_deg")?.to_radians();
    let dphi = number(get, "dphi_deg")?.to_radians();
    let (x, y, big_y, xyz, rgb, flags) = match model {
        BatchModel::Preetham | BatchModel::PreethamReferenceCode => {
            let set = if model == BatchModel::Preetham { CoefficientSet::Paper } else { CoefficientSet::ReferenceCode };
            let sky = PreethamSky::new(t, ts, set);
            let s = sky.evaluate(tv, gamma(tv, ts, dphi));
            (s.x, s.y, s.luminance, s.xyz, s.rgb, sky.flags(tv, &s))
        }
        BatchModel::Hosek => {
            let albedo = match get("albedo") {
                Ok(a) if !a.is_empty() => number(get, "albedo")?,
                _ => 0.3,
            };
            if !(0.0..=1.0).contains(&albedo) {
                return Err(format!("albedo {albedo} is outside 0..1"));
            }
            let e = std::f64::consts::FRAC_PI_2 - ts;
            let mut flags = Vec::new();
            if !(1.0..=10.0).contains(&t) {
                flags.push("T_outside_1..10");
            }
            if e < 0.0 {
                flags.push("sun_below_horizon");
            }
            if tv > std::f64::consts::FRAC_PI_2 {
                flags.push("view_below_horizon");
            }
            let sky = HosekSky::new(t, [albedo; 3], e);
            let cos_g = (e.sin() * tv.cos() + e.cos() * tv.sin() * dphi.cos()).clamp(-1.0, 1.0);
            let rgb: DVec3 = sky.radiance(tv, cos_g.acos());
            if rgb.min_element() < 0.0 {
                flags.push("negative_linear_sRGB");
            }
            let xyz = linear_srgb_to_xyz(rgb);
            let sum = xyz.x + xyz.y + xyz.z;
            (xyz.x / sum, xyz.y / sum, 683.0 * luminance(rgb) / 1000.0, xyz, rgb, flags)
        }
    };
    let f = |v: f64| v.to_string();
    Ok(vec![f(x), f(y), f(big_y), f(xyz.x), f(xyz.y), f(xyz.z), f(rgb.x), f(rgb.y), f(rgb.z), flags.join("|")])
}
