//! The bump function ρ_h of (11): smooth cut-off that makes every action function vanish
//! beyond its range.

/// `ρ_h(z)`: 1 on `[0, h)`, `½(1 + cos(π (z − h)/(1 − h)))` on `[h, 1]`, 0 beyond (and for
/// negative `z`). `h` must lie in `(0, 1)`; scenario validation guarantees it.
pub fn bump(z: f64, h: f64) -> f64 {
    if (0.0..h).contains(&z) {
        1.0
    } else if (h..=1.0).contains(&z) {
        0.5 * (1.0 + (std::f64::consts::PI * (z - h) / (1.0 - h)).cos())
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn continuous_at_h_and_one() {
        for h in [0.2, 0.5, 0.9] {
            let e = 1e-9;
            assert!((bump(h - e, h) - bump(h, h)).abs() < 1e-6);
            assert!((bump(1.0 - e, h) - bump(1.0, h)).abs() < 1e-6);
            assert!((bump(1.0 + e, h)).abs() < 1e-6);
            assert_eq!(bump(h, h), 1.0);
            assert!(bump(1.0, h).abs() < 1e-15);
        }
    }

    proptest! {
        #[test]
        fn values_in_unit_interval_and_non_increasing(h in 0.01f64..0.99, a in -1.0f64..2.0, b in -1.0f64..2.0) {
            let (lo, hi) = if a < b { (a.max(0.0), b.max(0.0)) } else { (b.max(0.0), a.max(0.0)) };
            let (vlo, vhi) = (bump(lo, h), bump(hi, h));
            prop_assert!((0.0..=1.0).contains(&vlo) && (0.0..=1.0).contains(&vhi));
            prop_assert!(vhi <= vlo + 1e-15);
        }

        #[test]
        fn vanishes_beyond_one(h in 0.01f64..0.99, z in 1.0f64..1e6) {
            prop_assert!(bump(z, h).abs() < 1e-15);
        }
    }
}
