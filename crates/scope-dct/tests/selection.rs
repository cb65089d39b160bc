//! Properties of the selections and orderings of `Compressor`.
// Index loops mirror the formulas (C[u, v], X[x, y]) and read better than iterator chains here.
#![allow(clippy::needless_range_loop)]

mod common;

use common::random;
use scope_dct::*;

const N: usize = 6;
const M: usize = 450;

fn block_of(x: &[f64], k1: usize, k2: usize) -> Vec<f64> {
    let mut b = vec![0.0; k1 * k2];
    Dct2Plan::new(N, M, k1, k2)
        .unwrap()
        .process(x, &mut b)
        .unwrap();
    b
}

#[test]
fn block_row_major_is_the_plan_output_and_col_major_its_transpose() {
    let x = random(N * M, 1);
    let b = block_of(&x, 6, 9);
    let mut row = Compressor::new(N, M, 6, 9, Selection::Block, Order::RowMajor).unwrap();
    let mut col = Compressor::new(N, M, 6, 9, Selection::Block, Order::ColMajor).unwrap();
    let (mut r, mut c) = (vec![0.0; 54], vec![0.0; 54]);
    row.compress(&x, &mut r).unwrap();
    col.compress(&x, &mut c).unwrap();
    assert_eq!(r, b);
    for u in 0..6 {
        for v in 0..9 {
            assert_eq!(r[u * 9 + v], b[u * 9 + v]);
            assert_eq!(c[v * 6 + u], b[u * 9 + v]);
            assert_eq!(Order::RowMajor.position(u, v, 6, 9), u * 9 + v);
            assert_eq!(Order::ColMajor.position(u, v, 6, 9), v * 6 + u);
        }
    }
    assert_eq!(row.last_block(), &b[..]);
    assert_eq!(Order::default(), Order::RowMajor);
    assert_eq!(Selection::default(), Selection::Block);
}

#[test]
fn top_k_picks_the_largest_magnitudes_in_flattening_order() {
    for (seed, order) in [(2, Order::RowMajor), (3, Order::ColMajor)] {
        let x = random(N * M, seed);
        let b = block_of(&x, 6, 9);
        for k in [1, 5, 20, 53, 54] {
            let sel = Selection::TopK { k, freeze: false };
            let mut comp = Compressor::new(N, M, 6, 9, sel, order).unwrap();
            assert_eq!(comp.output_len(), k);
            assert_eq!(comp.mask(), None, "no mask before the first call");
            let mut out = vec![0.0; k];
            comp.compress(&x, &mut out).unwrap();
            let mask = comp.mask().unwrap().to_vec();
            assert_eq!(mask.len(), k);
            // Outputs are the masked block entries, listed in flattening order.
            for (o, &i) in out.iter().zip(&mask) {
                assert_eq!(*o, b[i]);
            }
            let pos: Vec<usize> = mask
                .iter()
                .map(|&i| order.position_of_index(i, 6, 9))
                .collect();
            assert!(
                pos.windows(2).all(|w| w[0] < w[1]),
                "mask not in flattening order"
            );
            // Nothing left out is larger than anything chosen.
            let min_in = mask
                .iter()
                .map(|&i| b[i].abs())
                .fold(f64::INFINITY, f64::min);
            for i in 0..54 {
                if !mask.contains(&i) {
                    assert!(b[i].abs() <= min_in, "index {i} should have been chosen");
                }
            }
            // Independent check: sort all magnitudes and compare the k-th.
            let mut mags: Vec<f64> = b.iter().map(|v| v.abs()).collect();
            mags.sort_by(|a, c| c.total_cmp(a));
            assert_eq!(min_in, mags[k - 1]);
        }
    }
}

