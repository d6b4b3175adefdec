//! Runs independent jobs on a few worker threads (the command line's parallelism: each job builds
//! its own `Simulation`; the simulation library itself starts no threads).
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// `f(i, &items[i])` for every item on `jobs` threads (at most one per item; `jobs <= 1` runs in
/// the calling thread), results in item order. Workers take the next item as they finish one, so
/// long and short jobs balance.
pub fn map_parallel<T: Sync, R: Send>(jobs: usize, items: &[T], f: impl Fn(usize, &T) -> R + Sync) -> Vec<R> {
    let workers = jobs.min(items.len());
    if workers <= 1 {
        return items.iter().enumerate().map(|(i, x)| f(i, x)).collect();
    }
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= items.len() {
                    break;
                }
                let r = f(i, &items[i]);
                results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
            });
        }
    });
    results.into_inner().unwrap_or_else(|p| p.into_inner()).into_iter().map(|r| r.expect("every item ran")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_in_item_order_whatever_the_threads() {
        let items: Vec<u64> = (0..37).collect();
        // Uneven work so that items finish out of order.
        let work = |_: usize, &x: &u64| (0..(x % 5) * 20_000).fold(x, |a, k| a.wrapping_mul(31).wrapping_add(k));
        let serial = map_parallel(1, &items, work);
        for jobs in [2, 3, 8, 100] {
            assert_eq!(map_parallel(jobs, &items, work), serial, "jobs = {jobs}");
        }
        assert!(map_parallel::<u64, u64>(4, &[], work).is_empty());
    }

    #[test]
    fn every_item_runs_exactly_once() {
        let count = AtomicUsize::new(0);
        let items = vec![(); 50];
        let idx = map_parallel(4, &items, |i, _| {
            count.fetch_add(1, Ordering::Relaxed);
            i
        });
        assert_eq!(count.into_inner(), 50);
        assert_eq!(idx, (0..50).collect::<Vec<_>>());
    }
}
