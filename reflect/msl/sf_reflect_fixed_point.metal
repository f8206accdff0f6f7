// requires: sf_reflect_start, sf_reflect_residual, sf_reflect_found
// Distance impostors, the fixed-point step of thesis II: d <- d + |r| (1 - |p|/|p'|),
// `iterations` times from the start d0. Returns float4(direction, fallback code).
float4 sf_reflect_fixed_point(texturecube<float> environment, sampler environment_sampler,
                              float3 x, float3 r, int iterations) {
    bool ok = true;
    float2 start = sf_reflect_start(environment, environment_sampler, x, r, ok);
    float d = start.y;
    for (int i = 0; i < iterations; ++i) {
        float f = sf_reflect_residual(environment, environment_sampler, x, r, d, ok);
        d = max(d + start.x * f, 0.0);
    }
    return sf_reflect_found(x, r, d, ok);
}
