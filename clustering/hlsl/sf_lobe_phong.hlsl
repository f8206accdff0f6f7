// Normalised Phong (Lafortune and Willems 1994): (e+2)/(2 pi) max(0, r.l)^e n.l omega,
// r the mirror of v, the exponent widened by the lights' size, the solid angle `spread` (1/e' = 1/e + 0.36 omega,
// clustering/_lobes.py). Returns float2(weight, n.v for Fresnel).
float2 sf_lobe_phong(float3 n, float3 v, float3 l, float omega, float exponent, float spread) {
    float cos_light = max(dot(n, l), 0.0);
    float cos_view = max(dot(n, v), 1e-4);
    float3 mirror = 2.0 * dot(n, v) * n - v;
    float e = 1.0 / (1.0 / max(exponent, 1e-30) + 0.36 * spread);
    float lobe = (e + 2.0) / 6.28318530717958648 * pow(max(dot(mirror, l), 0.0), e);
    return float2(lobe * cos_light * omega, cos_view);
}
