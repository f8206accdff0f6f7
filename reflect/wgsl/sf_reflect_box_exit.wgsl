// Where x + r d leaves the box [low, high] (relative to the reference point); negative
// when x is not inside the box.
fn sf_reflect_box_exit(x: vec3<f32>, r: vec3<f32>, low: vec3<f32>, high: vec3<f32>) -> f32 {
    if (any(x <= low) || any(x >= high)) {
        return -1.0;
    }
    let safe = select(r, vec3<f32>(1e-30), abs(r) < vec3<f32>(1e-30));
    let t1 = (low - x) / safe;
    let t2 = (high - x) / safe;
    let far = max(t1, t2);
    return min(far.x, min(far.y, far.z));
}
