// requires: sf_reflect_start, sf_reflect_residual, sf_reflect_found
// Distance impostors, the fixed-point step of thesis II: d <- d + |r| (1 - |p|/|p'|),
// `iterations` times from the start d0. Returns vec4(direction, fallback code).
vec4 sf_reflect_fixed_point(samplerCube environment, vec3 x, vec3 r, int iterations) {
    bool ok = true;
    vec2 start = sf_reflect_start(environment, x, r, ok);
    float d = start.y;
    for (int i = 0; i < iterations; ++i) {
        float f = sf_reflect_residual(environment, x, r, d, ok);
        d = max(d + start.x * f, 0.0);
    }
    return sf_reflect_found(x, r, d, ok);
}
