//! One 15 s reset-mode trial of the tripod on every kind of ground, measured in the same run as
//! flat ground (the baseline; docs/robustness.md reports the ratios): rough ground through its
//! contact planes and through the heightfield, the one-way slope and steps, and the pyramids of
//! the terrain grid at level 5.
//!
//! `cargo bench -p scope-sim --bench terrain`

use criterion::{Criterion, criterion_group, criterion_main};
use scope_sim::{RoughContact, SimConfig, Simulator, Terrain, TrialMode, tripod_gait};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("terrain_trial_15s");
    g.sample_size(20);
    let rough = |contact| Terrain::Rough {
        amplitude_m: 0.08,
        wavelength_m: 1.5,
        seed: 1,
        contact,
    };
    let grounds = [
        ("flat", Terrain::Flat),
        ("rough-planes", rough(RoughContact::Planes)),
        ("rough-heightfield", rough(RoughContact::Heightfield)),
        ("slope", Terrain::named("slope").unwrap_or_default()),
        ("steps", Terrain::named("steps").unwrap_or_default()),
        (
            "slope-up-5",
            Terrain::at_level("slope-up", 5).unwrap_or_default(),
        ),
        (
            "slope-down-5",
            Terrain::at_level("slope-down", 5).unwrap_or_default(),
        ),
        (
            "steps-up-5",
            Terrain::at_level("steps-up", 5).unwrap_or_default(),
        ),
        (
            "steps-down-5",
            Terrain::at_level("steps-down", 5).unwrap_or_default(),
        ),
    ];
    for (name, terrain) in grounds {
        let cfg = SimConfig {
            mode: TrialMode::Reset,
            terrain,
            ..SimConfig::default()
        };
        let Ok(mut sim) = Simulator::new(&cfg) else {
            eprintln!("{name}: the simulator does not load");
            continue;
        };
        g.bench_function(name, |b| {
            b.iter(|| sim.run_trial(&mut tripod_gait()).distance_m)
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
