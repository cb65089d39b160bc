//! End to end: a tiny compare (2 methods × 3 runs × a few generations, reset mode), its
//! independence from the number of worker threads, and the report's numbers checked against
//! the run files.

use std::fs;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

use scope::compare::{self, CompareSpec, Silent};
use scope::config::{Config, Method, TrialMode};
use scope::report::{self, ReportOptions};

fn spec() -> CompareSpec {
    let mut c = Config::default();
    c.run.generations = 4;
    c.run.checkpoint_every = 2;
    c.ga.population = 6;
    c.ga.tournament = 4;
    c.ga.mutation_rate = 0.05;
    c.sim.mode = TrialMode::Reset;
    c.sim.trial_steps = c.sim.read_steps + c.sim.track_steps;
    CompareSpec {
        methods: vec![Method::Scope, Method::Raw],
        runs: 3,
        seed_base: 40,
        config: c,
    }
}

/// (generation, fitness) rows of a run's evaluations.csv.
fn rows(dir: &Path) -> Vec<(u64, f64)> {
    let mut rdr = csv::Reader::from_path(dir.join("evaluations.csv")).unwrap();
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            (r[0].parse().unwrap(), r[2].parse().unwrap())
        })
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// U of `a` against `b` by counting pairs (ties count one half): the textbook definition.
fn naive_u(a: &[f64], b: &[f64]) -> f64 {
    let mut u = 0.0;
    for x in a {
        for y in b {
            if x > y {
                u += 1.0;
            } else if x == y {
                u += 0.5;
            }
        }
    }
    u
}

#[test]
fn tiny_compare_is_independent_of_jobs_and_the_report_matches_the_files() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = spec();
    let (a, b) = (tmp.path().join("j2"), tmp.path().join("j1"));
    let stop = Arc::new(AtomicUsize::new(0));
    let out2 = compare::compare(&spec, &a, 2, stop.clone(), &Silent).unwrap();
    let out1 = compare::compare(&spec, &b, 1, stop.clone(), &Silent).unwrap();
    assert_eq!(out2.finished.len(), 6);
    assert!(out2.failed.is_empty() && out1.failed.is_empty());
    for id in spec.run_ids(&a) {
        let rel = id.dir.strip_prefix(&a).unwrap();
        assert_eq!(
            fs::read(id.dir.join("evaluations.csv")).unwrap(),
            fs::read(b.join(rel).join("evaluations.csv")).unwrap(),
            "{} differs between J = 2 and J = 1",
            rel.display()
        );
    }
    // Paired seeds: run i of both methods used seed_base + i.
    for (id, s) in &out2.finished {
        assert_eq!(s.seed, 40 + id.index as u64);
    }

    // A second compare over the same folder skips every finished run.
    let again = compare::compare(&spec, &a, 2, stop, &Silent).unwrap();
    assert_eq!(again.finished.len(), 6);
    for (id, s) in &again.finished {
        let before = &out2.finished.iter().find(|(i, _)| i == id).unwrap().1;
        assert_eq!(
            s.timing,
            before.timing,
            "{} was run again",
            id.dir.display()
        );
    }

    let (rep, files) = report::write_report(&a, &ReportOptions::default()).unwrap();
    assert!(files.markdown.exists() && files.stats.exists());
    let mut finals = std::collections::BTreeMap::new();
    let mut bests = std::collections::BTreeMap::new();
    for m in ["scope", "raw"] {
        let (mut f, mut bs) = (Vec::new(), Vec::new());
        for i in 0..3 {
            let r = rows(&a.join(m).join(format!("run-{i}")));
            let last: Vec<f64> = r.iter().filter(|x| x.0 == 4).map(|x| x.1).collect();
            assert_eq!(last.len(), 2);
            f.push(mean(&last));
            bs.push(r.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max));
        }
        let mr = rep.methods.iter().find(|x| x.name == m).unwrap();
        assert_eq!(mr.runs, 3);
        let fin = mr.final_generation.as_ref().unwrap();
        assert!(
            (fin.mean - mean(&f)).abs() < 1e-12,
            "{m}: {} vs {}",
            fin.mean,
            mean(&f)
        );
        let best = mr.best_so_far.as_ref().unwrap();
        assert!((best.mean - mean(&bs)).abs() < 1e-12);
        assert_eq!(mr.genome_len, vec![if m == "scope" { 108 } else { 5400 }]);
        finals.insert(m, f);
        bests.insert(m, bs);
    }
    let c = &rep.comparisons[0];
    assert_eq!((c.a.as_str(), c.b.as_str()), ("scope", "raw"));
    assert_eq!(
        c.best_so_far.mann_whitney.u,
        naive_u(&bests["scope"], &bests["raw"])
    );
    assert_eq!(
        c.final_generation.mann_whitney.u,
        naive_u(&finals["scope"], &finals["raw"])
    );
    // n = 3 per side without ties: the exact one-sided p is (#{U' ≥ U}) / C(6, 3).
    let md = fs::read_to_string(files.markdown).unwrap();
    assert!(md.contains("Mann–Whitney"), "{md}");
    assert!(a.join("scope").join(report::REPLAY_FILE).exists());
}
