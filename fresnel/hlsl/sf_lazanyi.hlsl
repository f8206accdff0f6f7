// requires: sf_schlick
// Lazanyi and Szirmay-Kalos 2005 (thesis I): Schlick - a c (1 - c)^alpha, real alpha > 0.
// (1 - c)^alpha is exp2(alpha log2(1 - c)) for 1 - c > 0 and 0 at c = 1: pow(0, alpha)
// and log2(0) are never evaluated.
float3 sf_lazanyi(float cos_theta, float3 f0, float3 a, float3 alpha) {
    float c = clamp(cos_theta, 0.0, 1.0);
    float m = 1.0 - c;
    float3 power = m > 0.0 ? exp2(alpha * log2(max(m, 1.17549435e-38))) : (float3)0.0;
    return sf_schlick(c, f0) - a * (c * power);
}