#[test]
fn top_k_ties_go_to_the_lower_index() {
    // An all-zero input: every coefficient ties at 0, so the mask is the first k indices.
    let x = vec![0.0; N * M];
    let mut comp = Compressor::new(
        N,
        M,
        6,
        9,
        Selection::TopK { k: 7, freeze: true },
        Order::RowMajor,
    )
    .unwrap();
    let mut out = vec![1.0; 7];
    comp.compress(&x, &mut out).unwrap();
    assert_eq!(comp.mask().unwrap(), &[0, 1, 2, 3, 4, 5, 6]);
    assert_eq!(out, vec![0.0; 7]);
    // Column-major: same chosen set, listed by column position.
    let mut comp = Compressor::new(
        N,
        M,
        6,
        9,
        Selection::TopK { k: 3, freeze: true },
        Order::ColMajor,
    )
    .unwrap();
    let mut out = vec![0.0; 3];
    comp.compress(&x, &mut out).unwrap();
    assert_eq!(comp.mask().unwrap(), &[0, 1, 2]); // (0,0),(0,1),(0,2): column positions 0, 6, 12
}

#[test]
fn frozen_mask_stays_and_unfrozen_mask_follows_the_input() {
    let a = random(N * M, 4);
    // An input whose largest coefficients sit elsewhere: a high-frequency pattern.
    let b: Vec<f64> = (0..N * M)
        .map(|i| if (i % M).is_multiple_of(2) { 1.0 } else { -1.0 } * ((i / M) as f64 - 2.5))
        .collect();
    let cand = (N, M); // choose from the whole matrix
    let mut frozen = Compressor::new(
        N,
        M,
        cand.0,
        cand.1,
        Selection::TopK {
            k: 10,
            freeze: true,
        },
        Order::RowMajor,
    )
    .unwrap();
    let mut live = Compressor::new(
        N,
        M,
        cand.0,
        cand.1,
        Selection::TopK {
            k: 10,
            freeze: false,
        },
        Order::RowMajor,
    )
    .unwrap();
    let mut out = vec![0.0; 10];
    frozen.compress(&a, &mut out).unwrap();
    live.compress(&a, &mut out).unwrap();
    let first = frozen.mask().unwrap().to_vec();
    assert_eq!(live.mask().unwrap(), &first[..]);
    frozen.compress(&b, &mut out).unwrap();
    live.compress(&b, &mut out).unwrap();
    assert_eq!(frozen.mask().unwrap(), &first[..], "frozen mask moved");
    assert_ne!(
        live.mask().unwrap(),
        &first[..],
        "live mask should follow the new input"
    );
    // The frozen outputs are the new input's coefficients at the old positions.
    let full = dct2(&b, N, M).unwrap();
    frozen.compress(&b, &mut out).unwrap();
    for (o, &i) in out.iter().zip(&first) {
        assert_eq!(*o, full[i]);
    }
    // clear_mask re-chooses.
    frozen.clear_mask();
    frozen.compress(&b, &mut out).unwrap();
    assert_eq!(frozen.mask().unwrap(), live.mask().unwrap());
}

#[test]
fn set_mask_restores_a_frozen_selection() {
    let x = random(N * M, 5);
    let sel = Selection::TopK { k: 4, freeze: true };
    let mut a = Compressor::new(N, M, 6, 9, sel, Order::ColMajor).unwrap();
    let mut out_a = vec![0.0; 4];
    a.compress(&x, &mut out_a).unwrap();
    let mut b = Compressor::new(N, M, 6, 9, sel, Order::ColMajor).unwrap();
    let mut reversed = a.mask().unwrap().to_vec();
    reversed.reverse();
    b.set_mask(&reversed).unwrap();
    assert_eq!(b.mask(), a.mask(), "re-sorted into flattening order");
    let y = random(N * M, 6);
    let (mut ya, mut yb) = (vec![0.0; 4], vec![0.0; 4]);
    a.compress(&y, &mut ya).unwrap();
    b.compress(&y, &mut yb).unwrap();
    assert_eq!(ya, yb);
    for bad in [&[0, 1, 2][..], &[0, 1, 2, 54], &[0, 1, 1, 2]] {
        assert!(
            matches!(b.set_mask(bad), Err(DctError::InvalidMask { .. })),
            "{bad:?}"
        );
    }
    let mut block = Compressor::new(N, M, 6, 9, Selection::Block, Order::RowMajor).unwrap();
    assert!(matches!(
        block.set_mask(&[0]),
        Err(DctError::InvalidMask { .. })
    ));
}

