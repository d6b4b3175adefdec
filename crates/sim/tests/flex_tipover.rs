//! A flexible vehicle (3 modes per strut) that tips over (issue 17): case 4 with a lateral
//! touchdown velocity of -8 m/s, simulated for 10 s: the flexible bodies' angle coordinates are
//! re-based (their floating-frame inertia uses the Cardan `B` of the re-based angles), the cabin
//! comes to lie on the deck and the energy ledger (modal strain and damping included) closes.
//!
//! Run: `cargo test --release -p touchdown-sim --test flex_tipover -- --nocapture`.
mod tipover_common;

use tipover_common::*;

// Measured (tol 1e-6, 10 ms samples): tipped over at 1.980 s; at 10 s tilt 97.27 deg, nose axis
// 1.471 m, bottom 3.421 m (the rigid pose), the deck's normal forces swinging by 1.1 % of the
// weight (leg 3 bending, 2 % modal damping), ledger within 1.8e-4 of KE0, 26 re-basings.
#[test]
fn flexible_tip_over_at_8_m_per_s_comes_to_rest_on_its_side() {
    check_tip_over("case 4 flexible (3 modes), vx = -8 m/s", &tip_over(-8.0, 0.0, 3, 10.0));
}
