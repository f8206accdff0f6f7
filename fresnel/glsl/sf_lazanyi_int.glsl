// requires: sf_schlick
// Lazanyi with a whole-number alpha in [0, 63] per channel: (1 - c)^alpha by binary
// exponentiation (six squarings), no pow.
vec3 sf_lazanyi_int(float cos_theta, vec3 f0, vec3 a, ivec3 alpha) {
    float c = clamp(cos_theta, 0.0, 1.0);
    float base = 1.0 - c;
    vec3 power = vec3(1.0);
    for (int bit = 0; bit < 6; ++bit) {
        power = mix(power, power * base, notEqual(alpha & (1 << bit), ivec3(0)));
        base *= base;
    }
    return sf_schlick(c, f0) - a * (c * power);
}
