// requires: sf_reflect_box_exit
// Parallax-corrected cube map (Lagarde and Zanuttini 2012): the ray's exit from the box
// proxy, looked up from the reference point; r (code 3) where x is outside the box.
vec4 sf_reflect_box(vec3 x, vec3 r, vec3 low, vec3 high) {
    float d = sf_reflect_box_exit(x, r, low, high);
    if (d < 0.0 || isinf(d) || isnan(d)) {
        return vec4(r, 3.0);
    }
    vec3 p = x + r * d;
    return length(p) < 1e-9 ? vec4(r, 0.0) : vec4(p, 0.0);
}
