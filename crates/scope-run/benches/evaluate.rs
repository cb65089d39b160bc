//! The cost of evaluating through the one door ([`Evaluator::evaluate_batch`]) against the bare
//! loop the run engine had before it (set the genome, run the trial, read the fitness),
//! measured side by side in one run: the ratio is what the door costs. One 15 s Mantis trial in
//! continuous mode per iteration; and the cost of a fresh evaluator, which `par_evaluate` pays
//! per genome.
//!
//!     cargo bench -p scope-run --bench evaluate

use criterion::{Criterion, criterion_group, criterion_main};
use scope_run::config::Config;
use scope_run::eval::{Evaluator, fitness};
use scope_run::setup::RunSetup;

fn genome(len: usize) -> Vec<f64> {
    (0..len).map(|i| ((i as f64) * 0.37).sin()).collect()
}

fn bench(c: &mut Criterion) {
    let setup = RunSetup::resolve(&Config::default()).expect("the paper config resolves");
    let g = vec![genome(setup.size.genes)];
    let mut group = c.benchmark_group("one trial");
    group.sample_size(20);
    let (mut sim, mut policy) = (setup.simulator().unwrap(), setup.policy().unwrap());
    group.bench_function("bare loop (baseline)", |b| {
        b.iter(|| {
            policy.set_genome(&g[0]).unwrap();
            let r = sim.run_trial(&mut policy);
            policy.end_batch().unwrap();
            fitness(&r)
        })
    });
    let mut ev = Evaluator::new(&setup).unwrap();
    group.bench_function("Evaluator::evaluate_batch", |b| {
        b.iter(|| ev.evaluate_batch(&g).unwrap()[0].fitness)
    });
    group.finish();
    // What `par_evaluate` adds per genome: a fresh simulator and policy.
    c.bench_function("a fresh evaluator (Simulator::new + Policy::new)", |b| {
        b.iter(|| Evaluator::new(&setup).unwrap().policy().genome_len())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
