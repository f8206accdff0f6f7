// The lookup direction of a search that settled on ray parameter d: x + r d, or the
// classical direction r (fallback code 1) where the search read an unusable distance
// or d is not finite. Returns vec4(direction, code).
vec4 sf_reflect_found(vec3 x, vec3 r, float d, bool ok) {
    ok = ok && !(isinf(d) || isnan(d));
    vec3 p = x + r * (ok ? d : 0.0);
    if (!ok) {
        return vec4(r, 1.0);
    }
    if (length(p) < 1e-9) {
        return vec4(r, 0.0);
    }
    return vec4(p, 0.0);
}
