//! Spectral droplet tables: normalisation, agreement with their model at off-grid angles,
//! the sun's disc, exports and loading, determinism.

use std::f64::consts::PI;

use droplet::scatter::model::{Droplet, MieModel, ScatteringModel};
use droplet::table::{
    self, ColumnSource, DropletTable, IndexSource, MonoSource, SunProfile, TableSpec, io,
};
use droplet::water::{IndexModel, Water};

fn water() -> IndexSource {
    IndexSource::Water(Water::new(IndexModel::Iapws, 20.0).unwrap())
}

fn mie_source(radius_um: f64) -> MonoSource {
    MonoSource {
        model: Box::new(MieModel),
        radius_um,
        index: water(),
    }
}

fn spec(radius_um: f64, wavelengths: &[f64], tolerance: f64, sun_disc: bool) -> TableSpec {
    TableSpec {
        model: "mie".into(),
        radius_um,
        distribution: "mono".into(),
        wavelengths_nm: wavelengths.to_vec(),
        tolerance,
        sun: if sun_disc {
            SunProfile::Uniform
        } else {
            SunProfile::Point
        },
        polarised: true,
    }
}

fn build(s: &TableSpec, src: &dyn ColumnSource) -> DropletTable {
    table::build(s, src, &|| {}).unwrap()
}

/// ∫ p dΩ = 1 per wavelength to 1e-9 (the interpolant's exact integral), and g agrees with
/// Mie's own g within the tolerance (g is a moment of the same p the tolerance bounds).
#[test]
fn columns_are_normalised_and_g_is_mies() {
    let t = build(
        &spec(50.0, &[450.0, 550.0, 650.0], 1e-3, false),
        &mie_source(50.0),
    );
    for c in &t.columns {
        assert!(
            (c.integral() - 1.0).abs() < 1e-9,
            "{} nm: {}",
            c.wavelength_nm,
            c.integral()
        );
        let drop = Droplet::new(
            50.0,
            c.wavelength_nm,
            water().index(c.wavelength_nm).unwrap(),
        )
        .unwrap();
        let g = MieModel.efficiencies(&drop).unwrap().g.unwrap();
        assert!(
            (c.g - g).abs() < 1e-3,
            "{} nm: g {} vs Mie {g}",
            c.wavelength_nm,
            c.g
        );
        // The polarised columns average to p.
        let (pp, pq) = (
            c.perp_per_sr.as_ref().unwrap(),
            c.par_per_sr.as_ref().unwrap(),
        );
        for k in 0..c.theta_rad.len() {
            assert!(
                ((pp[k] + pq[k]) / 2.0 - c.phase_per_sr[k]).abs()
                    <= 1e-12 * c.phase_per_sr[k].max(1e-300)
            );
        }
        let r = c.refinement.unwrap();
        assert!(r.integrated_error <= 1e-3);
        assert!(
            c.theta_rad.len() < r.test_points / 3,
            "the grid should be sparser than the test grid"
        );
    }
}

/// The table reproduces its model at angles it never saw: ∫ |p_Mie − p̂| dΩ over a grid 7×
/// denser than the test grid and offset from it, within the tolerance (plus 10 % for the
/// verification quadrature itself), for two tolerances and two sizes.
#[test]
fn reproduces_the_model_off_grid() {
    for (radius, tol) in [(5.0, 1e-3), (20.0, 1e-2), (20.0, 1e-3)] {
        let t = build(&spec(radius, &[550.0], tol, false), &mie_source(radius));
        let c = &t.columns[0];
        let n = 7 * c.refinement.unwrap().test_points;
        let theta: Vec<f64> = (0..n).map(|k| PI * (k as f64 + 0.37) / n as f64).collect();
        let drop = Droplet::new(radius, 550.0, water().index(550.0).unwrap()).unwrap();
        let q = MieModel.efficiencies(&drop).unwrap().q_sca.unwrap();
        let p = MieModel
            .intensities(&drop, &theta)
            .unwrap()
            .phase_per_sr(q)
            .unwrap();
        let err: f64 = theta
            .iter()
            .zip(&p)
            .map(|(t, v)| (v - c.phase(*t)).abs() * 2.0 * PI * t.sin() * PI / n as f64)
            .sum();
        println!(
            "a = {radius} µm, tol {tol}: {} points, off-grid ∫|p − p̂| dΩ = {err:.2e}",
            c.theta_rad.len()
        );
        assert!(err <= 1.1 * tol, "a = {radius}, tol {tol}: {err}");
    }
}

