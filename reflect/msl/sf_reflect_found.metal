// The lookup direction of a search that settled on ray parameter d: x + r d, or the
// classical direction r (fallback code 1) where the search read an unusable distance
// or d is not finite. Returns float4(direction, code).
float4 sf_reflect_found(float3 x, float3 r, float d, bool ok) {
    ok = ok && !(isinf(d) || isnan(d));
    float3 p = x + r * (ok ? d : 0.0);
    if (!ok) {
        return float4(r, 1.0);
    }
    if (length(p) < 1e-9) {
        return float4(r, 0.0);
    }
    return float4(p, 0.0);
}
