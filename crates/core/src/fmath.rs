//! The transcendental functions of the model, from one implementation on every platform.
//!
//! `f64::sin`, `exp`, `powf`, ... call the platform's C library, and those differ in the last bit:
//! msvcrt (Windows) gives other bits than glibc for sin, cos, exp, pow, tanh, atan2 and log on
//! most of 200 000 arguments (scripts/cross/check.sh, its libm probe), and a landing's contact
//! events amplify one ulp into 4e-4 relative after 2 s (issue 16). These wrappers call the `libm`
//! crate (a Rust port of musl's libm: pure, portable arithmetic), so the FMU gives the same bits
//! on Linux x86-64, Linux aarch64 and Windows x64. `sqrt`, `abs`, `powi` and the arithmetic
//! operators are exact or deterministic already and need no wrapper.
//!
//! The model's crates (core, model, sim, the FMU) call these, never the `f64` methods: the test
//! `model_code_calls_no_platform_libm` (crates/core/tests/fmath_only.rs) fails on a call site
//! outside test code.

#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}
/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}
/// `atan2(y, x)`: the angle of the point `(x, y)`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}
/// Natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}
/// `x^y` for a real exponent.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}
#[inline]
pub fn cosh(x: f64) -> f64 {
    libm::cosh(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Values known in closed form, and the `f64` methods within an ulp or two (both are
    /// faithful implementations; they need not agree in the last bit, which is the point).
    #[test]
    fn agrees_with_closed_forms_and_the_platform_within_ulps() {
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(cos(0.0), 1.0);
        assert!((sin(PI / 6.0) - 0.5).abs() <= 2.0 * f64::EPSILON);
        assert!((atan2(1.0, 1.0) - PI / 4.0).abs() <= f64::EPSILON);
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(powf(2.0, 10.0), 1024.0);
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(cosh(0.0), 1.0);
        let mut x = -7.3f64;
        while x < 7.3 {
            let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs()).max(1e-300);
            assert!(close(sin(x), x.sin()), "sin {x}");
            assert!(close(cos(x), x.cos()), "cos {x}");
            assert_eq!(sin_cos(x), (sin(x), cos(x)));
            assert!(close(exp(x), x.exp()), "exp {x}");
            assert!(close(tanh(x), x.tanh()), "tanh {x}");
            assert!(close(cosh(x), x.cosh()), "cosh {x}");
            assert!(close(atan2(x, 1.3), x.atan2(1.3)), "atan2 {x}");
            if x > 0.0 {
                assert!(close(ln(x), x.ln()), "ln {x}");
                assert!(close(powf(x, 1.37), x.powf(1.37)), "pow {x}");
            }
            x += 0.0137;
        }
    }
}
