//! Bad inputs are typed errors naming the value, never panics.
// Index loops mirror the formulas (C[u, v], X[x, y]) and read better than iterator chains here.
#![allow(clippy::needless_range_loop)]

use scope_dct::*;

#[test]
fn zero_sizes_and_oversized_blocks_are_rejected() {
    assert!(matches!(
        Dct2Plan::new(0, 450, 1, 1),
        Err(DctError::InvalidShape { .. })
    ));
    assert!(matches!(
        Dct2Plan::new(6, 0, 1, 1),
        Err(DctError::InvalidShape { .. })
    ));
    assert!(matches!(
        Dct2Plan::new(6, 450, 7, 9),
        Err(DctError::BlockTooLarge {
            name: "k1",
            k: 7,
            len: 6,
            ..
        })
    ));
    assert!(matches!(
        Dct2Plan::new(6, 450, 6, 451),
        Err(DctError::BlockTooLarge {
            name: "k2",
            k: 451,
            len: 450,
            ..
        })
    ));
    assert!(matches!(
        Dct2Plan::new(6, 450, 0, 9),
        Err(DctError::BlockTooLarge { k: 0, .. })
    ));
    assert!(matches!(
        Idct2Plan::new(6, 450, 6, 0),
        Err(DctError::BlockTooLarge { k: 0, .. })
    ));
    assert!(matches!(
        Dct2Plan::new(usize::MAX, 3, 1, 1),
        Err(DctError::InvalidShape { .. })
    ));
    assert!(matches!(
        Dct2Plan3d::new([2, 0, 3], [1, 1, 1]),
        Err(DctError::InvalidShape { .. })
    ));
    assert!(matches!(
        Dct2Plan3d::new([2, 4, 3], [1, 1, 4]),
        Err(DctError::BlockTooLarge { name: "k3", .. })
    ));
    let msg = Dct2Plan::new(6, 450, 7, 9).unwrap_err().to_string();
    assert_eq!(
        msg,
        "block size k1 = 7 is out of range: allowed 1..=6 (N (rows) has 6 entries)"
    );
    assert!(!msg.contains('\n'));
}

#[test]
fn wrong_lengths_are_rejected() {
    let mut p = Dct2Plan::new(6, 450, 6, 9).unwrap();
    let mut out = vec![0.0; 54];
    assert_eq!(
        p.process(&[0.0; 10], &mut out),
        Err(DctError::LengthMismatch {
            what: "input",
            expected: 2700,
            actual: 10
        })
    );
    assert!(matches!(
        p.process(&vec![0.0; 2700], &mut [0.0; 53]),
        Err(DctError::LengthMismatch { what: "output", .. })
    ));
    let mut c = Compressor::new(
        6,
        450,
        6,
        9,
        Selection::TopK { k: 5, freeze: true },
        Order::RowMajor,
    )
    .unwrap();
    assert!(matches!(
        c.compress(&vec![0.0; 2700], &mut out),
        Err(DctError::LengthMismatch {
            what: "output",
            expected: 5,
            actual: 54
        })
    ));
    let mut inv = Idct2Plan::new(3, 4, 2, 2).unwrap();
    assert!(matches!(
        inv.process(&[0.0; 3], &mut [0.0; 12]),
        Err(DctError::LengthMismatch { .. })
    ));
    assert!(matches!(
        retained_energy_ratio(&[0.0; 5], 2, 3, 1, 1),
        Err(DctError::LengthMismatch { .. })
    ));
}

#[test]
fn non_finite_input_names_the_first_bad_value() {
    let (n, m) = (6, 450);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut x = vec![0.5; n * m];
        x[4 * m + 17] = bad;
        x[5 * m + 3] = f64::NAN; // a later one: not reported
        for path in [Path::Fft, Path::Partial] {
            let mut p = Dct2Plan::with_path(n, m, 6, 9, path).unwrap();
            let mut out = vec![7.0; 54];
            match p.process(&x, &mut out) {
                Err(DctError::NonFinite {
                    row: 4,
                    col: 17,
                    value,
                }) => {
                    assert!(value.is_nan() == bad.is_nan() && (bad.is_nan() || value == bad));
                }
                other => panic!("{other:?}"),
            }
            assert_eq!(out, vec![7.0; 54], "output untouched on error");
        }
        let mut c = Compressor::new(
            n,
            m,
            6,
            9,
            Selection::Percentile { q: 10.0 },
            Order::ColMajor,
        )
        .unwrap();
        assert!(matches!(
            c.compress(&x, &mut vec![0.0; 54]),
            Err(DctError::NonFinite {
                row: 4,
                col: 17,
                ..
            })
        ));
    }
    let mut x3 = vec![1.0; 2 * 3 * 4];
    x3[(3 + 2) * 4 + 1] = f64::NAN; // (1, 2, 1)
    let mut p3 = Dct2Plan3d::new([2, 3, 4], [2, 2, 2]).unwrap();
    assert!(matches!(
        p3.process(&x3, &mut [0.0; 8]),
        Err(DctError::NonFinite3d {
            i: 1,
            j: 2,
            l: 1,
            ..
        })
    ));
    let mut inv = Idct2Plan::new(3, 4, 2, 2).unwrap();
    assert!(matches!(
        inv.process(&[0.0, 0.0, 0.0, f64::INFINITY], &mut [0.0; 12]),
        Err(DctError::NonFinite { row: 1, col: 1, .. })
    ));
    let msg = DctError::NonFinite {
        row: 4,
        col: 17,
        value: f64::NAN,
    }
    .to_string();
    assert_eq!(msg, "value NaN at row 4, column 17 (0-based) is not finite");
}

#[test]
fn selection_parameters_are_range_checked() {
    let new = |s| Compressor::new(6, 450, 6, 9, s, Order::RowMajor);
    assert!(matches!(
        new(Selection::TopK { k: 0, freeze: true }),
        Err(DctError::TopKOutOfRange { k: 0, max: 54 })
    ));
    assert!(matches!(
        new(Selection::TopK {
            k: 55,
            freeze: false
        }),
        Err(DctError::TopKOutOfRange { k: 55, max: 54 })
    ));
    for q in [-1.0, 100.0, 250.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                new(Selection::Percentile { q }),
                Err(DctError::PercentileOutOfRange { .. })
            ),
            "{q}"
        );
    }
    assert!(new(Selection::Percentile { q: 99.999 }).is_ok());
}

#[test]
fn energy_thresholds_are_checked() {
    let x: Vec<f64> = (0..24).map(|i| (i as f64).sin()).collect();
    let c = dct2(&x, 4, 6).unwrap();
    for t in [-0.1, 1.01, f64::NAN] {
        assert!(matches!(
            smallest_k2_for_ratio(&c, 4, 6, 4, t),
            Err(DctError::ThresholdOutOfRange { .. })
        ));
    }
    // One row of four cannot hold all the energy of a generic matrix.
    match smallest_k2_for_ratio(&c, 4, 6, 1, 1.0) {
        Err(DctError::ThresholdUnreachable { k1: 1, best, .. }) => assert!(best < 1.0),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        smallest_k2_for_ratio(&c, 4, 6, 5, 0.5),
        Err(DctError::BlockTooLarge { .. })
    ));
}

#[test]
fn plans_can_move_between_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Dct2Plan>();
    send_sync::<Idct2Plan>();
    send_sync::<Dct2Plan3d>();
    send_sync::<Idct2Plan3d>();
    send_sync::<Compressor>();
    send_sync::<DctError>();
}
