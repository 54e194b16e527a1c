//! Filling of the pixels the matcher left without a disparity, along each row: a run of invalid
//! pixels takes the smaller (farther) of the disparities that bound it on the left and right, the
//! background-fill of Hirschmueller (2008, section 4.3) in its simplest form. Left-right failures
//! are mostly occlusions and weak texture on the far side of a depth edge, where the background's
//! disparity is the better guess; a run touching the image side takes its one bounding value.

use super::sgm::INVALID;

/// Fill every run of invalid pixels of each row of `disparity` (row-major, `width` pixels a row)
/// with the smaller of its bounding valid disparities; a row without any valid pixel stays invalid.
pub fn fill_invalid_rows(disparity: &mut [f32], width: usize) {
    if width == 0 {
        return;
    }
    for row in disparity.chunks_exact_mut(width) {
        let mut x = 0;
        while x < width {
            if row[x] >= 0.0 {
                x += 1;
                continue;
            }
            let start = x;
            while x < width && row[x] < 0.0 {
                x += 1;
            }
            let before = start.checked_sub(1).map(|i| row[i]);
            let after = (x < width).then(|| row[x]);
            let value = match (before, after) {
                (Some(a), Some(b)) => a.min(b),
                (Some(a), None) => a,
                (None, Some(b)) => b,
                (None, None) => INVALID,
            };
            row[start..x].fill(value);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const X: f32 = INVALID;

    #[test]
    fn an_inner_run_takes_the_farther_bound_and_a_side_run_its_one_bound() {
        let mut d = vec![
            X, X, 5.0, X, X, 9.0, 7.5, X, /* next row */ X, X, X, X, X, X, X, X,
        ];
        fill_invalid_rows(&mut d, 8);
        assert_eq!(&d[..8], &[5.0, 5.0, 5.0, 5.0, 5.0, 9.0, 7.5, 7.5]);
        assert!(
            d[8..].iter().all(|&v| v == X),
            "a row with no valid pixel stays invalid"
        );
    }

    proptest! {
        #[test]
        fn filling_keeps_valid_pixels_and_uses_only_values_of_the_same_row(
            row in proptest::collection::vec(prop_oneof![Just(X), 0.0f32..100.0], 1..40),
        ) {
            let mut d = row.clone();
            fill_invalid_rows(&mut d, row.len());
            let any_valid = row.iter().any(|&v| v >= 0.0);
            for (&before, &after) in row.iter().zip(&d) {
                if before >= 0.0 {
                    prop_assert_eq!(before, after);
                } else if any_valid {
                    prop_assert!(row.contains(&after), "{} not from the row", after);
                } else {
                    prop_assert_eq!(after, X);
                }
            }
        }
    }
}
