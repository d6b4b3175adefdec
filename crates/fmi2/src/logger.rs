//! The importer's logger, copied at instantiation, with the log-category masks of
//! `fmi2SetDebugLogging`.
use std::ffi::{CStr, CString};

use crate::types::*;

/// The log categories every model declares first, in this order (bits 0 to 5).
pub const STANDARD_LOG_CATEGORIES: [&str; 6] = ["logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll"];

/// Category bit of `logEvents`.
pub const CAT_EVENTS: u32 = 1 << 0;
/// Category bit of `logStatusWarning`.
pub const CAT_WARNING: u32 = 1 << 1;
/// Category bit of `logStatusDiscard`.
pub const CAT_DISCARD: u32 = 1 << 2;
/// Category bit of `logStatusError`.
pub const CAT_ERROR: u32 = 1 << 3;
/// Category bit of `logStatusFatal`.
pub const CAT_FATAL: u32 = 1 << 4;
/// Category bit of `logAll` (enables every category).
pub const CAT_ALL: u32 = 1 << 5;

/// Call the importer's variadic logger with `"%s"` and the message as its argument.
fn call_logger(
    f: unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
    env: fmi2ComponentEnvironment,
    name: &CStr,
    status: fmi2Status,
    category: &CStr,
    text: &CStr,
) {
    // SAFETY: `f` is the importer's fmi2CallbackLogger; all strings are valid NUL-terminated
    // strings that outlive the call, and the format "%s" consumes exactly the one vararg given.
    unsafe { f(env, name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), text.as_ptr()) }
}

/// The importer's logger, copied at instantiation.
pub struct Logger {
    cb: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    name: CString,
    on: bool,
    mask: u32,
    categories: &'static [&'static str],
}

impl Logger {
    /// A logger calling `cb` (if any) with `env` and the instance name `name`; debug logging `on`
    /// or off, every category of `categories` enabled.
    pub fn new(cb: fmi2CallbackLogger, env: fmi2ComponentEnvironment, name: CString, on: bool, categories: &'static [&'static str]) -> Logger {
        Logger { cb, env, name, on, mask: every(categories), categories }
    }

    /// A logger without a callback (messages are dropped), e.g. for tests of a model.
    pub fn silent(categories: &'static [&'static str]) -> Logger {
        Logger::new(None, std::ptr::null_mut(), CString::default(), false, categories)
    }

    /// Send `msg` (as data: the format is "%s") with `status` in category bit `cat`.
    /// Messages with a non-OK status are always sent; others only with debug logging on and the
    /// category enabled.
    pub fn log(&self, status: fmi2Status, cat: u32, msg: &str) {
        let important = status != fmi2OK;
        if !(important || self.enabled(cat)) {
            return;
        }
        let Some(f) = self.cb else { return };
        let idx = cat.trailing_zeros() as usize;
        let cat_name = self.categories.get(idx).copied().unwrap_or("logAll");
        let cat_c = CString::new(cat_name).unwrap_or_default();
        let text = CString::new(msg.replace('\0', " ")).unwrap_or_default();
        call_logger(f, self.env, &self.name, status, &cat_c, &text);
    }

    /// Whether messages of category `cat` would be sent (to skip formatting them).
    pub fn enabled(&self, cat: u32) -> bool {
        self.on && (self.mask & (cat | CAT_ALL)) != 0
    }

    /// `fmi2SetDebugLogging`: no categories = all of them; else those named are switched on
    /// (`on`) or off. An unknown name is an error (and nothing changes).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut m = 0;
        for c in categories {
            let i = self.categories.iter().position(|k| k == c).ok_or_else(|| format!("unknown log category `{c}` (known: {})", self.categories.join(", ")))?;
            m |= 1 << i;
        }
        self.on = on;
        if categories.is_empty() {
            self.mask = every(self.categories);
        } else if on {
            self.mask = m;
        } else {
            self.mask &= !m;
            self.on = self.mask != 0 && self.on;
        }
        Ok(())
    }
}

fn every(categories: &[&str]) -> u32 {
    (1u32 << categories.len()) - 1
}

#[cfg(test)]
mod tests {
    use super::*;

    static CATS: [&str; 8] = ["logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logAll", "logContact", "logSolver"];

    #[test]
    fn categories_are_switched_by_name() {
        let mut l = Logger::silent(&CATS);
        assert!(!l.enabled(CAT_EVENTS), "debug logging off");
        l.set_debug_logging(true, &[]).unwrap();
        assert!(l.enabled(CAT_EVENTS) && l.enabled(1 << 7));
        l.set_debug_logging(true, &["logSolver"]).unwrap();
        assert!(l.enabled(1 << 7) && !l.enabled(CAT_EVENTS));
        l.set_debug_logging(false, &["logSolver"]).unwrap();
        assert!(!l.enabled(1 << 7));
        let e = l.set_debug_logging(true, &["logNothing"]).unwrap_err();
        assert!(e.contains("logNothing") && e.contains("logSolver"), "{e}");
        l.set_debug_logging(true, &["logAll"]).unwrap();
        assert!(l.enabled(1 << 6), "logAll enables every category");
    }
}
