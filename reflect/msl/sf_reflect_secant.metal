// requires: sf_reflect_start, sf_reflect_residual, sf_reflect_found
// Distance impostors, the secant step of thesis II between guesses l and p:
// d_new = d_p + (d_l - d_p) f_p / (f_p - f_l), from l = d0 and p = one fixed-point
// step, `iterations` times. Returns float4(direction, fallback code).
float4 sf_reflect_secant(texturecube<float> environment, sampler environment_sampler,
                         float3 x, float3 r, int iterations) {
    bool ok = true;
    float2 start = sf_reflect_start(environment, environment_sampler, x, r, ok);
    float d_l = start.y;
    float f_l = sf_reflect_residual(environment, environment_sampler, x, r, d_l, ok);
    float d_p = max(d_l + start.x * f_l, 0.0);
    float f_p = sf_reflect_residual(environment, environment_sampler, x, r, d_p, ok);
    for (int i = 0; i < iterations; ++i) {
        float slope = f_p - f_l;
        float d_new = abs(slope) < 1e-9 ? d_p : d_p + (d_l - d_p) * f_p / slope;
        d_l = d_p;
        f_l = f_p;
        d_p = max(d_new, 0.0);
        if (i + 1 < iterations) {
            f_p = sf_reflect_residual(environment, environment_sampler, x, r, d_p, ok);
        }
    }
    return sf_reflect_found(x, r, d_p, ok);
}
