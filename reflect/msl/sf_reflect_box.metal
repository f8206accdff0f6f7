// requires: sf_reflect_box_exit
// Parallax-corrected cube map (Lagarde and Zanuttini 2012): the ray's exit from the box
// proxy, looked up from the reference point; r (code 3) where x is outside the box.
float4 sf_reflect_box(float3 x, float3 r, float3 low, float3 high) {
    float d = sf_reflect_box_exit(x, r, low, high);
    if (d < 0.0 || isinf(d) || isnan(d)) {
        return float4(r, 3.0);
    }
    float3 p = x + r * d;
    return length(p) < 1e-9 ? float4(r, 0.0) : float4(p, 0.0);
}
