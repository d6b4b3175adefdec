//! Progress reporting for long commands (`touchdown cases`), on standard error.
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar over `total` steps (runs, or simulated milliseconds) drawn on standard error;
/// drawn only when standard error is a terminal and `quiet` is false, so logs and CI output stay
/// clean. Set the current item with `set_message`, advance with `inc`, end with `finish`.
pub fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    let style = ProgressStyle::with_template("{elapsed_precise} [{bar:40.cyan/blue}] {pos}/{len} {msg} (eta {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_counts_and_hides_when_quiet() {
        let b = progress_bar(6, true);
        assert!(b.is_hidden());
        b.set_message("case 1");
        b.inc(2);
        b.inc(4);
        assert_eq!(b.position(), 6);
        assert_eq!(b.length(), Some(6));
        b.finish();
        assert!(b.is_finished());
    }
}
