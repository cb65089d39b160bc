//! Intelligent Trial and Error's Gaussian process against scikit-learn's
//! (tests/fixtures/ite_sklearn.json, from scripts/gen_ite_fixture.py): the posterior mean and
//! standard deviation at every candidate, and the UCB choice among the untried ones.

use scope_evo::{Ite, IteConfig};
use serde_json::Value;

fn fixture() -> Value {
    let p =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/ite_sklearn.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn the_posterior_and_the_next_trial_match_scikit_learn() {
    let f = fixture();
    let cfg = IteConfig {
        length_scale: f["length_scale"].as_f64().unwrap(),
        noise: f["noise"].as_f64().unwrap(),
        kappa: f["kappa"].as_f64().unwrap(),
        // Never stop early: the fixture's observations are arbitrary.
        alpha: 1.0,
        max_trials: 1000,
    };
    let cases = f["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    let mut nexts = 0;
    for c in cases {
        let points: Vec<Vec<f64>> = c["points"].as_array().unwrap().iter().map(floats).collect();
        let mut ite = Ite::new(points, floats(&c["prior"]), cfg.clone()).unwrap();
        let tried: Vec<usize> = c["tried"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i.as_u64().unwrap() as usize)
            .collect();
        for (&i, y) in tried.iter().zip(floats(&c["observed"])) {
            ite.tell(i, y).unwrap();
        }
        let post = ite.posterior();
        let (mean, sd) = (floats(&c["mean"]), floats(&c["sd"]));
        for k in 0..mean.len() {
            assert!(
                (post.mean[k] - mean[k]).abs() < 1e-9,
                "seed {} point {k}: mean {} vs {}",
                c["seed"],
                post.mean[k],
                mean[k]
            );
            assert!(
                (post.sd[k] - sd[k]).abs() < 1e-6,
                "seed {} point {k}: sd {} vs {}",
                c["seed"],
                post.sd[k],
                sd[k]
            );
        }
        // The best prior may be observed low: stop only by the budget, so next() always picks.
        if ite.stopped().is_none() {
            assert_eq!(
                ite.next(),
                Some(c["next"].as_u64().unwrap() as usize),
                "seed {}",
                c["seed"]
            );
            nexts += 1;
        }
    }
    assert!(nexts >= 2, "only {nexts} cases checked the UCB choice");
}