/// The sun's disc removes the ripple: far fewer points for the same tolerance; it is an
/// isotropic convolution with a cap of radius ρ, so it multiplies g by ⟨cos d⟩ = (1 + cos ρ)/2
/// (within the tolerance both tables are built to), and it leaves Q's alone.
#[test]
fn the_sun_disc_smooths() {
    let raw = build(&spec(200.0, &[550.0], 1e-3, false), &mie_source(200.0));
    let sun = build(&spec(200.0, &[550.0], 1e-3, true), &mie_source(200.0));
    let (r, s) = (&raw.columns[0], &sun.columns[0]);
    println!(
        "raw {} points, sun {} points; g {} → {}",
        r.theta_rad.len(),
        s.theta_rad.len(),
        r.g,
        s.g
    );
    assert!(s.theta_rad.len() * 5 < r.theta_rad.len());
    let k1 = (1.0 + table::SUN_RADIUS_RAD.cos()) / 2.0;
    assert!((s.g - r.g * k1).abs() < 2e-3, "{} vs {}", s.g, r.g * k1);
    assert_eq!((s.q_ext, s.q_sca), (r.q_ext, r.q_sca));
    assert!(sun.sun.is_disc() && !raw.sun.is_disc());
    // The bow survives smoothing: the sun-averaged primary peak is still there, lower.
    let peak = |c: &droplet::table::TableColumn| {
        (13800..14200)
            .map(|k| c.phase(k as f64 * 1e-2 * PI / 180.0))
            .fold(0.0, f64::max)
    };
    assert!(peak(s) > 0.1 * peak(r) && peak(s) < peak(r));
}

