// Thesis III, diffuse: a light of solid angle omega in unit direction l weighs
// max(0, n.l) omega (the sum is the irradiance). Returns vec2(weight, Fresnel cosine).
vec2 sf_lobe_diffuse(vec3 n, vec3 v, vec3 l, float omega) {
    return vec2(max(dot(n, l), 0.0) * omega, 1.0);
}
