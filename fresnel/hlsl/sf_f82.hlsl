// requires: sf_schlick
// F82 (Hoffman 2019; Kutz et al. 2021; OpenPBR): Lazanyi with alpha = 6, a set so the
// curve meets the exact value at c = 1/7. (1 - c)^6 by multiplication.
float3 sf_f82(float cos_theta, float3 f0, float3 a) {
    float c = clamp(cos_theta, 0.0, 1.0);
    float m = 1.0 - c;
    float m2 = m * m;
    return sf_schlick(c, f0) - a * (c * (m2 * m2 * m2));
}
