// requires: sf_reflect_finite
// A distance the cube map stores is usable when finite and positive (a texel that saw
// nothing stores +inf: the miss sentinel, never read as a far hit).
fn sf_reflect_usable(stored: f32) -> bool {
    return sf_reflect_finite(stored) && stored > 0.0;
}
