// Thesis IV: the radiance a VPL (position y, normal ny, RGB power; ny = 0: isotropic, a
// point light's) sends the visible point x (normal nx, diffuse albedo), unoccluded:
// power * e * cos_x / max(|x - y|^2, epsilon) * albedo / pi, with e = cos_y / pi
// (Lambertian) or 1 / (4 pi) (isotropic). Zero behind either surface and for a VPL on x.
float3 sf_vpl_contribution(float3 x, float3 nx, float3 albedo, float3 y, float3 ny,
                           float3 power, float epsilon) {
    float3 w = y - x;
    float d2 = dot(w, w);
    if (d2 < 1e-24) {
        return (float3)0.0;
    }
    float inv = rsqrt(d2);
    float cos_x = max(dot(nx, w) * inv, 0.0);
    float e = dot(ny, ny) < 0.5 ? 0.25 : max(-dot(ny, w) * inv, 0.0);
    // 1 / pi^2: one pi from e, one from the diffuse BRDF albedo / pi.
    return power * albedo * (e * cos_x / max(d2, epsilon) * 0.101321183642337771);
}
