//! The paper's six simulation cases (vehicle.md section 10, the paper's Table 3) as defaults of the
//! run parameters, and case 0 ("custom") with the defaults of interface.md.

/// The run-parameter defaults one case sets. Velocities in G; vertical velocity negative
/// (descending).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    /// Case number, 0 = custom, 1..=6 = the paper's cases.
    pub number: i32,
    /// Deformation modes per flexible body (0 = rigid).
    pub modes: i32,
    /// CoM velocity at t = 0 in G (vx, vy, vz), m/s.
    pub init_v: [f64; 3],
    /// Initial yaw about the vehicle axis, deg.
    pub yaw_deg: f64,
    /// Initial pitch about the global y axis, deg (positive lowers the +x side).
    pub pitch_deg: f64,
    /// Initial roll about the global x axis, deg.
    pub roll_deg: f64,
    /// Angular velocity at t = 0 in G (wx, wy, wz), deg/s.
    pub init_w_deg: [f64; 3],
    /// 0 = no thrust, 1 = aftereffect from t = 0 (the table's "yes"), 2 = commanded.
    pub thrust_mode: i32,
    /// Apply the wind load.
    pub wind_enable: bool,
    /// One line describing the case.
    pub description: &'static str,
}

/// Case 0, "custom": the defaults of interface.md's parameter table.
pub const CUSTOM: Case = Case {
    number: 0,
    modes: 3,
    init_v: [0.0, 0.0, -1.8],
    yaw_deg: 0.0,
    pitch_deg: 0.0,
    roll_deg: 0.0,
    init_w_deg: [0.0; 3],
    thrust_mode: 0,
    wind_enable: false,
    description: "custom: interface.md defaults",
};

#[allow(clippy::too_many_arguments)] // one argument per column of the table
const fn paper(number: i32, modes: i32, v: [f64; 3], attitude: [f64; 3], w: [f64; 3], thrust: bool, wind: bool, description: &'static str) -> Case {
    Case {
        number,
        modes,
        init_v: v,
        yaw_deg: attitude[0],
        pitch_deg: attitude[1],
        roll_deg: attitude[2],
        init_w_deg: w,
        thrust_mode: if thrust { 1 } else { 0 },
        wind_enable: wind,
        description,
    }
}

/// The paper's cases 1..=6 (index `n - 1`). Attitude triples are read (yaw, pitch, roll) and
/// angular-velocity triples (wx, wy, wz) in G, as vehicle.md section 1 states [assumed reading].
pub const PAPER_CASES: [Case; 6] = [
    paper(1, 0, [0.0, 0.0, -1.8], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], false, false, "1.8 m/s vertical, rigid"),
    paper(2, 5, [0.0, 0.0, -1.8], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], false, false, "1.8 m/s vertical, flexible (5 modes)"),
    paper(3, 3, [0.0, 0.0, -2.45], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], false, false, "2.45 m/s vertical, flexible (3 modes)"),
    paper(4, 3, [-1.5, 0.0, -1.8], [0.0, 4.0, 0.0], [0.0, 4.0, 0.0], false, true, "1-2-1 mode: pitch 4 deg, lateral -1.5 m/s, wind"),
    paper(5, 3, [-1.5, 0.0, -1.8], [45.0, 4.0, 0.0], [0.0, 4.0, 0.0], true, true, "2-2 mode: yaw 45 deg, pitch 4 deg, thrust aftereffect, wind"),
    paper(6, 3, [-1.5, 0.0, -1.8], [45.0, 4.0, 0.0], [3.0, 4.0, 0.0], true, true, "2-2 mode as case 5 with a 3 deg/s roll rate"),
];

/// The defaults of case `n` (0 = custom, 1..=6 = the paper's); `None` outside 0..=6.
pub fn case(n: i32) -> Option<&'static Case> {
    match n {
        0 => Some(&CUSTOM),
        1..=6 => Some(&PAPER_CASES[(n - 1) as usize]),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_vehicle_md() {
        assert!(case(-1).is_none() && case(7).is_none());
        for n in 0..=6 {
            assert_eq!(case(n).unwrap().number, n);
        }
        let modes: Vec<i32> = PAPER_CASES.iter().map(|c| c.modes).collect();
        assert_eq!(modes, [0, 5, 3, 3, 3, 3]);
        let vz: Vec<f64> = PAPER_CASES.iter().map(|c| c.init_v[2]).collect();
        assert_eq!(vz, [-1.8, -1.8, -2.45, -1.8, -1.8, -1.8]);
        let vx: Vec<f64> = PAPER_CASES.iter().map(|c| c.init_v[0]).collect();
        assert_eq!(vx, [0.0, 0.0, 0.0, -1.5, -1.5, -1.5]);
        let thrust: Vec<i32> = PAPER_CASES.iter().map(|c| c.thrust_mode).collect();
        assert_eq!(thrust, [0, 0, 0, 0, 1, 1]);
        let wind: Vec<bool> = PAPER_CASES.iter().map(|c| c.wind_enable).collect();
        assert_eq!(wind, [false, false, false, true, true, true]);
        let c6 = case(6).unwrap();
        assert_eq!((c6.yaw_deg, c6.pitch_deg, c6.roll_deg), (45.0, 4.0, 0.0));
        assert_eq!(c6.init_w_deg, [3.0, 4.0, 0.0]);
        let c4 = case(4).unwrap();
        assert_eq!((c4.yaw_deg, c4.pitch_deg, c4.roll_deg), (0.0, 4.0, 0.0));
        assert_eq!(c4.init_w_deg, [0.0, 4.0, 0.0]);
        // Case 1 is case 2 with N = 0.
        let (c1, c2) = (case(1).unwrap(), case(2).unwrap());
        assert_eq!(Case { number: 2, modes: 5, description: c2.description, ..*c1 }, *c2);
    }
}
