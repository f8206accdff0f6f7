// Thesis IV: the radiance a VPL (position y, normal ny, RGB power; ny = 0: isotropic, a
// point light's) sends the visible point x (normal nx, diffuse albedo), unoccluded:
// power * e * cos_x / max(|x - y|^2, epsilon) * albedo / pi, with e = cos_y / pi
// (Lambertian) or 1 / (4 pi) (isotropic). Zero behind either surface and for a VPL on x.
vec3 sf_vpl_contribution(vec3 x, vec3 nx, vec3 albedo, vec3 y, vec3 ny, vec3 power,
                         float epsilon) {
    vec3 w = y - x;
    float d2 = dot(w, w);
    if (d2 < 1e-24) {
        return vec3(0.0);
    }
    float inv = inversesqrt(d2);
    float cos_x = max(dot(nx, w) * inv, 0.0);
    float e = dot(ny, ny) < 0.5 ? 0.25 : max(-dot(ny, w) * inv, 0.0);
    // 1 / pi^2: one pi from e, one from the diffuse BRDF albedo / pi.
    return power * albedo * (e * cos_x / max(d2, epsilon) * 0.101321183642337771);
}
