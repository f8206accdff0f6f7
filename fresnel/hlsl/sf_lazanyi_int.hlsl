// requires: sf_schlick
// Lazanyi with a whole-number alpha in [0, 63] per channel: (1 - c)^alpha by binary
// exponentiation (six squarings), no pow.
float3 sf_lazanyi_int(float cos_theta, float3 f0, float3 a, int3 alpha) {
    float c = clamp(cos_theta, 0.0, 1.0);
    float base = 1.0 - c;
    float3 power = (float3)1.0;
    for (int bit = 0; bit < 6; ++bit) {
        bool3 on = (alpha & (1 << bit)) != 0;
        power = on ? power * base : power;
        base *= base;
    }
    return sf_schlick(c, f0) - a * (c * power);
}
