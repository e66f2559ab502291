//! The variance study: every estimator is unbiased (within 4 standard errors of its
//! quadrature reference), and importance sampling beats naive sampling where the phase
//! function is concentrated (the forward cone, the smooth moment) and not at the bow cone,
//! where the table's mass is small and uniform sampling puts more samples.

use droplet::sampling::variance::variance_study;
use droplet::scatter::model::MieModel;
use droplet::table::{IndexSource, MonoSource, TableSpec, build};
use droplet::water::{IndexModel, Water};

#[test]
fn estimators_are_unbiased_and_importance_wins_where_it_should() {
    let water = Water::new(IndexModel::Iapws, 20.0).unwrap();
    let source = MonoSource {
        model: Box::new(MieModel),
        radius_um: 100.0,
        index: IndexSource::Water(water),
    };
    let spec = TableSpec {
        model: "mie".into(),
        radius_um: 100.0,
        distribution: "mono".into(),
        wavelengths_nm: vec![380.0, 480.0, 580.0, 680.0, 780.0],
        tolerance: 1e-3,
        sun: droplet::table::SunProfile::Uniform,
        polarised: false,
    };
    let t = build(&spec, &source, &|| {}).unwrap();
    let n = 200_000;
    let rows = variance_study(&t, n, 5).unwrap();
    assert_eq!(rows.len(), 12);
    for r in &rows {
        let se = (r.variance_per_sample / n as f64).sqrt();
        let z = (r.estimate - r.reference) / se;
        println!(
            "{:>12} {:>10}: {:.5} vs {:.5} (z = {z:+.2}), variance {:.3e}, {:.0} ns",
            r.function, r.sampler, r.estimate, r.reference, r.variance_per_sample, r.ns_per_sample
        );
        assert!(z.abs() < 4.0, "{} {}: z = {z}", r.function, r.sampler);
    }
    let var = |f: &str, s: &str| {
        rows.iter()
            .find(|r| r.function == f && r.sampler == s)
            .unwrap()
            .variance_per_sample
    };
    assert!(var("forward-cone", "importance") * 100.0 < var("forward-cone", "naive"));
    assert!(var("smooth", "importance") * 100.0 < var("smooth", "naive"));
    assert!(var("bow-cone", "importance") > var("bow-cone", "naive"));
}
