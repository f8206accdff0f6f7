// Thesis IV: the scalar a contribution is thresholded by (the mean of its RGB).
fn sf_vpl_weight(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(1.0 / 3.0));
}
