//! The registry of live instances and the reading of a foreign pointer's magic number without a
//! dereference (unix; elsewhere the registry alone decides).
use std::sync::{Mutex, MutexGuard};

/// Addresses of the live instances (returned by `fmi2Instantiate`, not yet freed).
///
/// The one piece of global mutable state of an FMU built on this crate, and it holds no model
/// data: without it a foreign non-NULL pointer passed as `fmi2Component` would be dereferenced to
/// read the magic number (a zeroed 256-byte buffer made the magic check read 12 kB past it:
/// SIGSEGV). With it a component is checked before any dereference. A `Mutex` (held only for the
/// lookup, insertion or removal) keeps it correct when instances live on several threads. One
/// cdylib serves one model, so one registry per loaded library.
static LIVE_INSTANCES: Mutex<Vec<usize>> = Mutex::new(Vec::new());

fn live_instances() -> MutexGuard<'static, Vec<usize>> {
    // A panic while the lock was held cannot leave the Vec inconsistent (push/retain/contains).
    LIVE_INSTANCES.lock().unwrap_or_else(|e| e.into_inner())
}

pub(crate) fn register(addr: usize) {
    let mut live = live_instances();
    if !live.contains(&addr) {
        live.push(addr);
    }
}

/// Remove `addr` from the live instances; `false` if it was not one.
pub(crate) fn unregister(addr: usize) -> bool {
    let mut live = live_instances();
    let n = live.len();
    live.retain(|&a| a != addr);
    live.len() != n
}

pub(crate) fn is_registered(addr: usize) -> bool {
    live_instances().contains(&addr)
}

/// The 8 bytes at `addr`, read without dereferencing: written through a pipe, which fails with
/// EFAULT (instead of a SIGSEGV) when the memory is not readable. `None` if unreadable.
#[cfg(unix)]
pub(crate) fn probe_u64(addr: usize) -> Option<u64> {
    let mut fds = [0 as libc::c_int; 2];
    if !make_pipe(&mut fds) {
        return None;
    }
    let mut v = 0u64;
    // SAFETY: the kernel checks `addr` (EFAULT when unreadable); `v` is 8 writable bytes; both
    // descriptors are ours and closed here.
    let ok = unsafe { libc::write(fds[1], addr as *const libc::c_void, 8) == 8 && libc::read(fds[0], &mut v as *mut u64 as *mut libc::c_void, 8) == 8 };
    unsafe {
        libc::close(fds[0]);
        libc::close(fds[1]);
    }
    ok.then_some(v)
}

#[cfg(any(target_os = "linux", target_os = "android"))]
fn make_pipe(fds: &mut [libc::c_int; 2]) -> bool {
    // SAFETY: pipe2 writes two descriptors into `fds`.
    unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) == 0 }
}

#[cfg(all(unix, not(any(target_os = "linux", target_os = "android"))))]
fn make_pipe(fds: &mut [libc::c_int; 2]) -> bool {
    // SAFETY: pipe writes two descriptors into `fds`; fcntl on our own descriptors.
    unsafe {
        if libc::pipe(fds.as_mut_ptr()) != 0 {
            return false;
        }
        for &fd in fds.iter() {
            libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC);
        }
    }
    true
}

/// Without a portable way to read possibly unmapped memory safely, a component that is not in
/// the registry is refused on other platforms (the registry alone decides; a host reloading the
/// library loses its instances there).
#[cfg(not(unix))]
pub(crate) fn probe_u64(addr: usize) -> Option<u64> {
    let _ = addr;
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn the_probe_reads_readable_memory_and_refuses_the_rest() {
        let x: u64 = 0x0123_4567_89ab_cdef;
        assert_eq!(probe_u64(&x as *const u64 as usize), Some(x));
        assert_eq!(probe_u64(0), None);
        assert_eq!(probe_u64(8), None);
    }

    #[test]
    fn register_and_unregister() {
        let a = 0x10_0000_usize;
        assert!(!is_registered(a));
        register(a);
        register(a);
        assert!(is_registered(a));
        assert!(unregister(a));
        assert!(!unregister(a), "registered once");
        assert!(!is_registered(a));
    }
}
