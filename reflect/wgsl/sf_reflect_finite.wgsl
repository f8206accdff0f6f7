// Whether d is finite: WGSL has no isinf or isnan, and a comparison with NaN is false.
fn sf_reflect_finite(d: f32) -> bool {
    return abs(d) <= 3.40282347e38;
}
