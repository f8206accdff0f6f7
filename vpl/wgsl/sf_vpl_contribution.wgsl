// Thesis IV: the radiance a VPL (position y, normal ny, RGB power; ny = 0: isotropic, a
// point light's) sends the visible point x (normal nx, diffuse albedo), unoccluded:
// power * e * cos_x / max(|x - y|^2, epsilon) * albedo / pi, with e = cos_y / pi
// (Lambertian) or 1 / (4 pi) (isotropic). Zero behind either surface and for a VPL on x.
fn sf_vpl_contribution(x: vec3<f32>, nx: vec3<f32>, albedo: vec3<f32>, y: vec3<f32>,
                       ny: vec3<f32>, power: vec3<f32>, epsilon: f32) -> vec3<f32> {
    let w = y - x;
    let d2 = dot(w, w);
    if (d2 < 1e-24) {
        return vec3<f32>(0.0);
    }
    let inv = inverseSqrt(d2);
    let cos_x = max(dot(nx, w) * inv, 0.0);
    let e = select(max(-dot(ny, w) * inv, 0.0), 0.25, dot(ny, ny) < 0.5);
    // 1 / pi^2: one pi from e, one from the diffuse BRDF albedo / pi.
    return power * albedo * (e * cos_x / max(d2, epsilon) * 0.101321183642337771);
}
