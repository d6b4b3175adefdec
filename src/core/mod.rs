//! Numerical core: bodies, joints, force laws, integrator, linear algebra, FE reduction, splines,
//! fitting. No I/O, nothing of FMI.
pub mod fe;
pub mod forces;
pub mod linalg;
