// requires: sf_reflect_start, sf_reflect_residual, sf_reflect_found
// The safeguarded fixed point (not in the thesis): the fixed point's steps,
// d <- d + |r| (1 - |p|/|p'|), until two iterates' residuals change sign; from then on
// regula falsi steps inside that bracket (the plain iteration jumps back and forth across
// a depth discontinuity, where more steps are not better). `iterations` steps, the same
// reads as the fixed point's. Returns float4(direction, fallback code).
float4 sf_reflect_guarded(texturecube<float> environment, sampler environment_sampler,
                          float3 x, float3 r, int iterations) {
    bool ok = true;
    float2 start = sf_reflect_start(environment, environment_sampler, x, r, ok);
    float d = start.y;
    float f = 0.0;
    if (iterations > 0) {  // fixed_point:0 reads no residual
        f = sf_reflect_residual(environment, environment_sampler, x, r, d, ok);
    }
    bool bracketed = false;
    float a = 0.0;
    float f_a = 0.0;
    float b = 0.0;
    float f_b = 0.0;
    for (int i = 0; i < iterations; ++i) {
        float next = max(d + start.x * f, 0.0);
        if (bracketed) {
            float slope = f_a - f_b;
            next = abs(slope) < 1e-9 ? b : a + (b - a) * f_a / slope;
        }
        if (i + 1 < iterations) {
            float f_next = sf_reflect_residual(environment, environment_sampler, x, r, next, ok);
            if (bracketed) {
                if (f_next > 0.0) {
                    a = next;
                    f_a = f_next;
                } else {
                    b = next;
                    f_b = f_next;
                }
            } else if ((f > 0.0) != (f_next > 0.0)) {
                bracketed = true;
                if (f > 0.0) {
                    a = d;
                    f_a = f;
                    b = next;
                    f_b = f_next;
                } else {
                    a = next;
                    f_a = f_next;
                    b = d;
                    f_b = f;
                }
            }
            f = f_next;
        }
        d = next;
    }
    return sf_reflect_found(x, r, d, ok);
}
