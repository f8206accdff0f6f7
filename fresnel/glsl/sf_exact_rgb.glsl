// requires: sf_conductor
// Exact Fresnel with one (n, k) per channel: itself an approximation of the spectral truth.
vec3 sf_exact_rgb(float cos_theta, vec3 n, vec3 k) {
    return sf_conductor(cos_theta, n, k);
}
