// requires: sf_reflect_usable
// |r| (the distance classical environment mapping reads in direction r) and the start
// d0 with |x + r d0| = |r|: exact where the environment is a sphere around the
// reference point. Returns float2(|r|, d0); `ok` turns false where |r| is unusable.
float2 sf_reflect_start(TextureCube<float4> environment, SamplerState environment_sampler,
                        float3 x, float3 r, inout bool ok) {
    float stored = environment.SampleLevel(environment_sampler, r, 0.0).a;
    float radius = 1.0;
    if (sf_reflect_usable(stored)) {
        radius = stored;
    } else {
        ok = false;
    }
    float b = dot(x, r);
    float disc = b * b - dot(x, x) + radius * radius;
    return float2(radius, max(-b + sqrt(max(disc, 0.0)), 0.0));
}