#[test]
fn percentile_zeroes_the_smallest_share_and_keeps_positions() {
    let x = random(N * M, 7);
    let b = block_of(&x, 6, 9);
    for order in [Order::RowMajor, Order::ColMajor] {
        let mut flat = vec![0.0; 54];
        order.flatten(&b, 6, 9, &mut flat).unwrap();
        for q in [0.0, 10.0, 50.0, 74.9, 99.0] {
            let mut comp = Compressor::new(N, M, 6, 9, Selection::Percentile { q }, order).unwrap();
            assert_eq!(comp.output_len(), 54);
            let mut out = vec![0.0; 54];
            comp.compress(&x, &mut out).unwrap();
            let zeroed = (q / 100.0 * 54.0).floor() as usize;
            let zeros: Vec<usize> = (0..54).filter(|&i| out[i] == 0.0).collect();
            assert_eq!(zeros.len(), zeroed, "q = {q}");
            let max_zeroed = zeros.iter().map(|&i| flat[i].abs()).fold(0.0, f64::max);
            for i in 0..54 {
                if out[i] != 0.0 {
                    assert_eq!(out[i], flat[i], "kept values unchanged, in place");
                    assert!(flat[i].abs() >= max_zeroed);
                }
            }
            // Consistent with top-K: the survivors are exactly the top (54 - zeroed).
            let mut top = Compressor::new(
                N,
                M,
                6,
                9,
                Selection::TopK {
                    k: 54 - zeroed,
                    freeze: false,
                },
                order,
            )
            .unwrap();
            let mut t = vec![0.0; 54 - zeroed];
            top.compress(&x, &mut t).unwrap();
            let kept: Vec<f64> = out.iter().copied().filter(|v| *v != 0.0).collect();
            assert_eq!(kept, t);
        }
    }
}

#[test]
fn compressors_are_deterministic() {
    let x = random(N * M, 8);
    for sel in [
        Selection::Block,
        Selection::TopK {
            k: 9,
            freeze: false,
        },
        Selection::Percentile { q: 30.0 },
    ] {
        let mut a = Compressor::new(N, M, 6, 9, sel, Order::RowMajor).unwrap();
        let mut b = Compressor::new(N, M, 6, 9, sel, Order::RowMajor).unwrap();
        let mut oa = vec![0.0; a.output_len()];
        let mut ob = vec![0.0; b.output_len()];
        for _ in 0..3 {
            a.compress(&x, &mut oa).unwrap();
        }
        b.compress(&x, &mut ob).unwrap();
        assert_eq!(oa, ob);
    }
}

#[cfg(feature = "serde")]
#[test]
fn serde_names_follow_the_config_format() {
    use serde_json::{from_str, json, to_value};
    assert_eq!(to_value(Order::RowMajor).unwrap(), json!("row"));
    assert_eq!(to_value(Order::ColMajor).unwrap(), json!("col"));
    assert_eq!(from_str::<Order>("\"col\"").unwrap(), Order::ColMajor);
    assert_eq!(
        to_value(Selection::Block).unwrap(),
        json!({"mode": "block"})
    );
    assert_eq!(
        to_value(Selection::TopK {
            k: 20,
            freeze: true
        })
        .unwrap(),
        json!({"mode": "topk", "k": 20, "freeze": true})
    );
    assert_eq!(
        from_str::<Selection>(r#"{"mode": "topk", "k": 20}"#).unwrap(),
        Selection::TopK {
            k: 20,
            freeze: true
        }
    );
    assert_eq!(
        from_str::<Selection>(r#"{"mode": "percentile", "q": 25.0}"#).unwrap(),
        Selection::Percentile { q: 25.0 }
    );
    assert!(from_str::<Selection>(r#"{"mode": "topk", "k": 2, "kk": 1}"#).is_err());
    assert!(from_str::<Selection>(r#"{"mode": "nope"}"#).is_err());
    assert!(from_str::<Order>("\"rows\"").is_err());
}
