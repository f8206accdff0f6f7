// GGX (Walter et al. 2007) with height-correlated Smith masking (Heitz 2014):
// D G2 / (4 n.v) omega for n.l > 0, alpha widened by the light's size
// (alpha'^2 = alpha^2 + 0.5 omega, clustering/_lobes.py). Returns vec2(weight, v.h).
fn sf_lobe_ggx(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, omega: f32, alpha: f32,
               spread: f32) -> vec2<f32> {
    let cos_light = max(dot(n, l), 0.0);
    let cos_view = max(dot(n, v), 1e-4);
    let a2 = max(alpha * alpha + 0.5 * spread, 1e-8);
    var h = l + v;
    let lh = length(h);
    h = select(vec3<f32>(0.0), h / lh, lh > 1e-30);
    let nh = clamp(dot(n, h), 0.0, 1.0);
    let q = nh * nh * (a2 - 1.0) + 1.0;
    let d = a2 / (3.14159265358979324 * q * q);
    let cl2 = max(max(cos_light, 1e-6) * max(cos_light, 1e-6), 1e-12);
    let cv2 = max(cos_view * cos_view, 1e-12);
    let lambda_l = (sqrt(1.0 + a2 * (1.0 - cl2) / cl2) - 1.0) * 0.5;
    let lambda_v = (sqrt(1.0 + a2 * (1.0 - cv2) / cv2) - 1.0) * 0.5;
    let g2 = 1.0 / (1.0 + lambda_l + lambda_v);
    let weight = select(0.0, d * g2 / (4.0 * cos_view) * omega, cos_light > 0.0);
    return vec2<f32>(weight, clamp(dot(v, h), 0.0, 1.0));
}