/// JSON round trip is exact; CSV reproduces every column as a function, exactly at every
/// point of every grid; Mitsuba values round trip exactly and carry the energy (their cell
/// means times the cell solid angle sum to 1).
#[test]
fn exports_round_trip() {
    let t = build(&spec(30.0, &[450.0, 650.0], 1e-3, true), &mie_source(30.0));
    let back = io::from_json(&io::to_json(&t).unwrap()).unwrap();
    assert_eq!(back, t);
    let csv = io::from_csv(&io::to_csv(&t).unwrap()).unwrap();
    for (a, b) in t.columns.iter().zip(&csv.columns) {
        assert_eq!(
            (a.q_ext, a.q_sca, a.albedo, a.g),
            (b.q_ext, b.q_sca, b.albedo, b.g)
        );
        // The cross-sections the volume integrators read survive CSV too.
        assert!(a.c_ext_um2.is_some() && a.c_sca_um2.is_some());
        assert_eq!((a.c_ext_um2, a.c_sca_um2), (b.c_ext_um2, b.c_sca_um2));
        for th in a.theta_rad.iter().chain(&b.theta_rad) {
            assert_eq!(
                a.phase(*th),
                b.phase(*th),
                "{} nm at θ = {th}",
                a.wavelength_nm
            );
        }
    }
    assert_eq!(
        (csv.model.as_str(), csv.radius_um, csv.tolerance, csv.sun),
        ("mie", 30.0, 1e-3, SunProfile::Uniform)
    );
    let dir = std::env::temp_dir().join(format!("droplet-table-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let files = io::write_mitsuba(&t, &dir.join("rain.txt"), 1024).unwrap();
    assert_eq!(files.len(), 2);
    for (f, c) in files.iter().zip(&t.columns) {
        let v = io::read_mitsuba_values(f).unwrap();
        assert_eq!(v, io::mitsuba_values(c, 1024).unwrap());
        // Mitsuba's trapezoid integral of the node values is ∫ p dΩ = 1.
        let dmu = 2.0 / 1023.0;
        let trapezoid: f64 = (v.iter().sum::<f64>() - 0.5 * (v[0] + v[1023])) * dmu * 2.0 * PI;
        assert!((trapezoid - 1.0).abs() < 1e-10, "{trapezoid}");
        // The last node is cos θ = 1, forward: the peak.
        assert!(v[1023] > v[0] && v[1023] == v.iter().cloned().fold(0.0, f64::max));
    }
    io::write_json(&t, &dir.join("t.json")).unwrap();
    assert_eq!(io::read(&dir.join("t.json")).unwrap(), t);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A file of the documented shape written by someone else loads (no sun_disc, no
/// interpolation, no cross-sections); malformed ones are errors naming the problem.
#[test]
fn foreign_and_corrupt_files() {
    let iso = 1.0 / (4.0 * PI);
    let text = format!(
        r#"{{"model": "hg", "radius_um": 1.0, "distribution": "mono", "tolerance": 0.001,
            "columns": [{{"wavelength_nm": 550.0, "theta_rad": [0.0, 1.0, {PI}], "phase_per_sr": [{iso}, {iso}, {iso}],
                          "q_ext": 2.0, "q_sca": 2.0, "albedo": 1.0, "g": 0.0}}]}}"#
    );
    let t = io::from_json(&text).unwrap();
    assert!(t.sun == SunProfile::Point && (t.columns[0].integral() - 1.0).abs() < 1e-12);
    for bad in [
        "{}".to_string(),
        "not json".to_string(),
        text.replace("[0.0, 1.0,", "[0.0, 4.0,"),
        text.replace(
            &format!("[{iso}, {iso}, {iso}]"),
            &format!("[{iso}, -1.0, {iso}]"),
        ),
        text.replace("\"phase_per_sr\": [", "\"phase_per_sr\": [1.0, "),
    ] {
        assert!(io::from_json(&bad).is_err(), "{bad}");
    }
    assert!(io::from_csv("garbage").is_err());
}

/// The same table on 1 and 2 threads: one drop size, and a distribution (equal-area radii).
#[test]
fn independent_of_thread_count() {
    use droplet::scatter::distribution::SizeDistribution;
    let on = |threads: usize, f: &(dyn Fn() -> DropletTable + Sync)| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    };
    let s = spec(40.0, &[400.0, 500.0, 600.0, 700.0], 1e-3, true);
    let mono = || build(&s, &mie_source(40.0));
    assert_eq!(on(1, &mono), on(2, &mono));
    let dist = SizeDistribution::LogNormal {
        median_radius_um: 40.0,
        rel_spread: 0.1,
    };
    let src = table::DistributionSource::new(Box::new(MieModel), dist, water(), 16);
    let averaged = || build(&s, &src);
    assert_eq!(on(1, &averaged), on(2, &averaged));
}

#[test]
fn bad_specs_are_errors() {
    let src = mie_source(10.0);
    for (tol, wl) in [
        (0.0, vec![550.0]),
        (1.0, vec![550.0]),
        (f64::NAN, vec![550.0]),
        (1e-3, vec![]),
        (1e-3, vec![600.0, 500.0]),
    ] {
        assert!(
            table::build(&spec(10.0, &wl, tol, false), &src, &|| {}).is_err(),
            "{tol} {wl:?}"
        );
    }
}

/// A size-distribution table converges as the number of radii doubles: the integrated
/// difference between successive tables falls (a = 50 µm, 10 % lognormal, sun's disc,
/// 550 nm, the table's equal-area radii). Measured: 16 → 32 → 64 → 128 radii change
/// ∫|Δp| dΩ by 0.0130, 0.0075, 0.0039 (the Gauss rule: 0.0139, 0.0092, 0.0068) — slowly,
/// because at a fixed angle |S|² oscillates in x (periods Δx ≈ 9 and ≈ 0.8), some 50 and 600
/// periods across the quadrature's ±4σ, which the sun's disc does not remove at this size
/// (xρ ≈ 3). Asserted: each doubling changes the table less than the one before, and by
/// less than 0.5 % at 128.
#[test]
fn size_averaged_tables_converge_with_radii() {
    use droplet::scatter::distribution::SizeDistribution;
    let dist = SizeDistribution::LogNormal {
        median_radius_um: 50.0,
        rel_spread: 0.1,
    };
    let table_with = |radii: usize| {
        let src = table::DistributionSource::new(Box::new(MieModel), dist, water(), radii);
        let s = TableSpec {
            distribution: dist.name(),
            ..spec(50.0, &[550.0], 1e-3, true)
        };
        build(&s, &src).columns.remove(0)
    };
    let cols: Vec<_> = [16, 32, 64, 128].iter().map(|&n| table_with(n)).collect();
    let n = 100_000;
    let diff = |a: &droplet::table::TableColumn, b: &droplet::table::TableColumn| -> f64 {
        (0..n)
            .map(|k| {
                let t = PI * (k as f64 + 0.5) / n as f64;
                (a.phase(t) - b.phase(t)).abs() * 2.0 * PI * t.sin() * PI / n as f64
            })
            .sum()
    };
    let d: Vec<f64> = cols.windows(2).map(|w| diff(&w[0], &w[1])).collect();
    println!("∫|Δp| dΩ for 16→32, 32→64, 64→128 radii: {d:?}");
    assert!(d[1] < d[0] && d[2] < d[1], "{d:?}");
    assert!(d[2] < 0.005, "{d:?}");
    // Cross-sections per drop are those of the distribution, Q relative to its mean area.
    let c = &cols[3];
    assert!(c.c_sca_um2.unwrap() > 0.0 && (c.q_sca - 2.0).abs() < 0.05);
}

/// The equal-area radii average the ripple down faster than the Gauss radii: against 512
/// equal-area radii (a = 50 µm, 10 % lognormal, sun's disc, 550 nm), tables of 32 and 64
/// radii are closer with the equal-area rule than with the Gauss rule. Measured ∫|Δp| dΩ:
/// equal-area 0.0066 and 0.0030, Gauss 0.0088 and 0.0058 (at 16 radii, measured once by
/// hand, the two were within 5 % of each other, so 16 is not asserted).
#[test]
fn equal_area_radii_beat_gauss_radii_on_the_ripple() {
    use droplet::scatter::distribution::{RadiusRule, SizeDistribution};
    let dist = SizeDistribution::LogNormal {
        median_radius_um: 50.0,
        rel_spread: 0.1,
    };
    let table_with = |radii: usize, rule: RadiusRule| {
        let src = table::DistributionSource {
            rule,
            ..table::DistributionSource::new(Box::new(MieModel), dist, water(), radii)
        };
        let s = TableSpec {
            distribution: dist.name(),
            ..spec(50.0, &[550.0], 1e-3, true)
        };
        build(&s, &src).columns.remove(0)
    };
    let reference = table_with(512, RadiusRule::EqualArea);
    let n = 100_000;
    let diff = |a: &droplet::table::TableColumn| -> f64 {
        (0..n)
            .map(|k| {
                let t = PI * (k as f64 + 0.5) / n as f64;
                (a.phase(t) - reference.phase(t)).abs() * 2.0 * PI * t.sin() * PI / n as f64
            })
            .sum()
    };
    for radii in [32, 64] {
        let e = diff(&table_with(radii, RadiusRule::EqualArea));
        let g = diff(&table_with(radii, RadiusRule::Gauss));
        println!("{radii} radii against 512: equal-area {e:.4}, Gauss {g:.4}");
        assert!(e < g, "{radii}: {e} vs {g}");
    }
}

/// A limb-darkened disc (Eddington law): the table is normalised, says so in JSON and CSV
/// and reads back the same, is refused without the disc, and concentrates the sunlight
/// toward the disc's centre, so the primary bow of a 500 µm drop at 550 nm peaks higher and
/// its first supernumerary minimum is deeper than under a uniform disc. Measured: peak
/// p = 0.0893 against 0.0878 sr⁻¹ (+1.7 %), first minimum 0.0255 against 0.0275 (−7 %).
#[test]
fn limb_darkened_disc_sharpens_the_bow() {
    let uniform = build(&spec(500.0, &[550.0], 1e-3, true), &mie_source(500.0));
    let darkened_spec = TableSpec {
        sun: SunProfile::Eddington,
        ..spec(500.0, &[550.0], 1e-3, true)
    };
    let darkened = build(&darkened_spec, &mie_source(500.0));
    assert!(darkened.sun.is_limb_darkened() && !uniform.sun.is_limb_darkened());
    let c = &darkened.columns[0];
    assert!((c.integral() - 1.0).abs() < 1e-9);
    // The bow and the first minimum outside it, on a 0.001° grid over 136–140°.
    let bow = |col: &droplet::table::TableColumn| {
        let deg: Vec<f64> = (0..=4000).map(|k| 136.0 + 0.001 * k as f64).collect();
        let p: Vec<f64> = deg.iter().map(|d| col.phase(d.to_radians())).collect();
        let peak = (0..p.len()).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
        let mut k = peak;
        while k + 1 < p.len() && p[k + 1] <= p[k] {
            k += 1;
        }
        (p[peak], p[k])
    };
    let (pu, mu) = bow(&uniform.columns[0]);
    let (pd, md) = bow(c);
    println!(
        "bow peak {pd:.4} (limb-darkened) vs {pu:.4} (uniform); first minimum {md:.4} vs {mu:.4}"
    );
    assert!(pd > pu && md < mu, "{pd} {pu} {md} {mu}");
    // Round trips keep the flag.
    let dir = std::env::temp_dir().join(format!("droplet-limb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (j, v) = (dir.join("t.json"), dir.join("t.csv"));
    io::write_json(&darkened, &j).unwrap();
    io::write_csv(&darkened, &v).unwrap();
    assert_eq!(io::read(&j).unwrap(), darkened);
    assert_eq!(io::read(&v).unwrap().sun, SunProfile::Eddington);
    // A file claiming a limb-darkened disc without the disc is refused.
    let text = std::fs::read_to_string(&j)
        .unwrap()
        .replace("\"sun_disc\":true", "\"sun_disc\":false");
    let e = io::from_json(&text).unwrap_err();
    assert!(e.to_string().contains("limb_darkening"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    // Without the disc: refused, naming the parameter.
    let e = SunProfile::from_flags(false, true).unwrap_err();
    assert!(e.to_string().contains("limb_darkening"), "{e}");
}

/// A table built from a recipe records it (and the crate version) in JSON and in CSV, and
/// a file written before provenance existed (the same table without it) still loads, equal
/// to the table in everything else.
#[test]
fn provenance_survives_json_and_csv_and_old_files_load() {
    let recipe = table::TableRecipe::mono_mie(5.0, &[450.0, 650.0])
        .with_tolerance(1e-2)
        .with_sun(SunProfile::Uniform);
    let t = recipe.build(&|| {}).unwrap();
    let p = t.provenance.clone().unwrap();
    assert_eq!(p.recipe, recipe);
    assert_eq!(p.crate_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(io::from_json(&io::to_json(&t).unwrap()).unwrap(), t);
    let csv = io::from_csv(&io::to_csv(&t).unwrap()).unwrap();
    assert_eq!(csv.provenance, Some(p));
    let old = DropletTable {
        provenance: None,
        ..t.clone()
    };
    let text = io::to_json(&old).unwrap();
    assert!(!text.contains("provenance"));
    assert_eq!(io::from_json(&text).unwrap(), old);
    // The file keys of the sun are the two flags, as before.
    assert!(
        text.contains(r#""sun_disc":true,"limb_darkening":false"#),
        "{}",
        &text[..200]
    );
}
