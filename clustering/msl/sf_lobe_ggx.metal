// GGX (Walter et al. 2007) with height-correlated Smith masking (Heitz 2014):
// D G2 / (4 n.v) omega for n.l > 0, alpha widened by the light's size
// (alpha'^2 = alpha^2 + 0.5 omega, clustering/_lobes.py). Returns float2(weight, v.h).
float2 sf_lobe_ggx(float3 n, float3 v, float3 l, float omega, float alpha, float spread) {
    float cos_light = max(dot(n, l), 0.0);
    float cos_view = max(dot(n, v), 1e-4);
    float a2 = max(alpha * alpha + 0.5 * spread, 1e-8);
    float3 h = l + v;
    float lh = length(h);
    h = lh > 1e-30 ? h / lh : float3(0.0);
    float nh = clamp(dot(n, h), 0.0, 1.0);
    float q = nh * nh * (a2 - 1.0) + 1.0;
    float d = a2 / (3.14159265358979324 * q * q);
    float cl2 = max(max(cos_light, 1e-6) * max(cos_light, 1e-6), 1e-12);
    float cv2 = max(cos_view * cos_view, 1e-12);
    float lambda_l = (sqrt(1.0 + a2 * (1.0 - cl2) / cl2) - 1.0) * 0.5;
    float lambda_v = (sqrt(1.0 + a2 * (1.0 - cv2) / cv2) - 1.0) * 0.5;
    float g2 = 1.0 / (1.0 + lambda_l + lambda_v);
    float weight = cos_light > 0.0 ? d * g2 / (4.0 * cos_view) * omega : 0.0;
    return float2(weight, clamp(dot(v, h), 0.0, 1.0));
}
