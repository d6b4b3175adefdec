//! Numerical core: bodies, joints, force laws, integrator, linear algebra, FE reduction, splines,
//! fitting. No I/O, nothing of FMI.
#![forbid(unsafe_code)]
pub mod body;
pub mod bytes;
pub mod fe;
pub mod fit;
pub mod fmath;
pub mod forces;
pub mod integrator;
pub mod joint;
pub mod linalg;
pub mod math;
pub mod signal;
pub mod spline;
