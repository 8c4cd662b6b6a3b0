//! The in-motion levelling against its defining equation
//! `f = C_bⁿᵀ (a_n − g_n)`: any attitude and acceleration of a road
//! vehicle come back.

use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use sins_aided::init::level_in_motion;

proptest! {
    #[test]
    fn in_motion_levelling_recovers_the_roll_and_pitch(
        roll in -30f64..30.0,
        pitch in -30f64..30.0,
        yaw in -180f64..180.0,
        a in prop::array::uniform3(-4f64..4.0),
    ) {
        let (roll, pitch, yaw) = (roll.to_radians(), pitch.to_radians(), yaw.to_radians());
        let c = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let a_n = Vector3::from(a);
        let f = c.inverse() * (a_n - Vector3::new(0.0, 0.0, 9.81));
        let (r, p) = level_in_motion(&f, &a_n, yaw);
        prop_assert!((r - roll).abs() < 1e-11, "roll {r} vs {roll}");
        prop_assert!((p - pitch).abs() < 1e-11, "pitch {p} vs {pitch}");
    }
}
