//! The one work pool: independent items on `jobs` threads, results in item order.
//!
//! Every worker takes the next unclaimed item from a shared counter, so a slow item does not
//! hold up the others, and the results are put back in item order, so they do not depend on
//! `jobs` or on which thread ran what (each item must be a pure function of its input and of the
//! state its worker builds for it). Scoped threads: the items and the closure may borrow.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Threads to use for `requested` (`None`: every core the OS gives us), at least 1.
pub fn threads(requested: Option<usize>) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

/// `f(i, &items[i])` for every item, on at most `jobs` threads, returned in item order.
///
/// Each worker first builds its own state with `init` (a simulator, a policy), then reuses it
/// for every item it takes: `f(&mut state, i, item)`.
pub fn map_with<T, S, R>(
    jobs: usize,
    items: &[T],
    init: impl Fn() -> S + Sync,
    f: impl Fn(&mut S, usize, &T) -> R + Sync,
) -> Vec<R>
where
    T: Sync,
    R: Send,
{
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::with_capacity(items.len()));
    let workers = jobs.max(1).min(items.len());
    std::thread::scope(|sc| {
        for _ in 0..workers {
            sc.spawn(|| {
                let mut state = init();
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(item) = items.get(i) else { break };
                    let r = f(&mut state, i, item);
                    // A poisoned lock means another worker panicked; its panic is re-raised
                    // when the scope joins, so this result can be dropped.
                    if let Ok(mut d) = done.lock() {
                        d.push((i, r));
                    }
                }
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_default();
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// `f(i, &items[i])` for every item on at most `jobs` threads, in item order.
pub fn map<T, R>(jobs: usize, items: &[T], f: impl Fn(usize, &T) -> R + Sync) -> Vec<R>
where
    T: Sync,
    R: Send,
{
    map_with(jobs, items, || (), |_, i, t| f(i, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_are_in_item_order_for_any_number_of_threads() {
        let items: Vec<u64> = (0..97).collect();
        // Uneven work, so threads finish out of order.
        let work = |i: usize, x: &u64| {
            std::thread::sleep(std::time::Duration::from_micros((x % 7) * 50));
            (i as u64, x * x)
        };
        let one = map(1, &items, work);
        assert_eq!(one, items.iter().map(|&x| (x, x * x)).collect::<Vec<_>>());
        for jobs in [2, 3, 8, 200] {
            assert_eq!(map(jobs, &items, work), one, "jobs = {jobs}");
        }
        assert!(map(4, &[] as &[u64], work).is_empty());
    }

    #[test]
    fn each_worker_builds_its_state_once() {
        let built = AtomicUsize::new(0);
        let items = vec![1; 50];
        let out = map_with(
            3,
            &items,
            || {
                built.fetch_add(1, Ordering::SeqCst);
                0_u32
            },
            |uses, _, x| {
                *uses += 1;
                *x
            },
        );
        assert_eq!(out.len(), 50);
        assert!(built.load(Ordering::SeqCst) <= 3);
    }
}
