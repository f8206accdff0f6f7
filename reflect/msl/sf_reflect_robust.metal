// requires: sf_reflect_box_exit, sf_reflect_residual, sf_reflect_found
// The robust variant (GPU Gems 3, ch. 17): a linear search at `steps` equal intervals
// of the ray to 1.05 times its exit from the room's box finds the first sign change of the residual, then
// `iterations` regula falsi steps keep the bracket. Where nothing is bracketed it
// answers the box proxy (code 2), and r where x is outside the box (code 3).
float4 sf_reflect_robust(texturecube<float> environment, sampler environment_sampler,
                         float3 x, float3 r, float3 low, float3 high, int steps, int iterations) {
    float far = sf_reflect_box_exit(x, r, low, high);
    if (far < 0.0 || isinf(far) || isnan(far)) {
        return float4(r, 3.0);
    }
    bool ok_a = true;
    float a = 0.0;
    float f_a = sf_reflect_residual(environment, environment_sampler, x, r, 0.0, ok_a);
    float b = 0.0;
    float f_b = 0.0;
    bool bracketed = false;
    for (int i = 1; i <= steps; ++i) {
        bool ok_b = true;
        b = (far * 1.05) * (float(i) / float(steps));
        f_b = sf_reflect_residual(environment, environment_sampler, x, r, b, ok_b);
        if (ok_a && ok_b && f_a > 0.0 && f_b <= 0.0) {
            bracketed = true;
            break;
        }
        a = b;
        f_a = f_b;
        ok_a = ok_b;
    }
    if (!bracketed) {
        float3 p = x + r * far;
        return float4(p, 2.0);
    }
    bool ok = true;
    float d = b;
    for (int j = 0; j < iterations; ++j) {
        float slope = f_a - f_b;
        d = abs(slope) < 1e-9 ? b : a + (b - a) * f_a / slope;
        if (j + 1 < iterations) {
            float f_d = sf_reflect_residual(environment, environment_sampler, x, r, d, ok);
            if (f_d > 0.0) {
                a = d;
                f_a = f_d;
            } else {
                b = d;
                f_b = f_d;
            }
        }
    }
    return sf_reflect_found(x, r, d, ok);
}
